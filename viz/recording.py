"""Write one simulated run to a rerun ``.rrd`` file, column-wise, with no viewer.

Entity layout of the file (rerun entity paths):

* ``/rig``                    static ``ViewCoordinates.RIGHT_HAND_Z_UP``
* ``/rig/{body}``             ``Transform3D`` (world-frame pose of the body) on the ``sim_time`` timeline,
                              one row per instant, sent with ``send_columns``. Bodies are flat children of
                              ``/rig`` (not nested like the MuJoCo tree) because the poses are world-frame.
                              A body that has geometry but no entry in ``body_poses`` gets a *static* pose
                              from forward kinematics at ``model.qpos0`` (right for fixed bodies).
* ``/rig/{body}/{geom}``      static geom pose relative to the body + shape (see :mod:`viz.rig_geometry`).
* ``/signals/{name}``         ``Scalars`` on ``sim_time`` (``send_columns``) + static ``SeriesLines`` whose
                              name is ``"{name} [{unit}]"`` (or just ``name`` without a unit).

``sim_time`` is a duration timeline (seconds, stored as int64 nanoseconds). The ``log_time``/``log_tick``
timelines are switched off so ``sim_time`` is the only timeline. A default blueprint (3D view of ``/rig``
beside a time-series view of ``/signals``) is stored in the file.

The file is written to ``<path>.rrd.part`` (``path.with_suffix(".rrd.part")``) and renamed to ``path`` only
once everything was flushed, so a failed run never leaves a half-written ``path`` behind.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from .rig_geometry import body_entity_names, entity_part, log_rig_geometry

__all__ = ["write_recording", "default_blueprint", "TIMELINE"]

TIMELINE = "sim_time"


def default_blueprint() -> rrb.Blueprint:
    """3D view of the rig beside a time-series view of all signals."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin="/rig", name="rig"),
            rrb.TimeSeriesView(origin="/signals", name="signals"),
            column_shares=[3, 2],
        ),
    )


def _times_ns(times) -> np.ndarray:
    t = np.asarray(times, dtype=np.float64)
    if t.ndim != 1:
        raise ValueError(f"times must be a 1-D array of seconds, got shape {t.shape}")
    if t.size == 0:
        raise ValueError("times is empty: nothing to record")
    if not np.all(np.isfinite(t)):
        bad = int(np.flatnonzero(~np.isfinite(t))[0])
        raise ValueError(f"times must be finite; times[{bad}] = {t[bad]!r}")
    if t.size > 1 and not np.all(np.diff(t) > 0):
        bad = int(np.flatnonzero(np.diff(t) <= 0)[0])
        raise ValueError(f"times must be strictly increasing; times[{bad + 1}]={t[bad + 1]!r} <= times[{bad}]={t[bad]!r}")
    # Round to the nearest ns ourselves: rerun's float path does (t * 1e9).astype(timedelta64[ns]), which truncates
    # (0.0003 s -> 299999 ns).
    ns = np.rint(t * 1e9).astype(np.int64)
    if ns.size > 1 and not np.all(np.diff(ns) > 0):
        bad = int(np.flatnonzero(np.diff(ns) <= 0)[0])
        raise ValueError(f"times[{bad}] and times[{bad + 1}] are closer than 1 ns, the resolution of '{TIMELINE}'")
    return ns


