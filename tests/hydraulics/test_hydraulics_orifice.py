"""Orifice flow: turbulent law, laminar-turbulent C_d(lambda), smoothness through dp = 0."""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np
import pytest

from actuators.hydraulics import orifice as O
from actuators.hydraulics.orifice import Orifice

RHO = 854.0        # kg/m^3, MIL-PRF-5606 at 40 degC
NU = 14.1e-6       # m^2/s
BAR = 1e5


@pytest.fixture(scope="module")
def bp() -> Orifice:
    return O.baseline_bypass()


def q_turb(o: Orifice, dp: float) -> float:
    return o.discharge_coefficient * o.area * math.sqrt(2.0 * abs(dp) / RHO) * math.copysign(1.0, dp)


def test_flow_matches_turbulent_formula(bp):
    """Q = C_d A sqrt(2 |dp| / rho) sign(dp) at 1-300 bar, both signs (rel 1e-9)."""
    for dp in (1 * BAR, 10 * BAR, 100 * BAR, 300 * BAR):
        for s in (1.0, -1.0):
            assert bp.flow(s * dp, RHO, NU) == pytest.approx(q_turb(bp, s * dp), rel=1e-9)


def test_tends_to_turbulent_law_at_high_reynolds(bp):
    """|Q / Q_turb - 1| < 1 % wherever Re = C_d(lambda) lambda >= 25; the error falls monotonically."""
    dps = np.logspace(-1, 7, 400)         # Pa
    errs, res = [], []
    for dp in dps:
        lam = O.flow_number(dp, bp.hydraulic_diameter, RHO, NU)
        cd = O.discharge_coefficient(lam, bp.discharge_coefficient, bp.critical_flow_number)
        res.append(cd * lam)
        errs.append(abs(bp.flow(dp, RHO, NU) / q_turb(bp, dp) - 1.0))
    errs, res = np.array(errs), np.array(res)
    assert np.all(errs[res >= 25.0] < 0.01)
    assert np.all(np.diff(errs) <= 1e-15)
    assert errs[0] > 0.5            # deep laminar at 0.1 Pa: far from the turbulent law


def test_laminar_limit_is_linear_with_finite_slope(bp):
    """Q / dp -> 4 C_d A d_h / (rho nu lambda_crit) as dp -> 0 (rel 1e-6)."""
    slope0 = 4.0 * bp.discharge_coefficient * bp.area * bp.hydraulic_diameter / (RHO * NU * bp.critical_flow_number)
    for dp in (1e-6, -1e-6, 1e-3):
        assert bp.flow(dp, RHO, NU) / dp == pytest.approx(slope0, rel=1e-6)
    q0, s0 = O.orifice_flow(0.0, bp.discharge_coefficient * bp.area, bp.hydraulic_diameter,
                            bp.critical_flow_number, RHO, NU)
    assert q0 == 0.0 and s0 == pytest.approx(slope0, rel=1e-12)


def test_flow_is_c1_through_zero(bp):
    """Q odd, continuous; its analytic slope matches a central difference (rel 1e-5) and is continuous at 0."""
    cda = bp.discharge_coefficient * bp.area
    args = (bp.hydraulic_diameter, bp.critical_flow_number, RHO, NU)
    dps = np.concatenate([-np.logspace(3, -4, 60), [0.0], np.logspace(-4, 3, 60)])
    qs = np.array([O.orifice_flow(dp, cda, *args)[0] for dp in dps])
    slopes = np.array([O.orifice_flow(dp, cda, *args)[1] for dp in dps])
    assert np.all(np.diff(qs) > 0.0)                                   # monotone, no jump
    np.testing.assert_allclose(qs, -qs[::-1], rtol=0, atol=1e-20)     # odd
    for dp in dps:
        hstep = max(abs(dp) * 1e-4, 1e-6)
        fd = (O.orifice_flow(dp + hstep, cda, *args)[0] - O.orifice_flow(dp - hstep, cda, *args)[0]) / (2 * hstep)
        assert O.orifice_flow(dp, cda, *args)[1] == pytest.approx(fd, rel=1e-5)
    s_left = O.orifice_flow(-1e-9, cda, *args)[1]
    s_right = O.orifice_flow(1e-9, cda, *args)[1]
    assert s_left == pytest.approx(slopes[60], rel=1e-8) and s_right == pytest.approx(slopes[60], rel=1e-8)


def test_critical_flow_number_matches_wuest():
    """lambda_crit = 2 C_d_inf / delta^2 = 30.6, so the laminar C_d = delta^2 lambda (Wuest, delta 0.2)."""
    assert O.LAMBDA_CRIT_SHARP == pytest.approx(2 * 0.611 / 0.04, rel=1e-3)
    lam = 1e-3
    cd = O.discharge_coefficient(lam, O.CD_SHARP, O.LAMBDA_CRIT_SHARP)
    assert cd == pytest.approx(0.2 ** 2 * lam, rel=1e-6)


def test_closed_orifice_passes_nothing():
    o = Orifice.sharp_edged(0.0)
    assert o.flow(100 * BAR, RHO, NU) == 0.0


@pytest.mark.parametrize("field", [f.name for f in dc.fields(Orifice)])
@pytest.mark.parametrize("bad", [-1.0, float("nan")])
def test_orifice_validation_names_field(bp, field, bad):
    with pytest.raises(ValueError, match=field):
        dc.replace(bp, **{field: bad})


def test_a_capillary_bundle_in_the_orifice_law_is_hagen_poiseuille():
    """The baseline's laminar by-pass: n capillaries of bore d and length L, written as the orifice law with
    area n pi d^2 / 4, hydraulic diameter d and lambda_crit = 128 C_d L / d. Its laminar slope is
    n pi d^4 / (128 mu L) (Hagen-Poiseuille), and at 63 bar the flow stays within 1 % of linear."""
    from elisa_twin.actuation.electrohydraulic_hla import hla_params
    from elisa_twin.model.params import load_rig
    rig = load_rig("baseline")
    p = hla_params(rig)
    bp, fluid, temp = p.bypass, p.fluid, rig.hydraulics.oil_temperature
    n, d, L = 360, 0.5e-3, 0.42                       # the bundle of baseline.toml
    assert bp.area == pytest.approx(n * math.pi / 4 * d ** 2, rel=1e-3)
    assert bp.critical_flow_number == pytest.approx(128 * bp.discharge_coefficient * L / d, rel=1e-4)
    rho, nu = fluid.density(temp), fluid.kinematic_viscosity(temp)
    hp = n * math.pi * d ** 4 / (128 * rho * nu * L)
    args = (bp.discharge_coefficient * bp.area, bp.hydraulic_diameter, bp.critical_flow_number, rho, nu)
    _, slope0 = O.orifice_flow(1.0, *args)
    assert slope0 == pytest.approx(hp, rel=2e-3)
    q63, _ = O.orifice_flow(63e5, *args)
    assert q63 == pytest.approx(hp * 63e5, rel=0.01)
