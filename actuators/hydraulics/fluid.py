"""Hydraulic fluid: effective bulk modulus with entrained air, density and viscosity vs temperature.

Pressures are gauge [Pa] (p = 0 is atmospheric), temperatures absolute [K].

Liquid (air-free) tangent bulk modulus, falling with temperature, rising with pressure:

    beta_l(T, p) = beta_0 * exp(-k_T (T - T_beta)) + K_p * p                              (1)

    beta_0, T_beta : tangent modulus at p = 0 and T_beta. Lee Co. "Bulk modulus" tables give
                     B_ref = 260,000 psi (1.79 GPa) for MIL-H-5606. Their pressure factors are
                     E_P = 0.91 at 500 psi and 0.98 at 2000 psi, so B_ref is a high-pressure value.
                     Extrapolated to p = 0 it is about 0.89 * 1.79 = 1.59 GPa [C].
    k_T            : 4.4e-3 1/K. From Lee Co.'s temperature factors E_T = 1.10 at 60 degF and
                     0.86 at 160 degF: ln(1.10/0.86) / 55.6 K = 4.4e-3 1/K, i.e. about -0.44 %/K.
                     E_T = 1 falls at about 38 degC (100 degF), the reference temperature [C].
    K_p            : 11. Lee's E_P slope gives about 12 [C]. Hayward (1970) puts the tangent
                     modulus slope at twice the secant slope, which is about 5.6 for mineral oils [R].

Effective bulk modulus with entrained air. This is the Simscape "Hydraulic Fluid" block formula
(MathWorks, hydraulicfluid reference page; physics-notes §5.2):

                     1 + a (p_a / (p_a + p))^(1/n)
    beta_e = beta_l ---------------------------------------------------                   (2)
                     1 + a p_a^(1/n) beta_l / (n (p_a + p)^((n+1)/n))

    a   = V_air / V_liquid at atmospheric pressure (the paper's 0.5 % air fraction, §2.4)
    n   = polytropic index of the air (1.4 adiabatic, 1.0 isothermal)
    p_a = atmospheric pressure

The absolute pressure p_a + p is floored at `cavitation_pressure` (see `pressure_floor`).
Formula (2) has no dissolution pressure. The free air term dies off as (p_a/(p_a+p))^((n+1)/n):
at 0.5 % air, beta_e/beta_l is about 0.02 at 0 bar, 0.5 at 10 bar, 0.97 at 50 bar and 0.998 at 200 bar.

Density. Thermal expansion is exponential. The pressure dependence is integrated from (1)
(d rho / rho = dp / beta_l):

    rho(T, p) = rho_0 * exp(-alpha_T (T - T_rho)) * (1 + K_p p / beta_0(T))^(1/K_p)        (3)

    alpha_T = 0.00046 1/degF = 8.3e-4 1/K (Lee Co., MIL-H-5606)

Kinematic viscosity: Walther's equation, ASTM D341, fitted through two anchor points:

    log10(log10(nu_cSt + 0.7)) = A - B log10(T)                                           (4)

mu = rho * nu. The anchors are the chosen oil's 40 degC and 100 degC viscosities.

Sources: Simscape Hydraulic Fluid block; Lee Co. Technical Hydraulic Handbook ("Bulk modulus",
"Bulk modulus (actual)"); ASTM D341; Merritt, Hydraulic Control Systems (1967) §2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from numba import njit

from ..layout import Layout
from ._validate import check_finite, check_nonnegative, check_positive

ZERO_C = 273.15      # K at 0 degC


@dataclass(frozen=True)
class Fluid:
    """Property laws of one hydraulic oil (SI units; see the module docstring for the equations)."""

    density_ref: float               # kg/m^3 at temperature_density_ref, atmospheric pressure
    temperature_density_ref: float   # K
    thermal_expansion: float         # 1/K, volumetric
    bulk_modulus_ref: float          # Pa, air-free tangent bulk modulus at p = 0 gauge, temperature_bulk_ref
    temperature_bulk_ref: float      # K
    bulk_modulus_temp_coeff: float   # 1/K, beta_l ~ exp(-k_T (T - T_ref))
    bulk_modulus_pressure_gain: float  # -, d beta_l / d p
    temperature_visc_1: float        # K, first viscosity anchor
    viscosity_1: float               # m^2/s, kinematic viscosity at temperature_visc_1
    temperature_visc_2: float        # K, second viscosity anchor (> first)
    viscosity_2: float               # m^2/s, kinematic viscosity at temperature_visc_2
    air_fraction: float              # -, entrained air volume / liquid volume at atmospheric pressure
    polytropic_index: float          # -, air compression exponent
    atmospheric_pressure: float      # Pa, absolute
    cavitation_pressure: float       # Pa, absolute pressure floor (air release / cavitation)

    def __post_init__(self) -> None:
        for f in fields(self):
            check_finite(self, f.name)
        for name in ("air_fraction", "bulk_modulus_temp_coeff", "bulk_modulus_pressure_gain",
                     "thermal_expansion"):
            check_nonnegative(self, name)
        for name in ("density_ref", "temperature_density_ref", "bulk_modulus_ref", "temperature_bulk_ref",
                     "temperature_visc_1", "viscosity_1", "temperature_visc_2", "viscosity_2",
                     "polytropic_index", "atmospheric_pressure", "cavitation_pressure"):
            check_positive(self, name)
        if self.temperature_visc_2 <= self.temperature_visc_1:
            raise ValueError("temperature_visc_2 must be above temperature_visc_1")
        if self.viscosity_2 >= self.viscosity_1:
            raise ValueError("viscosity_2 must be below viscosity_1 (viscosity falls with temperature)")
        if self.cavitation_pressure >= self.atmospheric_pressure:
            raise ValueError("cavitation_pressure must be below atmospheric_pressure")

    def as_array(self) -> np.ndarray:
        return FL.pack(self)

    # --- convenience wrappers (plain Python floats) ---------------------------------------------
    def liquid_bulk_modulus(self, temperature: float, p: float = 0.0) -> float:
        return float(liquid_bulk_modulus(p, temperature, self.as_array()))

    def bulk_modulus(self, temperature: float, p: float) -> float:
        """Effective bulk modulus beta_e [Pa] at gauge pressure p [Pa], temperature [K]."""
        return float(effective_bulk_modulus_at(p, temperature, self.as_array()))

    def density(self, temperature: float, p: float = 0.0) -> float:
        return float(density(p, temperature, self.as_array()))

    def kinematic_viscosity(self, temperature: float) -> float:
        return float(kinematic_viscosity(temperature, self.as_array()))

    def dynamic_viscosity(self, temperature: float, p: float = 0.0) -> float:
        return self.kinematic_viscosity(temperature) * self.density(temperature, p)

    def pressure_floor(self) -> float:
        """Lowest gauge pressure [Pa] the chambers may reach (cavitation floor)."""
        return self.cavitation_pressure - self.atmospheric_pressure

    # --- the two oils of the E-LISA class ----------------------------------------------------------
    @classmethod
    def mil_prf_5606(cls, air_fraction: float = 0.005) -> "Fluid":
        """MIL-PRF-5606H red aviation oil (AeroShell Fluid 41 / Royco 756 class). This is the baseline."""
        return cls(
            density_ref=872.0,                 # [R] AeroShell Fluid 41 typical 0.872 kg/L at 15 degC
            temperature_density_ref=ZERO_C + 15.0,  # datasheet reference temperature
            thermal_expansion=8.28e-4,         # Lee Co.: 0.00046 /degF for MIL-H-5606 -> 8.28e-4 /K
            bulk_modulus_ref=1.59e9,           # [C] Lee Co. 1.79 GPa (B_ref) x E_P(0 bar) ~ 0.89
            temperature_bulk_ref=ZERO_C + 37.8,  # [C] Lee Co. E_T = 1 at ~100 degF
            bulk_modulus_temp_coeff=4.4e-3,    # [C] Lee Co. E_T 1.10 @ 60 degF, 0.86 @ 160 degF
            bulk_modulus_pressure_gain=11.0,   # [C] Lee E_P slope ~12; Hayward tangent ~2 x 5.6 [R]
            temperature_visc_1=ZERO_C + 40.0,  # ASTM D445 anchor temperature
            viscosity_1=14.1e-6,               # [R] AeroShell Fluid 41 typ. 14.1 cSt (spec min 13.2)
            temperature_visc_2=ZERO_C + 100.0,  # ASTM D445 anchor temperature
            viscosity_2=5.3e-6,                # [R] AeroShell Fluid 41 typ. 5.3 cSt (spec min 4.90)
            air_fraction=air_fraction,         # paper §2.4: 0.5 % entrained air
            polytropic_index=1.4,              # adiabatic bubbles at oil-column frequencies (Simscape default)
            atmospheric_pressure=101325.0,     # standard atmosphere
            cavitation_pressure=5.0e3,         # [est] 0.05 bar abs: air release long before vapour pressure
        )

    @classmethod
    def iso_vg32(cls, air_fraction: float = 0.005) -> "Fluid":
        """ISO VG32 mineral hydraulic oil (HM/HLP 32, Shell Tellus S2 M 32 class): an alternative."""
        return cls(
            density_ref=872.0,                 # [R] Tellus S2 M 32 typical 0.872 kg/L at 15 degC
            temperature_density_ref=ZERO_C + 15.0,  # datasheet reference temperature
            thermal_expansion=7.5e-4,          # [R] mineral oil class 6.5-8e-4 /K
            bulk_modulus_ref=1.59e9,           # same mineral-oil class as MIL-PRF-5606 (see above)
            temperature_bulk_ref=ZERO_C + 37.8,  # as above
            bulk_modulus_temp_coeff=4.4e-3,    # as above
            bulk_modulus_pressure_gain=11.0,   # as above
            temperature_visc_1=ZERO_C + 40.0,  # ISO 3448 grade definition temperature
            viscosity_1=32.0e-6,               # ISO VG32 midpoint 32 cSt at 40 degC
            temperature_visc_2=ZERO_C + 100.0,  # ASTM D445 anchor temperature
            viscosity_2=5.4e-6,                # [R] VI ~100 oil of grade 32
            air_fraction=air_fraction,         # paper §2.4: 0.5 % entrained air
            polytropic_index=1.4,              # adiabatic, as above
            atmospheric_pressure=101325.0,     # standard atmosphere
            cavitation_pressure=5.0e3,         # [est] as above
        )


# Fluid.as_array() layout and its index constants
FL = Layout.of(Fluid)
RHO_REF = FL["density_ref"]                      # kg/m^3, density at temperature_rho_ref and p = 0
T_RHO_REF = FL["temperature_density_ref"]        # K
ALPHA_T = FL["thermal_expansion"]                # 1/K, volumetric thermal expansion
BETA_0 = FL["bulk_modulus_ref"]                  # Pa, liquid tangent bulk modulus at p = 0 and T_BETA_REF
T_BETA_REF = FL["temperature_bulk_ref"]          # K
K_T = FL["bulk_modulus_temp_coeff"]              # 1/K, relative decrease of beta_l with temperature
K_P = FL["bulk_modulus_pressure_gain"]           # -, d beta_l / d p
T_NU_1 = FL["temperature_visc_1"]                # K, viscosity anchor 1
NU_1 = FL["viscosity_1"]                         # m^2/s
T_NU_2 = FL["temperature_visc_2"]                # K, viscosity anchor 2
NU_2 = FL["viscosity_2"]                         # m^2/s
AIR = FL["air_fraction"]                         # -, entrained air volume fraction at atmospheric pressure
N_POLY = FL["polytropic_index"]                  # -, polytropic index of the air
P_ATM = FL["atmospheric_pressure"]               # Pa, atmospheric (absolute)
P_CAV = FL["cavitation_pressure"]                # Pa, absolute cavitation / air-release floor
N_FLUID = FL.n


def baseline() -> Fluid:
    """The E-LISA oil: MIL-PRF-5606 class with 0.5 % entrained air (paper §2.4)."""
    return Fluid.mil_prf_5606()


# ------------------------------------------------------------------------------------------------
# Compiled property laws (plain floats; `f` is Fluid.as_array())
# ------------------------------------------------------------------------------------------------

@njit(cache=True)
def liquid_bulk_modulus_T(temperature, f):
    """Air-free tangent bulk modulus at p = 0 and `temperature` [K], eq. (1) without K_p p."""
    return f[BETA_0] * math.exp(-f[K_T] * (temperature - f[T_BETA_REF]))


@njit(cache=True)
def liquid_bulk_modulus(p, temperature, f):
    """Eq. (1): air-free tangent bulk modulus [Pa] at gauge pressure p [Pa], temperature [K]."""
    return liquid_bulk_modulus_T(temperature, f) + f[K_P] * p


@njit(cache=True)
def effective_bulk_modulus(p, beta_l, air, n, p_atm, p_cav):
    """Eq. (2): Simscape effective bulk modulus [Pa] of a liquid (beta_l) carrying air fraction `air`."""
    pabs = p + p_atm
    if pabs < p_cav:
        pabs = p_cav
    if air <= 0.0:
        return beta_l
    ratio = p_atm / pabs
    num = 1.0 + air * ratio ** (1.0 / n)
    den = 1.0 + air * beta_l * ratio ** (1.0 / n) / (n * pabs)
    return beta_l * num / den


@njit(cache=True)
def effective_bulk_modulus_at(p, temperature, f):
    """beta_e(p, T, air) [Pa] for the fluid array f."""
    return effective_bulk_modulus(p, liquid_bulk_modulus(p, temperature, f), f[AIR], f[N_POLY],
                                  f[P_ATM], f[P_CAV])


@njit(cache=True)
def density(p, temperature, f):
    """Eq. (3): liquid density [kg/m^3] at gauge pressure p [Pa] and temperature [K]."""
    rho_t = f[RHO_REF] * math.exp(-f[ALPHA_T] * (temperature - f[T_RHO_REF]))
    b0 = liquid_bulk_modulus_T(temperature, f)
    kp = f[K_P]
    if kp < 1e-9:
        return rho_t * math.exp(p / b0)
    return rho_t * (1.0 + kp * p / b0) ** (1.0 / kp)


@njit(cache=True)
def walther_coefficients(t1, nu1, t2, nu2):
    """ASTM D341 (A, B) through (t1 [K], nu1 [m^2/s]) and (t2, nu2)."""
    z1 = math.log10(math.log10(nu1 * 1e6 + 0.7))
    z2 = math.log10(math.log10(nu2 * 1e6 + 0.7))
    b = (z1 - z2) / (math.log10(t2) - math.log10(t1))
    a = z1 + b * math.log10(t1)
    return a, b


@njit(cache=True)
def kinematic_viscosity(temperature, f):
    """Eq. (4): kinematic viscosity [m^2/s] at temperature [K] (Walther / ASTM D341)."""
    a, b = walther_coefficients(f[T_NU_1], f[NU_1], f[T_NU_2], f[NU_2])
    z = a - b * math.log10(temperature)
    return (10.0 ** (10.0 ** z) - 0.7) * 1e-6
