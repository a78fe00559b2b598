"""Oleo-pneumatic shock absorber (Milwitzky & Cook, NACA Report 1154)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

from elisa_twin.test_article import (
    SA_N_PARAMS,
    SA_P0,
    SA_STROKE_MAX,
    shock_absorber_force,
    static_force,
    stroke_at_static_load,
)
from elisa_twin.test_article import shock_absorber as sa_mod

from article_params import SHOCK, shock

P = SHOCK.as_array()


def polytropic(params, s):
    a = params.area_gas
    v0 = params.volume_gas_extended
    return params.p0 * a * (v0 / (v0 - a * s)) ** params.polytropic_index - params.p_atm * a


def test_as_array_layout():
    assert P.dtype == np.float64 and P.shape == (SA_N_PARAMS,)
    assert P[SA_P0] == SHOCK.p0 and P[SA_STROKE_MAX] == SHOCK.stroke_max
    for name in sa_mod.__all__:
        if name.startswith("SA_") and name != "SA_N_PARAMS":
            field = name[3:].lower()
            assert P[getattr(sa_mod, name)] == getattr(SHOCK, field), field
    assert len({getattr(sa_mod, n) for n in sa_mod.__all__ if n.startswith("SA_")}) == SA_N_PARAMS + 1


@pytest.mark.parametrize("s", [0.0, 0.01, 0.05, 0.1, 0.15, 0.2, 0.249, 0.25])
def test_static_curve_is_polytropic_law(s):
    assert static_force(SHOCK, s) == pytest.approx(polytropic(SHOCK, s), rel=1e-12)
    f_total, f_gas, f_hyd, f_fric = shock_absorber_force(s, 0.0, 0.0, P)
    assert f_hyd == 0.0 and f_fric == 0.0
    assert f_total == pytest.approx(polytropic(SHOCK, s), rel=1e-12)


def test_preload_at_full_extension():
    expected = (SHOCK.p0 - SHOCK.p_atm) * SHOCK.area_gas
    assert static_force(SHOCK, 0.0) == pytest.approx(expected, rel=1e-12)


def test_isothermal_hand_value():
    # n = 1, half the gas volume squeezed out -> absolute pressure doubles.
    prm = shock(polytropic_index=1.0)
    s_half = 0.5 * prm.volume_gas_extended / prm.area_gas
    prm = shock(polytropic_index=1.0, stroke_max=s_half + 0.01, axle_to_lower_bearing_extended=0.5)
    expected = (2.0 * prm.p0 - prm.p_atm) * prm.area_gas
    assert static_force(prm, s_half) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("s", [0.0, 0.03, 0.12, 0.2, 0.25])
def test_stroke_at_static_load_inverts_static_force(s):
    f = static_force(SHOCK, s)
    s_back = stroke_at_static_load(SHOCK, f)
    assert s_back == pytest.approx(s, abs=1e-12)
    assert static_force(SHOCK, s_back) == pytest.approx(f, rel=1e-12)


def test_stroke_at_static_load_ends():
    assert stroke_at_static_load(SHOCK, 0.0) == 0.0
    assert stroke_at_static_load(SHOCK, 0.5 * static_force(SHOCK, 0.0)) == 0.0
    with pytest.raises(ValueError, match="bottoms"):
        stroke_at_static_load(SHOCK, 1.01 * static_force(SHOCK, SHOCK.stroke_max))
    with pytest.raises(ValueError):
        static_force(SHOCK, -0.01)


def _coef(params, rebound=False):
    cd = params.cd_rebound if rebound else params.cd_compression
    ao = params.orifice_area_rebound if rebound else params.orifice_area_compression
    return params.oil_density * params.area_hydraulic**3 / (2.0 * cd**2 * ao**2)


@pytest.mark.parametrize("v", [0.1, 0.7, 2.5])
def test_hydraulic_force_quadratic_and_compression_coefficients(v):
    s = 0.1
    _, _, f1, _ = shock_absorber_force(s, v, 0.0, P)
    _, _, f2, _ = shock_absorber_force(s, 2.0 * v, 0.0, P)
    assert f1 > 0.0
    assert f2 == pytest.approx(4.0 * f1, rel=1e-12)
    assert f1 == pytest.approx(_coef(SHOCK) * v * v, rel=1e-12)


@pytest.mark.parametrize("v", [0.1, 0.7, 2.5])
def test_hydraulic_force_uses_rebound_coefficients(v):
    s = 0.1
    _, _, f1, _ = shock_absorber_force(s, -v, 0.0, P)
    _, _, f2, _ = shock_absorber_force(s, -2.0 * v, 0.0, P)
    assert f1 < 0.0
    assert f2 == pytest.approx(4.0 * f1, rel=1e-12)
    assert f1 == pytest.approx(-_coef(SHOCK, rebound=True) * v * v, rel=1e-12)
    assert _coef(SHOCK, rebound=True) != pytest.approx(_coef(SHOCK))
    # Changing only the compression orifice leaves rebound untouched.
    p_alt = shock(orifice_area_compression=1e-4, cd_compression=0.9).as_array()
    assert shock_absorber_force(s, -v, 0.0, p_alt)[2] == f1
    assert shock_absorber_force(s, v, 0.0, p_alt)[2] != shock_absorber_force(s, v, 0.0, P)[2]


@pytest.mark.parametrize("f_x", [0.0, 3e3, -1.2e4])
@pytest.mark.parametrize("s", [0.0, 0.1, 0.25])
def test_friction_zero_at_rest_and_odd(s, f_x):
    assert shock_absorber_force(s, 0.0, f_x, P)[3] == 0.0
    for v in (1e-4, 2e-3, 0.05, 1.0):
        fp = shock_absorber_force(s, v, f_x, P)[3]
        fm = shock_absorber_force(s, -v, f_x, P)[3]
        assert fp > 0.0
        assert fm == pytest.approx(-fp, rel=1e-14)


def test_friction_hand_calculation_with_bearing_lever_arms():
    s, v = 0.1, 1.0  # tanh(1 / 5e-3) == 1 to machine precision
    f_x = 1.0e4
    b = SHOCK.bearing_overlap_extended + s  # 0.30 m
    a = SHOCK.axle_to_lower_bearing_extended - s  # 0.35 m
    n_lower = f_x * (a + b) / b
    n_upper = f_x * a / b
    seal = SHOCK.seal_friction_coefficient * polytropic(SHOCK, s)
    bearing = SHOCK.bearing_friction_coefficient * (n_upper + n_lower)
    assert bearing == pytest.approx(0.1 * 1e4 * (0.35 + 0.30 + 0.35) / 0.30)
    f_fric0 = shock_absorber_force(s, v, 0.0, P)[3]
    f_fric = shock_absorber_force(s, v, f_x, P)[3]
    assert f_fric0 == pytest.approx(seal, rel=1e-12)
    assert f_fric == pytest.approx(seal + bearing, rel=1e-12)
    assert shock_absorber_force(s, v, -f_x, P)[3] == f_fric  # drag sign irrelevant
    # Grows linearly with drag.
    f_fric2 = shock_absorber_force(s, v, 2.0 * f_x, P)[3]
    assert f_fric2 - f_fric0 == pytest.approx(2.0 * (f_fric - f_fric0), rel=1e-12)
    # Deeper in the stroke the lever arm a shrinks and the overlap b grows: less bearing load.
    deep = shock_absorber_force(0.2, v, f_x, P)[3] - shock_absorber_force(0.2, v, 0.0, P)[3]
    b2, a2 = SHOCK.bearing_overlap_extended + 0.2, SHOCK.axle_to_lower_bearing_extended - 0.2
    assert deep == pytest.approx(SHOCK.bearing_friction_coefficient * f_x * (2 * a2 + b2) / b2, rel=1e-12)
    assert deep < bearing


def test_friction_regularisation_slope():
    s, v = 0.1, 1e-6
    f_c = SHOCK.seal_friction_coefficient * polytropic(SHOCK, s)
    f = shock_absorber_force(s, v, 0.0, P)[3]
    assert f == pytest.approx(f_c * math.tanh(v / SHOCK.friction_velocity), rel=1e-12)
    assert f / v == pytest.approx(f_c / SHOCK.friction_velocity, rel=1e-6)


def test_total_is_sum_of_parts():
    f_total, f_gas, f_hyd, f_fric = shock_absorber_force(0.13, 0.8, 4e3, P)
    assert f_total == f_gas + f_hyd + f_fric
    assert f_gas > 0 and f_hyd > 0 and f_fric > 0


def test_finite_outside_stroke():
    for s in (-0.05, SHOCK.stroke_max + 0.1):
        out = shock_absorber_force(s, 0.3, 1e3, P)
        assert all(math.isfinite(x) for x in out)
    assert shock_absorber_force(-0.05, 0.0, 0.0, P)[1] == pytest.approx(static_force(SHOCK, 0.0))


@njit(cache=False)
def _call_from_njit(s, s_dot, f_x, p):
    f_total, f_gas, f_hyd, f_fric = shock_absorber_force(s, s_dot, f_x, p)
    return f_total - (f_gas + f_hyd + f_fric)


def test_kernel_callable_from_njit():
    assert _call_from_njit(0.1, 0.5, 1e3, P) == 0.0


@settings(deadline=None, max_examples=200)
@given(
    s1=st.floats(0.0, SHOCK.stroke_max, allow_nan=False),
    s2=st.floats(0.0, SHOCK.stroke_max, allow_nan=False),
)
def test_static_total_force_monotonic_in_stroke(s1, s2):
    lo, hi = min(s1, s2), max(s1, s2)
    f_lo = shock_absorber_force(lo, 0.0, 0.0, P)[0]
    f_hi = shock_absorber_force(hi, 0.0, 0.0, P)[0]
    assert f_hi >= f_lo
    if hi - lo > 1e-9:
        assert f_hi > f_lo
