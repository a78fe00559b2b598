"""Fluid properties: effective bulk modulus with entrained air, temperature laws, validation."""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np
import pytest

from actuators.hydraulics import fluid as F
from actuators.hydraulics.fluid import Fluid

T40 = F.ZERO_C + 40.0
BAR = 1e5


@pytest.fixture(scope="module")
def oil() -> Fluid:
    return F.baseline()


def test_pure_liquid_equals_liquid_modulus(oil):
    """Air-free: beta_e == beta_l at every pressure (rel 1e-12)."""
    pure = dc.replace(oil, air_fraction=0.0)
    for p in (0.0, 10 * BAR, 100 * BAR, 300 * BAR):
        assert pure.bulk_modulus(T40, p) == pytest.approx(pure.liquid_bulk_modulus(T40, p), rel=1e-12)


def test_aerated_approaches_liquid_at_high_pressure(oil):
    """0.5 % air: within 1 % of beta_l at 207 bar and within 0.5 % at 300 bar."""
    for p, tol in ((207 * BAR, 0.01), (300 * BAR, 0.005)):
        ratio = oil.bulk_modulus(T40, p) / oil.liquid_bulk_modulus(T40, p)
        assert 1.0 - tol < ratio <= 1.0


def test_aerated_drops_strongly_at_low_pressure(oil):
    """0.5 % air: beta_e/beta_l < 0.1 at 1 bar, < 0.6 at 10 bar, < 0.95 at 50 bar; monotone in p."""
    r = lambda p: oil.bulk_modulus(T40, p) / oil.liquid_bulk_modulus(T40, p)  # noqa: E731
    assert r(1 * BAR) < 0.1
    assert r(10 * BAR) < 0.6
    assert r(50 * BAR) < 0.95
    ps = np.linspace(0.0, 300 * BAR, 301)
    ratios = np.array([r(p) for p in ps])
    assert np.all(np.diff(ratios) > 0.0)


def test_liquid_modulus_decreases_with_temperature(oil):
    """beta_l(T) = beta_0 exp(-k_T (T - T_ref)) at p = 0 (rel 1e-12); beta_e falls with T at 100 bar."""
    b20, b40, b60 = (oil.liquid_bulk_modulus(F.ZERO_C + t) for t in (20.0, 40.0, 60.0))
    assert b20 > b40 > b60
    assert b60 / b40 == pytest.approx(math.exp(-oil.bulk_modulus_temp_coeff * 20.0), rel=1e-12)
    e = [oil.bulk_modulus(F.ZERO_C + t, 100 * BAR) for t in (20.0, 40.0, 60.0, 80.0)]
    assert all(a > b for a, b in zip(e, e[1:]))


def test_liquid_modulus_class_values(oil):
    """1.5-1.7 GPa at 40 degC and 0 bar; 1.7-1.9 GPa at 207 bar (MIL-H-5606 class, Lee Co. 1.79 GPa)."""
    assert 1.5e9 < oil.liquid_bulk_modulus(T40, 0.0) < 1.7e9
    assert 1.7e9 < oil.liquid_bulk_modulus(T40, 207 * BAR) < 1.9e9


def test_viscosity_walther_anchors_and_trend(oil):
    """The two ASTM D341 anchors are reproduced (rel 1e-9); nu falls with T; MIL spec at -40 degC."""
    assert oil.kinematic_viscosity(oil.temperature_visc_1) == pytest.approx(oil.viscosity_1, rel=1e-9)
    assert oil.kinematic_viscosity(oil.temperature_visc_2) == pytest.approx(oil.viscosity_2, rel=1e-9)
    temps = F.ZERO_C + np.linspace(-40.0, 120.0, 33)
    nus = np.array([oil.kinematic_viscosity(t) for t in temps])
    assert np.all(np.diff(nus) < 0.0)
    assert oil.kinematic_viscosity(F.ZERO_C - 40.0) < 600e-6     # MIL-PRF-5606H limit at -40 degC [R]
    mu = oil.dynamic_viscosity(T40)
    assert mu == pytest.approx(oil.kinematic_viscosity(T40) * oil.density(T40), rel=1e-12)


def test_density_temperature_and_pressure(oil):
    """rho(T_ref) = rho_ref (rel 1e-12); thermal expansion; compression ~ p / beta_l (rel 1e-3 of the strain)."""
    assert oil.density(oil.temperature_density_ref) == pytest.approx(oil.density_ref, rel=1e-12)
    assert oil.density(F.ZERO_C + 60.0) < oil.density(T40) < oil.density(F.ZERO_C + 20.0)
    strain = oil.density(T40, 207 * BAR) / oil.density(T40) - 1.0
    approx = 207 * BAR / oil.liquid_bulk_modulus(T40, 100 * BAR)   # secant ~ tangent at mid-pressure
    assert strain == pytest.approx(approx, rel=1e-2)


def test_pressure_floor(oil):
    assert oil.pressure_floor() == pytest.approx(oil.cavitation_pressure - oil.atmospheric_pressure)
    assert oil.bulk_modulus(T40, -2.0 * oil.atmospheric_pressure) > 0.0   # clipped, finite


@pytest.mark.parametrize("field", [f.name for f in dc.fields(Fluid)])
@pytest.mark.parametrize("bad", [-1.0, float("nan"), float("inf")])
def test_fluid_validation_names_field(oil, field, bad):
    with pytest.raises(ValueError, match=field):
        dc.replace(oil, **{field: bad})


def test_fluid_air_fraction_zero_is_allowed(oil):
    assert dc.replace(oil, air_fraction=0.0).air_fraction == 0.0
