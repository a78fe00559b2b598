"""Aircraft parameters load strictly; eq. 3 lift by hand; eq. 2 statics balance."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest
import tomli_w

from elisa_twin.command.aircraft import AIRCRAFT_DIR, aero_forces, load_aircraft
from elisa_twin.command.generator import ForceCommandGenerator, model_derivatives, N_OUT
from elisa_twin.errors import UserError


@pytest.fixture(scope="module")
def aircraft():
    return load_aircraft("small-transport-6t")


@pytest.fixture(scope="module")
def gen(aircraft, baseline):
    return ForceCommandGenerator(aircraft, baseline)


def test_shipped_aircraft_load():
    for path in AIRCRAFT_DIR.glob("*.toml"):
        ac = load_aircraft(path.stem)
        assert ac.mass.total > 0 and len(ac.aero.table) >= 2


def test_lift_at_touchdown_speed_by_hand(aircraft):
    # eq. 3 with q = rho v^2 / 2: at 55 m/s and the 6 deg touchdown attitude (a table row, C_L = 1.32)
    v, theta = 55.0, math.radians(6.0)
    f = aero_forces(aircraft, v, theta)
    assert abs(f.lift - 0.5 * 1.225 * 55.0**2 * 16.0 * 1.32) <= 1e-12 * f.lift
    assert abs(f.tail_lift - 0.5 * 1.225 * 55.0**2 * 3.9 * 0.19) <= 1e-12 * abs(f.tail_lift)
    assert abs(f.drag - 0.5 * 1.225 * 55.0**2 * 16.0 * 0.137) <= 1e-12 * f.drag
    assert f.thrust == 1000.0
    # a realistic fraction of the weight at touchdown (CS 23.473(b): up to 2/3 W), decaying with v^2
    w = 6000 * 9.80665
    assert 0.6 < f.lift / w < 0.7
    mid = aero_forces(aircraft, 22.0, math.radians(3.0))                 # between rows: linear interpolation
    assert abs(mid.lift - 0.5 * 1.225 * 22.0**2 * 16.0 * 1.02) <= 1e-12 * mid.lift
    assert aero_forces(aircraft, 55.0, 0.0).lift / w < 0.4


@pytest.mark.parametrize("v", [0.0, 22.0, 40.0, 55.0, 60.0])
def test_static_loads_balance_eq2(gen, aircraft, v):
    sp = gen.static_leg_loads(v)
    g = 9.80665
    w = sp.weight
    assert abs(w - gen.sprung_mass * g) < 1e-9 * w
    th = sp.pitch
    f = aero_forces(aircraft, v, th)
    geo = aircraft.geometry
    c, s = math.cos(th), math.sin(th)
    # vertical: 2 F_MLG + F_NLG = W - (L + L_T) cos - (T - D) sin
    vert = 2 * sp.f_mlg + sp.f_nlg - w + (f.lift + f.tail_lift) * c + (f.thrust - f.drag) * s
    assert abs(vert) <= 1e-6 * w
    # moments about the MLG (eq. 2 at rest, arms signed by the geometry)
    m_w = -w * (geo.cg_forward_of_mlg * c - geo.cg_height_above_mlg * s)
    m_aero = (f.lift * geo.wing_lift_arm + f.tail_lift * geo.tail_lift_arm - f.thrust * geo.thrust_arm
              + f.drag * geo.drag_arm)
    m_nlg = sp.f_nlg * geo.wheelbase * c
    scale = w * geo.cg_forward_of_mlg
    assert abs(m_w + m_aero + m_nlg) <= 1e-6 * scale
    # and the dynamic model is at rest there
    dy, out = np.empty(8), np.empty(N_OUT)
    y = np.array(sp.state)
    model_derivatives(y, v, 0.0, 0.0, 0.0, 0.0, 0.0, gen._ac, gen._tab, gen._sa_m, gen._gp_m, gen._sa_n, gen._gp_n,
                      dy, out)
    assert np.max(np.abs(dy[[1, 5, 7]])) < 1e-9 and abs(dy[3]) < 1e-9
    assert abs(out[0] - sp.f_mlg) <= 1e-6 * sp.f_mlg
    # the lift unloads the gear as the speed grows
    assert sp.f_mlg <= gen.static_leg_loads(0.0).f_mlg


def test_static_shares_at_rest(gen):
    sp = gen.static_leg_loads(0.0)
    total = 2 * sp.f_mlg + sp.f_nlg
    assert 0.44 < sp.f_mlg / total < 0.46 and 0.09 < sp.f_nlg / total < 0.11
    assert abs(sp.stroke_mlg - sp.stroke_nlg) < 2e-3          # the NLG strut is the MLG's scaled by the share
    assert abs(math.degrees(sp.pitch)) < 0.1


def _write(tmp_path, doc):
    path = tmp_path / "ac.toml"
    path.write_bytes(tomli_w.dumps(doc).encode())
    return path


@pytest.mark.parametrize("mutate, key, reason", [
    (lambda d: d["mass"].update(colour="red"), "mass.colour", "unknown key"),
    (lambda d: d["geometry"].pop("wheelbase"), "geometry.wheelbase", "missing key"),
    (lambda d: d["aero"].update(wing_area="16 kg"), "aero.wing_area", "dimension"),
    (lambda d: d["mass"].update(total="-6 t"), "mass.total", "greater than 0"),
    (lambda d: d["geometry"].update(cg_forward_of_mlg="7 m"), "geometry", "between"),
    (lambda d: d["aero"]["table"].reverse(), "aero", "increasing"),
    (lambda d: d["aero"]["table"][0].update(cl="high"), "aero.table.0.cl", ""),
])
def test_bad_aircraft_file_refused(tmp_path, mutate, key, reason):
    doc = tomllib.loads((AIRCRAFT_DIR / "small-transport-6t.toml").read_text())
    mutate(doc)
    path = _write(tmp_path, doc)
    with pytest.raises(UserError) as exc:
        load_aircraft(path)
    msg = str(exc.value)
    assert str(path) in msg and f"key '{key}'" in msg and reason in msg, msg
