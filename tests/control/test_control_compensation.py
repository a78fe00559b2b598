"""Fig. 5's compensations (control/compensation.py): the velocity law cancels the motion's force rate in
the plant's own chamber equations, the land selection, the acceleration lead, the dp high-pass, and on
the twin the velocity compensation removes part of the loaded leg's low-frequency lag."""

from __future__ import annotations

import math

import numpy as np
import pytest

from actuators.hydraulics import cylinder as cyl
from elisa_twin.actuation.electrohydraulic_hla import compensation_params, hla_params
from elisa_twin.control.compensation import ActuatorCompensation
from elisa_twin.model.params import load_rig

T = 1e-3


def _comp(baseline, **keys) -> ActuatorCompensation:
    rig = load_rig("baseline", {f"compensation.{k}": v for k, v in keys.items()})
    return ActuatorCompensation(compensation_params(rig, hla_params(rig)), T)


def _settle(comp, x0, v, p1, p2, u_last, n=200):
    """Constant extension rate v from x0 for n periods; returns the last output."""
    for k in range(n):
        u = comp.step(x0 + v * (k + 1) * T, p1, p2, u_last)
    return u


def test_all_gains_zero_is_equation_1_alone(baseline):
    comp = _comp(baseline, velocity_gain=0.0, pressure_feedback_gain="0 1/N")
    assert not comp.p.active
    assert _settle(comp, 0.0, 0.05, 120e5, 90e5, 0.1) == 0.0


@pytest.mark.parametrize("u_last, v", [(0.15, 0.05), (0.15, -0.05), (-0.1, 0.05), (-0.1, -0.05)])
def test_velocity_compensation_cancels_the_motion_force_rate(baseline, u_last, v):
    """With the valve flows the law commands (the open lands' flow gains at the measured pressures), the
    plant's chamber equations (actuators.hydraulics.cylinder.pressure_rates) give dF_p/dt = 0 for the
    motion: A1 dp1/dt - A2 dp2/dt vanishes to round-off (the valve's own dynamics aside)."""
    comp = _comp(baseline, velocity_gain=1.0)
    p = comp.p
    p1, p2, x = 117e5, 94e5, 0.08
    u = _settle(comp, x - 200 * v * T, v, p1, p2, u_last)
    assert comp.velocity == pytest.approx(v, rel=1e-9)
    sq = lambda dp: p.rated_flow * math.sqrt(dp / p.land_pressure_drop)  # noqa: E731
    if u_last >= 0:                      # P->A into the cap side, B->T out of the annulus
        q1, q2 = sq(p.supply_pressure - p1) * u, -sq(p2 - p.return_pressure) * u
    else:                                # A->T out of the cap side, P->B into the annulus
        q1, q2 = sq(p1 - p.return_pressure) * u, -sq(p.supply_pressure - p2) * u
    c = hla_params(baseline).cylinder.as_array()
    v1, v2 = cyl.chamber_volumes(x, c)
    beta = 1.2e9
    dp1, dp2 = cyl.pressure_rates(q1, q2, 0.0, v, beta, beta, v1, v2, c)
    motion_rate = beta * (c[cyl.A1] ** 2 / v1 + c[cyl.A2] ** 2 / v2) * abs(v)   # what it would be uncompensated
    assert abs(c[cyl.A1] * dp1 - c[cyl.A2] * dp2) < 1e-9 * motion_rate
    assert math.copysign(1.0, u) == math.copysign(1.0, v)


def test_velocity_gain_scales_and_acceleration_lead_leads(baseline):
    full = _settle(_comp(baseline, velocity_gain=1.0), 0.0, 0.05, 117e5, 94e5, 0.15)
    half = _settle(_comp(baseline, velocity_gain=0.5), 0.0, 0.05, 117e5, 94e5, 0.15)
    assert half == pytest.approx(0.5 * full, rel=1e-12)
    # constant acceleration a: after the filters settle v_c = v(t) + tau_a a, i.e. the velocity of t + tau_a
    a, tau = 2.0, 5e-3
    comp = _comp(baseline, velocity_gain=1.0, acceleration_lead=f"{tau} s")
    x = lambda k: 0.5 * a * (k * T) ** 2  # noqa: E731
    for k in range(1, 400):
        comp.step(x(k), 117e5, 94e5, 0.15)
    # on a ramp the backward difference lags T/2 and the 2 ms filter its time constant; a constant
    # acceleration comes through both exactly
    lag = T / 2 + comp.p.velocity_filter
    assert comp.acceleration == pytest.approx(a, rel=1e-9)
    assert comp.velocity + tau * comp.acceleration == pytest.approx(a * (399 * T - lag + tau), rel=1e-9)


