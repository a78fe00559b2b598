"""A run's recording.rrd read back with rerun's own reader: geometry, one pose per recorded instant for
every moving body, every signal equal to signals.parquet at the same instants, the blueprint."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq
from rerun.chunk import RrdReader

from elisa_twin.model.mujoco_rig import MOVING_BODIES
from elisa_twin.sim.signals import groups as signal_groups
from elisa_twin.io.run import run_scenario


def test_run_recording_matches_the_parquet(tmp_path):
    out = tmp_path / "run"
    run_scenario("sine-5kN-2Hz", out, duration=0.5, progress=False)
    table = pq.read_table(out / "signals.parquet")
    t = table.column("time").to_numpy()
    reader = RrdReader(str(out / "recording.rrd"))
    assert reader.blueprints()
    poses: dict[str, int] = {}
    values: dict[str, list] = {}
    times: dict[str, list] = {}
    static_paths = set()
    for chunk in reader.stream().to_chunks():
        path = chunk.entity_path
        if chunk.is_static:
            static_paths.add(path)
            continue
        rb = chunk.to_record_batch()
        stamps = rb.column("sim_time").cast(pa.int64()).to_numpy() * 1e-9
        if path.startswith("/rig/"):
            poses[path] = poses.get(path, 0) + len(stamps)
        elif path.startswith("/signals/"):
            times.setdefault(path, []).append(stamps)
            values.setdefault(path, []).append(pc.list_flatten(rb.column("Scalars:scalars")).to_numpy())
    n_pose = len(np.arange(0, t[-1] + 1e-9, 0.01))          # the scenario records poses at 10 ms
    for body in MOVING_BODIES:
        assert poses[f"/rig/{body}"] == n_pose, body
    for arrow in ("hla_force", "tire_force"):
        assert poses[f"/rig/arrows/{arrow}"] == n_pose, arrow
    assert any(p.startswith("/rig/drum/") for p in static_paths)   # geometry logged once
    groups = signal_groups(table.column_names)
    assert groups["force_hla"] == "hla" and groups["p1"] == "hydraulics" and groups["ema1_iq"] == "brake"
    for name in table.column_names:
        if name == "time":
            continue
        path = f"/signals/{groups[name]}/{name}"
        v = np.concatenate(values[path])
        ts = np.concatenate(times[path])
        order = np.argsort(ts)
        np.testing.assert_allclose(ts[order], t, atol=1e-9)
        np.testing.assert_array_equal(v[order], table.column(name).to_numpy())
