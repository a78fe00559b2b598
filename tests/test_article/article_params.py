"""Representative parameter sets for the tests (a ~6 t small-transport main leg; placeholders,
not supplier data: see physics-notes.md section 6)."""

import math
from dataclasses import replace

from elisa_twin.test_article import ShockAbsorberParams, TireParams

_AREA_GAS = math.pi * 0.035**2  # 70 mm gas piston

SHOCK = ShockAbsorberParams(
    p0=1.5e6,
    area_gas=_AREA_GAS,
    volume_gas_extended=_AREA_GAS * 0.33,
    polytropic_index=1.1,
    p_atm=101325.0,
    area_hydraulic=3.5e-3,
    orifice_area_compression=5.0e-5,
    orifice_area_rebound=2.5e-5,
    cd_compression=0.7,
    cd_rebound=0.65,
    oil_density=850.0,
    seal_friction_coefficient=0.02,
    bearing_friction_coefficient=0.1,
    bearing_overlap_extended=0.20,
    axle_to_lower_bearing_extended=0.45,
    friction_velocity=5.0e-3,
    stroke_max=0.25,
)

TIRE = TireParams(
    k_t=8.0e5,
    c_t=2.0e3,
    wheel_diameter=0.5,
    drum_diameter=2.0,
    u_roll=0.01,
    omega_ref=1.0,
    v_eps=0.1,
)


def shock(**overrides) -> ShockAbsorberParams:
    return replace(SHOCK, **overrides)


def tire(**overrides) -> TireParams:
    return replace(TIRE, **overrides)
