"""Write one simulated run to a rerun ``.rrd`` file, column-wise, with no viewer.

Entity layout of the file (rerun entity paths, see also :mod:`viz.layout`):

* ``/rig``                    static ``ViewCoordinates.RIGHT_HAND_Z_UP``
* ``/rig/{body}``             ``Transform3D`` (world-frame pose of the body) on the ``sim_time`` timeline,
                              one row per instant, sent with ``send_columns``. Bodies are flat children of
                              ``/rig`` (not nested like the MuJoCo tree) because the poses are world-frame.
                              A body that has geometry but no entry in ``body_poses`` gets a *static* pose
                              from forward kinematics at ``model.qpos0`` (right for fixed bodies).
* ``/rig/{body}/{geom}``      static geom pose relative to the body + shape (see :mod:`viz.rig_geometry`).
* ``/rig/arrows/{name}``      ``Arrows3D``: one arrow per pose instant (origins, vectors in world frame, metres),
                              colour/radius/label static. See :func:`viz.forces.force_arrow`.
* ``/rig/camera/{camera}``    camera frames (``EncodedImage`` JPEG by default) on ``sim_time``.
* ``/signals/{group}/{name}`` ``Scalars`` on ``sim_time`` (``send_columns``) + static ``SeriesLines`` whose
                              name is ``"{name} [{unit}]"`` (or just ``name`` without a unit).
                              Without a group: ``/signals/{name}``.

``sim_time`` is a duration timeline (seconds, stored as int64 nanoseconds). The ``log_time``/``log_tick``
timelines are switched off so ``sim_time`` is the only timeline. A default blueprint
(:func:`viz.layout.default_blueprint`, built from the signals present) is stored in the file.

The file is written to ``<path>.rrd.part`` (``path.with_suffix(".rrd.part")``) and renamed to ``path`` only
once everything was flushed, so a failed run never leaves a half-written ``path`` behind.
"""

from __future__ import annotations

import io
import os
from collections.abc import Mapping
from pathlib import Path

import mujoco
import numpy as np
import rerun as rr

from .layout import (
    TIMELINE,
    arrow_entity,
    camera_entity,
    check_groups,
    default_blueprint,
    series_color,
    signal_entity,
)
from .rig_geometry import body_entity_names, entity_part, log_rig_geometry

__all__ = ["write_recording", "default_blueprint", "TIMELINE", "ARROW_COLORS"]

#: colours of the force arrows the twin records (others get a palette colour)
ARROW_COLORS: dict[str, tuple[int, int, int]] = {
    "hla_force": (230, 60, 40),
    "tire_force": (40, 200, 90),
}
_ARROW_FALLBACK = ((240, 200, 40), (60, 160, 240), (200, 80, 220), (250, 140, 30))
IMAGE_FORMATS = ("jpeg", "png", "raw")


# ------------------------------------------------------------------------------------------------
# input checks
def _times_ns(times, what: str = "times", allow_empty: bool = False) -> np.ndarray:
    t = np.asarray(times, dtype=np.float64)
    if t.ndim != 1:
        raise ValueError(f"{what} must be a 1-D array of seconds, got shape {t.shape}")
    if t.size == 0:
        if allow_empty:
            return np.zeros(0, dtype=np.int64)
        raise ValueError(f"{what} is empty: nothing to record")
    if not np.all(np.isfinite(t)):
        bad = int(np.flatnonzero(~np.isfinite(t))[0])
        raise ValueError(f"{what} must be finite; {what}[{bad}] = {t[bad]!r}")
    if t.size > 1 and not np.all(np.diff(t) > 0):
        bad = int(np.flatnonzero(np.diff(t) <= 0)[0])
        raise ValueError(f"{what} must be strictly increasing; {what}[{bad + 1}]={t[bad + 1]!r} <= "
                         f"{what}[{bad}]={t[bad]!r}")
    # Round to the nearest ns ourselves: rerun's float path does (t * 1e9).astype(timedelta64[ns]), which truncates
    # (0.0003 s -> 299999 ns).
    ns = np.rint(t * 1e9).astype(np.int64)
    if ns.size > 1 and not np.all(np.diff(ns) > 0):
        bad = int(np.flatnonzero(np.diff(ns) <= 0)[0])
        raise ValueError(f"{what}[{bad}] and {what}[{bad + 1}] are closer than 1 ns, the resolution of '{TIMELINE}'")
    return ns


