"""Three-stage flow-control servovalve (160 L/min class, main spool with its own LVDT loop).

The paper (§2.1, §2.4) gives only "160 L/min three-stage servovalve, internal parameters tuned to
the catalogue". The structure is the usual Moog D79x-type valve (Moog TB103; physics-notes §5.1):

  command u in [-1, 1]: the main-spool position demand as a fraction of full stroke (the valve
  electronics' rated input, e.g. +-10 V or +-10 mA).

  LVDT loop (proportional, in the valve electronics):
      e   = clip(u, -1, 1) - x_s / x_max
      i_p = clip(K_e e, -1, 1)                       pilot drive, saturated at rated current

  pilot (torque motor + two-stage pilot valve). A 2nd-order fit from drive to normalised pilot
  flow q_p, as TB103 recommends:
      q_p'' = w_p^2 (i_p - q_p) - 2 zeta_p w_p q_p'

  main spool, driven by the pilot flow. Its velocity saturates with the pilot flow, and its
  position is stopped at the stroke end:
      x_s' = v_max clip(q_p, -1, 1),       |x_s| <= x_max  (hard stop)

  Small-signal (unsaturated) closed loop, with K = K_e v_max / x_max [1/s]:
      x_s / (u x_max) = K / (s (s^2/w_p^2 + 2 zeta_p s / w_p + 1) + K)
  Its phase is -90 deg where the real part of the denominator vanishes:
      w_90 = sqrt(K w_p / (2 zeta_p))          (valid while w_90 < w_p)

Four-way critical-centre metering, one sharp-edged orifice per land. The land flow is sized by
the rated flow at the rated drop (Moog 76x/77x datasheet flow law):

      Q_land = Q_N (x_open / x_max) sqrt(|dp| / dp_N,land) tanh(2 lambda / lambda_crit) sign(dp)

  dp_N,land = rated_pressure_drop / 2. The rated drop is the total across the valve, P->A plus B->T.
  lambda = (2 x_open / nu) sqrt(2 |dp| / rho) is the land's flow number. The hydraulic diameter of
  a slit of opening x << width is 2x. The tanh factor is the laminar/turbulent transition of
  orifice.py. It is 1 to within 1e-12 at any opening above a few micrometres and a few bar. At a
  closing land it makes Q C1 in dp with a finite slope, and that slope goes into the linearly
  implicit pressure step.

      x_s > 0: P->A and B->T open          x_s < 0: P->B and A->T open
      Q1 = Q_PA - Q_AT + G_l (p_s - p1) - G_l (p1 - p_r)      into chamber 1 (cap side)
      Q2 = Q_PB - Q_BT + G_l (p_s - p2) - G_l (p2 - p_r)      into chamber 2 (annulus)

  G_l is a small laminar land-leakage conductance per land, the same at every opening. Its total
  null leakage is G_l (p_s - p_r) with the ports blocked.

Inputs: u [-], p_s, p_r, p1, p2 [Pa gauge], rho [kg/m^3], nu [m^2/s].
Outputs: Q1, Q2 [m^3/s, positive into the chamber], their slopes dQ1/dp1, dQ2/dp2 [m^3/(s Pa)].
States: q_p [-], q_p' [1/s], x_s [m].

The dynamics parameters are a class estimate, not a datasheet fit (physics-notes §5.1 [R]). Valves
of the 150-250 L/min three-stage class with LVDT feedback reach -90 deg at 50-100 Hz at +-10 %
signal, and go 0-100 % in 5-15 ms. The baseline gives f_90 = 78 Hz and a 0-100 % step to 90 % in
about 9.3 ms (99 % in 12 ms).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from numba import njit

from ..layout import Layout
from ._validate import check_finite, check_nonnegative, check_positive
from .orifice import LAMBDA_CRIT_SHARP, transition_flow

LPM = 1e-3 / 60.0    # m^3/s per L/min
BAR = 1e5            # Pa per bar


@dataclass(frozen=True)
class Servovalve:
    rated_flow: float              # m^3/s, Q_N at rated_pressure_drop
    rated_pressure_drop: float     # Pa, total valve drop at rated flow (2 lands)
    spool_stroke: float            # m, main-spool stroke x_max
    max_spool_velocity: float      # m/s, main-spool velocity at saturated pilot flow
    position_loop_gain: float      # -, K_e
    pilot_frequency: float         # rad/s, w_p
    pilot_damping: float           # -, zeta_p
    land_leakage: float            # m^3/(s Pa), G_l per land (0: leak-free)
    critical_flow_number: float    # -, lambda_crit of the lands

    def __post_init__(self) -> None:
        for f in fields(self):
            check_finite(self, f.name)
        check_nonnegative(self, "land_leakage")
        for f in fields(self):
            if f.name != "land_leakage":
                check_positive(self, f.name)

    def as_array(self) -> np.ndarray:
        return SV.pack(self)

    # --- small-signal figures (analytic) -------------------------------------------------------
    @property
    def loop_gain(self) -> float:
        """K = K_e v_max / x_max [1/s]: the LVDT loop's crossover for an ideal pilot."""
        return self.position_loop_gain * self.max_spool_velocity / self.spool_stroke

    def phase_90_frequency(self) -> float:
        """f_90 [Hz] of the linear (unsaturated) spool loop: sqrt(K w_p / (2 zeta_p)) / (2 pi)."""
        return math.sqrt(self.loop_gain * self.pilot_frequency / (2.0 * self.pilot_damping)) / (2.0 * math.pi)

    def small_signal_response(self, freq_hz) -> np.ndarray:
        """x_s / (u x_max) at freq_hz (complex array), unsaturated linear model."""
        s = 2j * np.pi * np.asarray(freq_hz, dtype=float)
        k, w, z = self.loop_gain, self.pilot_frequency, self.pilot_damping
        return k / (s * (s * s / w ** 2 + 2.0 * z * s / w + 1.0) + k)

    def saturation_error(self) -> float:
        """|e| above which the pilot drive saturates: 1 / K_e (a small signal stays below it)."""
        return 1.0 / self.position_loop_gain


