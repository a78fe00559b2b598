"""The MJCF rig: compiles and steps without warnings, every element named, MjSpec variants, and the
analytic drum coast-down with the geared inertia I_drum + r^2 N I_disk."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from elisa_twin.model.mujoco_rig import ACTUATORS, JOINTS, RigAdapter, build_model
from elisa_twin.model.params import load_rig
from elisa_twin.model.paths import mjcf_dir

OBJECTS = {
    "body": (mujoco.mjtObj.mjOBJ_BODY, "nbody"), "joint": (mujoco.mjtObj.mjOBJ_JOINT, "njnt"),
    "geom": (mujoco.mjtObj.mjOBJ_GEOM, "ngeom"), "site": (mujoco.mjtObj.mjOBJ_SITE, "nsite"),
    "tendon": (mujoco.mjtObj.mjOBJ_TENDON, "ntendon"), "actuator": (mujoco.mjtObj.mjOBJ_ACTUATOR, "nu"),
    "equality": (mujoco.mjtObj.mjOBJ_EQUALITY, "neq"), "sensor": (mujoco.mjtObj.mjOBJ_SENSOR, "nsensor"),
    "camera": (mujoco.mjtObj.mjOBJ_CAMERA, "ncam"), "light": (mujoco.mjtObj.mjOBJ_LIGHT, "nlight"),
}


def _warnings(data):
    return {i: data.warning[i].number for i in range(len(data.warning)) if data.warning[i].number}


@pytest.mark.parametrize("name", ["rig.xml", "scene.xml"])
def test_mjcf_files_compile_and_step_without_warnings(name):
    m = mujoco.MjModel.from_xml_path(str(mjcf_dir() / name))
    d = mujoco.MjData(m)
    mujoco.mj_step(m, d, nstep=2000)
    assert _warnings(d) == {}
    assert np.all(np.isfinite(d.qpos))


@pytest.mark.parametrize("overrides", [{}, {"inertia_disks.count": 0}, {"inertia_disks.count": 8},
                                       {"drum.diameter": "2.4 m", "inertia_disks.gear_ratio": 3.0}])
def test_every_element_is_named_and_built_model_steps_clean(overrides):
    m = build_model(load_rig("baseline", overrides))
    for kind, (obj, count) in OBJECTS.items():
        for i in range(getattr(m, count)):
            if kind == "body" and i == 0:
                continue                                       # the world body
            assert mujoco.mj_id2name(m, obj, i), f"unnamed {kind} #{i}"
    d = mujoco.MjData(m)
    RigAdapter.resolve(m).set_initial_state(d, gap=0.04, drum_speed=20.0, gear_ratio=2.5)
    mujoco.mj_step(m, d, nstep=2000)
    assert _warnings(d) == {}


def test_variants_change_the_built_model(baseline):
    m0 = build_model(baseline)
    m6 = build_model(load_rig("baseline", {"inertia_disks.count": 6}))
    fly = lambda m: m.body_inertia[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "inertia_disks"), 1]  # noqa: E731
    assert fly(m0) == pytest.approx(4 * baseline.inertia_disks.inertia_each)
    assert fly(m6) == pytest.approx(6 * baseline.inertia_disks.inertia_each)
    disks = [mujoco.mj_id2name(m6, mujoco.mjtObj.mjOBJ_GEOM, i) for i in range(m6.ngeom)]
    assert sum(n.startswith("inertia_disk_") for n in disks) == 6
    m_big = build_model(load_rig("baseline", {"drum.diameter": "2.4 m"}))
    shell = mujoco.mj_name2id(m_big, mujoco.mjtObj.mjOBJ_GEOM, "drum_shell")
    assert m_big.geom_size[shell, 0] == pytest.approx(1.2)
    # the tire still touches the drum in the reference pose: wheel centre - r = drum top
    d = mujoco.MjData(m_big)
    mujoco.mj_forward(m_big, d)
    wheel = d.xpos[mujoco.mj_name2id(m_big, mujoco.mjtObj.mjOBJ_BODY, "wheel")][2]
    drum = d.xpos[mujoco.mj_name2id(m_big, mujoco.mjtObj.mjOBJ_BODY, "drum")][2]
    assert wheel - 0.25 == pytest.approx(drum + 1.2, abs=1e-12)


def test_adapter_resolves_all_names(baseline):
    a = RigAdapter.resolve(build_model(baseline))
    assert len(a.qpos_adr) == len(JOINTS) and len(a.ctrl_adr) == len(ACTUATORS)
    assert a.moving_mass() == pytest.approx(baseline.hla.rod_mass + 350 + 45 + 22 + 18)


@pytest.mark.parametrize("count", [0, 4, 6])
def test_drum_coast_down_matches_geared_inertia(count):
    """omega(t) = omega0 exp(-c_eff t / I_eq), I_eq = I_drum + r^2 N I_disk, c_eff = c_drum + r^2 c_disk."""
    rig = load_rig("baseline", {"inertia_disks.count": count, "drum.bearing_damping": "300 N*m*s/rad",
                                "inertia_disks.bearing_damping": "20 N*m*s/rad"})
    m = build_model(rig)
    a = RigAdapter.resolve(m)
    d = mujoco.MjData(m)
    omega0 = 55.0
    a.set_initial_state(d, gap=0.1, drum_speed=omega0, gear_ratio=rig.inertia_disks.gear_ratio)
    r, n = rig.inertia_disks.gear_ratio, count
    i_eq = rig.drum.inertia + r ** 2 * n * rig.inertia_disks.inertia_each
    assert i_eq == pytest.approx(rig.equivalent_inertia)
    c_eff = rig.drum.bearing_damping + (r ** 2 * rig.inertia_disks.bearing_damping if n else 0.0)
    dof = a.dof_adr[a.joint("drum_spin")]
    times, omegas = [], []
    for k in range(1, 21):
        mujoco.mj_step(m, d, nstep=1000)                   # 0.1 s
        times.append(d.time)
        omegas.append(d.qvel[dof])
    expected = omega0 * np.exp(-c_eff * np.array(times) / i_eq)
    # tolerance: the gear equality is a stiff soft constraint (1 ms); 2e-4 relative over 2 s
    np.testing.assert_allclose(omegas, expected, rtol=2e-4)
    assert omegas[-1] < 0.85 * omega0                      # the decay is really tested
    if n:
        assert d.qvel[a.flywheel_dof] == pytest.approx(r * d.qvel[dof], rel=1e-4)


def test_mjcf_folder_is_found():
    assert (mjcf_dir() / "rig.xml").is_file()
    assert (mjcf_dir() / "scene.xml").is_file()