def _check_poses(body_poses: Mapping, n: int, model_bodies: list[str]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    known = set(model_bodies)
    out: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for name, value in (body_poses or {}).items():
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
    for name, value in (signals or {}).items():
        if not isinstance(name, str) or not name:
            raise ValueError(f"signal names must be non-empty strings, got {name!r}")
        v = np.asarray(value, dtype=np.float64)
        if v.shape != (n,):
            raise ValueError(f"signals[{name!r}] has shape {v.shape}, expected ({n},) to match times")
        out[name] = v
    return out


def _check_arrows(arrows: Mapping | None, m: int) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    out: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for name, value in (arrows or {}).items():
        if not isinstance(name, str) or not name:
            raise ValueError(f"arrow names must be non-empty strings, got {name!r}")
        try:
            origins, vectors = value
        except (TypeError, ValueError):
            raise ValueError(f"arrows[{name!r}] must be an (origins (M,3), vectors (M,3)) pair") from None
        origins = np.asarray(origins, dtype=np.float64)
        vectors = np.asarray(vectors, dtype=np.float64)
        for what, a in (("origins", origins), ("vectors", vectors)):
            if a.shape != (m, 3):
                raise ValueError(f"arrows[{name!r}] {what} has shape {a.shape}, expected ({m}, 3) to match the "
                                 f"pose times")
        out[name] = (origins, vectors)
    return out


def _check_frames(frames, k: int, what: str) -> np.ndarray:
    f = np.asarray(frames)
    if f.dtype != np.uint8:
        raise ValueError(f"{what} frames must be uint8, got {f.dtype}")
    if f.ndim != 4 or f.shape[0] != k or f.shape[3] not in (3, 4) or f.shape[1] < 1 or f.shape[2] < 1:
        raise ValueError(f"{what} frames have shape {f.shape}, expected ({k}, H, W, 3) to match its times")
    return f


def _check_images(images, camera: str, image_format: str) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """``(times, frames)`` for ``camera``, or a mapping camera -> (times, frames)."""
    if image_format not in IMAGE_FORMATS:
        raise ValueError(f"image_format must be one of {IMAGE_FORMATS}, got {image_format!r}")
    if images is None:
        return {}
    items = images.items() if isinstance(images, Mapping) else [(camera, images)]
    out: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for cam, value in items:
        if not isinstance(cam, str) or not cam:
            raise ValueError(f"camera names must be non-empty strings, got {cam!r}")
        try:
            t, frames = value
        except (TypeError, ValueError):
            raise ValueError(f"images for camera {cam!r} must be a (times (K,), frames uint8 (K,H,W,3)) pair") from None
        ns = _times_ns(t, what=f"image times of {cam!r}", allow_empty=True)
        if ns.size == 0 and np.size(frames) == 0:
            continue                                  # a camera with no frames is left out
        out[cam] = (ns, _check_frames(frames, ns.size, f"camera {cam!r}"))
    return out


def _static_body_pose(model: mujoco.MjModel, body: int) -> tuple[np.ndarray, np.ndarray]:
    d = mujoco.MjData(model)
    mujoco.mj_kinematics(model, d)
    return d.xpos[body].copy(), d.xquat[body].copy()


# ------------------------------------------------------------------------------------------------
# logging helpers, shared with viz.live
def series_label(name: str, units: Mapping[str, str]) -> str:
    unit = units.get(name)
    return f"{name} [{unit}]" if unit else name


def log_signal_style(rec: rr.RecordingStream, name: str, units: Mapping[str, str], groups: Mapping[str, str],
                     views=()) -> None:
    rec.log(signal_entity(name, groups),
            rr.SeriesLines(names=[series_label(name, units)], colors=[series_color(name, views)]),
            static=True, strict=True)


def arrow_color(name: str, index: int = 0) -> tuple[int, int, int]:
    return ARROW_COLORS.get(name, _ARROW_FALLBACK[index % len(_ARROW_FALLBACK)])


def log_arrow_style(rec: rr.RecordingStream, name: str, index: int = 0, radius: float = 0.04) -> None:
    rec.log(arrow_entity(name),
            rr.Arrows3D.from_fields(colors=[arrow_color(name, index)], radii=[radius], labels=[name],
                                    show_labels=True),
            static=True, strict=True)


def log_static_poses(rec: rr.RecordingStream, model: mujoco.MjModel, geom_bodies, posed) -> None:
    """Static poses (forward kinematics at qpos0) for the bodies with geometry and no recorded pose."""
    bodies = body_entity_names(model)
    for name in geom_bodies:
        if name not in posed:
            p, q = _static_body_pose(model, bodies.index(name))
            rec.log(f"rig/{entity_part(name)}", rr.Transform3D(translation=p, quaternion=q[[1, 2, 3, 0]]),
                    static=True, strict=True)


def _td(ns: np.ndarray) -> np.ndarray:
    return ns.astype("timedelta64[ns]")


def send_signals(rec, ns: np.ndarray, sigs: Mapping[str, np.ndarray], groups, chunk: int,
                 paths: Mapping[str, str] | None = None) -> None:
    """``paths``: optional name -> entity path cache (else computed from ``groups``)."""
    td = _td(ns)
    ents = {name: (paths[name] if paths and name in paths else signal_entity(name, groups)) for name in sigs}
    for s in range(0, ns.size, chunk):
        e = min(s + chunk, ns.size)
        tc = rr.TimeColumn(TIMELINE, duration=td[s:e])
        for name, v in sigs.items():
            rec.send_columns(ents[name], indexes=[tc], columns=rr.Scalars.columns(scalars=v[s:e]), strict=True)


def send_poses(rec, ns: np.ndarray, poses: Mapping[str, tuple[np.ndarray, np.ndarray]], chunk: int) -> None:
    td = _td(ns)
    for s in range(0, ns.size, chunk):
        e = min(s + chunk, ns.size)
        tc = rr.TimeColumn(TIMELINE, duration=td[s:e])
        for name, (pos, quat) in poses.items():
            rec.send_columns(f"rig/{entity_part(name)}", indexes=[tc],
                             columns=rr.Transform3D.columns(translation=pos[s:e], quaternion=quat[s:e][:, [1, 2, 3, 0]]),
                             strict=True)


def send_arrows(rec, ns: np.ndarray, arrows: Mapping[str, tuple[np.ndarray, np.ndarray]], chunk: int) -> None:
    td = _td(ns)
    for s in range(0, ns.size, chunk):
        e = min(s + chunk, ns.size)
        tc = rr.TimeColumn(TIMELINE, duration=td[s:e])
        for name, (origins, vectors) in arrows.items():
            # Arrows3D.columns partitions into unit-length batches by default: one arrow per row.
            rec.send_columns(arrow_entity(name), indexes=[tc],
                             columns=rr.Arrows3D.columns(origins=origins[s:e], vectors=vectors[s:e]), strict=True)


def encode_frames(frames: np.ndarray, image_format: str = "jpeg", jpeg_quality: int = 85) -> list[bytes]:
    """JPEG/PNG bytes for each uint8 (H,W,3|4) frame (Pillow, a dependency of rerun-sdk)."""
    from PIL import Image

    out = []
    for f in frames:
        buf = io.BytesIO()
        if image_format == "jpeg":
            Image.fromarray(np.ascontiguousarray(f[..., :3])).save(buf, format="JPEG", quality=int(jpeg_quality))
        else:
            Image.fromarray(np.ascontiguousarray(f)).save(buf, format="PNG", compress_level=6)
        out.append(buf.getvalue())
    return out


def send_images(rec, camera: str, ns: np.ndarray, frames: np.ndarray, image_format: str = "jpeg",
                jpeg_quality: int = 85, chunk: int = 50) -> None:
    td = _td(ns)
    for s in range(0, ns.size, chunk):
        e = min(s + chunk, ns.size)
        tc = rr.TimeColumn(TIMELINE, duration=td[s:e])
        block = frames[s:e]
        if image_format == "raw":
            k, h, w, c = block.shape
            fmt = rr.components.ImageFormat(width=w, height=h, color_model="RGB" if c == 3 else "RGBA",
                                            channel_datatype="U8")
            cols = rr.Image.columns(buffer=[f.tobytes() for f in block], format=[fmt] * k)
        else:
            media = "image/jpeg" if image_format == "jpeg" else "image/png"
            blobs = encode_frames(block, image_format, jpeg_quality)
            cols = rr.EncodedImage.columns(blob=blobs, media_type=[media] * len(blobs))
        rec.send_columns(camera_entity(camera), indexes=[tc], columns=cols, strict=True)


# ------------------------------------------------------------------------------------------------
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
    *,
    arrows: Mapping[str, tuple[np.ndarray, np.ndarray]] | None = None,
    groups: Mapping[str, str] | None = None,
    images=None,
    camera: str = "side",
    image_format: str = "jpeg",
    jpeg_quality: int = 85,
    arrow_radius: float = 0.04,
    views=(),
) -> None:
    """Write rig geometry, body poses, force arrows, camera frames and signals of one run to ``path``.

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
    arrows: name -> (origins (M,3), vectors (M,3)) in world frame and metres, on the pose times; logged at
        ``rig/arrows/{name}``, one arrow per pose instant. See :func:`viz.forces.force_arrow`.
    groups: signal name -> group path ("hla", "aircraft/brake", ...): the signal goes to ``signals/{group}/{name}``.
        Signals without a group stay at ``signals/{name}``.
    images: ``(times (K,), frames uint8 (K,H,W,3))`` of ``camera``, or a mapping camera -> such a pair; logged at
        ``rig/camera/{camera}`` (see :class:`viz.camera.CameraFrames`).
    image_format: ``"jpeg"`` (default, small), ``"png"`` (lossless) or ``"raw"`` (``rr.Image``, large).
    views: the overview stack of the stored blueprint, ((view name, signal names), ...) (:func:`default_blueprint`).

    Raises ValueError on inconsistent input, before anything is written.
    """
    path = Path(path)
    chunk = int(chunk)
    if chunk < 1:
        raise ValueError(f"chunk must be >= 1, got {chunk}")
    ns = _times_ns(times)
    n = ns.size
    bodies = body_entity_names(model)
    pose_ns = ns if pose_times is None else _times_ns(pose_times, what="pose_times")
    poses = _check_poses(body_poses, pose_ns.size, bodies)
    sigs = _check_signals(signals, n)
    arrs = _check_arrows(arrows, pose_ns.size)
    imgs = _check_images(images, camera, image_format)
    groups = check_groups(groups)
    units = dict(units or {})
    for name in sigs:
        signal_entity(name, groups)                   # raises on a bad group before anything is written

    part = path.with_suffix(".rrd.part")
    part.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream(application_id, recording_id=recording_id)
    if not rec.is_enabled():
        raise RuntimeError("rerun logging is disabled (RERUN=off?): cannot write a recording")
    rec.set_log_time_enabled(False)
    rec.set_log_tick_enabled(False)
    try:
        rec.save(part, default_blueprint=default_blueprint(list(sigs), groups, cameras=list(imgs), views=views))

        geom_bodies = log_rig_geometry(rec, model, root="rig")
        log_static_poses(rec, model, geom_bodies, poses)
        for name in sigs:
            log_signal_style(rec, name, units, groups, views)
        for i, name in enumerate(arrs):
            log_arrow_style(rec, name, i, arrow_radius)

        send_poses(rec, pose_ns, poses, chunk)
        send_arrows(rec, pose_ns, arrs, chunk)
        for cam, (ins, frames) in imgs.items():
            send_images(rec, cam, ins, frames, image_format, jpeg_quality)
        send_signals(rec, ns, sigs, groups, chunk)
        rec.flush()
    except BaseException:
        rec.disconnect()
        part.unlink(missing_ok=True)
        raise
    rec.disconnect()
    os.replace(part, path)
