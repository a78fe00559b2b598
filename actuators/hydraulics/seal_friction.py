"""Seal friction of the HLA cylinder: the LuGre model plus viscous friction (paper eq. 5, F_fr and gamma).

LuGre (Canudas de Wit, Olsson, Astrom, Lischinsky, IEEE TAC 40(3) 1995; physics-notes §5.4):

    g(v)   = F_c + (F_s - F_c) exp(-(v / v_s)^2)          Stribeck curve
    dz/dt  = v - sigma_0 |v| z / g(v)                      bristle deflection z [m]
    F_fr   = sigma_0 z + sigma_1 dz/dt                     seal friction [N]
    F_visc = gamma v                                       viscous friction (the paper's gamma)

v is the rod's velocity relative to the cylinder, x_dot [m/s]. Friction opposes v, so the net rod
force is F_h - F_fr - F_visc.

Integration. The LuGre z equation is stiff: sigma_0 |v| / g reaches 1e6 1/s at 0.1 m/s. The
mechanics hold v constant over a base step, and for constant v the z equation is linear in z.
So it is advanced by its exact solution over any step h:

    z_ss = sign(v) g(v) / sigma_0,     z(t + h) = z_ss + (z - z_ss) exp(-sigma_0 |v| h / g(v))

This update is unconditionally stable and never overshoots z_ss. At v = 0, z holds: that is
presliding, or the stuck state. Steady sliding gives the Stribeck static law exactly:
F = sign(v) g(v) + gamma v.

Parameters: F_c, F_s [N], v_s [m/s], sigma_0 [N/m], sigma_1 [N s/m], gamma [N s/m].
F_c = F_s = 0 switches the seal friction off (z stays 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from numba import njit

from ..layout import Layout
from ._validate import check_finite, check_nonnegative, check_positive


@dataclass(frozen=True)
class SealFriction:
    coulomb_force: float        # N, F_c
    static_force: float         # N, F_s >= F_c
    stribeck_velocity: float    # m/s, v_s
    bristle_stiffness: float    # N/m, sigma_0
    bristle_damping: float      # N s/m, sigma_1
    viscous_coefficient: float  # N s/m, gamma

    def __post_init__(self) -> None:
        for f in fields(self):
            check_finite(self, f.name)
        for name in ("coulomb_force", "static_force", "bristle_damping", "viscous_coefficient"):
            check_nonnegative(self, name)
        check_positive(self, "stribeck_velocity")
        check_positive(self, "bristle_stiffness")
        if self.static_force < self.coulomb_force:
            raise ValueError(f"SealFriction.static_force must be >= coulomb_force, got {self.static_force!r}")

    @classmethod
    def none(cls) -> "SealFriction":
        """No seal and no viscous friction (for analytic checks)."""
        return cls(coulomb_force=0.0, static_force=0.0, stribeck_velocity=0.01,
                   bristle_stiffness=1e7, bristle_damping=0.0, viscous_coefficient=0.0)

    def as_array(self) -> np.ndarray:
        return SF.pack(self)

    def steady_force(self, v: float) -> float:
        """Stribeck static law sign(v) g(v) + gamma v [N] (the LuGre steady state)."""
        return float(stribeck_force(v, self.as_array()))


# SealFriction.as_array() layout and its index constants
SF = Layout.of(SealFriction)
F_C = SF["coulomb_force"]            # N, Coulomb level
F_S = SF["static_force"]             # N, static (break-away) level
V_S = SF["stribeck_velocity"]        # m/s, Stribeck velocity
SIGMA_0 = SF["bristle_stiffness"]    # N/m, bristle stiffness
SIGMA_1 = SF["bristle_damping"]      # N s/m, bristle (micro) damping
GAMMA = SF["viscous_coefficient"]    # N s/m, viscous coefficient
N_FRICTION = SF.n


def baseline() -> SealFriction:
    """Low-friction PTFE seals of an 80 mm load actuator (all [est], to be identified on the rig)."""
    return SealFriction(
        coulomb_force=400.0,        # [est] piston + rod PTFE seals at ~100 bar, ~0.4 % of stall force
        static_force=600.0,         # [est] break-away 1.5 x Coulomb (LuGre demo ratio, physics-notes §5.4)
        stribeck_velocity=0.01,     # [est] typical of lubricated hydraulic seals, 5-20 mm/s
        bristle_stiffness=2.0e7,    # [est] presliding 20 um at F_c
        bristle_damping=2.0e4,      # [est] ~critical for the presliding mode of the 25 kg rod
        viscous_coefficient=1000.0,  # [est] gamma: 1 kN at 1 m/s
    )


# ------------------------------------------------------------------------------------------------
# Compiled kernels (`fr` is SealFriction.as_array())
# ------------------------------------------------------------------------------------------------

@njit(cache=True)
def stribeck_level(v, fr):
    """g(v) [N]."""
    r = v / fr[V_S]
    return fr[F_C] + (fr[F_S] - fr[F_C]) * math.exp(-r * r)


@njit(cache=True)
def bristle_update(z, v, h, fr):
    """Exact z(t + h) [m] for velocity v held over h."""
    g = stribeck_level(v, fr)
    if g <= 0.0:
        return 0.0
    if v == 0.0:
        return z
    s0 = fr[SIGMA_0]
    zss = g / s0 if v > 0.0 else -g / s0
    return zss + (z - zss) * math.exp(-s0 * abs(v) * h / g)


@njit(cache=True)
def friction_forces(z, v, fr):
    """(F_fr, F_visc) [N] at bristle state z and velocity v."""
    g = stribeck_level(v, fr)
    if g <= 0.0:
        f_seal = 0.0
    else:
        zd = v - fr[SIGMA_0] * abs(v) * z / g
        f_seal = fr[SIGMA_0] * z + fr[SIGMA_1] * zd
    return f_seal, fr[GAMMA] * v


@njit(cache=True)
def stribeck_force(v, fr):
    """Static Stribeck law [N]: sign(v) g(v) + gamma v (LuGre in steady sliding)."""
    g = stribeck_level(v, fr)
    if v > 0.0:
        return g + fr[GAMMA] * v
    if v < 0.0:
        return -g + fr[GAMMA] * v
    return 0.0
