"""Oleo-pneumatic shock absorber of the landing-gear leg (single-chamber, Milwitzky & Cook).

The leg of the test article is the "non-linear spring-damper element representative of the
shock-absorber" between the moving platform and the wheel (paper Fig. 7, eqs. 7-8, where it is
linearised as k_leg, c_leg, F*_leg). Here it is the classical oleo-pneumatic model of
Milwitzky & Cook, *Analysis of Landing-Gear Behavior*, NACA Report 1154 (1953):

    F = F_gas + F_hyd + F_fric                                                   [N]

Gas spring (polytropic, with precharge):

    F_gas = p0 * A_a * (V0 / (V0 - A_a * s))**n - p_atm * A_a

    p0    absolute precharge pressure at full extension (s = 0)                   [Pa]
    A_a   pneumatic (gas) area                                                     [m^2]
    V0    gas volume at full extension                                             [m^3]
    n     polytropic index (1.0 isothermal / static, 1.1-1.3 dynamic)              [-]
    p_atm outside pressure acting on the piston area                               [Pa]

    so the preload at full extension is F_gas(0) = (p0 - p_atm) * A_a.

Hydraulic orifice damping (quadratic, separate compression / rebound orifices):

    F_hyd = rho * A_h**3 / (2 * Cd**2 * A_o**2) * s_dot * |s_dot|

    (Cd, A_o) = (cd_compression, orifice_area_compression) for s_dot > 0,
                (cd_rebound,     orifice_area_rebound)     for s_dot < 0.
    rho oil density [kg/m^3], A_h hydraulic area [m^2], A_o net orifice area [m^2].

Friction (seal + bearings), regularised Coulomb:

    F_fric = (mu_s * |F_gas| + mu_b * (N_upper + N_lower)) * tanh(s_dot / v_f)

    The bearing normal loads come from the horizontal (drag) force F_x at the axle, which bends
    the sliding tube between its two bearings. With the bearing overlap b = b0 + s and the
    axle-to-lower-bearing distance a = a0 - s (moment balance about each bearing):

        N_lower = |F_x| * (a + b) / b,      N_upper = |F_x| * a / b.

    tanh(s_dot / v_f) replaces sign(s_dot), so the law has a finite slope at rest,

        c_f = d F_fric / d s_dot = F_c / v_f * (1 - tanh^2(s_dot / v_f))     [N s/m]   (friction_damping)

    up to F_c / v_f ~ 1e6 N s/m. Explicitly at the 0.1 ms step it is unstable on the 22 kg axle
    (c_f dt / m > 2: a 5 kHz flip of the friction force); the plant couples it linearly implicitly
    instead: the stroke DoF's damping is set to c_f every base step and the actuator adds
    F_fric(s_dot0) - c_f s_dot0, so MuJoCo's implicit integrator applies the first-order expansion of
    F_fric about the step's start. The regularised law cannot hold a static stick exactly: the leg
    creeps at s_dot ~ v_f F / F_c, which is acceptable for landing / roll-out runs.

Conventions (fixed, the co-simulation loop relies on them): stroke s >= 0 is compression
(s = 0 fully extended), s_dot > 0 compressing, F > 0 resists compression (pushes the wheel axle
down and the leg up). The end stops are not part of this component: outside [0, stroke_max] the
gas law and the bearing geometry are evaluated at the nearest end of the stroke so the kernel
stays finite; the loop models top-out / bottoming contacts itself.

Kernels: ``shock_absorber_force(s, s_dot, f_x, p) -> (f_total, f_gas, f_hyd, f_fric)`` [N];
  ``coulomb_force(s, f_gas, f_x, p)`` [N]; ``friction_damping(s, s_dot, f_gas, f_x, p)`` [N s/m]
  s [m], s_dot [m/s], f_x horizontal (drag) force at the axle [N] (sign irrelevant),
  p = ShockAbsorberParams.as_array() indexed by the SA_* constants below.

Sources: Milwitzky & Cook, NACA Report 1154 (1953) (gas, orifice and bearing-friction terms);
physics-notes.md section 5.3; De Martin, Jacazio, Sorli, Aerospace 2022, 9, 114, eqs. 7-8
(where this element sits in the rig model).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from actuators.layout import Layout

from ._validation import check_fields

__all__ = [
    "SA_P0",
    "SA_AREA_GAS",
    "SA_VOLUME_GAS_EXTENDED",
    "SA_POLYTROPIC_INDEX",
    "SA_P_ATM",
    "SA_AREA_HYDRAULIC",
    "SA_ORIFICE_AREA_COMPRESSION",
    "SA_ORIFICE_AREA_REBOUND",
    "SA_CD_COMPRESSION",
    "SA_CD_REBOUND",
    "SA_OIL_DENSITY",
    "SA_SEAL_FRICTION_COEFFICIENT",
    "SA_BEARING_FRICTION_COEFFICIENT",
    "SA_BEARING_OVERLAP_EXTENDED",
    "SA_AXLE_TO_LOWER_BEARING_EXTENDED",
    "SA_FRICTION_VELOCITY",
    "SA_STROKE_MAX",
    "SA_N_PARAMS",
    "ShockAbsorberParams",
    "shock_absorber_force",
    "coulomb_force",
    "friction_damping",
    "gas_force",
    "static_force",
    "stroke_at_static_load",
]

# Fields that must be strictly positive; the rest must be >= 0 (all must be finite).
_STRICTLY_POSITIVE = (
    "p0",
    "area_gas",
    "volume_gas_extended",
    "polytropic_index",
    "area_hydraulic",
    "orifice_area_compression",
    "orifice_area_rebound",
    "cd_compression",
    "cd_rebound",
    "oil_density",
    "bearing_overlap_extended",
    "axle_to_lower_bearing_extended",
    "friction_velocity",
    "stroke_max",
)


@dataclass(frozen=True)
class ShockAbsorberParams:
    """Parameters of the oleo-pneumatic shock absorber, SI units.

    p0                              absolute gas precharge pressure at full extension [Pa]
    area_gas                        pneumatic area A_a [m^2]
    volume_gas_extended             gas volume at full extension V0 [m^3]
    polytropic_index                polytropic exponent n [-]
    p_atm                           outside (atmospheric) pressure on A_a [Pa], >= 0
    area_hydraulic                  hydraulic area A_h [m^2]
    orifice_area_compression        net orifice area in compression [m^2]
    orifice_area_rebound            net orifice area in rebound [m^2]
    cd_compression                  orifice discharge coefficient in compression [-]
    cd_rebound                      orifice discharge coefficient in rebound [-]
    oil_density                     rho [kg/m^3]
    seal_friction_coefficient       mu_s, seal friction per unit gas force [-], >= 0
    bearing_friction_coefficient    mu_b, bearing friction coefficient [-], >= 0
    bearing_overlap_extended        b0, distance between the bearings at s = 0 [m]
    axle_to_lower_bearing_extended  a0, axle to lower bearing at s = 0 [m]
    friction_velocity               v_f, tanh regularisation speed [m/s]
    stroke_max                      usable stroke [m]

    Checks: all finite; p_atm and the friction coefficients >= 0, all others > 0;
    p0 > p_atm (positive preload); V0 - A_a * stroke_max > 0 (gas never fully squeezed);
    a0 >= stroke_max (the axle never passes the lower bearing).
    """

    p0: float
    area_gas: float
    volume_gas_extended: float
    polytropic_index: float
    p_atm: float
    area_hydraulic: float
    orifice_area_compression: float
    orifice_area_rebound: float
    cd_compression: float
    cd_rebound: float
    oil_density: float
    seal_friction_coefficient: float
    bearing_friction_coefficient: float
    bearing_overlap_extended: float
    axle_to_lower_bearing_extended: float
    friction_velocity: float
    stroke_max: float

    def __post_init__(self) -> None:
        check_fields(self, _STRICTLY_POSITIVE)
        if self.p0 <= self.p_atm:
            raise ValueError(
                f"p0 (absolute precharge, {self.p0!r} Pa) must exceed p_atm ({self.p_atm!r} Pa)"
            )
        if self.volume_gas_extended - self.area_gas * self.stroke_max <= 0.0:
            raise ValueError(
                "volume_gas_extended must exceed area_gas * stroke_max "
                f"({self.volume_gas_extended!r} <= {self.area_gas * self.stroke_max!r} m^3)"
            )
        if self.axle_to_lower_bearing_extended < self.stroke_max:
            raise ValueError(
                "axle_to_lower_bearing_extended must be >= stroke_max "
                f"({self.axle_to_lower_bearing_extended!r} < {self.stroke_max!r} m)"
            )

    def as_array(self) -> np.ndarray:
        """Float64 parameter array for the kernels, indexed by the SA_* constants."""
        return SA.pack(self)


# ShockAbsorberParams.as_array() layout: the indices into the float64 array taken by the kernels
SA = Layout.of(ShockAbsorberParams)
SA_P0 = SA["p0"]                                                          # Pa, absolute
SA_AREA_GAS = SA["area_gas"]                                              # m^2
SA_VOLUME_GAS_EXTENDED = SA["volume_gas_extended"]                        # m^3
SA_POLYTROPIC_INDEX = SA["polytropic_index"]                              # -
SA_P_ATM = SA["p_atm"]                                                    # Pa
SA_AREA_HYDRAULIC = SA["area_hydraulic"]                                  # m^2
SA_ORIFICE_AREA_COMPRESSION = SA["orifice_area_compression"]              # m^2
SA_ORIFICE_AREA_REBOUND = SA["orifice_area_rebound"]                      # m^2
SA_CD_COMPRESSION = SA["cd_compression"]                                  # -
SA_CD_REBOUND = SA["cd_rebound"]                                          # -
SA_OIL_DENSITY = SA["oil_density"]                                        # kg/m^3
SA_SEAL_FRICTION_COEFFICIENT = SA["seal_friction_coefficient"]            # -
SA_BEARING_FRICTION_COEFFICIENT = SA["bearing_friction_coefficient"]      # -
SA_BEARING_OVERLAP_EXTENDED = SA["bearing_overlap_extended"]              # m
SA_AXLE_TO_LOWER_BEARING_EXTENDED = SA["axle_to_lower_bearing_extended"]  # m
SA_FRICTION_VELOCITY = SA["friction_velocity"]                            # m/s
SA_STROKE_MAX = SA["stroke_max"]                                          # m
SA_N_PARAMS = SA.n


@njit(cache=True)
def gas_force(s, p):
    """Polytropic gas-spring force F_gas(s) [N]; s [m] is clamped to [0, stroke_max]."""
    s_c = min(max(s, 0.0), p[SA_STROKE_MAX])
    a_a = p[SA_AREA_GAS]
    v0 = p[SA_VOLUME_GAS_EXTENDED]
    return p[SA_P0] * a_a * (v0 / (v0 - a_a * s_c)) ** p[SA_POLYTROPIC_INDEX] - p[SA_P_ATM] * a_a


@njit(cache=True)
def shock_absorber_force(s, s_dot, f_x, p):
    """Shock-absorber force and its parts, (f_total, f_gas, f_hyd, f_fric) [N].

    s stroke [m] (>= 0 compression), s_dot stroke rate [m/s] (> 0 compressing),
    f_x horizontal force at the axle [N], p = ShockAbsorberParams.as_array().
    Positive forces resist compression.
    """
    f_gas = gas_force(s, p)

    # Hydraulic orifice damping, compression or rebound orifice.
    if s_dot > 0.0:
        cd = p[SA_CD_COMPRESSION]
        a_o = p[SA_ORIFICE_AREA_COMPRESSION]
    else:
        cd = p[SA_CD_REBOUND]
        a_o = p[SA_ORIFICE_AREA_REBOUND]
    a_h = p[SA_AREA_HYDRAULIC]
    f_hyd = p[SA_OIL_DENSITY] * a_h * a_h * a_h / (2.0 * cd * cd * a_o * a_o) * s_dot * abs(s_dot)

    # Seal + bearing friction, regularised Coulomb.
    f_fric = coulomb_force(s, f_gas, f_x, p) * math.tanh(s_dot / p[SA_FRICTION_VELOCITY])

    return f_gas + f_hyd + f_fric, f_gas, f_hyd, f_fric


@njit(cache=True)
def coulomb_force(s, f_gas, f_x, p):
    """Friction level F_c = mu_s |F_gas| + mu_b (N_upper + N_lower) [N] at stroke s, gas force f_gas
    and axle drag f_x (bearing loads from the moment balance about each bearing)."""
    s_c = min(max(s, 0.0), p[SA_STROKE_MAX])
    b = p[SA_BEARING_OVERLAP_EXTENDED] + s_c
    a = p[SA_AXLE_TO_LOWER_BEARING_EXTENDED] - s_c
    fx = abs(f_x)
    n_lower = fx * (a + b) / b
    n_upper = fx * a / b
    return p[SA_SEAL_FRICTION_COEFFICIENT] * abs(f_gas) + p[SA_BEARING_FRICTION_COEFFICIENT] * (n_upper + n_lower)


@njit(cache=True)
def friction_damping(s, s_dot, f_gas, f_x, p):
    """Slope of the friction law, d F_fric / d s_dot = F_c / v_f (1 - tanh^2(s_dot / v_f)) [N s/m]."""
    v_f = p[SA_FRICTION_VELOCITY]
    th = math.tanh(s_dot / v_f)
    return coulomb_force(s, f_gas, f_x, p) / v_f * (1.0 - th * th)


def static_force(params: ShockAbsorberParams, s: float) -> float:
    """Static (s_dot = 0) shock-absorber force at stroke s [m], i.e. F_gas(s) [N].

    Plain-Python helper for initialisation and tests; s must lie in [0, stroke_max].
    """
    s = float(s)
    if not (0.0 <= s <= params.stroke_max):
        raise ValueError(f"s must lie in [0, stroke_max={params.stroke_max!r}] m, got {s!r}")
    return float(gas_force(s, params.as_array()))


def stroke_at_static_load(params: ShockAbsorberParams, force: float) -> float:
    """Stroke s [m] at which the static force equals ``force`` [N] (inverse of static_force).

    Returns 0.0 when force does not exceed the preload (p0 - p_atm) * A_a (the leg stays fully
    extended on its top-out stop). Raises ValueError when force exceeds the static force at
    stroke_max (the leg would bottom). Solved with scipy's brentq on [0, stroke_max] (the static
    curve is strictly increasing there), to ~1e-15 m.
    """
    from scipy.optimize import brentq

    force = float(force)
    if not math.isfinite(force):
        raise ValueError(f"force must be finite, got {force!r}")
    f_min = static_force(params, 0.0)
    f_max = static_force(params, params.stroke_max)
    if force <= f_min:
        return 0.0
    if force > f_max:
        raise ValueError(
            f"force {force!r} N exceeds the static force at stroke_max ({f_max!r} N): the leg bottoms"
        )
    p = params.as_array()
    return float(
        brentq(lambda s: gas_force(s, p) - force, 0.0, params.stroke_max, xtol=1e-15, rtol=8.9e-16)
    )
