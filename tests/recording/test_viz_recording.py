"""Round-trip tests for viz.write_recording: write a small rig run to .rrd, read it back with RrdReader."""

from __future__ import annotations

import mujoco
import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pytest
import rerun as rr
from rerun.chunk import RrdReader

import viz
from viz import log_rig_geometry, write_recording

XML = """
<mujoco model="mini_rig">
  <option timestep="0.001"/>
  <asset>
    <mesh name="tet" vertex="0 0 0  0.2 0 0  0 0.2 0  0 0 0.2"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <body name="base" pos="0 0 0.05">
      <geom name="base_box" type="box" size="0.5 0.5 0.05" rgba="0.5 0.5 0.5 1"/>
      <geom name="marker" type="mesh" mesh="tet" pos="0.4 0.4 0.1"/>
      <geom name="bollard" type="capsule" size="0.03 0.1" pos="-0.4 0.4 0.2"/>
      <geom name="egg" type="ellipsoid" size="0.05 0.05 0.08" pos="-0.4 -0.4 0.2"/>
    </body>
    <body name="platform" pos="0 0 1.0">
      <joint name="platform_slide" type="slide" axis="0 0 1" damping="50"/>
      <geom name="platform_box" type="box" size="0.3 0.3 0.05" rgba="0.8 0.2 0.2 1" mass="20"/>
      <body name="wheel" pos="0 0 -0.4">
        <joint name="wheel_spin" type="hinge" axis="0 1 0"/>
        <geom name="tire" type="cylinder" size="0.2 0.05" euler="90 0 0" rgba="0.1 0.1 0.1 1" mass="5"/>
        <geom name="hidden" type="sphere" size="0.05" rgba="0 0 0 0" mass="0.1"/>
      </body>
    </body>
    <body name="drum" pos="1.0 0 0.3">
      <joint name="drum_spin" type="hinge" axis="0 1 0"/>
      <geom name="drum_cyl" type="cylinder" size="0.3 0.15" euler="90 0 0" rgba="0.2 0.4 0.8 1" mass="50"/>
    </body>
  </worldbody>
</mujoco>
"""

BODIES = ("platform", "wheel", "drum")
N = 200


@pytest.fixture(scope="module")
def run():
    m = mujoco.MjModel.from_xml_string(XML)
    d = mujoco.MjData(m)
    d.qvel[m.joint("wheel_spin").dofadr[0]] = 30.0
    d.qvel[m.joint("drum_spin").dofadr[0]] = -10.0
    ids = {b: m.body(b).id for b in BODIES}
    t = np.empty(N)
    pos = {b: np.empty((N, 3)) for b in BODIES}
    quat = {b: np.empty((N, 4)) for b in BODIES}
    z = np.empty(N)
    omega = np.empty(N)
    for i in range(N):
        mujoco.mj_step(m, d)
        t[i] = d.time
        for b, bid in ids.items():
            pos[b][i] = d.xpos[bid]
            quat[b][i] = d.xquat[bid]
        z[i] = d.qpos[m.joint("platform_slide").qposadr[0]]
        omega[i] = d.qvel[m.joint("wheel_spin").dofadr[0]]
    poses = {b: (pos[b], quat[b]) for b in BODIES}
    signals = {"platform_z": z, "wheel_omega": omega}
    return m, t, poses, signals


@pytest.fixture(scope="module")
def rrd(run, tmp_path_factory):
    m, t, poses, signals = run
    path = tmp_path_factory.mktemp("rrd") / "run.rrd"
    # chunk=64 forces several send_columns calls per entity
    write_recording(path, m, t, poses, signals, units={"platform_z": "m", "wheel_omega": "rad/s"}, chunk=64)
    assert path.exists()
    assert not path.with_suffix(".rrd.part").exists()
    return path


def _chunks(path):
    return list(RrdReader(path).stream().to_chunks())


def _temporal(chunks, entity):
    """Concatenate the non-static record batches of one entity, sorted by sim_time."""
    rbs = [c.to_record_batch() for c in chunks if c.entity_path == entity and not c.is_static]
    assert rbs, f"no temporal data for {entity}"
    tbl = pa.Table.from_batches(rbs, schema=rbs[0].schema) if len(rbs) > 1 else pa.Table.from_batches(rbs)
    tbl = tbl.sort_by("sim_time")
    return tbl


def _list_values(col, width=None):
    """Flatten a list<...> (or list<fixed_size_list<k>>) column into a numpy array, one row per row."""
    arr = col.combine_chunks() if isinstance(col, pa.ChunkedArray) else col
    while pa.types.is_list(arr.type) or pa.types.is_large_list(arr.type) or pa.types.is_fixed_size_list(arr.type):
        arr = pc.list_flatten(arr)
    flat = arr.to_numpy(zero_copy_only=False)
    return flat if width is None else flat.reshape(-1, width)


def test_entity_paths(rrd):
    paths = {c.entity_path for c in _chunks(rrd)}
    for p in (
        "/rig",
        "/rig/platform",
        "/rig/platform/platform_box",
        "/rig/wheel",
        "/rig/wheel/tire",
        "/rig/drum",
        "/rig/drum/drum_cyl",
        "/rig/base",  # fixed body without a pose: gets a static transform from qpos0
        "/rig/base/base_box",
        "/signals/platform_z",
        "/signals/wheel_omega",
    ):
        assert p in paths, p
    assert "/rig/wheel/hidden" not in paths  # alpha 0
    assert not any(p.endswith("/floor") for p in paths)  # plane


