"""Force arrows for the 3-D view: ``(origins, vectors)`` pairs for :func:`viz.write_recording` ``arrows=``.

Example (what the twin records)::

    rod = site_positions(model, "load_cell_site", *poses["hla_rod"])            # (M,3) world
    arrows = {
        "hla_force": force_arrow(rod, f_hla_at_pose_times, (0, 0, -1), 5e-5),     # pushes the rod down
        "tire_force": force_arrow(contact, f_n_at_pose_times, (0, 0, 1), 5e-5),   # pushes the tire up
    }

``metres_per_newton`` = 5e-5 draws 20 kN as a 1 m arrow.
"""

from __future__ import annotations

import mujoco
import numpy as np

__all__ = ["force_arrow", "site_positions", "body_points"]


def force_arrow(points, force, direction, metres_per_newton: float, *, anchor: str = "tail",
                offset=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """One arrow per instant: vector ``force[i] * metres_per_newton * unit(direction)`` at ``points[i]``.

    points: (M,3) world positions [m]; force: (M,) signed force [N] (a negative force flips the arrow);
    direction: (3,) or (M,3), normalised here (must be non-zero); metres_per_newton: drawing scale [m/N].
    anchor: ``"tail"`` (default: the arrow starts at the point) or ``"tip"`` (it ends there, "pushing" on it).
    offset: (3,) metres added to every origin, e.g. to draw an arrow beside the part it acts on rather than
        inside it (the rig's forces act on its centre line, hidden in the rod and the strut).
    Returns ``(origins (M,3), vectors (M,3))`` as float64 arrays.
    """
    p = np.array(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must have shape (M, 3), got {p.shape}")
    m = p.shape[0]
    f = np.asarray(force, dtype=np.float64)
    if f.shape != (m,):
        raise ValueError(f"force has shape {f.shape}, expected ({m},) to match points")
    d = np.asarray(direction, dtype=np.float64)
    if d.shape not in ((3,), (m, 3)):
        raise ValueError(f"direction must have shape (3,) or ({m}, 3), got {d.shape}")
    norm = np.linalg.norm(d, axis=-1, keepdims=True)
    if not np.all(np.isfinite(norm)) or np.any(norm == 0):
        raise ValueError("direction must be finite and non-zero")
    scale = float(metres_per_newton)
    if not np.isfinite(scale):
        raise ValueError(f"metres_per_newton must be finite, got {metres_per_newton!r}")
    if anchor not in ("tail", "tip"):
        raise ValueError(f"anchor must be 'tail' or 'tip', got {anchor!r}")
    off = np.asarray(offset, dtype=np.float64)
    if off.shape != (3,) or not np.all(np.isfinite(off)):
        raise ValueError(f"offset must be 3 finite numbers, got {offset!r}")
    unit = d / norm
    vectors = (f * scale)[:, None] * np.broadcast_to(unit, (m, 3))
    origins = p + off
    if anchor == "tip":
        origins = origins - vectors
    return origins, vectors


def body_points(pos, quat, local) -> np.ndarray:
    """World positions of a point fixed in a body: ``pos + R(quat) @ local`` for each pose.

    pos: (M,3); quat: (M,4) MuJoCo wxyz; local: (3,) in the body frame.
    """
    pos = np.asarray(pos, dtype=np.float64)
    quat = np.asarray(quat, dtype=np.float64)
    local = np.asarray(local, dtype=np.float64)
    if pos.ndim != 2 or pos.shape[1] != 3 or quat.shape != (pos.shape[0], 4) or local.shape != (3,):
        raise ValueError(f"expected pos (M,3), quat (M,4), local (3,); got {pos.shape}, {quat.shape}, {local.shape}")
    out = np.empty_like(pos)
    tmp = np.empty(3)
    for i in range(pos.shape[0]):
        mujoco.mju_rotVecQuat(tmp, local, quat[i])
        out[i] = pos[i] + tmp
    return out


def site_positions(model: mujoco.MjModel, site: str, pos, quat) -> np.ndarray:
    """World positions of the MuJoCo site ``site`` from recorded poses (pos, quat wxyz) of the body it is on."""
    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
    if sid < 0:
        raise ValueError(f"no site named {site!r} in the model")
    return body_points(pos, quat, model.site_pos[sid])
