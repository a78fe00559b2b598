"""Burckhardt coefficient table and its peak (Burckhardt 1993; Kiencke & Nielsen)."""

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from elisa_twin.test_article import (
    SURFACES,
    Surface,
    burckhardt_dmu_dslip,
    burckhardt_mu,
    mu_at_lock,
    peak_mu,
    peak_slip,
    surface,
)

REQUIRED = (
    "dry_asphalt",
    "wet_asphalt",
    "dry_concrete",
    "dry_cobblestone",
    "wet_cobblestone",
    "snow",
    "ice",
)

# physics-notes.md section 2.3, derived columns (rounded to 2-3 digits): s_opt, mu_max, mu(1).
TABLE = {
    "dry_asphalt": (0.170, 1.170, 0.760),
    "wet_asphalt": (0.131, 0.801, 0.510),
    "dry_concrete": (0.160, 1.090, 0.660),
    "dry_cobblestone": (0.400, 1.000, 0.700),
    "wet_cobblestone": (0.140, 0.380, 0.280),
    "snow": (0.060, 0.190, 0.130),
    "ice": (1.0, 0.050, 0.050),
}


def _mu(surf, lam, v=0.0):
    return burckhardt_mu(lam, v, surf.c1, surf.c2, surf.c3, surf.c4)


def numeric_peak(surf):
    """Dense grid on [0, 1], then a bounded Brent refinement around the best grid point."""
    n = 200_001
    grid = np.linspace(0.0, 1.0, n)
    mu = surf.c1 * (1.0 - np.exp(-surf.c2 * grid)) - surf.c3 * grid
    i = int(np.argmax(mu))
    h = 1.0 / (n - 1)
    lo, hi = max(0.0, grid[i] - 2 * h), min(1.0, grid[i] + 2 * h)
    res = minimize_scalar(lambda x: -_mu(surf, x), bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-12})
    x, m = float(res.x), -float(res.fun)
    if mu[i] > m:  # boundary maximum (ice)
        x, m = float(grid[i]), float(mu[i])
    return x, m


def test_table_has_required_surfaces():
    for name in REQUIRED:
        s = surface(name)
        assert isinstance(s, Surface) and s.name == name and s.c4 == 0.0
    assert set(REQUIRED) <= set(SURFACES)


def test_unknown_surface_lists_known_names():
    with pytest.raises(KeyError) as exc:
        surface("lava")
    msg = str(exc.value)
    assert "lava" in msg
    for name in REQUIRED:
        assert name in msg


@pytest.mark.parametrize("name", REQUIRED)
def test_peak_against_numeric_maximisation(name):
    surf = surface(name)
    x_num, m_num = numeric_peak(surf)
    assert peak_mu(surf) == pytest.approx(m_num, abs=1e-6)
    if surf.c3 > 0:
        assert peak_slip(surf) == pytest.approx(x_num, abs=1e-6)
    else:
        # c3 = 0 (ice): mu rises monotonically and is flat to rounding beyond lam ~ 0.12
        # (exp(-306 lam) < 1e-16), so the grid argmax is not meaningful; the maximum over [0, 1]
        # is attained at the clip lam = 1.
        assert peak_slip(surf) == 1.0
        assert peak_mu(surf) >= m_num
    if surf.c3 > 0:
        assert peak_slip(surf) == pytest.approx(math.log(surf.c1 * surf.c2 / surf.c3) / surf.c2, rel=1e-15)
        assert burckhardt_dmu_dslip(peak_slip(surf), 0.0, surf.c1, surf.c2, surf.c3, 0.0) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("name", REQUIRED)
def test_derived_columns_of_the_table(name):
    s_opt, mu_max, mu_1 = TABLE[name]
    surf = surface(name)
    assert peak_slip(surf) == pytest.approx(s_opt, abs=5e-3)
    assert peak_mu(surf) == pytest.approx(mu_max, abs=5e-3)
    assert mu_at_lock(surf) == pytest.approx(mu_1, abs=5e-3)
    assert _mu(surf, 1.0) == mu_at_lock(surf)


def test_dry_asphalt_peak():
    surf = surface("dry_asphalt")
    assert peak_slip(surf) == pytest.approx(0.17, abs=2e-3)
    assert peak_mu(surf) == pytest.approx(1.17, abs=2e-3)


def test_ice_has_no_interior_peak():
    ice = surface("ice")
    assert ice.c3 == 0.0
    assert peak_slip(ice) == 1.0
    lam = np.linspace(0.0, 1.0, 1001)
    assert np.all(np.diff([_mu(ice, x) for x in lam]) >= 0.0)


def test_peak_slip_clips_when_no_rising_side():
    # c1 c2 <= c3: mu decreases from lam = 0, the peak is at 0.
    assert peak_slip(Surface("odd", 0.1, 1.0, 0.5)) == 0.0


def test_velocity_term():
    surf = replace(surface("dry_asphalt"), c4=0.03)
    assert surf.c4 == 0.03
    assert peak_mu(surf, v=20.0) == pytest.approx(peak_mu(surface("dry_asphalt")) * math.exp(-0.6), rel=1e-14)
    assert peak_slip(surf) == peak_slip(surface("dry_asphalt"))


@pytest.mark.parametrize("name", REQUIRED)
@pytest.mark.parametrize("lam", [0.0, 0.01, 0.1, 0.3, 0.7, 1.0])
def test_derivative_against_finite_difference(name, lam):
    surf = replace(surface(name), c4=0.02)
    v, h = 15.0, 1e-6
    fd = (_mu(surf, lam + h, v) - _mu(surf, lam - h, v)) / (2 * h)
    an = burckhardt_dmu_dslip(lam, v, surf.c1, surf.c2, surf.c3, surf.c4)
    # central difference truncation error ~ h^2 |mu'''| / 6, mu''' ~ c1 c2^3
    assert an == pytest.approx(fd, abs=1e-7 * max(1.0, surf.c1 * surf.c2**3 * 1e-5))


@pytest.mark.parametrize(
    ("field", "value"),
    [("c1", -1.0), ("c1", 0.0), ("c2", float("nan")), ("c3", -0.1), ("c4", float("inf")), ("c4", -0.01)],
)
def test_surface_validation(field, value):
    kwargs = {"name": "x", "c1": 1.0, "c2": 20.0, "c3": 0.5, "c4": 0.0}
    kwargs[field] = value
    with pytest.raises(ValueError, match=field):
        Surface(**kwargs)
    with pytest.raises(ValueError, match="name"):
        Surface("", 1.0, 20.0, 0.5)
