"""Live streaming with viz.live.LiveRecording, checked headless: a `rerun --save` gRPC server on loopback (the
viewer binary of rerun-sdk, no GPU needed) receives the blocks and writes them to a file we read back."""

from __future__ import annotations

import os
import signal
import subprocess
import time
import warnings

import mujoco
import numpy as np
import pyarrow as pa
import pytest
from rerun.chunk import RrdReader

import viz.live
from viz.live import LiveRecording
from viz.viewer import free_port, grpc_url, viewer_binary, wait_for_port

XML = """
<mujoco>
  <worldbody>
    <geom name="base" type="box" size="0.5 0.5 0.05"/>
    <body name="rod" pos="0 0 1.5">
      <joint name="rod_slide" type="slide" axis="0 0 1"/>
      <geom name="rod_shaft" type="cylinder" size="0.03 0.3" mass="5"/>
    </body>
    <body name="wheel" pos="0 0 0.6">
      <joint name="wheel_spin" type="hinge" axis="0 1 0"/>
      <geom name="tire" type="cylinder" size="0.2 0.05" zaxis="0 1 0" mass="5"/>
    </body>
  </worldbody>
</mujoco>
"""
UNITS = {"time": "s", "force_cmd": "N", "force_hla": "N", "slip": "-"}
GROUPS = {"force_cmd": "command", "force_hla": "hla", "slip": "tire"}
BLOCKS, ROWS, POSE_EVERY = 3, 40, 10


