"""Stream a run to rerun while it simulates: buffered blocks of rows, sent as columns.

    live = LiveRecording(model, SIGNALS, groups, MOVING_BODIES, connect="rerun+http://127.0.0.1:9876/proxy")
    ...  # every ~0.1 s of simulated time:
    live.log_block(t_block, {name: values}, pose_t_block, {body: (pos, quat)}, arrows={...})
    live.close()

Sinks (any combination of ``path`` with one of ``connect``/``spawn``):

* ``connect=ADDR``: a running viewer or ``rerun --serve-grpc`` server; ADDR is a port, ``HOST:PORT`` or a URL
  ``rerun+http://HOST:PORT/proxy`` (the 0.41 form). The address is checked with a TCP connect first, so an
  unreachable viewer fails at once with ``ConnectionError`` (rerun's own gRPC sink would only retry in the
  background and drop the data).
* ``spawn=True``: start a viewer (``rerun_cli/rerun`` of rerun-sdk, detached, GUI) on ``spawn_port`` and stream to
  it; if one already listens there it is reused.
* ``path=FILE.rrd``: also write the stream to a file (``FILE.rrd.part``, renamed on :meth:`close`; removed by
  ``close(discard=True)`` or when the ``with`` block raises).

The default blueprint (:func:`viz.layout.default_blueprint` from the names in ``units``) goes to every sink.
Entity paths are those of :func:`viz.write_recording` (see :mod:`viz.layout`). Static geometry, the static pose of
bodies not in ``body_names`` and the series names are logged at construction (series and arrow styles on first
use).
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Iterable, Mapping
from pathlib import Path

import mujoco
import numpy as np
import rerun as rr

from .layout import check_groups, default_blueprint, signal_entity
from .recording import (
    _check_arrows,
    _check_images,
    _check_poses,
    _check_signals,
    _times_ns,
    log_arrow_style,
    log_signal_style,
    log_static_poses,
    send_arrows,
    send_images,
    send_poses,
    send_signals,
)
from .rig_geometry import body_entity_names, log_rig_geometry
from .viewer import DEFAULT_PORT, grpc_url, host_port, port_open, viewer_binary, wait_for_port

__all__ = ["LiveRecording"]


class LiveRecording:
    """A rerun recording fed block by block during a run (see the module docstring)."""

    def __init__(
        self,
        model: mujoco.MjModel,
        units: Mapping[str, str],
        groups: Mapping[str, str] | None = None,
        body_names: Iterable[str] = (),
        *,
        path=None,
        connect: str | int | None = None,
        spawn: bool = False,
        recording_id: str | None = None,
        application_id: str = "elisa_twin",
        cameras: Iterable[str] = (),
        spawn_port: int = DEFAULT_PORT,
        connect_timeout_s: float = 2.0,
        image_format: str = "jpeg",
        jpeg_quality: int = 85,
        arrow_radius: float = 0.04,
        views=(),
    ):
        if connect is not None and spawn:
            raise ValueError("give either connect=ADDR or spawn=True, not both")
        if path is None and connect is None and not spawn:
            raise ValueError("LiveRecording needs a sink: path=FILE.rrd, connect=ADDR and/or spawn=True")
        self.model = model
        self.units = dict(units or {})
        self.groups = check_groups(groups)
        names = body_entity_names(model)
        self.body_names = list(body_names)
        for b in self.body_names:
            if b not in names:
                raise ValueError(f"body_names: no body {b!r} in the model (bodies: {sorted(names)})")
        self.cameras = list(cameras)
        self.image_format, self.jpeg_quality, self.arrow_radius = image_format, int(jpeg_quality), float(arrow_radius)
        self.recording_id = recording_id or f"live-{uuid.uuid4().hex[:12]}"
        signal_names = [n for n in self.units if n != "time"]
        for n in signal_names:
            signal_entity(n, self.groups)
        self.views = tuple(views)
        self.blueprint = default_blueprint(signal_names, self.groups, cameras=self.cameras, views=self.views)

        self.url: str | None = None
        sinks: list = []
        if spawn or connect is not None:
            sinks.append(self._viewer_sink(spawn, connect, int(spawn_port), connect_timeout_s))
        self.path = Path(path) if path is not None else None
        self._part = None
        if self.path is not None:
            self._part = self.path.with_suffix(".rrd.part")
            self._part.parent.mkdir(parents=True, exist_ok=True)
            sinks.append(rr.FileSink(self._part))

        self._rec = rr.RecordingStream(application_id, recording_id=self.recording_id)
        if not self._rec.is_enabled():
            raise RuntimeError("rerun logging is disabled (RERUN=off?): cannot stream a recording")
        self._rec.set_log_time_enabled(False)
        self._rec.set_log_tick_enabled(False)
        self._closed = False
        try:
            self._rec.set_sinks(*sinks, default_blueprint=self.blueprint)
            geom_bodies = log_rig_geometry(self._rec, model, root="rig")
            log_static_poses(self._rec, model, geom_bodies, set(self.body_names))
            self._styled: set[str] = set()
            self._paths: dict[str, str] = {}
            self._arrows_styled: dict[str, int] = {}
            self._last: dict[str, int] = {}
            self.rows = 0
        except BaseException:
            self.close(discard=True)
            raise

    def _viewer_sink(self, spawn: bool, connect, spawn_port: int, connect_timeout_s: float) -> "rr.GrpcSink":
        """The sink to a viewer: one spawned on spawn_port (unless one listens there already), or the one at
        `connect`, which must listen."""
        if spawn:
            self.url = grpc_url(spawn_port)
            if not port_open("127.0.0.1", spawn_port, 0.3):
                rr.spawn(port=spawn_port, connect=False, hide_welcome_screen=True, executable_path=viewer_binary())
                if not wait_for_port("127.0.0.1", spawn_port, 20.0):
                    raise ConnectionError(f"the spawned rerun viewer does not listen on 127.0.0.1:{spawn_port}")
            return rr.GrpcSink(self.url)
        self.url = grpc_url(connect)
        host, port = host_port(self.url)
        if not port_open(host, port, connect_timeout_s):
            raise ConnectionError(f"no rerun viewer or server at {self.url} (nothing listens on {host}:{port}); "
                                  f"start one with `rerun` or `rerun --serve-grpc`, or use spawn")
        return rr.GrpcSink(self.url)

    # --------------------------------------------------------------------------------------------
    def _after_last(self, key: str, ns: np.ndarray, what: str) -> None:
        if ns.size and key in self._last and ns[0] <= self._last[key]:
            raise ValueError(f"{what} must continue after the previous block: {ns[0] * 1e-9!r} s <= "
                             f"{self._last[key] * 1e-9!r} s")

    def log_block(self, times, signals: Mapping[str, np.ndarray], pose_times=None,
                  poses: Mapping[str, tuple[np.ndarray, np.ndarray]] | None = None,
                  arrows: Mapping[str, tuple[np.ndarray, np.ndarray]] | None = None,
                  images=None) -> None:
        """Send one block: signals (N rows at ``times``), poses and arrows (M rows at ``pose_times``), images.

        Every part may be empty (``pose_times=None`` when the block holds no pose instant). Times must go on from
        the previous block. Everything is checked before anything is sent (ValueError).
        ``images``: ``(times, frames)`` of the first of ``cameras`` (or ``"side"``), or camera -> (times, frames).
        """
        if self._closed:
            raise RuntimeError("LiveRecording is closed")
        ns = _times_ns(times, allow_empty=True)
        sigs = _check_signals(signals, ns.size)
        pose_ns = _times_ns([] if pose_times is None else pose_times, what="pose_times", allow_empty=True)
        pz = _check_poses(poses or {}, pose_ns.size, body_entity_names(self.model))
        arrs = _check_arrows(arrows, pose_ns.size)
        imgs = _check_images(images, self.cameras[0] if self.cameras else "side", self.image_format)
        for name in sigs:
            if name not in self._paths:
                self._paths[name] = signal_entity(name, self.groups)
        self._after_last("signals", ns, "times")
        self._after_last("poses", pose_ns, "pose_times")
        for cam, (ins, _) in imgs.items():
            self._after_last(f"camera:{cam}", ins, f"image times of {cam!r}")

        rec = self._rec
        for name in sigs:
            if name not in self._styled:
                log_signal_style(rec, name, self.units, self.groups, self.views)
                self._styled.add(name)
        for name in arrs:
            if name not in self._arrows_styled:
                self._arrows_styled[name] = len(self._arrows_styled)
                log_arrow_style(rec, name, self._arrows_styled[name], self.arrow_radius)
        chunk = max(ns.size, pose_ns.size, 1)
        if pose_ns.size:
            send_poses(rec, pose_ns, pz, chunk)
            send_arrows(rec, pose_ns, arrs, chunk)
            self._last["poses"] = int(pose_ns[-1])
        for cam, (ins, frames) in imgs.items():
            send_images(rec, cam, ins, frames, self.image_format, self.jpeg_quality)
            self._last[f"camera:{cam}"] = int(ins[-1])
        if ns.size:
            send_signals(rec, ns, sigs, self.groups, chunk, self._paths)
            self._last["signals"] = int(ns[-1])
            self.rows += int(ns.size)

    def flush(self, timeout_s: float = 10.0) -> None:
        self._rec.flush(timeout_sec=timeout_s)

    def close(self, discard: bool = False, timeout_s: float = 10.0) -> None:
        """Flush and disconnect; rename the ``.rrd.part`` file to ``path`` (or delete it if ``discard``).

        Idempotent. Raises RuntimeError (after cleaning up) if the stream could not be delivered.
        """
        if getattr(self, "_closed", True):
            return
        self._closed = True
        err = None
        try:
            self._rec.flush(timeout_sec=timeout_s)
        except Exception as e:  # noqa: BLE001 - reported below, after the cleanup
            err = e
        self._rec.disconnect()
        if self._part is not None:
            if discard:
                self._part.unlink(missing_ok=True)
            elif self._part.exists():
                os.replace(self._part, self.path)
        if err is not None and not discard:
            raise RuntimeError(f"rerun: could not deliver the live stream ({self.url or self.path}): {err}") from err

    def __enter__(self) -> LiveRecording:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close(discard=exc_type is not None)
