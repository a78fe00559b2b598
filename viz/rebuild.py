"""Rebuild body poses from recorded joint coordinates, so a recording can be remade without re-simulating.

The twin records one column ``q_<joint>`` per joint (``d.qpos`` of that joint at the record instants) into
``signals.parquet``. :func:`poses_from_joint_signals` puts them back into an ``MjData`` row by row and runs
``mujoco.mj_kinematics``: the poses are the ones MuJoCo computed during the run (bit for bit when the columns are
float64 copies of ``d.qpos``, as ``mj_step1`` runs the same kinematics on the same numbers).

Column naming (:func:`joint_column_names`): ``q_<joint>`` for hinge/slide joints; a ball joint has 4 columns
``q_<joint>_0..3`` (quaternion wxyz), a free joint 7 (``_0..2`` position, ``_3..6`` quaternion).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import mujoco
import numpy as np

from .rig_geometry import body_entity_names

__all__ = ["joint_column_names", "joint_qpos_columns", "joint_columns_from_signals", "poses_from_joint_signals"]

_JT = mujoco.mjtJoint
_WIDTH = {int(_JT.mjJNT_FREE): 7, int(_JT.mjJNT_BALL): 4, int(_JT.mjJNT_SLIDE): 1, int(_JT.mjJNT_HINGE): 1}


def _joint_name(model: mujoco.MjModel, j: int) -> str:
    return mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint{j}"


def _width(model: mujoco.MjModel, j: int) -> int:
    return _WIDTH[int(model.jnt_type[j])]


def joint_column_names(model: mujoco.MjModel, prefix: str = "q_") -> dict[str, list[str]]:
    """joint name -> the signal column names that hold its qpos (see the module docstring)."""
    out: dict[str, list[str]] = {}
    for j in range(model.njnt):
        name = _joint_name(model, j)
        w = _width(model, j)
        out[name] = [f"{prefix}{name}"] if w == 1 else [f"{prefix}{name}_{k}" for k in range(w)]
    return out


def joint_qpos_columns(model: mujoco.MjModel, qpos, prefix: str = "q_") -> dict[str, np.ndarray]:
    """Signal columns ``q_<joint>`` from a (N, nq) array of qpos rows (or one (nq,) row): for recording."""
    q = np.asarray(qpos, dtype=np.float64)
    one = q.ndim == 1
    q = np.atleast_2d(q)
    if q.shape[1] != model.nq:
        raise ValueError(f"qpos has {q.shape[1]} columns, the model has nq={model.nq}")
    out: dict[str, np.ndarray] = {}
    names = joint_column_names(model, prefix)
    for j in range(model.njnt):
        adr = int(model.jnt_qposadr[j])
        for k, col in enumerate(names[_joint_name(model, j)]):
            out[col] = q[0, adr + k] if one else q[:, adr + k].copy()
    return out


def joint_columns_from_signals(model: mujoco.MjModel, signals: Mapping[str, np.ndarray],
                               prefix: str = "q_") -> dict[str, np.ndarray]:
    """joint name -> (N,) or (N,k) array, from signal columns named as :func:`joint_column_names` says.

    Joints with no column are left out (:func:`poses_from_joint_signals` decides what that means).
    """
    out: dict[str, np.ndarray] = {}
    for joint, cols in joint_column_names(model, prefix).items():
        if all(c in signals for c in cols):
            arrs = [np.asarray(signals[c], dtype=np.float64) for c in cols]
            out[joint] = arrs[0] if len(arrs) == 1 else np.stack(arrs, axis=1)
    return out


def poses_from_joint_signals(
    model: mujoco.MjModel,
    joint_columns: Mapping[str, np.ndarray],
    bodies: Iterable[str] | None = None,
    *,
    missing: str = "error",
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """World-frame body poses from joint coordinates, with ``mujoco.mj_kinematics``.

    joint_columns: joint name -> (N,) values (hinge/slide) or (N,4) ball / (N,7) free qpos rows.
    bodies: which bodies to return (default: every body but the world body), by name.
    missing: ``"error"`` (default) raises ValueError naming the joints without a column; ``"qpos0"`` holds them
        at ``model.qpos0``.
    Returns body name -> (pos (N,3), quat (N,4) wxyz), the format of :func:`viz.write_recording` ``body_poses``.
    """
    if missing not in ("error", "qpos0"):
        raise ValueError(f"missing must be 'error' or 'qpos0', got {missing!r}")
    names = body_entity_names(model)
    if bodies is None:
        wanted = list(range(1, model.nbody))
    else:
        wanted = []
        for b in bodies:
            if b not in names:
                raise ValueError(f"no body named {b!r} in the model")
            wanted.append(names.index(b))

    joint_ids = {_joint_name(model, j): j for j in range(model.njnt)}
    n = None
    cols: list[tuple[int, int, np.ndarray]] = []
    for name, values in joint_columns.items():
        if name not in joint_ids:
            raise ValueError(f"joint_columns[{name!r}]: no joint of that name in the model "
                             f"(joints: {sorted(joint_ids)})")
        j = joint_ids[name]
        w = _width(model, j)
        v = np.asarray(values, dtype=np.float64)
        if w == 1 and v.ndim == 1:
            v = v[:, None]
        if v.ndim != 2 or v.shape[1] != w:
            raise ValueError(f"joint_columns[{name!r}] has shape {np.shape(values)}, expected (N,)"
                             + ("" if w == 1 else f" x {w}"))
        if n is None:
            n = v.shape[0]
        elif v.shape[0] != n:
            raise ValueError(f"joint_columns[{name!r}] has {v.shape[0]} rows, the others {n}")
        cols.append((int(model.jnt_qposadr[j]), w, v))
    absent = sorted(set(joint_ids) - set(joint_columns))
    if absent and missing == "error":
        raise ValueError(f"no recorded coordinates for joint(s) {', '.join(absent)} (expected columns "
                         f"{', '.join(c for a in absent for c in joint_column_names(model)[a])})")
    if n is None:
        raise ValueError("joint_columns is empty: no rows to compute poses for")

    d = mujoco.MjData(model)
    d.qpos[:] = model.qpos0
    qpos = np.tile(model.qpos0, (n, 1))
    for adr, w, v in cols:
        qpos[:, adr:adr + w] = v
    pos = np.empty((len(wanted), n, 3))
    quat = np.empty((len(wanted), n, 4))
    idx = np.asarray(wanted, dtype=np.int64)
    for i in range(n):
        d.qpos[:] = qpos[i]
        mujoco.mj_kinematics(model, d)
        pos[:, i] = d.xpos[idx]
        quat[:, i] = d.xquat[idx]
    return {names[b]: (pos[k], quat[k]) for k, b in enumerate(wanted)}
