"""Sharp-edged orifice whose discharge coefficient depends on the Reynolds/flow number (the by-pass, eq. 5).

Turbulent law (paper eq. 5, Q_bp):

    Q = C_d A sqrt(2 |dp| / rho) sign(dp)                                                  (1)

Discharge coefficient vs the flow number. Borutzky, Barnard & Thoma, "An orifice flow model for
laminar and turbulent conditions", Simulation Modelling Practice and Theory 10 (2002) 141-152:

    lambda = (d_h / nu) sqrt(2 |dp| / rho)          flow number (Re = C_d lambda)
    C_d(lambda) = C_d_inf tanh(2 lambda / lambda_crit)                                     (2)

Laminar limit (lambda -> 0). C_d ~ 2 C_d_inf lambda / lambda_crit, so Q is proportional to dp:

    Q -> (4 C_d_inf A d_h / (rho nu lambda_crit)) dp         finite slope through dp = 0

Turbulent limit (lambda >> lambda_crit). C_d -> C_d_inf exponentially; it is within 1 % of the
limit once 2 lambda / lambda_crit > 2.65. Q(dp) is C1 through dp = 0: its slope is continuous and
finite, and only its second derivative jumps. So the flow can be integrated explicitly, and its
slope can go into a linearly implicit step.

lambda_crit is matched to Wuest's laminar law for a sharp orifice, C_d = delta sqrt(Re) with
delta = 0.2 (Merritt, Hydraulic Control Systems, ch. 3, orifice flow). Inserting Re = C_d lambda
gives C_d = delta^2 lambda. Equating that with the laminar limit of (2):

    lambda_crit = 2 C_d_inf / delta^2 = 2 * 0.611 / 0.04 = 30.6

C_d_inf = pi / (pi + 2) = 0.611 is the von Mises sharp-edged value (Merritt ch. 3).

Inputs: dp [Pa] (upstream - downstream), A [m^2], d_h [m], nu [m^2/s], rho [kg/m^3].
Output: Q [m^3/s], positive in the direction of dp; slope dQ/d(dp) [m^3/(s Pa)].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..layout import Layout
from ._validate import check_nonnegative, check_positive

CD_SHARP = math.pi / (math.pi + 2.0)     # von Mises sharp-edged jet, 0.611
WUEST_DELTA = 0.2                        # Wuest laminar coefficient, C_d = delta sqrt(Re) (Merritt ch. 3)
LAMBDA_CRIT_SHARP = 2.0 * CD_SHARP / WUEST_DELTA ** 2   # 30.6, see the docstring


@dataclass(frozen=True)
class Orifice:
    """A fixed orifice. area = 0 is a closed orifice (no by-pass)."""

    area: float                    # m^2, metering area
    hydraulic_diameter: float      # m, 4 A / wetted perimeter (the bore for a round hole)
    discharge_coefficient: float   # -, C_d_inf, turbulent limit
    critical_flow_number: float    # -, lambda_crit of eq. (2)

    def __post_init__(self) -> None:
        check_nonnegative(self, "area")
        check_positive(self, "hydraulic_diameter")
        check_positive(self, "discharge_coefficient")
        check_positive(self, "critical_flow_number")
        if self.discharge_coefficient > 1.0:
            raise ValueError(f"Orifice.discharge_coefficient must be <= 1, got {self.discharge_coefficient!r}")

    @classmethod
    def sharp_edged(cls, diameter: float) -> "Orifice":
        """A round sharp-edged hole of `diameter` [m] (use diameter 0 for a closed orifice)."""
        if not (math.isfinite(diameter) and diameter >= 0.0):
            raise ValueError(f"Orifice.diameter must be finite and >= 0, got {diameter!r}")
        return cls(area=math.pi / 4.0 * diameter ** 2, hydraulic_diameter=max(diameter, 1e-6),
                   discharge_coefficient=CD_SHARP, critical_flow_number=LAMBDA_CRIT_SHARP)

    def as_array(self) -> np.ndarray:
        return ORI.pack(self)

    def flow(self, dp: float, rho: float, nu: float) -> float:
        q, _ = orifice_flow(dp, self.discharge_coefficient * self.area, self.hydraulic_diameter,
                            self.critical_flow_number, rho, nu)
        return float(q)


# Orifice.as_array() layout and its index constants
ORI = Layout.of(Orifice)
AREA = ORI["area"]                           # m^2
D_H = ORI["hydraulic_diameter"]              # m, hydraulic diameter
CD_INF = ORI["discharge_coefficient"]        # -, turbulent discharge coefficient
LAMBDA_CRIT = ORI["critical_flow_number"]    # -, critical flow number
N_ORIFICE = ORI.n


def baseline_bypass() -> Orifice:
    """The E-LISA calibrated by-pass between the HLA lines (paper §2.1). The diameter is [est]."""
    # [est] 1.5 mm: 14 L/min at 200 bar (~9 % of rated flow) damps the oil column with a
    # stall-force loss under 1 %. It is to be calibrated on the force-loop margins (docs/design.md §7, R1/R2).
    return Orifice.sharp_edged(1.5e-3)


# ------------------------------------------------------------------------------------------------
# Compiled kernels
# ------------------------------------------------------------------------------------------------

@njit(cache=True)
def transition_flow(dp, cda, a, rho):
    """Q = cda * s * tanh(a s) * sign(dp), with s = sqrt(2 |dp| / rho) and a = 2 d_h / (nu lambda_crit).

    Returns (Q, dQ/d dp). `cda` is the turbulent C_d_inf * A [m^2]. For a valve land, cda is the
    rated-flow equivalent. The slope is finite at dp = 0: 2 a cda / rho.
    """
    if cda <= 0.0:
        return 0.0, 0.0
    adp = abs(dp)
    s = math.sqrt(2.0 * adp / rho)
    t = a * s
    if t < 1e-4:
        th = t * (1.0 - t * t / 3.0)
        th_over_s = a * (1.0 - t * t / 3.0)
        sech2 = 1.0 - t * t
    else:
        th = math.tanh(t)
        th_over_s = th / s
        sech2 = 1.0 - th * th
    q = cda * s * th
    if dp < 0.0:
        q = -q
    slope = cda / rho * (a * sech2 + th_over_s)
    return q, slope


@njit(cache=True)
def laminar_factor(d_h, nu, lam_crit):
    """a = 2 d_h / (nu lambda_crit) [s/m]: tanh argument per unit of sqrt(2 |dp| / rho)."""
    return 2.0 * d_h / (nu * lam_crit)


@njit(cache=True)
def orifice_flow(dp, cda, d_h, lam_crit, rho, nu):
    """Eqs. (1)-(2): flow [m^3/s] and slope [m^3/(s Pa)] through an orifice with C_d(lambda)."""
    return transition_flow(dp, cda, laminar_factor(d_h, nu, lam_crit), rho)


@njit(cache=True)
def discharge_coefficient(flow_number, cd_inf, lam_crit):
    """Eq. (2): C_d(lambda)."""
    return cd_inf * math.tanh(2.0 * flow_number / lam_crit)


@njit(cache=True)
def flow_number(dp, d_h, rho, nu):
    """lambda = (d_h / nu) sqrt(2 |dp| / rho); the Reynolds number is C_d * lambda."""
    return d_h / nu * math.sqrt(2.0 * abs(dp) / rho)
