"""HLA kernel: static force, blocked ports, oil-column frequency, no-load speed, stall force,
substep convergence, determinism, parameter validation."""

from __future__ import annotations

import dataclasses as dc
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.optimize import fsolve

from actuators.hydraulics import actuator as A
from actuators.hydraulics import orifice as O
from actuators.hydraulics import seal_friction as S
from actuators.hydraulics.cylinder import Cylinder

BAR = 1e5
DT = 1e-4


@pytest.fixture(scope="module")
def hla() -> A.HlaParams:
    return A.baseline()


def leak_free(p: A.HlaParams) -> A.HlaParams:
    """Valve centred and sealed: no land leakage, no piston leakage, no by-pass, no friction."""
    return dc.replace(p, servovalve=dc.replace(p.servovalve, land_leakage=0.0),
                      cylinder=dc.replace(p.cylinder, leakage_coefficient=0.0),
                      bypass=O.Orifice.sharp_edged(0.0), friction=S.SealFriction.none())


def run_with_mass(p, u, mass, x0, v0, p1, p2, n_steps, n_sub=A.N_SUB_DEFAULT):
    """Kernel coupled to a free mass on the rod (symplectic Euler at the base step)."""
    a = p.as_array()
    s = A.initial_state(p, p1, p2)
    out = A.new_output()
    x, v = x0, v0
    rec = np.empty((n_steps, A.N_OUT + 2))
    for i in range(n_steps):
        A.hla_substeps(s, u, x, v, a, DT, n_sub, out)
        v += out[A.OUT_FORCE] / mass * DT
        x += v * DT
        rec[i, :A.N_OUT] = out
        rec[i, A.N_OUT] = x
        rec[i, A.N_OUT + 1] = v
    return rec


# ------------------------------------------------------------------------------------------------

def test_static_force_equals_kernel_force_without_friction(hla):
    """At rest with friction off, the kernel force is p1 A1 - p2 A2 of its own pressures (rel 1e-9)."""
    p = dc.replace(hla, friction=S.SealFriction.none())
    a = p.as_array()
    out = A.new_output()
    for p1, p2, u in ((50 * BAR, 80 * BAR, 0.0), (150 * BAR, 20 * BAR, 0.3), (5 * BAR, 200 * BAR, -0.7)):
        s = A.initial_state(p, p1, p2)
        A.hla_substeps(s, u, 0.1, 0.0, a, DT, A.N_SUB_DEFAULT, out)
        f = out[A.OUT_P1] * p.cylinder.piston_area - out[A.OUT_P2] * p.cylinder.annulus_area
        assert out[A.OUT_FORCE] == pytest.approx(f, rel=1e-9)
        assert out[A.OUT_FORCE] == pytest.approx(A.hydraulic_force(p, out[A.OUT_P1], out[A.OUT_P2]), rel=1e-9)
        assert out[A.OUT_F_FRICTION] == 0.0


@pytest.mark.parametrize("target", [-60e3, -26.5e3, 0.0, 20e3, 90e3])
def test_rest_state_holds_target_force(hla, target):
    """rest_state_for_force: start there, hold u_hold for 0.1 s, the force stays at target (1e-6 of stall)."""
    p1, p2, u = A.rest_state_for_force(hla, target)
    s = A.initial_state(hla, p1, p2, spool=u * hla.servovalve.spool_stroke)
    a = hla.as_array()
    out = A.new_output()
    for _ in range(1000):
        A.hla_substeps(s, u, 0.0, 0.0, a, DT, A.N_SUB_DEFAULT, out)
    assert out[A.OUT_FORCE] == pytest.approx(target, abs=1e-6 * 1e5)


def test_blocked_ports_leak_free_hold_exactly(hla):
    """No leakage path, valve at rest: pressures stay bit-identical for 1 s."""
    p = leak_free(hla)
    a = p.as_array()
    s = A.initial_state(p, 150 * BAR, 20 * BAR)
    out = A.new_output()
    for _ in range(10000):
        A.hla_substeps(s, 0.0, 0.05, 0.0, a, DT, A.N_SUB_DEFAULT, out)
    assert s[A.S_P1] == 150 * BAR and s[A.S_P2] == 20 * BAR


