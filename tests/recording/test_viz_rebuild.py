"""Poses rebuilt from recorded joint coordinates (q_<joint> columns) equal the poses recorded while simulating."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from viz.rebuild import (
    joint_column_names,
    joint_columns_from_signals,
    joint_qpos_columns,
    poses_from_joint_signals,
)

# slides, hinges, a joint-equality gearbox, a ball joint and a free body: every joint type
XML = """
<mujoco>
  <option timestep="0.002" gravity="0 0 -9.81"><flag contact="disable"/></option>
  <worldbody>
    <body name="platform" pos="0 0 2">
      <joint name="platform_slide" type="slide" axis="0 0 1" damping="20"/>
      <geom type="box" size="0.3 0.3 0.04" mass="30"/>
      <body name="axle" pos="0 0 -0.6">
        <joint name="shock_stroke" type="slide" axis="0 0 1" stiffness="4000" damping="50"/>
        <geom type="capsule" size="0.04 0.2" mass="5"/>
        <body name="wheel" pos="0 0 0" euler="0 0 10">
          <joint name="wheel_spin" type="hinge" axis="0 -1 0"/>
          <geom type="cylinder" size="0.25 0.08" zaxis="0 1 0" mass="10"/>
        </body>
      </body>
    </body>
    <body name="drum" pos="0 0 0.8">
      <joint name="drum_spin" type="hinge" axis="0 1 0" damping="0.5"/>
      <geom type="cylinder" size="0.5 0.2" zaxis="0 1 0" mass="100"/>
    </body>
    <body name="flywheel" pos="-1.5 0 0.8">
      <joint name="flywheel_spin" type="hinge" axis="0 1 0"/>
      <geom type="cylinder" size="0.4 0.1" zaxis="0 1 0" mass="50"/>
    </body>
    <body name="pendulum" pos="1.5 0 2">
      <joint name="pivot" type="ball" damping="0.1"/>
      <geom type="capsule" fromto="0 0 0 0.3 0.1 -0.6" size="0.03" mass="2"/>
    </body>
    <body name="loose" pos="2.5 0 2">
      <freejoint name="loose_free"/>
      <geom type="box" size="0.1 0.05 0.02" mass="1"/>
    </body>
  </worldbody>
  <equality>
    <joint joint1="flywheel_spin" joint2="drum_spin" polycoef="0 2.5 0 0 0"/>
  </equality>
</mujoco>
"""
N = 300


@pytest.fixture(scope="module")
def run():
    m = mujoco.MjModel.from_xml_string(XML)
    d = mujoco.MjData(m)
    d.qvel[m.joint("wheel_spin").dofadr[0]] = 40.0
    d.qvel[m.joint("drum_spin").dofadr[0]] = -7.0
    d.qvel[m.joint("pivot").dofadr[0]:m.joint("pivot").dofadr[0] + 3] = [1.0, -2.0, 0.5]
    d.qvel[m.joint("loose_free").dofadr[0]:m.joint("loose_free").dofadr[0] + 6] = [0.3, 0, 2, 4, 1, -3]
    bodies = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(1, m.nbody)]
    qpos = np.empty((N, m.nq))
    pos = {b: np.empty((N, 3)) for b in bodies}
    quat = {b: np.empty((N, 4)) for b in bodies}
    for i in range(N):                 # record as the twin does: after mj_step1, before mj_step2
        mujoco.mj_step1(m, d)
        qpos[i] = d.qpos
        for b in bodies:
            pos[b][i] = d.xpos[m.body(b).id]
            quat[b][i] = d.xquat[m.body(b).id]
        mujoco.mj_step2(m, d)
    signals = joint_qpos_columns(m, qpos)          # the q_<joint> columns of signals.parquet
    return m, signals, {b: (pos[b], quat[b]) for b in bodies}


def test_column_names():
    m = mujoco.MjModel.from_xml_string(XML)
    names = joint_column_names(m)
    assert names["wheel_spin"] == ["q_wheel_spin"]
    assert names["pivot"] == [f"q_pivot_{k}" for k in range(4)]
    assert names["loose_free"] == [f"q_loose_free_{k}" for k in range(7)]
    assert sum(len(v) for v in names.values()) == m.nq


def test_rebuilt_poses_equal_recorded_poses(run):
    m, signals, recorded = run
    joints = joint_columns_from_signals(m, signals)
    assert set(joints) == {"platform_slide", "shock_stroke", "wheel_spin", "drum_spin", "flywheel_spin",
                           "pivot", "loose_free"}
    rebuilt = poses_from_joint_signals(m, joints)
    assert set(rebuilt) == set(recorded)
    for b, (pos, quat) in recorded.items():
        np.testing.assert_allclose(rebuilt[b][0], pos, rtol=0, atol=1e-12, err_msg=b)
        np.testing.assert_allclose(rebuilt[b][1], quat, rtol=0, atol=1e-12, err_msg=b)
    # the comparison is not trivial: things moved and spun
    assert np.ptp(recorded["platform"][0][:, 2]) > 1e-3
    assert np.ptp(recorded["wheel"][1][:, 0]) > 0.1
    assert np.ptp(recorded["loose"][0][:, 2]) > 0.1


def test_subset_of_bodies_and_round_trip_through_float_columns(run):
    m, signals, recorded = run
    # what comes back from parquet: float64 columns, looked up by name
    cols = {k: np.array(v, dtype=np.float64) for k, v in signals.items()}
    out = poses_from_joint_signals(m, joint_columns_from_signals(m, cols), bodies=["wheel", "drum"])
    assert list(out) == ["wheel", "drum"]
    np.testing.assert_array_equal(out["wheel"][0], recorded["wheel"][0])


def test_missing_and_unknown_joints(run):
    m, signals, recorded = run
    joints = joint_columns_from_signals(m, signals)
    partial = {k: v for k, v in joints.items() if k != "shock_stroke"}
    with pytest.raises(ValueError, match="shock_stroke"):
        poses_from_joint_signals(m, partial)
    held = poses_from_joint_signals(m, partial, bodies=["drum"], missing="qpos0")
    np.testing.assert_allclose(held["drum"][1], recorded["drum"][1], atol=1e-12)
    with pytest.raises(ValueError, match="no joint of that name"):
        poses_from_joint_signals(m, joints | {"nope": joints["wheel_spin"]})
    with pytest.raises(ValueError, match="rows"):
        poses_from_joint_signals(m, joints | {"wheel_spin": joints["wheel_spin"][:-1]})
    with pytest.raises(ValueError, match="no body"):
        poses_from_joint_signals(m, joints, bodies=["nobody"])