def _check_poses(body_poses: Mapping, n: int, model_bodies: list[str]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    known = set(model_bodies)
    out: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for name, value in body_poses.items():
        if name not in known:
            raise ValueError(f"body_poses[{name!r}]: no body of that name in the model (bodies: {sorted(known)})")
        try:
            pos, quat = value
        except (TypeError, ValueError):
            raise ValueError(f"body_poses[{name!r}] must be a (pos (N,3), quat_wxyz (N,4)) pair") from None
        pos = np.asarray(pos, dtype=np.float64)
        quat = np.asarray(quat, dtype=np.float64)
        if pos.shape != (n, 3):
            raise ValueError(f"body_poses[{name!r}] pos has shape {pos.shape}, expected ({n}, 3) to match times")
        if quat.shape != (n, 4):
            raise ValueError(f"body_poses[{name!r}] quat has shape {quat.shape}, expected ({n}, 4) to match times")
        out[name] = (pos, quat)
    return out


def _check_signals(signals: Mapping, n: int) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for name, value in signals.items():
        if not isinstance(name, str) or not name:
            raise ValueError(f"signal names must be non-empty strings, got {name!r}")
        v = np.asarray(value, dtype=np.float64)
        if v.shape != (n,):
            raise ValueError(f"signals[{name!r}] has shape {v.shape}, expected ({n},) to match times")
        out[name] = v
    return out


def _static_body_pose(model: mujoco.MjModel, body: int) -> tuple[np.ndarray, np.ndarray]:
    d = mujoco.MjData(model)
    mujoco.mj_kinematics(model, d)
    return d.xpos[body].copy(), d.xquat[body].copy()


def write_recording(
    path,
    model: mujoco.MjModel,
    times,
    body_poses: Mapping[str, tuple[np.ndarray, np.ndarray]],
    signals: Mapping[str, np.ndarray],
    units: Mapping[str, str] | None = None,
    recording_id: str = "run",
    application_id: str = "elisa_twin",
    chunk: int = 5000,
    pose_times=None,
) -> None:
    """Write rig geometry, body poses and signals of one run to the rerun file ``path``.

    Parameters
    ----------
    path: output ``.rrd`` file. Written as ``path.with_suffix(".rrd.part")`` then renamed.
    model: the compiled model the run used (for the static geometry).
    times: (N,) seconds, finite and strictly increasing.
    body_poses: body name -> (pos (N,3) world frame, quat (N,4) MuJoCo wxyz), e.g. ``d.xpos[b]``/``d.xquat[b]``.
    signals: name -> (N,) values. Non-finite values are allowed (they are data).
    units: optional name -> unit string, shown in the series name as ``"name [unit]"``.
    chunk: rows per ``send_columns`` call.
    pose_times: (M,) seconds of the body poses when they are sampled slower than the signals
        (default: ``times``, then poses are (N, ...)).

    Raises ValueError on inconsistent input, before anything is written.
    """
    path = Path(path)
    chunk = int(chunk)
    if chunk < 1:
        raise ValueError(f"chunk must be >= 1, got {chunk}")
    ns = _times_ns(times)
    n = ns.size
    bodies = body_entity_names(model)
    pose_ns = ns if pose_times is None else _times_ns(pose_times)
    poses = _check_poses(body_poses, pose_ns.size, bodies)
    sigs = _check_signals(signals, n)
    units = dict(units or {})

    part = path.with_suffix(".rrd.part")
    part.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream(application_id, recording_id=recording_id)
    if not rec.is_enabled():
        raise RuntimeError("rerun logging is disabled (RERUN=off?): cannot write a recording")
    rec.set_log_time_enabled(False)
    rec.set_log_tick_enabled(False)
    try:
        rec.save(part, default_blueprint=default_blueprint())

        geom_bodies = log_rig_geometry(rec, model, root="rig")
        for name in geom_bodies:
            if name not in poses:
                p, q = _static_body_pose(model, bodies.index(name))
                rec.log(
                    f"rig/{entity_part(name)}",
                    rr.Transform3D(translation=p, quaternion=q[[1, 2, 3, 0]]),
                    static=True,
                    strict=True,
                )
        for name, label in ((s, f"{s} [{units[s]}]" if units.get(s) else s) for s in sigs):
            rec.log(f"signals/{entity_part(name)}", rr.SeriesLines(names=[label]), static=True, strict=True)

        for stamps, series in ((pose_ns, "poses"), (ns, "signals")):
            td = stamps.astype("timedelta64[ns]")
            for s in range(0, stamps.size, chunk):
                e = min(s + chunk, stamps.size)
                tc = rr.TimeColumn(TIMELINE, duration=td[s:e])
                if series == "poses":
                    for name, (pos, quat) in poses.items():
                        rec.send_columns(
                            f"rig/{entity_part(name)}",
                            indexes=[tc],
                            columns=rr.Transform3D.columns(translation=pos[s:e],
                                                           quaternion=quat[s:e][:, [1, 2, 3, 0]]),
                            strict=True,
                        )
                else:
                    for name, v in sigs.items():
                        rec.send_columns(
                            f"signals/{entity_part(name)}",
                            indexes=[tc],
                            columns=rr.Scalars.columns(scalars=v[s:e]),
                            strict=True,
                        )
        rec.flush()
    except BaseException:
        rec.disconnect()
        part.unlink(missing_ok=True)
        raise
    rec.disconnect()
    os.replace(part, path)
