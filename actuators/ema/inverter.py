"""Three-phase PWM inverter of one EMA, with its Hall-sensor rotor-angle channel.

Paper: De Martin, Jacazio, Sorli, Aerospace 2022, 9, 114, §2.5: "three-phase inverter with pulse
width modulation (PWM)", "10 kHz ... carrier frequency", "the sensor suit was modeled through
second order transfer functions ... of the Hall-effect sensors". PWM after Mohan, Undeland,
Robbins, *Power Electronics*, ch. 8 (sine-triangle PWM); the functional (average-value) model as
in Krause et al., *Analysis of Electric Machinery and Drive Systems*, ch. 6.

Duty from the controller's phase-voltage reference (centred, sine-triangle):

    d_k = clip(0.5 + v_ref,k / V_dc, 0, 1)                                         [-]

Average-value model (default, INV_SWITCHING = 0), pole voltage against the DC-link midpoint:

    v_k = (d_k - 0.5) V_dc                                                          [V]

Switching model (INV_SWITCHING = 1): leg k is high (+V_dc/2) while the triangular carrier
c(t) in [0, 1] (valley at t = n/f_c, peak half a period later) is below d_k, else low (-V_dc/2).
Over a substep [t0, t1] the kernel returns the exact time average of that square wave,

    v_k = (on_time_k(t0, t1) / (t1 - t0) - 0.5) V_dc

so it reproduces the switched voltage (and the current ripple) as the substep shrinks well below
1/f_c (use >= 20 substeps per carrier period), and it keeps the volt-seconds exact for any step.
Over whole carrier periods both models give the same volt-seconds, hence the same mean currents;
a current loop sampled at the carrier valleys and peaks (20 kHz for a 10 kHz carrier) reads the
ripple-free mean current. Linear range: |v_ref| <= m_max V_dc/2 (m_max = 1 sine-triangle).
Dead time and device drops are neglected.

Hall-sensor angle channel: the second-order transfer function of the paper is taken as the
type-2 angle-tracking observer that interpolates the Hall signals,

    theta_hat/theta_el = (2 zeta w_n s + w_n^2) / (s^2 + 2 zeta w_n s + w_n^2)
    d theta_hat/dt = omega_hat + 2 zeta w_n (theta_el - theta_hat)
    d omega_hat/dt = w_n^2 (theta_el - theta_hat)

which has no steady lag at constant speed (a plain second-order low-pass would lag by
2 zeta omega_el / w_n, ~40 deg at full speed) and returns the speed estimate omega_hat used by the
decoupling and the force-loop damping. hall_sector() gives the six-step Hall code for reference.

Inputs/outputs: V_dc [V], f_c [Hz], duties [-], voltages [V], times [s], angles [rad],
w_n [rad/s], zeta [-].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..layout import Layout
from ._validation import check_fields

__all__ = [
    "INV_V_DC", "INV_F_CARRIER", "INV_SWITCHING", "INV_M_MAX", "INV_HALL_WN", "INV_HALL_ZETA",
    "INV_N_PARAMS", "InverterParams", "duty_from_voltage", "pole_voltages_average", "carrier_on_time",
    "pole_voltages_switching", "pole_voltages", "voltage_limit", "hall_observer_derivatives",
    "hall_sector",
]


@dataclass(frozen=True)
class InverterParams:
    """v_dc DC-link voltage [V]; f_carrier PWM carrier frequency [Hz]; switching 0 = average-value
    model, 1 = sine-triangle switching model; m_max linear modulation limit [-] in (0, 1];
    hall_wn, hall_zeta natural frequency [rad/s] and damping [-] of the Hall angle channel."""

    v_dc: float
    f_carrier: float
    switching: float
    m_max: float
    hall_wn: float
    hall_zeta: float

    def __post_init__(self) -> None:
        check_fields(self, flag=("switching",), unit=("m_max",))

    @classmethod
    def baseline(cls, switching: bool = False) -> "InverterParams":
        return cls(
            v_dc=270.0,                         # MEA HVDC bus (MIL-STD-704F 270 V DC): ~3 A per 0.4 kW EMA instead of ~30 A at 28 V
            f_carrier=10e3,                     # paper §2.5: "an initial value of 10 kHz" for the PWM carrier
            switching=1.0 if switching else 0.0,  # average-value model by default (paper: functional model [19])
            m_max=1.0,                          # sine-triangle linear range: phase peak <= V_dc/2 = 135 V
            hall_wn=2.0 * math.pi * 1000.0,     # 1 kHz: accel. error alpha_el/w_n^2 < 0.01 rad el. at 1e5 rad/s^2 (K_t i_max / J); above the 590 Hz max electrical frequency
            hall_zeta=0.7,                      # standard well-damped second order
        )

    def as_array(self) -> np.ndarray:
        return INV.pack(self)


# InverterParams.as_array() layout and its index constants
INV = Layout.of(InverterParams)
INV_V_DC = INV["v_dc"]                # V, DC-link voltage
INV_F_CARRIER = INV["f_carrier"]      # Hz, PWM carrier frequency
INV_SWITCHING = INV["switching"]      # -, 0 average-value model, 1 switching model
INV_M_MAX = INV["m_max"]              # -, linear modulation limit
INV_HALL_WN = INV["hall_wn"]          # rad/s, Hall angle channel natural frequency
INV_HALL_ZETA = INV["hall_zeta"]      # -, Hall angle channel damping
INV_N_PARAMS = INV.n


@njit(cache=True)
def voltage_limit(p):
    """Largest phase-voltage amplitude in the linear range, m_max V_dc / 2 [V]."""
    return p[INV_M_MAX] * 0.5 * p[INV_V_DC]


@njit(cache=True)
def duty_from_voltage(v_a, v_b, v_c, v_dc, out):
    """Centred sine-triangle duties d_k = clip(0.5 + v_k/V_dc, 0, 1) into out[0:3]."""
    out[0] = min(max(0.5 + v_a / v_dc, 0.0), 1.0)
    out[1] = min(max(0.5 + v_b / v_dc, 0.0), 1.0)
    out[2] = min(max(0.5 + v_c / v_dc, 0.0), 1.0)


@njit(cache=True)
def pole_voltages_average(d_a, d_b, d_c, v_dc, out):
    """Average-value pole voltages (d_k - 0.5) V_dc [V] into out[0:3]."""
    out[0] = (d_a - 0.5) * v_dc
    out[1] = (d_b - 0.5) * v_dc
    out[2] = (d_c - 0.5) * v_dc


@njit(cache=True)
def carrier_on_time(d, t, period):
    """Time in [0, t] (t >= 0) during which the triangular carrier (valley at 0) is below d [s]."""
    n = math.floor(t / period)
    tau = t - n * period
    half_on = 0.5 * d * period
    g = min(tau, half_on) + max(0.0, tau - (period - half_on))
    return n * d * period + g


@njit(cache=True)
def _leg_average(d, t0, t1, period):
    n0 = math.floor(t0 / period)
    base = n0 * period                     # measure from the period start: keeps the difference exact
    on = carrier_on_time(d, t1 - base, period) - carrier_on_time(d, t0 - base, period)
    return on / (t1 - t0)


@njit(cache=True)
def pole_voltages_switching(d_a, d_b, d_c, t0, t1, v_dc, f_c, out):
    """Switching-model pole voltages averaged exactly over [t0, t1] (t0 >= 0) [V] into out[0:3]."""
    period = 1.0 / f_c
    out[0] = (_leg_average(d_a, t0, t1, period) - 0.5) * v_dc
    out[1] = (_leg_average(d_b, t0, t1, period) - 0.5) * v_dc
    out[2] = (_leg_average(d_c, t0, t1, period) - 0.5) * v_dc


@njit(cache=True)
def pole_voltages(d_a, d_b, d_c, t0, t1, p, out):
    """Pole voltages over [t0, t1] from the model selected by p[INV_SWITCHING]."""
    if p[INV_SWITCHING] > 0.5:
        pole_voltages_switching(d_a, d_b, d_c, t0, t1, p[INV_V_DC], p[INV_F_CARRIER], out)
    else:
        pole_voltages_average(d_a, d_b, d_c, p[INV_V_DC], out)


@njit(cache=True)
def hall_observer_derivatives(theta_el, theta_hat, omega_hat, wn, zeta):
    """(d theta_hat/dt, d omega_hat/dt) of the second-order Hall angle channel."""
    e = theta_el - theta_hat
    return omega_hat + 2.0 * zeta * wn * e, wn * wn * e


@njit(cache=True)
def hall_sector(theta_el):
    """Six-step Hall sector 0..5 of the electrical angle (60 deg each, sector 0 from -30 deg)."""
    x = (theta_el + math.pi / 6.0) / (math.pi / 3.0)
    return int(math.floor(x)) % 6