# Servovalve.as_array() layout and its index constants
SV = Layout.of(Servovalve)
Q_N = SV["rated_flow"]                   # m^3/s, rated flow at the rated total drop
DP_N = SV["rated_pressure_drop"]         # Pa, rated total valve drop (both lands)
X_MAX = SV["spool_stroke"]               # m, main-spool stroke (each side)
V_MAX = SV["max_spool_velocity"]         # m/s, main-spool velocity at full pilot flow
K_E = SV["position_loop_gain"]           # -, LVDT-loop gain: pilot drive per unit normalised spool error
W_P = SV["pilot_frequency"]              # rad/s, pilot natural frequency
ZETA_P = SV["pilot_damping"]             # -, pilot damping ratio
G_LEAK = SV["land_leakage"]              # m^3/(s Pa), laminar leakage conductance per land
LAMBDA_C = SV["critical_flow_number"]    # -, critical flow number of the lands
N_VALVE = SV.n


def baseline() -> Servovalve:
    """160 L/min three-stage valve of the E-LISA HLA (Moog D792 class). Dynamics are a class estimate."""
    return Servovalve(
        rated_flow=160.0 * LPM,          # paper §2.1: 160 L/min
        rated_pressure_drop=70.0 * BAR,  # Moog rule: rated at 70 bar total = 35 bar per land
        spool_stroke=1.0e-3,             # [est] +-1 mm main spool; only sets the land flow numbers
        max_spool_velocity=0.12,         # [est] full stroke in 8.3 ms at saturated pilot flow -> 0-100 % t90 9.3 ms
        position_loop_gain=2.5,          # [est] K = 2.5 * 120 1/s = 300 1/s -> f_90 = 78 Hz; linear below 40 % error
        pilot_frequency=2.0 * math.pi * 180.0,  # [est] two-stage pilot class, f_90 150-250 Hz [R]
        pilot_damping=0.7,               # TB103 2nd-order fits, zeta 0.5-0.8 [R]
        land_leakage=3.0 * LPM / (204.0 * BAR),  # [est] 3 L/min main-stage null leakage at 204 bar
        critical_flow_number=LAMBDA_CRIT_SHARP,  # sharp lands, Wuest/Borutzky (orifice.py)
    )


# ------------------------------------------------------------------------------------------------
# Compiled kernels (`v` is Servovalve.as_array())
# ------------------------------------------------------------------------------------------------

@njit(cache=True)
def pilot_spool_rates(q, qd, xs, u, v):
    """Rates (dq_p/dt, dq_p'/dt, dx_s/dt) of the pilot and main spool for command u."""
    xmax = v[X_MAX]
    if u > 1.0:
        u = 1.0
    elif u < -1.0:
        u = -1.0
    xsc = min(max(xs, -xmax), xmax)
    ip = v[K_E] * (u - xsc / xmax)
    if ip > 1.0:
        ip = 1.0
    elif ip < -1.0:
        ip = -1.0
    w = v[W_P]
    dq = qd
    dqd = w * w * (ip - q) - 2.0 * v[ZETA_P] * w * qd
    qc = min(max(q, -1.0), 1.0)
    dxs = v[V_MAX] * qc
    if (xs >= xmax and dxs > 0.0) or (xs <= -xmax and dxs < 0.0):
        dxs = 0.0
    return dq, dqd, dxs


@njit(cache=True)
def land_flow(x_open, dp, v, rho, nu):
    """Flow [m^3/s] and slope dQ/d dp through one metering land opened by x_open >= 0 [m]."""
    if x_open <= 0.0:
        return 0.0, 0.0
    dpn_land = 0.5 * v[DP_N]
    cda = v[Q_N] * (x_open / v[X_MAX]) / math.sqrt(2.0 * dpn_land / rho)
    a = 2.0 * (2.0 * x_open) / (nu * v[LAMBDA_C])
    return transition_flow(dp, cda, a, rho)


@njit(cache=True)
def metering_flows(xs, ps, pr, p1, p2, v, rho, nu):
    """Flows into chamber 1 and 2 [m^3/s] and their slopes dQ1/dp1, dQ2/dp2 [m^3/(s Pa)]."""
    xmax = v[X_MAX]
    x = min(max(xs, -xmax), xmax)
    xp = x if x > 0.0 else 0.0
    xn = -x if x < 0.0 else 0.0
    g = v[G_LEAK]
    q_pa, s_pa = land_flow(xp, ps - p1, v, rho, nu)
    q_at, s_at = land_flow(xn, p1 - pr, v, rho, nu)
    q_pb, s_pb = land_flow(xn, ps - p2, v, rho, nu)
    q_bt, s_bt = land_flow(xp, p2 - pr, v, rho, nu)
    q1 = q_pa - q_at + g * (ps - p1) - g * (p1 - pr)
    q2 = q_pb - q_bt + g * (ps - p2) - g * (p2 - pr)
    dq1 = -s_pa - s_at - 2.0 * g
    dq2 = -s_pb - s_bt - 2.0 * g
    return q1, q2, dq1, dq2