def test_blocked_ports_settle_and_hold_with_leakage(hla):
    """Baseline, valve at rest, rod blocked.

    (a) The first-step drift equals the leakage and by-pass prediction (rel 1 %).
    (b) After 2 s the pressures reach the rest pressures (0.01 bar).
    (c) Started at the rest pressures, they drift less than 1 Pa in 1 s.
    """
    a = hla.as_array()
    out = A.new_output()
    p1, p2 = 150 * BAR, 20 * BAR
    s = A.initial_state(hla, p1, p2)
    A.hla_substeps(s, 0.0, 0.0, 0.0, a, DT, A.N_SUB_DEFAULT, out)
    # independent prediction: land leakage, piston leakage and turbulent by-pass (lambda >> lambda_crit)
    rho, g, cyl, bp = a[A.H_RHO], hla.servovalve.land_leakage, hla.cylinder, hla.bypass
    ps, pr = hla.supply_pressure, hla.return_pressure
    q_bp = bp.discharge_coefficient * bp.area * math.sqrt(2 * (p1 - p2) / rho)
    q_int = q_bp + cyl.leakage_coefficient * (p1 - p2)
    v1, v2 = cyl.volumes(0.0)
    rate1 = hla.bulk_modulus(p1) / v1 * (g * (ps - p1) - g * (p1 - pr) - q_int)
    rate2 = hla.bulk_modulus(p2) / v2 * (g * (ps - p2) - g * (p2 - pr) + q_int)
    assert (out[A.OUT_P1] - p1) / DT == pytest.approx(rate1, rel=0.01)
    assert (out[A.OUT_P2] - p2) / DT == pytest.approx(rate2, rel=0.01)
    for _ in range(20000):
        A.hla_substeps(s, 0.0, 0.0, 0.0, a, DT, A.N_SUB_DEFAULT, out)
    q1, q2 = A.steady_pressures(hla, 0.0)
    assert s[A.S_P1] == pytest.approx(q1, abs=0.01 * BAR) and s[A.S_P2] == pytest.approx(q2, abs=0.01 * BAR)
    s = A.initial_state(hla, q1, q2)
    for _ in range(10000):
        A.hla_substeps(s, 0.0, 0.0, 0.0, a, DT, A.N_SUB_DEFAULT, out)
    assert abs(s[A.S_P1] - q1) < 1.0 and abs(s[A.S_P2] - q2) < 1.0


@pytest.mark.parametrize("symmetric", [False, True])
def test_oil_column_natural_frequency(hla, symmetric):
    """Valve centred, no leakage/by-pass/friction, 500 kg on the rod: f within 2 % of omega_h / 2 pi.

    omega_h = sqrt((beta_1 A1^2 / V1 + beta_2 A2^2 / V2) / m), which is
    sqrt(beta A^2 (1/V1 + 1/V2) / m) for the symmetric (equal-area) case.
    """
    p = leak_free(hla)
    if symmetric:
        p = dc.replace(p, cylinder=dc.replace(p.cylinder, annulus_area=p.cylinder.piston_area))
    a1, a2 = p.cylinder.piston_area, p.cylinder.annulus_area
    p2 = 100 * BAR
    p1 = p2 * a2 / a1                                    # force balance: no static load
    m = 500.0
    rec = run_with_mass(p, 0.0, m, 0.0, 1e-3, p1, p2, 3000)
    v = rec[:, A.N_OUT + 1]
    t = (np.arange(len(v)) + 1) * DT
    idx = np.nonzero(np.sign(v[1:]) != np.sign(v[:-1]))[0]
    crossings = t[idx] - v[idx] * DT / (v[idx + 1] - v[idx])
    f_sim = 0.5 / np.mean(np.diff(crossings))
    v1, v2 = p.cylinder.volumes(0.0)
    if symmetric:
        beta = p.bulk_modulus(p2)
        omega = math.sqrt(beta * a1 ** 2 * (1 / v1 + 1 / v2) / m)
    else:
        omega = math.sqrt(p.oil_column_stiffness(0.0, p1, p2) / m)
    f_h = omega / (2 * math.pi)
    print(f"oil column ({'symmetric' if symmetric else 'single-rod'}): simulated {f_sim:.3f} Hz, "
          f"omega_h/2pi {f_h:.3f} Hz")
    assert f_sim == pytest.approx(f_h, rel=0.02)


# --- full command: no-load speed and stall force -------------------------------------------------

