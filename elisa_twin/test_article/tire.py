"""Tire - runway-simulator (drum) contact: normal force, Burckhardt friction, torques.

Paper: De Martin, Jacazio, Sorli, Aerospace 2022, 9, 114, eqs. 8-10.

Normal force (eq. 8, compressive only, "the tire never pulls"):

    F_n = max(0, k_t * delta + c_t * delta_dot)   if delta > 0,   else 0          [N]

    delta     tire deflection (>= 0 pressed on the drum) [m]; paper: x_leg - x_rw
    delta_dot deflection rate [m/s]; k_t [N/m], c_t [N s/m]

Effective rolling radius (eq. 9): r_eff = D_w/2 - delta [m]  (delta clamped at >= 0, so a
wheel off the drum has r_eff = D_w/2).

Slip. The paper calls lambda "the ratio" of the drum tip speed and the tire speed; the Burckhardt
law needs lambda in [0, 1] in braking, so it is read here as the braking slip

    lambda = (v_drum - v_wheel) / max(|v_drum|, v_eps) = 1 - v_wheel / v_drum  (|v_drum| > v_eps)

    v_drum  = omega_drum * D_drum / 2   drum tip speed (= aircraft speed on the rig) [m/s]
    v_wheel = omega_wheel * r_eff        wheel circumferential speed [m/s]
    v_eps   floor of the denominator [m/s], keeps lambda finite at v_drum = 0.

lambda = 0 free rolling, 1 locked wheel, < 0 when the wheel runs faster than the drum
(forward drum, v_drum > 0). lambda is clipped to [-1, 1], so it stays bounded at v_drum = 0
(|lambda| <= |v_wheel| / v_eps before clipping). The formula is odd under a reversal of both
speeds (drum running backwards: locked wheel -> lambda = -1), so f_t = mu F_n always pulls the
wheel speed towards the drum speed.

Speed/rotation signs: omega_wheel > 0 is forward rolling of the wheel, omega_drum > 0 is the drum
rotation whose tip speed drives the wheel forward (the two physically counter-rotate; each is
measured in its own "rolling" sense, as in eqs. 9 and 10).

Friction (Burckhardt 1993, tabulated in Kiencke & Nielsen, *Automotive Control Systems*):

    mu_B(lam, v) = (c1 * (1 - exp(-c2 * lam)) - c3 * lam) * exp(-c4 * v),   lam in [0, 1]
    d mu_B / d lam = (c1 * c2 * exp(-c2 * lam) - c3) * exp(-c4 * v)
    mu(lambda) = sign(lambda) * mu_B(|lambda|, |v_drum|)

    (the paper's mu * sign(lambda) with mu = mu_B(|lambda|) is folded into the signed mu here).

Tangential force on the tire at the contact: f_t = mu * F_n [N], positive in the direction that
accelerates the wheel (drum surface faster than the wheel -> f_t > 0). Its derivative at fixed
F_n with respect to the relative speed v_rel = v_wheel - v_drum (denominator of lambda held
fixed) is

    dft_dvrel = -F_n * mu_B'(|lambda|) * exp(-c4 |v_drum|) / max(|v_drum|, v_eps)   [N s/m]

which is <= 0 on the rising side of the mu-slip curve (stable, dissipative) and > 0 past the
peak; it is 0 where |lambda| is clipped (> 1) or F_n = 0. The loop uses it for a
linearly-implicit wheel-speed update.

Tread deflection (transient slip; the default, `transient = True`). Eq. 10's law of the kinematic
slip has no stick: at v_drum -> 0 its slope F_n c1 c2 / v_eps is ~1e7 N s/m and past |lambda| = 1 its
force is +-mu F_n with slope 0, so a braked wheel on a stopped drum chatters. The tire's longitudinal
carcass/tread deflection x_t [m] is a state instead (Pacejka, *Tire and Vehicle Dynamics*, 3rd ed. 2012,
ch. 7, the relaxation-length model; MF-Tyre's low-speed damping, ibid. ch. 8):

    sigma dx_t/dt + |V| x_t = sigma V_s,     V_s = v_drum - v_wheel,  V = v_drum           [m/s]
    kappa' = x_t / sigma                 transient slip; steady state at speed: kappa' = lambda
    f_t = sign(kappa') mu_B(|kappa'|, V) F_n + k_Vlow0 w(V) dx_t/dt,   |f_t| <= mu_B(lam*, V) F_n
    w(V) = (1 + cos(pi V / V_low)) / 2   for V < V_low, else 0          (MF-Tyre's low-speed fade)
    |x_t| <= sigma (1 - (1 - lam*) w(V))   the tread slides: at rest at the Burckhardt peak lam*,
                                           from V_low up at kappa' = 1

sigma the relaxation length [m], lam* = ln(c1 c2 / c3) / c2 the peak slip. At speed this is eq. 10
with the force lagging the slip by sigma / V (9 ms at 55 m/s); at rest it is a spring of
stiffness mu_B'(0) F_n / sigma that holds the wheel up to mu_B(lam*) F_n and slides at that force,
and the tread's rate damping makes the spring's swing decay. x_t advances with the implicit
relaxation x_new = (x_t + h V_s) / (1 + h V / sigma) over the base step h with the speeds at the
step's start; off the drum x_t = 0.

Torques (eq. 9 and eq. 10 without the brake torque and the viscous bearing terms):

    wheel: T_w  = +f_t * r_eff      - F_n * u * tanh(omega_wheel / omega_ref)     [N m]
    drum:  T_rw = -f_t * D_drum / 2 - F_n * u * tanh(omega_drum / omega_ref)      [N m]

    u rolling-resistance arm [m]; omega_ref [rad/s] (default 1; the paper writes tanh(theta_dot)
    in rad/s, i.e. omega_ref = 1 rad/s), regularising the sign of the rolling resistance.

Kernels (numba, plain floats and float64 arrays; p = TireParams.as_array(), TIRE_* indices):
    tire_forces(delta, delta_dot, omega_wheel, omega_drum, p)
        -> (f_n, f_t, mu, lam, r_eff, dft_dvrel)                 eq. 10's steady law
    transient_tire_forces(delta, delta_dot, omega_wheel, omega_drum, u, h, p)
        -> (f_n, f_t, mu, lam, r_eff, u_new, kappa)              the tread-deflection model
    burckhardt_peak_slip(c1, c2, c3) -> lam*
    normal_force(delta, delta_dot, k_t, c_t) -> f_n
    slip(v_drum, v_wheel, v_eps) -> lam
    burckhardt_mu(lam, v, c1, c2, c3, c4) -> mu_B;  burckhardt_dmu_dslip(...) -> d mu_B / d lam
    rolling_resistance_torque(f_n, omega, u, omega_ref) -> F_n u tanh(omega/omega_ref) (magnitude
        term, to be subtracted)
    wheel_torque(f_t, f_n, r_eff, omega_wheel, p), drum_torque(f_t, f_n, omega_drum, p)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numba import njit

from actuators.layout import Layout

from ._validation import check_fields

__all__ = [
    "TIRE_K_T",
    "TIRE_C_T",
    "TIRE_D_W",
    "TIRE_D_DRUM",
    "TIRE_U_ROLL",
    "TIRE_OMEGA_REF",
    "TIRE_V_EPS",
    "TIRE_C1",
    "TIRE_C2",
    "TIRE_C3",
    "TIRE_C4",
    "TIRE_SIGMA",
    "TIRE_TREAD_DAMPING",
    "TIRE_V_LOW",
    "TIRE_TRANSIENT",
    "TIRE_N_PARAMS",
    "TireParams",
    "normal_force",
    "effective_radius",
    "slip",
    "burckhardt_mu",
    "burckhardt_dmu_dslip",
    "rolling_resistance_torque",
    "tire_forces",
    "burckhardt_peak_slip",
    "transient_tire_forces",
    "wheel_torque",
    "drum_torque",
]

# TireParams.as_array() layout: the indices into the float64 array taken by the kernels (the field
# order, but `transient` last)
TIRE = Layout("k_t", "c_t", "wheel_diameter", "drum_diameter", "u_roll", "omega_ref", "v_eps", "c1", "c2", "c3", "c4",
              "relaxation_length", "tread_damping", "low_speed", "transient")
TIRE_K_T = TIRE["k_t"]                          # N/m
TIRE_C_T = TIRE["c_t"]                          # N s/m
TIRE_D_W = TIRE["wheel_diameter"]               # m
TIRE_D_DRUM = TIRE["drum_diameter"]             # m
TIRE_U_ROLL = TIRE["u_roll"]                    # m
TIRE_OMEGA_REF = TIRE["omega_ref"]              # rad/s
TIRE_V_EPS = TIRE["v_eps"]                      # m/s
TIRE_C1 = TIRE["c1"]                            # -
TIRE_C2 = TIRE["c2"]                            # -
TIRE_C3 = TIRE["c3"]                            # -
TIRE_C4 = TIRE["c4"]                            # s/m
TIRE_SIGMA = TIRE["relaxation_length"]          # m
TIRE_TREAD_DAMPING = TIRE["tread_damping"]      # N s/m
TIRE_V_LOW = TIRE["low_speed"]                  # m/s
TIRE_TRANSIENT = TIRE["transient"]              # 1.0 tread-deflection model, 0.0 steady law
TIRE_N_PARAMS = TIRE.n

_STRICTLY_POSITIVE = ("k_t", "wheel_diameter", "drum_diameter", "omega_ref", "v_eps", "c1", "c2",
                      "relaxation_length", "low_speed")


@dataclass(frozen=True)
class TireParams:
    """Tire-drum contact parameters, SI units.

    k_t             tire vertical stiffness [N/m], > 0
    c_t             tire vertical damping [N s/m], >= 0
    wheel_diameter  D_w, unloaded tire diameter [m], > 0
    drum_diameter   D_drum (paper D_rw), runway-simulator diameter [m], > 0
    u_roll          rolling-resistance arm u [m], >= 0
    omega_ref       tanh reference speed of the rolling resistance [rad/s], > 0 (default 1)
    v_eps           slip denominator floor [m/s], > 0 (default 0.1)
    c1, c2, c3, c4  Burckhardt coefficients: c1 [-] > 0, c2 [-] > 0, c3 [-] >= 0,
                    c4 [s/m] >= 0 (default: dry asphalt, c4 = 0)
    transient       True: the tread-deflection (transient-slip) model; False: eq. 10's steady
                    Burckhardt force of the kinematic slip (needs the implicit slip damping)
    relaxation_length  sigma, longitudinal relaxation length [m], > 0
    tread_damping   k_Vlow0, low-speed damping of the tread deflection rate [N s/m], >= 0
    low_speed       V_low, rolling speed below which the tread damping acts (cosine fade) [m/s], > 0

    Use ``with_surface(surface)`` to swap the Burckhardt coefficients for a
    ``surfaces.Surface`` (or anything with c1..c4 attributes).
    """

    k_t: float
    c_t: float
    wheel_diameter: float
    drum_diameter: float
    u_roll: float
    omega_ref: float = 1.0
    v_eps: float = 0.1
    c1: float = 1.2801
    c2: float = 23.99
    c3: float = 0.52
    c4: float = 0.0
    transient: bool = True
    relaxation_length: float = 0.5
    tread_damping: float = 4.0e3
    low_speed: float = 1.0

    def __post_init__(self) -> None:
        check_fields(self, _STRICTLY_POSITIVE)

    def with_surface(self, surface) -> "TireParams":
        """Copy with the Burckhardt coefficients c1..c4 taken from ``surface``."""
        return replace(self, c1=surface.c1, c2=surface.c2, c3=surface.c3, c4=surface.c4)

    def as_array(self) -> np.ndarray:
        """Float64 parameter array for the kernels, indexed by the TIRE_* constants."""
        return TIRE.pack(self)


@njit(cache=True)
def normal_force(delta, delta_dot, k_t, c_t):
    """Compressive-only contact force F_n [N] (eq. 8): max(0, k_t delta + c_t delta_dot), 0 off contact."""
    if delta > 0.0:
        f = k_t * delta + c_t * delta_dot
        if f > 0.0:
            return f
    return 0.0


@njit(cache=True)
def effective_radius(delta, d_w):
    """Effective rolling radius r_eff = D_w/2 - delta [m] (eq. 9), delta clamped at >= 0."""
    return 0.5 * d_w - max(delta, 0.0)


@njit(cache=True)
def slip(v_drum, v_wheel, v_eps):
    """Braking slip lambda = (v_drum - v_wheel) / max(|v_drum|, v_eps), clipped to [-1, 1]."""
    lam = (v_drum - v_wheel) / max(abs(v_drum), v_eps)
    return min(max(lam, -1.0), 1.0)


@njit(cache=True)
def burckhardt_mu(lam, v, c1, c2, c3, c4):
    """Burckhardt mu_B(lam, v) = (c1 (1 - exp(-c2 lam)) - c3 lam) exp(-c4 v), lam in [0, 1], v [m/s]."""
    return (c1 * (1.0 - math.exp(-c2 * lam)) - c3 * lam) * math.exp(-c4 * v)


@njit(cache=True)
def burckhardt_dmu_dslip(lam, v, c1, c2, c3, c4):
    """d mu_B / d lam = (c1 c2 exp(-c2 lam) - c3) exp(-c4 v)."""
    return (c1 * c2 * math.exp(-c2 * lam) - c3) * math.exp(-c4 * v)


@njit(cache=True)
def rolling_resistance_torque(f_n, omega, u, omega_ref):
    """Rolling-resistance torque term F_n u tanh(omega / omega_ref) [N m] (subtract it: it opposes omega)."""
    return f_n * u * math.tanh(omega / omega_ref)


@njit(cache=True)
def tire_forces(delta, delta_dot, omega_wheel, omega_drum, p):
    """Contact forces: (f_n [N], f_t [N], mu [-], lam [-], r_eff [m], dft_dvrel [N s/m]).

    delta [m], delta_dot [m/s], omega_wheel [rad/s], omega_drum [rad/s], p = TireParams.as_array().
    """
    f_n = normal_force(delta, delta_dot, p[TIRE_K_T], p[TIRE_C_T])
    r_eff = effective_radius(delta, p[TIRE_D_W])
    v_drum = omega_drum * 0.5 * p[TIRE_D_DRUM]
    v_wheel = omega_wheel * r_eff
    den = max(abs(v_drum), p[TIRE_V_EPS])
    lam_raw = (v_drum - v_wheel) / den
    lam = min(max(lam_raw, -1.0), 1.0)
    a = abs(lam)
    v = abs(v_drum)
    c1 = p[TIRE_C1]
    c2 = p[TIRE_C2]
    c3 = p[TIRE_C3]
    c4 = p[TIRE_C4]
    mu_b = burckhardt_mu(a, v, c1, c2, c3, c4)
    if lam > 0.0:
        mu = mu_b
    elif lam < 0.0:
        mu = -mu_b
    else:
        mu = 0.0
    f_t = mu * f_n
    if abs(lam_raw) > 1.0 or f_n == 0.0:
        dft_dvrel = 0.0
    else:
        # d mu / d lam = mu_B'(|lam|) on both sides; d lam / d v_rel = -1 / den.
        dft_dvrel = -f_n * burckhardt_dmu_dslip(a, v, c1, c2, c3, c4) / den
    return f_n, f_t, mu, lam, r_eff, dft_dvrel


@njit(cache=True)
def burckhardt_peak_slip(c1, c2, c3):
    """Slip of the Burckhardt maximum, lam* = ln(c1 c2 / c3) / c2 clipped to [0, 1] (1 when c3 = 0)."""
    if c3 <= 0.0 or c1 * c2 <= c3:
        return 1.0 if c3 <= 0.0 else 0.0
    return min(math.log(c1 * c2 / c3) / c2, 1.0)


@njit(cache=True)
def transient_tire_forces(delta, delta_dot, omega_wheel, omega_drum, u, h, p):
    """Tread-deflection contact: (f_n, f_t, mu, lam, r_eff, u_new, kappa) after advancing the tread
    deflection u [m] over the step h [s] (h = 0: evaluate only). lam is the kinematic slip (as
    tire_forces), kappa = u_new / sigma the transient slip the force is made of."""
    f_n = normal_force(delta, delta_dot, p[TIRE_K_T], p[TIRE_C_T])
    r_eff = effective_radius(delta, p[TIRE_D_W])
    v_drum = omega_drum * 0.5 * p[TIRE_D_DRUM]
    v_wheel = omega_wheel * r_eff
    lam = min(max((v_drum - v_wheel) / max(abs(v_drum), p[TIRE_V_EPS]), -1.0), 1.0)
    if f_n == 0.0:                      # off the drum the tread is free: no deflection, no force
        return 0.0, 0.0, 0.0, lam, r_eff, 0.0, 0.0
    sigma = p[TIRE_SIGMA]
    v = abs(v_drum)
    c1, c2, c3, c4 = p[TIRE_C1], p[TIRE_C2], p[TIRE_C3], p[TIRE_C4]
    k_peak = burckhardt_peak_slip(c1, c2, c3)
    fade = 0.5 * (1.0 + math.cos(math.pi * v / p[TIRE_V_LOW])) if v < p[TIRE_V_LOW] else 0.0
    u_max = sigma * (1.0 - (1.0 - k_peak) * fade)     # sliding limit: kappa* at rest, 1 from V_low up
    u_new = (u + h * (v_drum - v_wheel)) / (1.0 + h * v / sigma)       # implicit in the relaxation
    u_new = min(max(u_new, -u_max), u_max)
    rate = (u_new - u) / h if h > 0.0 else (v_drum - v_wheel) - v / sigma * u
    kappa = u_new / sigma
    mu_b = burckhardt_mu(abs(kappa), v, c1, c2, c3, c4)
    mu = mu_b if kappa > 0.0 else (-mu_b if kappa < 0.0 else 0.0)
    f_max = burckhardt_mu(k_peak, v, c1, c2, c3, c4) * f_n             # adhesion limit
    f_t = min(max(mu * f_n + p[TIRE_TREAD_DAMPING] * fade * rate, -f_max), f_max)
    return f_n, f_t, f_t / f_n, lam, r_eff, u_new, kappa


@njit(cache=True)
def wheel_torque(f_t, f_n, r_eff, omega_wheel, p):
    """Wheel torque from the contact (eq. 9 without brake and bearing terms) [N m]:
    f_t r_eff - F_n u tanh(omega_w / omega_ref)."""
    return f_t * r_eff - rolling_resistance_torque(f_n, omega_wheel, p[TIRE_U_ROLL], p[TIRE_OMEGA_REF])


@njit(cache=True)
def drum_torque(f_t, f_n, omega_drum, p):
    """Drum torque from the contact (eq. 10 without the bearing term) [N m]:
    -f_t D_drum/2 - F_n u tanh(omega_d / omega_ref)."""
    return -f_t * 0.5 * p[TIRE_D_DRUM] - rolling_resistance_torque(
        f_n, omega_drum, p[TIRE_U_ROLL], p[TIRE_OMEGA_REF]
    )