def test_pressure_feedback_is_a_first_order_high_pass(baseline):
    """A step of p1 A1 - p2 A2 by dF: u_p jumps to -K dF and decays as exp(-w_hp t) (bilinear map)."""
    k, f_hp = 2e-6, 5.0
    comp = _comp(baseline, pressure_feedback_gain=f"{k} 1/N", pressure_feedback_highpass=f"{f_hp} Hz")
    p = comp.p
    p1, p2 = 117e5, 94e5
    comp.reset(0.0, p1 * p.piston_area - p2 * p.annulus_area)
    dF = 1000.0
    out = [comp.step(0.0, p1 + dF / p.piston_area, p2) for _ in range(400)]
    w = 2 * math.pi * f_hp
    n = int(round(1 / (w * T)))           # one time constant
    assert out[0] == pytest.approx(-k * dF * (1 + (2 - w * T) / (2 + w * T)) / 2, rel=1e-12)
    assert out[n] / out[0] == pytest.approx(math.exp(-w * n * T), rel=0.02)
    assert abs(out[-1]) < 1e-4 * abs(out[0])


def test_velocity_compensation_lifts_the_loaded_plant_phase(baseline):
    """Measured (double-rod HLA, laminar by-pass): at 30 kN, 3 % valve, 0.88 Hz the plant F_z / d
    lags 42.6 deg with eq. (1) alone and 9.5 deg with the velocity compensation, and its gain doubles
    (6.5e4 -> 1.25e5 N per unit valve): the motion's flow no longer comes out of the force."""
    from elisa_twin.analysis.margins import Excitation, plant_frf
    exc = Excitation(amplitude=0.03)
    assert baseline.compensation.velocity_gain == 1.0
    off = plant_frf(load_rig("baseline", {"compensation.velocity_gain": 0.0}), 30e3, exc, freqs=[0.88]).H[0]
    on = plant_frf(baseline, 30e3, exc, freqs=[0.88]).H[0]
    lag_off, lag_on = -np.degrees(np.angle(off)), -np.degrees(np.angle(on))
    print(f"lag off {lag_off:.1f} deg, on {lag_on:.1f} deg, |G| off {abs(off):.4g}, on {abs(on):.4g}")
    assert lag_off - lag_on > 20.0, (lag_off, lag_on)
    assert lag_on < 20.0
    assert abs(on) > 1.5 * abs(off)


def _lvdt_rates(comp, v, n, q):
    """The estimator's filtered rate on an LVDT reading of a constant rate v, quantised to q (round(y/q) q)."""
    out = []
    for k in range(n):
        comp.step(round(v * (k + 1) * T / q) * q, 120e5, 90e5, 0.1)
        out.append(comp.velocity)
    return np.array(out)


@pytest.mark.parametrize("estimator", ["difference", "adaptive_window"])
def test_rate_of_a_quantised_creep(baseline, estimator):
    """A 1.5 mm/s creep on the 16-bit LVDT (q = 10.7 um: a count every 7 periods). The difference passes each
    count as a pulse q / T (10.7 mm/s, half of it through the 1 ms filter); the adaptive window spans up to
    3 counts and keeps the estimate within 0.5 mm/s of the truth (measured: the largest error 0.30 mm/s;
    the difference's 3.9 mm/s)."""
    comp = _comp(baseline, velocity_estimator=estimator, velocity_gain=0.0)
    q = comp.p.position_lsb
    assert q == pytest.approx(0.7 / 2 ** 16)
    rates = _lvdt_rates(comp, 1.5e-3, 400, q)[100:]
    assert np.mean(rates) == pytest.approx(1.5e-3, rel=0.05)            # both unbiased on average
    if estimator == "difference":
        assert np.max(rates) > 4e-3                                     # the count pulses
    else:
        assert np.max(np.abs(rates - 1.5e-3)) < 0.5e-3
        assert comp.window > 7                                          # longer than one count's interval


def test_adaptive_window_stays_short_in_motion(baseline):
    """At 50 mm/s (4.7 counts per period, more than the 3 a window may span) the window is one period, as the
    difference: no lag added, the estimate within one count per period of the truth."""
    comp = _comp(baseline, velocity_estimator="adaptive_window", velocity_gain=0.0)
    q = comp.p.position_lsb
    rates = _lvdt_rates(comp, 0.05, 200, q)
    assert comp.window == 1 and np.max(np.abs(rates[-50:] - 0.05)) < q / T