def bridge_no_load(p: A.HlaParams):
    """Independent steady no-load solution (turbulent lands, leakage, turbulent by-pass): (v, p1, p2)."""
    sv, c, bp = p.servovalve, p.cylinder, p.bypass
    rho = p.as_array()[A.H_RHO]
    ps, pr, g, qn, dpn = p.supply_pressure, p.return_pressure, sv.land_leakage, sv.rated_flow, 0.5 * sv.rated_pressure_drop
    land = lambda dp: qn * math.sqrt(abs(dp) / dpn) * math.copysign(1.0, dp)  # noqa: E731
    orif = lambda dp: bp.discharge_coefficient * bp.area * math.sqrt(2 * abs(dp) / rho) * math.copysign(1.0, dp)  # noqa: E731

    def res(z):
        v, p1, p2 = z[0], z[1] * BAR, z[2] * BAR
        qi = orif(p1 - p2) + c.leakage_coefficient * (p1 - p2)
        r1 = land(ps - p1) + g * (ps - p1) - g * (p1 - pr) - qi - c.piston_area * v
        r2 = -land(p2 - pr) + g * (ps - p2) - g * (p2 - pr) + qi + c.annulus_area * v
        return [r1 * 1e3, r2 * 1e3, (p1 * c.piston_area - p2 * c.annulus_area) * 1e-3]

    v, p1, p2 = fsolve(res, [1.0, 40.0, 65.0], xtol=1e-13)
    return v, p1 * BAR, p2 * BAR


@pytest.fixture(scope="module")
def no_load_run(hla):
    p = dc.replace(hla, friction=S.SealFriction.none())
    p1, p2 = A.steady_pressures(p, 0.0)
    rec = run_with_mass(p, 1.0, 50.0, -0.25, 0.0, p1, p2, 600)   # 60 ms; speed steady after ~25 ms
    return p, rec


def test_no_load_extension_velocity(no_load_run):
    """Full command, no load: v = Q/A1 with the load-free bridge p1 A1 = p2 A2 (3 %); the complete bridge
    with leakage and by-pass (0.2 %)."""
    p, rec = no_load_run
    v_sim = rec[-100:, A.N_OUT + 1].mean()
    sv, c = p.servovalve, p.cylinder
    ps, pr = p.supply_pressure, p.return_pressure
    r = c.annulus_area / c.piston_area
    p2 = (r * r * ps + pr) / (1 + r ** 3)
    p1 = r * p2
    v_simple = sv.rated_flow * math.sqrt((ps - p1) / (0.5 * sv.rated_pressure_drop)) / c.piston_area
    v_full, _, _ = bridge_no_load(p)
    print(f"no-load speed at full command: simulated {v_sim:.4f} m/s, Q/A1 {v_simple:.4f} m/s, "
          f"full bridge {v_full:.4f} m/s")
    assert v_sim == pytest.approx(v_simple, rel=0.03)
    assert v_sim == pytest.approx(v_full, rel=0.002)


def test_servovalve_flow_at_full_command_against_free_cylinder(no_load_run):
    """Q1 = Q_N sqrt((p_s - p1) / dp_N), -Q2 = Q_N sqrt((p2 - p_r) / dp_N) within 2 % (land leakage included)."""
    p, rec = no_load_run
    sv = p.servovalve
    last = rec[-1]
    dpn = 0.5 * sv.rated_pressure_drop
    q1_law = sv.rated_flow * math.sqrt((p.supply_pressure - last[A.OUT_P1]) / dpn)
    q2_law = -sv.rated_flow * math.sqrt((last[A.OUT_P2] - p.return_pressure) / dpn)
    print(f"valve flow at full command: Q1 {last[A.OUT_Q1] * 6e4:.1f} L/min (law {q1_law * 6e4:.1f}), "
          f"Q2 {last[A.OUT_Q2] * 6e4:.1f} L/min (law {q2_law * 6e4:.1f})")
    assert last[A.OUT_Q1] == pytest.approx(q1_law, rel=0.02)
    assert last[A.OUT_Q2] == pytest.approx(q2_law, rel=0.02)


