"""Double-acting single-rod hydraulic cylinder: chamber pressures and rod force (paper eq. 5).

Paper eq. (5), as read here:
  * The flow terms' A_c are the chamber areas: A_c1 = A1 (cap side, chamber 1) and A_c2 = A2
    (annulus, chamber 2). The paper writes a bare A_c there (docs/design.md §4).
  * "beta / (V0 +- A x) dp/dt" is read as the capacitance form (V_i / beta) dp_i/dt, which is
    what the units require (Merritt ch. 6).
  * One V0 at mid stroke cannot hold for both chambers when A1 != A2. Each chamber gets its own
    dead volume instead, with x the rod extension from mid stroke:

      V1(x) = V_d1 + A1 (L/2 + x)          V2(x) = V_d2 + A2 (L/2 - x)                      (1)

    x is clamped to [-L/2, L/2] for the volumes. The end stops themselves are mechanical (the
    caller's MuJoCo joint limits). No cushioning is modelled.

Continuity of each chamber, Merritt ch. 6; Jelali & Kroll, Hydraulic Servo-systems, ch. 3:

  (V1 / beta_e(p1)) dp1/dt = Q1 - A1 x_dot - Q_li - Q_bp                                     (2)
  (V2 / beta_e(p2)) dp2/dt = Q2 + A2 x_dot + Q_li + Q_bp

  Q_li = C_li (p1 - p2)   laminar leakage across the piston seal
  Q_bp = by-pass orifice flow from chamber 1 to chamber 2 (orifice.py)
  Q1, Q2 = servovalve flows into the chambers (servovalve.py)

Pressures are clipped from below at the fluid's cavitation floor (fluid.Fluid.pressure_floor).

Hydraulic force on the rod, > 0 extends it (eq. 5, third line):

  F_h = p1 A1 - p2 A2                                                                       (3)

Oil-column stiffness at rest with the ports blocked. This is the linearisation of (2)-(3) in x
with Q1 = Q2 = Q_li = Q_bp = 0 (Merritt ch. 6, here with unequal areas):

  k_h = beta_1 A1^2 / V1 + beta_2 A2^2 / V2,       omega_h = sqrt(k_h / m)                   (4)

  For equal areas this is omega_h = sqrt(beta A^2 (1/V1 + 1/V2) / m) (physics-notes §5.1).

Units: areas [m^2], volumes [m^3], x [m], x_dot [m/s], pressures [Pa gauge], flows [m^3/s],
C_li [m^3/(s Pa)], force [N].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from numba import njit

from ..layout import Layout
from ._validate import check_finite, check_nonnegative, check_positive


@dataclass(frozen=True)
class Cylinder:
    piston_area: float          # m^2, A1
    annulus_area: float         # m^2, A2
    stroke: float               # m, L
    dead_volume_1: float        # m^3, cap side: valve manifold passage, port and end clearance
    dead_volume_2: float        # m^3, rod side
    leakage_coefficient: float  # m^3/(s Pa), C_li (0: leak-free piston)

    def __post_init__(self) -> None:
        for f in fields(self):
            check_finite(self, f.name)
        check_nonnegative(self, "leakage_coefficient")
        for name in ("piston_area", "annulus_area", "stroke", "dead_volume_1", "dead_volume_2"):
            check_positive(self, name)

    @classmethod
    def from_bore(cls, bore: float, rod: float, stroke: float, dead_volume_1: float,
                  dead_volume_2: float, leakage_coefficient: float, through_rod: bool = False) -> "Cylinder":
        """A cylinder of `bore` and `rod` diameters [m]: single-rod (A1 = bore area, A2 = annulus), or with
        `through_rod` a double-rod (through-rod, symmetric) one with the rod on both sides, A1 = A2 = annulus."""
        if not (math.isfinite(bore) and math.isfinite(rod) and 0.0 < rod < bore):
            raise ValueError(f"Cylinder.rod must satisfy 0 < rod < bore, got bore={bore!r}, rod={rod!r}")
        annulus = math.pi / 4.0 * (bore ** 2 - rod ** 2)
        a1 = annulus if through_rod else math.pi / 4.0 * bore ** 2
        return cls(piston_area=a1, annulus_area=annulus, stroke=stroke,
                   dead_volume_1=dead_volume_1, dead_volume_2=dead_volume_2,
                   leakage_coefficient=leakage_coefficient)

    def as_array(self) -> np.ndarray:
        return CYL.pack(self)

    def volumes(self, x: float) -> tuple[float, float]:
        v1, v2 = chamber_volumes(x, self.as_array())
        return float(v1), float(v2)

    def force(self, p1: float, p2: float) -> float:
        return float(hydraulic_force(p1, p2, self.as_array()))


# Cylinder.as_array() layout and its index constants
CYL = Layout.of(Cylinder)
A1 = CYL["piston_area"]              # m^2, cap-side piston area
A2 = CYL["annulus_area"]             # m^2, annulus area
STROKE = CYL["stroke"]               # m, full stroke L
V_D1 = CYL["dead_volume_1"]          # m^3, dead volume of chamber 1 (at x = -L/2)
V_D2 = CYL["dead_volume_2"]          # m^3, dead volume of chamber 2 (at x = +L/2)
C_LI = CYL["leakage_coefficient"]    # m^3/(s Pa), internal (piston-seal) leakage coefficient
N_CYLINDER = CYL.n


def baseline() -> Cylinder:
    """E-LISA HLA: 80 mm bore / 50 mm rod / 0.6 m stroke, with the valve on a manifold (all [est])."""
    return Cylinder.from_bore(
        bore=0.080,                 # docs/design.md §7 / rig baseline.toml: 80 mm bore, ~5.0e-3 m^2
        rod=0.050,                  # 50 mm rod -> annulus 3.06e-3 m^2 (ratio 0.61)
        stroke=0.60,                # rig baseline.toml: 0.6 m stroke
        dead_volume_1=0.15e-3,      # [est] manifold-mounted valve: ~0.15 L of passages, port and clearance
        dead_volume_2=0.15e-3,      # [est] same on the rod side
        leakage_coefficient=1e-13,  # [est] PTFE piston seal: 0.12 L/min at 200 bar
    )


# ------------------------------------------------------------------------------------------------
# Compiled kernels (`c` is Cylinder.as_array())
# ------------------------------------------------------------------------------------------------

@njit(cache=True)
def chamber_volumes(x, c):
    """Eq. (1): (V1, V2) [m^3] at rod extension x [m] from mid stroke (clamped to the stroke)."""
    half = 0.5 * c[STROKE]
    xc = min(max(x, -half), half)
    return c[V_D1] + c[A1] * (half + xc), c[V_D2] + c[A2] * (half - xc)


@njit(cache=True)
def pressure_rates(q1, q2, q_int, x_dot, beta1, beta2, v1, v2, c):
    """Eq. (2): (dp1/dt, dp2/dt) [Pa/s]. q_int = Q_li + Q_bp is the internal flow from 1 to 2."""
    dp1 = beta1 / v1 * (q1 - c[A1] * x_dot - q_int)
    dp2 = beta2 / v2 * (q2 + c[A2] * x_dot + q_int)
    return dp1, dp2


@njit(cache=True)
def hydraulic_force(p1, p2, c):
    """Eq. (3): p1 A1 - p2 A2 [N], > 0 extends the rod."""
    return p1 * c[A1] - p2 * c[A2]


@njit(cache=True)
def oil_column_stiffness(beta1, beta2, v1, v2, c):
    """Eq. (4): k_h [N/m] of the blocked oil columns."""
    return beta1 * c[A1] ** 2 / v1 + beta2 * c[A2] ** 2 / v2
