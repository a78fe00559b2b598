"""Rerun visualisation for the rig twin: static MuJoCo geometry and column-wise .rrd recordings.

* :func:`log_rig_geometry`   – static geoms under ``rig/{body}/{geom}`` (see :mod:`viz.rig_geometry`).
* :func:`write_recording`    – a whole run (geometry, world-frame body poses, force arrows, camera frames,
  grouped signals) to one ``.rrd`` file on the ``sim_time`` timeline (see :mod:`viz.recording`).
* :func:`default_blueprint`  – the layout stored in the file, from the signals present (:mod:`viz.layout`).
* :func:`force_arrow`        – ``(origins, vectors)`` for ``write_recording(arrows=...)`` (:mod:`viz.forces`).
* :mod:`viz.live`            – :class:`~viz.live.LiveRecording`, streaming blocks to a viewer and/or a file.
* :mod:`viz.camera`          – :func:`~viz.camera.select_gl_backend`, :class:`~viz.camera.CameraFrames`.
* :mod:`viz.snapshot`        – :func:`~viz.snapshot.snapshot` (PNG of a recording at T, headless viewer).
* :mod:`viz.rebuild`         – :func:`~viz.rebuild.poses_from_joint_signals` (poses from ``q_<joint>`` columns).

``viz.live``, ``viz.camera``, ``viz.snapshot`` and ``viz.rebuild`` are imported on demand (not here), so
``import viz`` stays light. This package must not import ``elisa_twin``; the dependency goes the other way.
"""

from .forces import force_arrow, site_positions
from .layout import default_blueprint, signal_entity
from .recording import write_recording
from .rig_geometry import log_rig_geometry

__all__ = ["write_recording", "log_rig_geometry", "default_blueprint", "signal_entity", "force_arrow",
           "site_positions"]
