"""A run as a rerun recording: which signal goes in which group, the force arrows, camera frames,
live streaming, and rebuilding a recording from a run folder without re-simulating.

The rerun specifics (entity paths, blueprint, send_columns, snapshots) live in `viz`; this module
only knows the rig: its signals, its bodies and sites, its cameras.

    recording.rrd:  /rig/<body>/<geom>   geometry from the compiled model (static)
                    /rig/<body>          world pose per pose instant (sim_time)
                    /rig/arrows/hla_force, /rig/arrows/tire_force
                    /rig/camera/side     MuJoCo off-screen frames (with --camera-frames)
                    /signals/<group>/<name>  every signal, "name [unit]"
"""

from __future__ import annotations

import json
from pathlib import Path

import mujoco
import numpy as np

from elisa_twin.sim import signals as SIG
from elisa_twin.errors import UserError
from elisa_twin.model.mujoco_rig import MOVING_BODIES

ARROW_SCALE = 2.5e-5            # m/N: 40 kN draws as 1 m
ARROW_OFFSET = (0.0, -0.35, 0.0)  # beside the rod and strut (the forces act on the centre line)


def force_arrows(model, poses, pose_idx, signals) -> dict:
    """HLA force at the load cell (pushing down) and tire normal force at the contact (pushing up)."""
    from viz import force_arrow, site_positions
    rod_pos, rod_quat = poses["hla_rod"]
    axle_pos, _ = poses["axle"]
    lc = site_positions(model, "load_cell_site", rod_pos, rod_quat)
    contact = axle_pos - np.outer(signals["effective_radius"][pose_idx], [0.0, 0.0, 1.0])
    return {
        "hla_force": force_arrow(lc, signals["force_hla"][pose_idx], (0, 0, -1), ARROW_SCALE, anchor="tip",
                                 offset=ARROW_OFFSET),
        "tire_force": force_arrow(contact, signals["tire_force"][pose_idx], (0, 0, 1), ARROW_SCALE, anchor="tip",
                                  offset=ARROW_OFFSET),
    }


def pose_rows(times, pose_times) -> np.ndarray:
    """Row of each pose instant in the signal table."""
    idx = np.searchsorted(times, pose_times - 1e-12)
    return np.clip(idx, 0, len(times) - 1)


def camera_frames(model, signals, period: float = 0.1, camera: str = "side", size=(480, 320)):
    """Off-screen frames every `period` s, rendered from the recorded joint coordinates."""
    from viz.camera import CameraFrames
    from viz.rebuild import joint_columns_from_signals
    try:
        cam = CameraFrames(model, camera, width=size[0], height=size[1])
    except RuntimeError as exc:
        raise UserError(f"--camera-frames: {exc}") from None
    t = signals["time"]
    rows = pose_rows(t, np.arange(t[0], t[-1] + 1e-9, period))
    cols = joint_columns_from_signals(model, signals)
    d = mujoco.MjData(model)
    try:
        for i in rows:
            for name, values in cols.items():
                j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
                d.qpos[model.jnt_qposadr[j]] = values[i]
            mujoco.mj_kinematics(model, d)
            cam.capture(float(t[i]), d)
        return cam.images()
    finally:
        cam.close()


def write_run_recording(path: Path, model, signals, units, pose_times, poses, recording_id: str,
                        camera: bool = False) -> None:
    from viz import write_recording
    idx = pose_rows(signals["time"], pose_times)
    images = camera_frames(model, signals) if camera else None
    write_recording(path, model, signals["time"], poses, {k: v for k, v in signals.items() if k != "time"},
                    units=units, recording_id=recording_id, pose_times=pose_times,
                    arrows=force_arrows(model, poses, idx, signals), groups=SIG.groups(signals), views=SIG.VIEWS,
                    images=images)


def rebuild_recording(run_dir: Path, camera: bool = False) -> Path:
    """recording.rrd of a run folder rebuilt from signals.parquet and params.resolved.toml."""
    import pyarrow.parquet as pq

    from viz.rebuild import joint_columns_from_signals, poses_from_joint_signals

    from elisa_twin.model.mujoco_rig import build_model
    from elisa_twin.io.inputs import resolve_inputs
    run_dir = Path(run_dir)
    sig_path, params = run_dir / "signals.parquet", run_dir / "params.resolved.toml"
    for p in (sig_path, params):
        if not p.is_file():
            raise UserError("not a run folder (missing file)", file=str(p))
    inputs = resolve_inputs(params)
    model = build_model(inputs.rig)
    table = pq.read_table(sig_path)
    signals = {n: table.column(n).to_numpy() for n in table.column_names}
    units = {f.name: f.metadata[b"unit"].decode() for f in table.schema}
    sc = inputs.scenario
    stride = int(round((sc.recording_pose_period or sc.record_period) / sc.record_period))
    pick = np.arange(0, len(signals["time"]), stride)
    cols = {k: v[pick] for k, v in joint_columns_from_signals(model, signals).items()}
    poses = poses_from_joint_signals(model, cols, bodies=[b for b in MOVING_BODIES
                                                         if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, b) >= 0])
    summary = json.loads((run_dir / "summary.json").read_text()) if (run_dir / "summary.json").is_file() else {}
    rid = f"{sc.name}-{summary.get('params_sha256', inputs.sha256)[:12]}"
    out = run_dir / "recording.rrd"
    write_run_recording(out, model, signals, units, signals["time"][pick], poses, rid, camera=camera)
    return out


class LiveStream:
    """Streams a run to a rerun viewer block by block while it runs (columns, not rows)."""

    BLOCK_ROWS = 500

    def __init__(self, twin, connect: str | None, spawn: bool, recording_id: str):
        from viz.live import LiveRecording
        self.model = twin.model
        units = twin.signal_units
        try:
            self.rec = LiveRecording(twin.model, units, SIG.groups(units), views=SIG.VIEWS, body_names=list(twin.adapter.body_ids),
                                     connect=connect, spawn=spawn, recording_id=recording_id)
        except (ConnectionError, RuntimeError, OSError) as exc:
            raise UserError(f"cannot stream to the rerun viewer: {exc}",
                            file="--rerun-connect" if connect else "--rerun-spawn") from None

    def __call__(self, signals, pose_times, poses) -> None:
        idx = pose_rows(signals["time"], pose_times)
        arrows = force_arrows(self.model, poses, idx, signals) if len(pose_times) else None
        self.rec.log_block(signals["time"], {k: v for k, v in signals.items() if k != "time"},
                           pose_times if len(pose_times) else None, poses if len(pose_times) else None, arrows)

    def close(self) -> None:
        self.rec.close()
