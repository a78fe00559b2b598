"""Hydraulic load actuator (HLA): servovalve + cylinder + by-pass + seal friction, compiled substep kernel.

Composition (paper eq. 5, §2.1, §2.4):

    servovalve.py   u -> pilot (2nd order) -> main spool (LVDT loop, stroke stop) -> Q1(p1), Q2(p2)
    cylinder.py     (V_i / beta_e(p_i)) dp_i/dt = Q_i -+ A_i x_dot -+ Q_li -+ Q_bp
    orifice.py      Q_bp = C_d(lambda) A_bp sqrt(2 |p1 - p2| / rho) sign(p1 - p2)
    fluid.py        beta_e(p, T, air), rho(T), nu(T)
    seal_friction.py LuGre F_fr(z, x_dot) + gamma x_dot

    net rod force  F = p1 A1 - p2 A2 - F_fr - gamma x_dot          (> 0 extends the rod)

Kernel contract: `hla_substeps(state, u_cmd, x, x_dot, p, dt, n_sub, out)`.
  state  float64[N_STATE]: pilot flow q_p [-], its rate [1/s], main spool x_s [m], p1, p2
         [Pa gauge], LuGre z [m]. It is updated in place.
  u_cmd  valve command [-], clipped to [-1, 1] (fraction of the rated spool stroke).
  x      rod extension from mid stroke [m] at the start of the base step. x_dot [m/s] is the rate.
         Both come from the mechanics and are held: x advances linearly with x_dot inside the step.
  p      HlaParams.as_array().  dt the base step [s] (1e-4 in the rig).  n_sub the substeps.
  out    float64[N_OUT], written at the end of the step (see the OUT_* constants).

Integration. Each substep h = dt / n_sub is one step of the two-stage Rosenbrock method ROS2
(Verwer, Spee, Blom & Hundsdorfer, SIAM J. Sci. Comput. 20(4) 1999, gamma = 1 + 1/sqrt(2)):

    (I - gamma h W) k1 = f(t, y)
    (I - gamma h W) k2 = f(t + h, y + h k1) - 2 k1
    y+ = y + 1.5 h k1 + 0.5 h k2

W is the exact Jacobian of the chamber pressures with respect to (p1, p2). That block is stiff:
chamber compliance V / beta_e, fed through open lands, leakage and the by-pass. At a closing land
the time constant drops to microseconds. W is zero for the valve states.

ROS2 is second order for any W (a W-method), and it is L-stable on the pressure block. So the
pressures are stable at any h, and a steady state (f = 0) is an exact fixed point.

On the valve states, where W = 0, the scheme reduces to Heun's explicit RK2. That is stable while
|lambda h| stays inside the RK2 region. The fastest mode is the pilot, w_p = 1131 rad/s with
zeta 0.7. The baseline h = 25 us (n_sub = 4) gives w_p h = 0.03, far inside.

The LuGre z is advanced by its exact solution for the held x_dot (seal_friction.py).

Coupling with the mechanics is explicit: the caller's mass sees this force over the next base
step. The oil column is then a symplectic-Euler spring, stable for omega_h dt < 2. For the 25 kg
rod on k_h ~ 4e7 N/m, omega_h dt = 0.13 at dt = 1e-4 s.

Outputs: OUT_FORCE [N] net force on the rod; OUT_P1, OUT_P2 [Pa gauge]; OUT_Q1, OUT_Q2 [m^3/s]
valve flows into the chambers; OUT_QBP [m^3/s] by-pass flow 1 -> 2; OUT_SPOOL [m] main-spool
position; OUT_F_HYD [N] p1 A1 - p2 A2; OUT_F_FRICTION [N] F_fr + gamma x_dot; OUT_QLI [m^3/s]
piston leakage 1 -> 2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..layout import Layout
from . import cylinder as cyl
from . import fluid as fl
from . import orifice as ori
from . import seal_friction as sf
from . import servovalve as sv
from ._validate import check_finite, check_positive
from .cylinder import Cylinder
from .fluid import Fluid
from .orifice import Orifice
from .seal_friction import SealFriction
from .servovalve import Servovalve

BAR = 1e5

# --- HlaParams.as_array() layout: an operating-point head, then the component arrays -----------
HLA = Layout(
    "rho", "nu", "beta_l", "kp", "air", "n_poly", "p_atm", "p_cav", "p_floor", "p_s", "p_r",
    ("servovalve", sv.SV), ("cylinder", cyl.CYL), ("bypass", ori.ORI), ("friction", sf.SF),
)
H_RHO = HLA["rho"]            # kg/m^3, oil density at the oil temperature (atmospheric)
H_NU = HLA["nu"]              # m^2/s, kinematic viscosity at the oil temperature
H_BETA_L = HLA["beta_l"]      # Pa, air-free bulk modulus at the oil temperature, p = 0
H_KP = HLA["kp"]              # -, d beta_l / d p
H_AIR = HLA["air"]            # -, entrained air fraction
H_NPOLY = HLA["n_poly"]       # -, polytropic index
H_PATM = HLA["p_atm"]         # Pa, atmospheric (absolute)
H_PCAV = HLA["p_cav"]         # Pa, cavitation floor (absolute)
H_PFLOOR = HLA["p_floor"]     # Pa, cavitation floor (gauge)
H_PS = HLA["p_s"]             # Pa, supply pressure (gauge)
H_PR = HLA["p_r"]             # Pa, return pressure (gauge)
N_HEAD = HLA["servovalve"]    # -, entries of the head
OFF_VALVE = HLA["servovalve"]  # Servovalve.as_array()
OFF_CYL = HLA["cylinder"]     # Cylinder.as_array()
OFF_BP = HLA["bypass"]        # Orifice.as_array() (by-pass)
OFF_FR = HLA["friction"]      # SealFriction.as_array()
N_PARAMS = HLA.n

# --- state ----------------------------------------------------------------------------------------
S_PILOT = 0        # -, normalised pilot flow q_p
S_PILOT_RATE = 1   # 1/s
S_SPOOL = 2        # m, main-spool position x_s
S_P1 = 3           # Pa gauge, cap-side chamber
S_P2 = 4           # Pa gauge, annulus chamber
S_Z = 5            # m, LuGre bristle deflection
N_STATE = 6

# --- outputs --------------------------------------------------------------------------------------
OUT_FORCE = 0      # N, net rod force (hydraulic - seal friction - viscous), > 0 extends
OUT_P1 = 1         # Pa gauge
OUT_P2 = 2         # Pa gauge
OUT_Q1 = 3         # m^3/s, valve flow into chamber 1
OUT_Q2 = 4         # m^3/s, valve flow into chamber 2
OUT_QBP = 5        # m^3/s, by-pass flow 1 -> 2
OUT_SPOOL = 6      # m, main-spool position
OUT_F_HYD = 7      # N, p1 A1 - p2 A2
OUT_F_FRICTION = 8  # N, F_fr + gamma x_dot (subtracted from OUT_F_HYD)
OUT_QLI = 9        # m^3/s, piston leakage 1 -> 2
N_OUT = 10

GAMMA_ROS2 = 1.0 + 1.0 / math.sqrt(2.0)
N_SUB_DEFAULT = 4          # h = 25 us at dt = 1e-4 s (substep convergence test)
DT_BASE = 1e-4             # s, the rig's MuJoCo base step


@dataclass(frozen=True)
class HlaParams:
    """Everything the HLA kernel needs, in SI units."""

    fluid: Fluid
    servovalve: Servovalve
    cylinder: Cylinder
    bypass: Orifice
    friction: SealFriction
    supply_pressure: float      # Pa gauge
    return_pressure: float      # Pa gauge
    oil_temperature: float      # K

    def __post_init__(self) -> None:
        for name, typ in (("fluid", Fluid), ("servovalve", Servovalve), ("cylinder", Cylinder),
                          ("bypass", Orifice), ("friction", SealFriction)):
            if not isinstance(getattr(self, name), typ):
                raise ValueError(f"HlaParams.{name} must be a {typ.__name__}")
        check_finite(self, "return_pressure")
        check_positive(self, "supply_pressure")
        check_positive(self, "oil_temperature")
        if self.return_pressure >= self.supply_pressure:
            raise ValueError("HlaParams.return_pressure must be below supply_pressure")
        if self.return_pressure < self.fluid.pressure_floor():
            raise ValueError("HlaParams.return_pressure must be above the fluid's cavitation floor")
        if not 200.0 < self.oil_temperature < 450.0:
            raise ValueError(f"HlaParams.oil_temperature must be in (200, 450) K, got {self.oil_temperature!r}")

    @classmethod
    def baseline(cls) -> "HlaParams":
        return baseline()

    def as_array(self) -> np.ndarray:
        f = self.fluid
        fa = f.as_array()
        t = self.oil_temperature
        return HLA.pack(dict(
            rho=fl.density(0.0, t, fa),
            nu=fl.kinematic_viscosity(t, fa),
            beta_l=fl.liquid_bulk_modulus_T(t, fa),
            kp=f.bulk_modulus_pressure_gain,
            air=f.air_fraction,
            n_poly=f.polytropic_index,
            p_atm=f.atmospheric_pressure,
            p_cav=f.cavitation_pressure,
            p_floor=f.pressure_floor(),
            p_s=self.supply_pressure,
            p_r=self.return_pressure,
            servovalve=self.servovalve, cylinder=self.cylinder, bypass=self.bypass, friction=self.friction,
        ))

    # --- conveniences ---------------------------------------------------------------------------
    def bulk_modulus(self, p: float) -> float:
        """beta_e [Pa] at gauge pressure p at the oil temperature."""
        return float(_beta_e(p, self.as_array()))

    def oil_column_stiffness(self, x: float, p1: float, p2: float) -> float:
        """k_h [N/m] of the blocked chambers at extension x and pressures p1, p2 (cylinder eq. 4)."""
        a = self.as_array()
        c = a[OFF_CYL:OFF_CYL + cyl.N_CYLINDER]
        v1, v2 = cyl.chamber_volumes(x, c)
        return float(cyl.oil_column_stiffness(_beta_e(p1, a), _beta_e(p2, a), v1, v2, c))


def baseline() -> HlaParams:
    """The E-LISA HLA: 160 L/min valve, 80/50 mm x 0.6 m cylinder, 1.5 mm by-pass, 207 bar, 40 degC."""
    return HlaParams(
        fluid=fl.baseline(),                 # MIL-PRF-5606 class, 0.5 % air (paper §2.4)
        servovalve=sv.baseline(),            # 160 L/min at 70 bar, f_90 78 Hz (class estimate)
        cylinder=cyl.baseline(),             # 80 mm bore, 50 mm rod, 0.6 m stroke
        bypass=ori.baseline_bypass(),        # [est] 1.5 mm sharp-edged by-pass (paper §2.1)
        friction=sf.baseline(),              # [est] PTFE seals, LuGre
        supply_pressure=207.0 * BAR,         # paper §2.1: power unit at 207 bar
        return_pressure=3.0 * BAR,           # [est] return line back-pressure through the filter/cooler
        oil_temperature=fl.ZERO_C + 40.0,    # paper §2.4: 40 degC
    )


# ------------------------------------------------------------------------------------------------
# Compiled kernel
# ------------------------------------------------------------------------------------------------

@njit(cache=True)
def _beta_e(pr, p):
    pc = max(pr, p[H_PFLOOR])
    bl = p[H_BETA_L] + p[H_KP] * pc
    return fl.effective_bulk_modulus(pc, bl, p[H_AIR], p[H_NPOLY], p[H_PATM], p[H_PCAV])


@njit(cache=True)
def _rates(q, qd, xs, p1, p2, u, x, x_dot, p, v, c, bp):
    """Right-hand side and the pressure Jacobian; also the flows (for the outputs)."""
    rho = p[H_RHO]
    nu = p[H_NU]
    dq, dqd, dxs = sv.pilot_spool_rates(q, qd, xs, u, v)
    q1, q2, s1, s2 = sv.metering_flows(xs, p[H_PS], p[H_PR], p1, p2, v, rho, nu)
    qbp, sbp = ori.orifice_flow(p1 - p2, bp[ori.CD_INF] * bp[ori.AREA], bp[ori.D_H],
                                bp[ori.LAMBDA_CRIT], rho, nu)
    qli = c[cyl.C_LI] * (p1 - p2)
    gi = c[cyl.C_LI] + sbp
    v1, v2 = cyl.chamber_volumes(x, c)
    b1 = _beta_e(p1, p)
    b2 = _beta_e(p2, p)
    dp1, dp2 = cyl.pressure_rates(q1, q2, qli + qbp, x_dot, b1, b2, v1, v2, c)
    c1 = b1 / v1
    c2 = b2 / v2
    j11 = c1 * (s1 - gi)
    j12 = c1 * gi
    j21 = c2 * gi
    j22 = c2 * (s2 - gi)
    return dq, dqd, dxs, dp1, dp2, j11, j12, j21, j22, q1, q2, qbp, qli


@njit(cache=True)
def _ros2_substep(q, qd, xs, p1, p2, u, x0, x_dot, h, gh, floor, xmax, p, v, c, bp):
    """One ROS2 substep of h from the rod position x0 (the pressure block linearly implicit, W = I - gamma h J;
    the spool clipped at its stops, the pressures at the floor); the new (q, qd, xs, p1, p2)."""
    r = _rates(q, qd, xs, p1, p2, u, x0, x_dot, p, v, c, bp)
    # W = I - gamma h J on the pressure block (an M-matrix: det > 0)
    m11 = 1.0 - gh * r[5]
    m12 = -gh * r[6]
    m21 = -gh * r[7]
    m22 = 1.0 - gh * r[8]
    det = m11 * m22 - m12 * m21
    k1q = r[0]
    k1qd = r[1]
    k1xs = r[2]
    k1p1 = (m22 * r[3] - m12 * r[4]) / det
    k1p2 = (m11 * r[4] - m21 * r[3]) / det

    xs_s = min(max(xs + h * k1xs, -xmax), xmax)
    p1_s = max(p1 + h * k1p1, floor)
    p2_s = max(p2 + h * k1p2, floor)
    r2 = _rates(q + h * k1q, qd + h * k1qd, xs_s, p1_s, p2_s, u, x0 + x_dot * h, x_dot, p, v, c, bp)
    b1 = r2[3] - 2.0 * k1p1
    b2 = r2[4] - 2.0 * k1p2
    k2q = r2[0] - 2.0 * k1q
    k2qd = r2[1] - 2.0 * k1qd
    k2xs = r2[2] - 2.0 * k1xs
    k2p1 = (m22 * b1 - m12 * b2) / det
    k2p2 = (m11 * b2 - m21 * b1) / det

    return (q + h * (1.5 * k1q + 0.5 * k2q),
            qd + h * (1.5 * k1qd + 0.5 * k2qd),
            min(max(xs + h * (1.5 * k1xs + 0.5 * k2xs), -xmax), xmax),
            max(p1 + h * (1.5 * k1p1 + 0.5 * k2p1), floor),
            max(p2 + h * (1.5 * k1p2 + 0.5 * k2p2), floor))


@njit(cache=True)
def hla_substeps(state, u_cmd, x, x_dot, p, dt, n_sub, out):
    """Advance the HLA over one base step dt with n_sub ROS2 substeps; write the outputs (see module)."""
    if n_sub < 1:
        raise ValueError("hla_substeps: n_sub must be >= 1")
    v = p[OFF_VALVE:OFF_VALVE + sv.N_VALVE]
    c = p[OFF_CYL:OFF_CYL + cyl.N_CYLINDER]
    bp = p[OFF_BP:OFF_BP + ori.N_ORIFICE]
    fr = p[OFF_FR:OFF_FR + sf.N_FRICTION]
    u = u_cmd
    if u > 1.0:
        u = 1.0
    elif u < -1.0:
        u = -1.0
    floor = p[H_PFLOOR]
    xmax = v[sv.X_MAX]
    h = dt / n_sub
    gh = GAMMA_ROS2 * h

    q = state[S_PILOT]
    qd = state[S_PILOT_RATE]
    xs = state[S_SPOOL]
    p1 = state[S_P1]
    p2 = state[S_P2]

    for k in range(n_sub):
        q, qd, xs, p1, p2 = _ros2_substep(q, qd, xs, p1, p2, u, x + x_dot * (k * h), x_dot, h, gh, floor, xmax,
                                          p, v, c, bp)

    z = sf.bristle_update(state[S_Z], x_dot, dt, fr)
    state[S_PILOT] = q
    state[S_PILOT_RATE] = qd
    state[S_SPOOL] = xs
    state[S_P1] = p1
    state[S_P2] = p2
    state[S_Z] = z

    r = _rates(q, qd, xs, p1, p2, u, x + x_dot * dt, x_dot, p, v, c, bp)
    f_h = cyl.hydraulic_force(p1, p2, c)
    f_fr, f_visc = sf.friction_forces(z, x_dot, fr)
    out[OUT_FORCE] = f_h - f_fr - f_visc
    out[OUT_P1] = p1
    out[OUT_P2] = p2
    out[OUT_Q1] = r[9]
    out[OUT_Q2] = r[10]
    out[OUT_QBP] = r[11]
    out[OUT_SPOOL] = xs
    out[OUT_F_HYD] = f_h
    out[OUT_F_FRICTION] = f_fr + f_visc
    out[OUT_QLI] = r[12]


# ------------------------------------------------------------------------------------------------
# Steady state at rest (x_dot = 0): for initialisation and analytic checks
# ------------------------------------------------------------------------------------------------

@njit(cache=True)
def _rest_residuals(xs, p1, p2, p):
    """Net inflow (chamber 1, chamber 2) [m^3/s] at rest with the spool held at xs."""
    v = p[OFF_VALVE:OFF_VALVE + sv.N_VALVE]
    c = p[OFF_CYL:OFF_CYL + cyl.N_CYLINDER]
    bp = p[OFF_BP:OFF_BP + ori.N_ORIFICE]
    q1, q2, _, _ = sv.metering_flows(xs, p[H_PS], p[H_PR], p1, p2, v, p[H_RHO], p[H_NU])
    qbp, _ = ori.orifice_flow(p1 - p2, bp[ori.CD_INF] * bp[ori.AREA], bp[ori.D_H],
                              bp[ori.LAMBDA_CRIT], p[H_RHO], p[H_NU])
    qi = c[cyl.C_LI] * (p1 - p2) + qbp
    return q1 - qi, q2 + qi


@njit(cache=True)
def _p2_given_p1(xs, p1, p):
    """Root in p2 of the chamber-2 balance (decreasing in p2) on [p_r, p_s], by bisection."""
    lo = p[H_PR]
    hi = p[H_PS]
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        _, r2 = _rest_residuals(xs, p1, mid, p)
        if r2 > 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@njit(cache=True)
def steady_pressures_array(xs, p):
    """(p1, p2) [Pa] with zero net chamber flow at rest, spool at xs [m] (nested monotone bisection)."""
    lo = p[H_PR]
    hi = p[H_PS]
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        r1, _ = _rest_residuals(xs, mid, _p2_given_p1(xs, mid, p), p)
        if r1 > 0.0:
            lo = mid
        else:
            hi = mid
    p1 = 0.5 * (lo + hi)
    return p1, _p2_given_p1(xs, p1, p)


@njit(cache=True)
def _static_force_array(xs, p):
    c = p[OFF_CYL:OFF_CYL + cyl.N_CYLINDER]
    p1, p2 = steady_pressures_array(xs, p)
    return cyl.hydraulic_force(p1, p2, c)


@njit(cache=True)
def _spool_for_force(force, p):
    xmax = p[OFF_VALVE + sv.X_MAX]
    lo = -xmax
    hi = xmax
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        if _static_force_array(mid, p) < force:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _conductive_at_null(params: HlaParams) -> bool:
    return params.servovalve.land_leakage > 0.0


def steady_pressures(params: HlaParams, u: float = 0.0) -> tuple[float, float]:
    """Chamber pressures [Pa] at rest (x_dot = 0) with the spool held at u * x_max.

    With the spool centred this needs some land leakage, because the pressures of a perfectly
    leak-free closed valve are undetermined.
    """
    if not math.isfinite(u):
        raise ValueError(f"u must be finite, got {u!r}")
    u = min(max(u, -1.0), 1.0)
    if u == 0.0 and not _conductive_at_null(params):
        raise ValueError("steady_pressures: a leak-free valve at null has no unique rest pressures")
    p1, p2 = steady_pressures_array(u * params.servovalve.spool_stroke, params.as_array())
    return float(p1), float(p2)


def static_force(params: HlaParams, u: float = 0.0) -> float:
    """Steady hydraulic force [N] at rest with the spool held at u * x_max (stall force at u = 1)."""
    p1, p2 = steady_pressures(params, u)
    return float(p1 * params.cylinder.piston_area - p2 * params.cylinder.annulus_area)


def rest_state_for_force(params: HlaParams, force: float) -> tuple[float, float, float]:
    """(p1, p2, u_hold) such that the HLA holds `force` [N] at rest in steady state.

    u_hold is the valve command that keeps the spool at the required offset. Use
    initial_state(params, p1, p2, spool=u_hold * x_max) and command u_hold to start without
    a transient.
    """
    if not math.isfinite(force):
        raise ValueError(f"force must be finite, got {force!r}")
    if not _conductive_at_null(params):
        raise ValueError("rest_state_for_force needs a valve with land leakage > 0")
    f_lo, f_hi = static_force(params, -1.0), static_force(params, 1.0)
    if not f_lo <= force <= f_hi:
        raise ValueError(f"force {force:.6g} N is outside the static range [{f_lo:.6g}, {f_hi:.6g}] N")
    a = params.as_array()
    xs = float(_spool_for_force(float(force), a))
    p1, p2 = steady_pressures_array(xs, a)
    return float(p1), float(p2), xs / params.servovalve.spool_stroke


def initial_state(params: HlaParams, p1: float, p2: float, spool: float = 0.0, z: float = 0.0) -> np.ndarray:
    """A state array with the pilot at rest, the spool at `spool` [m], chamber pressures p1, p2 [Pa]."""
    for name, val in (("p1", p1), ("p2", p2), ("spool", spool), ("z", z)):
        if not math.isfinite(val):
            raise ValueError(f"initial_state: {name} must be finite, got {val!r}")
    floor = params.fluid.pressure_floor()
    if p1 < floor or p2 < floor:
        raise ValueError("initial_state: p1 and p2 must be above the cavitation floor")
    xmax = params.servovalve.spool_stroke
    if abs(spool) > xmax:
        raise ValueError(f"initial_state: spool must be within +-{xmax} m")
    s = np.zeros(N_STATE, dtype=np.float64)
    s[S_SPOOL] = spool
    s[S_P1] = p1
    s[S_P2] = p2
    s[S_Z] = z
    return s


def hydraulic_force(params: HlaParams, p1: float, p2: float) -> float:
    """p1 A1 - p2 A2 [N]."""
    return params.cylinder.force(p1, p2)


def new_output() -> np.ndarray:
    """An output buffer for hla_substeps."""
    return np.zeros(N_OUT, dtype=np.float64)