def _server(path, port):
    """`rerun --save PATH` listening on 127.0.0.1:PORT: it writes whatever SDKs stream to it."""
    proc = subprocess.Popen([viewer_binary(), "--save", str(path), "--bind", "127.0.0.1", "--port", str(port)],
                            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    if not wait_for_port("127.0.0.1", port, 20.0, proc):
        _stop(proc)
        pytest.fail("rerun --save server did not start")
    return proc


def _stop(proc, saved=None):
    if saved is not None:                       # let it write what it received, then ask it to stop
        last, stable_since = -1, time.monotonic()
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            size = saved.stat().st_size if saved.exists() else 0
            if size != last:
                last, stable_since = size, time.monotonic()
            elif size > 0 and time.monotonic() - stable_since > 0.5:
                break
            time.sleep(0.05)
    for sig in (signal.SIGINT, signal.SIGKILL):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            break
        try:
            proc.wait(timeout=5)
            break
        except subprocess.TimeoutExpired:
            continue


def _read(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # a stream saved by `rerun --save` has no footer: a RerunWarning
        rd = RrdReader(path)
        counts: dict[str, int] = {}
        values: dict[str, list] = {}
        for c in rd.stream().to_chunks():
            if c.is_static:
                continue
            rb = c.to_record_batch()
            counts[c.entity_path] = counts.get(c.entity_path, 0) + rb.num_rows
            if "Scalars:scalars" in rb.schema.names:
                values.setdefault(c.entity_path, []).append(
                    (rb.column("sim_time").cast(pa.int64()).to_numpy(),
                     pa.compute.list_flatten(rb.column("Scalars:scalars")).to_numpy()))
        blueprints = rd.blueprints()
    return counts, values, blueprints


def _stream(live, m):
    d = mujoco.MjData(m)
    rng = np.random.default_rng(1)
    sent = {n: [] for n in ("force_cmd", "force_hla", "slip")}
    for b in range(BLOCKS):
        t = (b * ROWS + np.arange(ROWS)) * 1e-3
        sig = {n: rng.normal(size=ROWS) for n in sent}
        for n in sent:
            sent[n].append(sig[n])
        pt = t[::POSE_EVERY]
        poses = {}
        for body in ("rod", "wheel"):
            mujoco.mj_kinematics(m, d)
            poses[body] = (np.repeat(d.xpos[m.body(body).id][None], pt.size, 0),
                           np.repeat(d.xquat[m.body(body).id][None], pt.size, 0))
        arrows = {"hla_force": (poses["rod"][0], np.tile([0, 0, -0.5], (pt.size, 1)))}
        live.log_block(t, sig, pt, poses, arrows=arrows)
    return {n: np.concatenate(v) for n, v in sent.items()}


@pytest.fixture(scope="module")
def model():
    return mujoco.MjModel.from_xml_string(XML)


def test_stream_arrives_at_a_server_and_in_the_file(model, tmp_path):
    port = free_port()
    saved = tmp_path / "server.rrd"
    local = tmp_path / "live.rrd"
    proc = _server(saved, port)
    try:
        live = LiveRecording(model, UNITS, GROUPS, ["rod", "wheel"], path=local,
                             connect=f"rerun+http://127.0.0.1:{port}/proxy", recording_id="live-test")
        sent = _stream(live, model)
        assert live.rows == BLOCKS * ROWS
        live.close()
        live.close()                                             # idempotent
    finally:
        _stop(proc, saved)
    assert local.exists() and not local.with_suffix(".rrd.part").exists()
    for path in (saved, local):
        counts, values, blueprints = _read(path)
        assert counts["/signals/command/force_cmd"] == BLOCKS * ROWS, path
        assert counts["/signals/tire/slip"] == BLOCKS * ROWS, path
        assert counts["/rig/rod"] == counts["/rig/wheel"] == BLOCKS * ROWS // POSE_EVERY, path
        assert counts["/rig/arrows/hla_force"] == BLOCKS * ROWS // POSE_EVERY, path
        ts, vs = zip(*values["/signals/hla/force_hla"])
        ts, vs = np.concatenate(ts), np.concatenate(vs)
        np.testing.assert_array_equal(vs[np.argsort(ts)], sent["force_hla"])
    assert RrdReader(local).blueprints()                         # the file sink got the blueprint


def test_connect_to_a_closed_port_fails_fast_and_cleanly(model, tmp_path):
    port = free_port()                                           # nothing listens there
    t0 = time.monotonic()
    with pytest.raises(ConnectionError, match=f"127.0.0.1:{port}"):
        LiveRecording(model, UNITS, GROUPS, ["rod"], path=tmp_path / "x.rrd", connect=port)
    assert time.monotonic() - t0 < 5
    assert list(tmp_path.iterdir()) == []


def test_spawn_starts_a_viewer_binary_and_streams_to_it(model, tmp_path, monkeypatch):
    port = free_port()
    saved = tmp_path / "spawned.rrd"
    procs = []

    def fake_spawn(*, port, connect, executable_path, **kw):     # a headless stand-in for the GUI viewer
        assert connect is False and os.path.isfile(executable_path)
        procs.append(_server(saved, port))

    monkeypatch.setattr(viz.live.rr, "spawn", fake_spawn)
    try:
        with LiveRecording(model, UNITS, GROUPS, ["rod", "wheel"], spawn=True, spawn_port=port) as live:
            _stream(live, model)
    finally:
        for p in procs:
            _stop(p, saved)
    assert len(procs) == 1
    counts, _, _ = _read(saved)
    assert counts["/signals/command/force_cmd"] == BLOCKS * ROWS


def test_blocks_must_go_on_in_time_and_a_failed_run_leaves_no_file(model, tmp_path):
    path = tmp_path / "live.rrd"
    with pytest.raises(ValueError, match="previous block"):
        with LiveRecording(model, UNITS, GROUPS, ["rod"], path=path) as live:
            live.log_block([0.0, 0.1], {"slip": [0.0, 1.0]})
            live.log_block([0.2], {"slip": [2.0]}, pose_times=None)           # a block without poses is fine
            live.log_block([0.15], {"slip": [3.0]})
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(ValueError, match="shape"):
        with LiveRecording(model, UNITS, GROUPS, ["rod"], path=path) as live:
            live.log_block([0.0, 0.1], {"slip": [1.0]})
    assert list(tmp_path.iterdir()) == []
    with LiveRecording(model, UNITS, GROUPS, ["rod"], path=path) as live:                # the normal end
        live.log_block([0.0, 0.1], {"slip": [0.0, 1.0]})
    assert [p.name for p in tmp_path.iterdir()] == ["live.rrd"]


def test_argument_checks(model):
    with pytest.raises(ValueError, match="sink"):
        LiveRecording(model, UNITS, GROUPS, ["rod"])
    with pytest.raises(ValueError, match="either"):
        LiveRecording(model, UNITS, GROUPS, ["rod"], connect=9876, spawn=True)
    with pytest.raises(ValueError, match="no body"):
        LiveRecording(model, UNITS, GROUPS, ["nobody"], connect=9876)
    assert grpc_url(9876) == "rerun+http://127.0.0.1:9876/proxy"
    assert grpc_url("10.0.0.2:9000") == "rerun+http://10.0.0.2:9000/proxy"
    assert grpc_url("rerun+http://h:1/proxy") == "rerun+http://h:1/proxy"
    with pytest.raises(ValueError):
        grpc_url("http://h:1/proxy")