def test_stall_force_at_full_command(hla):
    """Rod blocked, full command. The force approaches p_s A1 - p_r A2 (within 2 %, and below it,
    because of the by-pass losses). It matches the by-pass bridge solved analytically (0.1 %) and
    static_force (rel 1e-6)."""
    a = hla.as_array()
    p1, p2 = A.steady_pressures(hla, 0.0)
    s = A.initial_state(hla, p1, p2)
    out = A.new_output()
    for _ in range(500):
        A.hla_substeps(s, 1.0, 0.0, 0.0, a, DT, A.N_SUB_DEFAULT, out)
    f_sim = out[A.OUT_FORCE]
    c, sv, bp = hla.cylinder, hla.servovalve, hla.bypass
    ps, pr, rho = hla.supply_pressure, hla.return_pressure, a[A.H_RHO]
    ideal = ps * c.piston_area - pr * c.annulus_area
    dpn, qn, g = 0.5 * sv.rated_pressure_drop, sv.rated_flow, sv.land_leakage

    def res(z):
        p1, p2 = z[0] * BAR, z[1] * BAR
        qi = bp.discharge_coefficient * bp.area * math.sqrt(2 * (p1 - p2) / rho) + c.leakage_coefficient * (p1 - p2)
        r1 = qn * math.sqrt(max(ps - p1, 0) / dpn) + g * (ps - p1) - g * (p1 - pr) - qi
        r2 = -qn * math.sqrt(max(p2 - pr, 0) / dpn) + g * (ps - p2) - g * (p2 - pr) + qi
        return [r1 * 1e3, r2 * 1e3]

    q1, q2 = fsolve(res, [206.0, 3.5], xtol=1e-13)
    f_bridge = q1 * BAR * c.piston_area - q2 * BAR * c.annulus_area
    print(f"stall force: simulated {f_sim / 1e3:.3f} kN, by-pass bridge {f_bridge / 1e3:.3f} kN, "
          f"p_s A1 - p_r A2 {ideal / 1e3:.3f} kN, by-pass flow {out[A.OUT_QBP] * 6e4:.1f} L/min")
    assert f_sim == pytest.approx(ideal, rel=0.02) and f_sim < ideal
    assert f_sim == pytest.approx(f_bridge, rel=1e-3)
    assert f_sim == pytest.approx(A.static_force(hla, 1.0), rel=1e-6)


# --- numerics -------------------------------------------------------------------------------------

def prescribed_run(p, n_sub, t_end=0.1):
    """Command steps and a 40 Hz sine with the rod moving at 0.3 m/s x sin(2 pi 8 t): (p1, p2, F) per step."""
    a = p.as_array()
    p1, p2 = A.steady_pressures(p, 0.0)
    s = A.initial_state(p, p1, p2)
    out = A.new_output()
    n = int(round(t_end / DT))
    rec = np.empty((n, 3))
    x = -0.1
    for i in range(n):
        t = i * DT
        u = 0.6 if t < 0.03 else (-0.8 if t < 0.06 else 0.3 * math.sin(2 * math.pi * 40 * t))
        xd = 0.3 * math.sin(2 * math.pi * 8 * t)
        A.hla_substeps(s, u, x, xd, a, DT, n_sub, out)
        x += xd * DT
        rec[i] = out[A.OUT_P1], out[A.OUT_P2], out[A.OUT_FORCE]
    return rec


def test_substep_convergence(hla):
    """Halving the substep from 25 us to 12.5 us moves p1, p2 by < 0.05 bar and the force by < 20 N
    (2e-4 of stall), over pressures that swing 0.4-300 bar. The change shrinks at each halving.
    One substep is also stable."""
    r = {n: prescribed_run(hla, n) for n in (1, 2, 4, 8)}
    d24 = np.abs(r[2] - r[4]).max(axis=0)
    d48 = np.abs(r[4] - r[8]).max(axis=0)
    print(f"substep convergence 4->8: dp1 {d48[0] / BAR:.4f} bar, dp2 {d48[1] / BAR:.4f} bar, dF {d48[2]:.2f} N")
    assert d48[0] < 0.05 * BAR and d48[1] < 0.05 * BAR and d48[2] < 20.0
    assert np.all(d48 < d24)
    assert np.all(np.isfinite(r[1]))


