"""Rerun visualisation for the rig twin: static MuJoCo geometry and column-wise .rrd recordings.

* :func:`log_rig_geometry` – static geoms under ``rig/{body}/{geom}`` (see :mod:`viz.rig_geometry`).
* :func:`write_recording`  – a whole run (geometry, world-frame body poses, signals) to one ``.rrd``
  file on the ``sim_time`` timeline (see :mod:`viz.recording`).

This package must not import ``elisa_twin``; the dependency goes the other way.
"""

from .recording import write_recording
from .rig_geometry import log_rig_geometry

__all__ = ["write_recording", "log_rig_geometry"]