def test_one_pose_per_instant(rrd, run):
    _, t, poses, _ = run
    chunks = _chunks(rrd)
    t_ns = np.rint(t * 1e9).astype(np.int64)
    for b in BODIES:
        tbl = _temporal(chunks, f"/rig/{b}")
        assert tbl.num_rows == N
        ts = tbl.column("sim_time").cast(pa.int64()).to_numpy()
        np.testing.assert_array_equal(ts, t_ns)
        trans = _list_values(tbl.column("Transform3D:translation"), 3)
        np.testing.assert_array_equal(trans, poses[b][0].astype(np.float32))
        q_xyzw = _list_values(tbl.column("Transform3D:quaternion"), 4)
        np.testing.assert_array_equal(q_xyzw, poses[b][1][:, [1, 2, 3, 0]].astype(np.float32))
    # the wheel really moved (so the comparison above is not trivial)
    assert np.ptp(poses["platform"][0][:, 2]) > 1e-3


def test_signals_round_trip(rrd, run):
    _, t, _, signals = run
    chunks = _chunks(rrd)
    t_ns = np.rint(t * 1e9).astype(np.int64)
    for name, values in signals.items():
        tbl = _temporal(chunks, f"/signals/{name}")
        assert tbl.num_rows == N
        np.testing.assert_array_equal(tbl.column("sim_time").cast(pa.int64()).to_numpy(), t_ns)
        v = _list_values(tbl.column("Scalars:scalars"))
        assert v.dtype == np.float64  # rerun 0.41 stores Scalars as float64: exact round trip
        np.testing.assert_array_equal(v, values)


def test_series_names_with_units(rrd):
    names = {}
    for c in _chunks(rrd):
        if c.entity_path.startswith("/signals/") and c.is_static:
            rb = c.to_record_batch()
            names[c.entity_path] = pc.list_flatten(rb.column("SeriesLines:names")).to_pylist()
    assert names == {"/signals/platform_z": ["platform_z [m]"], "/signals/wheel_omega": ["wheel_omega [rad/s]"]}


def test_blueprint_and_recording_ids(rrd):
    rd = RrdReader(rrd)
    assert len(rd.blueprints()) >= 1
    (entry,) = rd.recordings()
    assert entry.application_id == "elisa_twin"
    assert entry.recording_id == "run"


def test_only_timeline_is_sim_time(rrd):
    temporal = [c for c in _chunks(rrd) if not c.is_static]
    assert temporal
    assert {tl for c in temporal for tl in c.timeline_names} == {"sim_time"}


def test_geometry_shapes(rrd, run):
    m = run[0]
    cols = {}
    for c in _chunks(rrd):
        if c.is_static and c.entity_path.startswith("/rig/"):
            cols.setdefault(c.entity_path, set()).update(c.to_record_batch().schema.names)
    assert "Boxes3D:half_sizes" in cols["/rig/base/base_box"]
    assert "Cylinders3D:lengths" in cols["/rig/wheel/tire"]
    assert "Capsules3D:lengths" in cols["/rig/base/bollard"]
    assert "Ellipsoids3D:half_sizes" in cols["/rig/base/egg"]
    assert "Ellipsoids3D:half_sizes" not in cols.get("/rig/wheel/hidden", set())
    assert {"Mesh3D:vertex_positions", "Mesh3D:triangle_indices"} <= cols["/rig/base/marker"]
    for p in cols:
        if p.count("/") == 3:  # /rig/{body}/{geom}
            assert "Transform3D:translation" in cols[p], p
    # the cylinder length is the full MuJoCo length (2 * half-length)
    for c in _chunks(rrd):
        if c.entity_path == "/rig/wheel/tire" and "Cylinders3D:lengths" in c.to_record_batch().schema.names:
            rb = c.to_record_batch()
            assert _list_values(rb.column("Cylinders3D:lengths"))[0] == pytest.approx(2 * m.geom("tire").size[1])
            assert _list_values(rb.column("Cylinders3D:radii"))[0] == pytest.approx(m.geom("tire").size[0])


def test_geometry_return_value(run):
    m = run[0]
    rec = rr.RecordingStream("viz_test", recording_id="geom")
    mem = rec.memory_recording()
    assert log_rig_geometry(rec, m) == ["base", "platform", "wheel", "drum"]
    rec.flush()
    assert len(mem.drain_as_bytes()) > 0
    rec.disconnect()


@pytest.mark.parametrize(
    "case",
    ["signal_length", "pose_length", "quat_shape", "nan_time", "non_increasing", "unknown_body", "times_2d"],
)
def test_bad_input_raises_and_writes_nothing(run, tmp_path, case):
    m, t, poses, signals = run
    t = t.copy()
    poses = dict(poses)
    signals = dict(signals)
    if case == "signal_length":
        signals["platform_z"] = signals["platform_z"][:-1]
    elif case == "pose_length":
        poses["wheel"] = (poses["wheel"][0][:-1], poses["wheel"][1][:-1])
    elif case == "quat_shape":
        poses["wheel"] = (poses["wheel"][0], poses["wheel"][1][:, :3])
    elif case == "nan_time":
        t[17] = np.nan
    elif case == "non_increasing":
        t[5] = t[4]
    elif case == "unknown_body":
        poses["no_such_body"] = poses["wheel"]
    elif case == "times_2d":
        t = t[:, None]
    path = tmp_path / "bad.rrd"
    with pytest.raises(ValueError):
        write_recording(path, m, t, poses, signals)
    assert list(tmp_path.iterdir()) == []


def test_failure_mid_write_leaves_old_file_and_no_part(run, tmp_path, monkeypatch):
    m, t, poses, signals = run
    path = tmp_path / "run.rrd"
    path.write_bytes(b"previous")

    def boom(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(viz.recording, "log_rig_geometry", boom)
    with pytest.raises(RuntimeError, match="boom"):
        write_recording(path, m, t, poses, signals)
    assert path.read_bytes() == b"previous"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.rrd"]