def test_stiff_chamber_is_stable_without_overshoot(hla):
    """At the stroke end the cap chamber is 1 cm^3 (beta/V x land slope 1e5-1e9 1/s, h = 100 us).
    Filled at full command, p1 rises monotonically to the supply and stays there (overshoot < 1e-6 bar)."""
    p = dc.replace(hla, cylinder=dc.replace(hla.cylinder, dead_volume_1=1e-6))
    a = p.as_array()
    s = A.initial_state(p, 10 * BAR, 10 * BAR)
    out = A.new_output()
    x_end = -0.5 * p.cylinder.stroke
    p1 = []
    for _ in range(300):
        A.hla_substeps(s, 1.0, x_end, 0.0, a, DT, 1, out)
        p1.append(out[A.OUT_P1])
    p1 = np.array(p1)
    assert np.all(np.diff(p1) >= -1e-6) and p1.max() <= p.supply_pressure + 0.1
    assert p1[-1] == pytest.approx(A.steady_pressures(p, 1.0)[0], abs=1.0)


def test_determinism_bit_identical(hla):
    a = prescribed_run(hla, A.N_SUB_DEFAULT, t_end=0.05)
    b = prescribed_run(hla, A.N_SUB_DEFAULT, t_end=0.05)
    assert a.tobytes() == b.tobytes()


def test_kernel_refuses_zero_substeps(hla):
    s = A.initial_state(hla, 100 * BAR, 100 * BAR)
    with pytest.raises(ValueError, match="n_sub"):
        A.hla_substeps(s, 0.0, 0.0, 0.0, hla.as_array(), DT, 0, A.new_output())


# --- parameters -----------------------------------------------------------------------------------

def test_param_array_layout(hla):
    a = hla.as_array()
    assert a.dtype == np.float64 and a.shape == (A.N_PARAMS,)
    np.testing.assert_array_equal(a[A.OFF_VALVE:A.OFF_CYL], hla.servovalve.as_array())
    np.testing.assert_array_equal(a[A.OFF_CYL:A.OFF_BP], hla.cylinder.as_array())
    np.testing.assert_array_equal(a[A.OFF_BP:A.OFF_FR], hla.bypass.as_array())
    np.testing.assert_array_equal(a[A.OFF_FR:], hla.friction.as_array())
    assert a[A.H_PS] == 207 * BAR and a[A.H_PR] == 3 * BAR
    assert hla.cylinder.piston_area == pytest.approx(5.027e-3, rel=1e-3)


@pytest.mark.parametrize("field", ["supply_pressure", "oil_temperature", "return_pressure"])
@pytest.mark.parametrize("bad", [-1e9, float("nan")])
def test_hla_validation_names_field(hla, field, bad):
    with pytest.raises(ValueError, match=field):
        dc.replace(hla, **{field: bad})


def test_hla_validation_relations(hla):
    with pytest.raises(ValueError, match="return_pressure"):
        dc.replace(hla, return_pressure=hla.supply_pressure)
    with pytest.raises(ValueError, match="cylinder"):
        dc.replace(hla, cylinder=None)
    with pytest.raises(ValueError, match="p1"):
        A.initial_state(hla, float("nan"), 0.0)
    with pytest.raises(ValueError, match="outside"):
        A.rest_state_for_force(hla, 1e6)


@pytest.mark.parametrize("field", [f.name for f in dc.fields(Cylinder)])
@pytest.mark.parametrize("bad", [-1.0, float("nan")])
def test_cylinder_validation_names_field(hla, field, bad):
    with pytest.raises(ValueError, match=field):
        dc.replace(hla.cylinder, **{field: bad})


def test_actuators_do_not_import_mujoco():
    code = ("import sys, actuators.hydraulics; "
            "bad = [m for m in ('mujoco', 'elisa_twin', 'viz') if m in sys.modules]; "
            "sys.exit(1 if bad else 0)")
    assert subprocess.run([sys.executable, "-c", code], cwd=None).returncode == 0


def test_a_through_rod_cylinder_has_the_annulus_on_both_sides():
    from actuators.hydraulics.cylinder import Cylinder
    single = Cylinder.from_bore(0.1, 0.063, 0.6, 1.5e-4, 1.5e-4, 0.0)
    double = Cylinder.from_bore(0.1, 0.063, 0.6, 1.5e-4, 1.5e-4, 0.0, through_rod=True)
    annulus = math.pi / 4 * (0.1 ** 2 - 0.063 ** 2)
    assert (single.piston_area, single.annulus_area) == pytest.approx((math.pi / 4 * 0.1 ** 2, annulus))
    assert double.piston_area == double.annulus_area == pytest.approx(annulus)
    assert double.force(100e5, 100e5) == 0.0           # equal pressures: no force (the single rod pushes)
    assert single.force(100e5, 100e5) == pytest.approx(100e5 * math.pi / 4 * 0.063 ** 2)
