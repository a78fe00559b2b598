"""Static rig geometry for rerun, taken from a compiled MuJoCo model.

What is logged, and where (all ``static=True``):

* ``{root}``                      – ``rr.ViewCoordinates.RIGHT_HAND_Z_UP`` (MuJoCo is Z-up, right-handed).
* ``{root}/{body}/{geom}``        – ``rr.Transform3D``: the geom's pose *relative to its body*
                                    (``model.geom_pos``, ``model.geom_quat``; wxyz converted to xyzw),
                                  – plus one shape archetype: box -> ``Boxes3D``, cylinder -> ``Cylinders3D``,
                                    capsule -> ``Capsules3D``, sphere/ellipsoid -> ``Ellipsoids3D``,
                                    mesh -> ``Mesh3D`` (from ``mesh_vert``/``mesh_face``).

The body entities ``{root}/{body}`` are flat (direct children of ``{root}``, not nested like the MuJoCo
kinematic tree) and carry no transform here: :func:`viz.recording.write_recording` logs world-frame
body poses there, which the geom entities inherit. Geoms of the world body go under ``{root}/world``.

Skipped: planes, geoms whose rgba alpha is 0, and types with no rerun primitive (height fields, SDFs).

Shape conventions checked against rerun 0.41 docstrings: ``Cylinders3D`` is centred on the origin with
its axis on local +Z (same as MuJoCo, no extra rotation needed); ``Capsules3D`` runs from (0,0,0) to
(0,0,length) along +Z, so it is shifted by -half_length to be centred like MuJoCo's capsule.
"""

from __future__ import annotations

import mujoco
import numpy as np
import rerun as rr

__all__ = ["log_rig_geometry", "entity_part", "body_entity_names"]

_GT = mujoco.mjtGeom


def entity_part(name: str) -> str:
    """One entity-path part for a MuJoCo name (escaped so that '/', spaces, etc. stay inside the part)."""
    return rr.escape_entity_path_part(name)


def _name(model: mujoco.MjModel, objtype: mujoco.mjtObj, i: int, fallback: str) -> str:
    name = mujoco.mj_id2name(model, objtype, i)
    return name if name else fallback


def body_entity_names(model: mujoco.MjModel) -> list[str]:
    """Body names as used in entity paths: body 0 is "world", unnamed bodies become f"body{i}"."""
    out = ["world"]
    for b in range(1, model.nbody):
        out.append(_name(model, mujoco.mjtObj.mjOBJ_BODY, b, f"body{b}"))
    return out


def _rgba_u8(rgba: np.ndarray) -> np.ndarray:
    return np.clip(np.rint(np.asarray(rgba, dtype=np.float64) * 255.0), 0, 255).astype(np.uint8)


def _shape(model: mujoco.MjModel, g: int, color: np.ndarray):
    """The rerun archetype for geom ``g`` in its own frame, or None if the type is not supported."""
    gtype = int(model.geom_type[g])
    size = np.asarray(model.geom_size[g], dtype=np.float64)
    colors = [color]
    if gtype == _GT.mjGEOM_BOX:
        return rr.Boxes3D(half_sizes=[size[:3]], colors=colors, fill_mode="solid")
    if gtype == _GT.mjGEOM_CYLINDER:
        # MuJoCo: size = (radius, half_length), axis local z. rerun: centred, axis +Z.
        return rr.Cylinders3D(lengths=[2.0 * size[1]], radii=[size[0]], colors=colors, fill_mode="solid")
    if gtype == _GT.mjGEOM_CAPSULE:
        # MuJoCo: centred, size = (radius, half_length). rerun: from (0,0,0) to (0,0,length).
        return rr.Capsules3D(
            lengths=[2.0 * size[1]],
            radii=[size[0]],
            translations=[[0.0, 0.0, -size[1]]],
            colors=colors,
            fill_mode="solid",
        )
    if gtype == _GT.mjGEOM_SPHERE:
        r = size[0]
        return rr.Ellipsoids3D(half_sizes=[[r, r, r]], colors=colors, fill_mode="solid")
    if gtype == _GT.mjGEOM_ELLIPSOID:
        return rr.Ellipsoids3D(half_sizes=[size[:3]], colors=colors, fill_mode="solid")
    if gtype == _GT.mjGEOM_MESH:
        mid = int(model.geom_dataid[g])
        if mid < 0:
            return None
        va, vn = int(model.mesh_vertadr[mid]), int(model.mesh_vertnum[mid])
        fa, fn = int(model.mesh_faceadr[mid]), int(model.mesh_facenum[mid])
        verts = np.asarray(model.mesh_vert[va : va + vn], dtype=np.float32)
        faces = np.asarray(model.mesh_face[fa : fa + fn], dtype=np.uint32)  # indices local to the mesh
        return rr.Mesh3D(vertex_positions=verts, triangle_indices=faces, albedo_factor=color)
    return None  # hfield, sdf, plane, ...


def log_rig_geometry(rec: rr.RecordingStream, model: mujoco.MjModel, root: str = "rig") -> list[str]:
    """Log the model's visible geoms as static rerun geometry under ``root``.

    Returns the names of the bodies (excluding "world") that received at least one geom, in body order.
    """
    rec.log(root, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True, strict=True)
    bodies = body_entity_names(model)
    used: dict[int, None] = {}
    for g in range(model.ngeom):
        rgba = model.geom_rgba[g]
        if rgba[3] == 0.0 or int(model.geom_type[g]) == _GT.mjGEOM_PLANE:
            continue
        shape = _shape(model, g, _rgba_u8(rgba))
        if shape is None:
            continue
        b = int(model.geom_bodyid[g])
        gname = _name(model, mujoco.mjtObj.mjOBJ_GEOM, g, f"geom{g}")
        path = f"{root}/{entity_part(bodies[b])}/{entity_part(gname)}"
        q = np.asarray(model.geom_quat[g], dtype=np.float64)  # wxyz
        rec.log(
            path,
            rr.Transform3D(translation=np.asarray(model.geom_pos[g], dtype=np.float64), quaternion=q[[1, 2, 3, 0]]),
            static=True,
            strict=True,
        )
        rec.log(path, shape, static=True, strict=True)
        if b != 0:
            used[b] = None
    return [bodies[b] for b in sorted(used)]
