"""LuGre seal friction with the exact bristle update."""

from __future__ import annotations

import dataclasses as dc

import numpy as np
import pytest

from actuators.hydraulics import seal_friction as S
from actuators.hydraulics.seal_friction import SealFriction


@pytest.fixture(scope="module")
def fr() -> SealFriction:
    return S.baseline()


@pytest.mark.parametrize("v", [-0.5, -0.01, -1e-3, 1e-4, 5e-3, 0.02, 1.0])
def test_steady_sliding_is_the_stribeck_law(fr, v):
    """After sliding at constant v, F_fr + gamma v = sign(v) g(v) + gamma v (rel 1e-9)."""
    a = fr.as_array()
    z = S.bristle_update(0.0, v, 10.0, a)
    f_seal, f_visc = S.friction_forces(z, v, a)
    assert f_seal + f_visc == pytest.approx(fr.steady_force(v), rel=1e-9)


def test_exact_update_is_a_semigroup_and_never_overshoots(fr):
    """z(2h) == z(h) twice (rel 1e-12); with huge steps z stays between z0 and z_ss (no overshoot)."""
    a = fr.as_array()
    v, h = 0.05, 3e-6
    z2 = S.bristle_update(S.bristle_update(1e-6, v, h, a), v, h, a)
    assert z2 == pytest.approx(S.bristle_update(1e-6, v, 2 * h, a), rel=1e-12)
    zss = S.stribeck_level(v, a) / fr.bristle_stiffness
    for h in (1e-6, 1e-4, 1e-2, 1.0):
        z = S.bristle_update(-zss, v, h, a)
        assert -zss <= z <= zss


def test_stiction_holds_and_presliding_is_elastic(fr):
    """At v = 0, z holds; a 10 um presliding deflection gives sigma_0 z (rel 1e-12)."""
    a = fr.as_array()
    z = S.bristle_update(1e-5, 0.0, 1.0, a)
    assert z == 1e-5
    f_seal, f_visc = S.friction_forces(z, 0.0, a)
    assert f_seal == pytest.approx(fr.bristle_stiffness * 1e-5, rel=1e-12) and f_visc == 0.0


def test_breakaway_peak_between_coulomb_and_static(fr):
    """Ramping v from rest: the peak of F_fr lies in (F_c, F_s] (+1 % for the sigma_1 term)."""
    a = fr.as_array()
    z, dt, peak = 0.0, 1e-4, 0.0
    for i in range(2000):
        v = 1e-3 * i * dt / 0.1      # 0 -> 2e-3 m/s in 0.2 s
        z = S.bristle_update(z, v, dt, a)
        peak = max(peak, S.friction_forces(z, v, a)[0])
    assert fr.coulomb_force < peak <= 1.01 * fr.static_force


def test_no_friction_record_is_zero():
    a = SealFriction.none().as_array()
    z = S.bristle_update(0.0, 0.3, 1e-4, a)
    assert z == 0.0 and S.friction_forces(z, 0.3, a) == (0.0, 0.0)


@pytest.mark.parametrize("field", [f.name for f in dc.fields(SealFriction)])
@pytest.mark.parametrize("bad", [-1.0, float("nan")])
def test_friction_validation_names_field(fr, field, bad):
    with pytest.raises(ValueError, match=field):
        dc.replace(fr, **{field: bad})


def test_static_below_coulomb_is_refused(fr):
    with pytest.raises(ValueError, match="static_force"):
        dc.replace(fr, static_force=0.5 * fr.coulomb_force)


def test_arrays_are_float64(fr):
    assert fr.as_array().dtype == np.float64 and fr.as_array().shape == (S.N_FRICTION,)
