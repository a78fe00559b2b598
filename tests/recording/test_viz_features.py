"""write_recording's grouped signals, force arrows, camera images and default blueprint, read back with RrdReader."""

from __future__ import annotations

import io

import mujoco
import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pytest

from elisa_twin.sim.signals import VIEWS
from PIL import Image
from rerun.chunk import RrdReader

from viz import default_blueprint, force_arrow, signal_entity, site_positions, write_recording
from viz.forces import body_points

XML = """
<mujoco model="mini_rig">
  <option timestep="0.001"/>
  <worldbody>
    <geom name="base_box" type="box" size="0.5 0.5 0.05" rgba="0.2 0.35 0.6 1"/>
    <camera name="side" pos="0 -4 1" xyaxes="1 0 0 0 0 1"/>
    <body name="rod" pos="0 0 1.5">
      <joint name="rod_slide" type="slide" axis="0 0 1" damping="50"/>
      <geom name="rod_shaft" type="cylinder" size="0.03 0.3" rgba="0.5 0.5 0.5 1" mass="5"/>
      <site name="load_cell" pos="0 0 -0.3"/>
    </body>
    <body name="wheel" pos="0 0 0.6">
      <joint name="wheel_spin" type="hinge" axis="0 1 0"/>
      <geom name="tire" type="cylinder" size="0.2 0.05" zaxis="0 1 0" rgba="0.1 0.1 0.1 1" mass="5"/>
      <geom name="wheel_mark" type="box" pos="0.15 0 0" size="0.04 0.055 0.01" rgba="0.95 0.95 0.95 1" mass="0.1"/>
    </body>
  </worldbody>
</mujoco>
"""

N, STRIDE = 120, 4                      # 120 signal rows, a pose every 4th row
UNITS = {"force_cmd": "N", "force_hla": "N", "tire_force": "N", "p1": "Pa", "slip": "-", "extra": ""}
GROUPS = {"force_cmd": "command", "force_hla": "hla", "p1": "hla/hydraulics", "tire_force": "tire", "slip": "tire"}


@pytest.fixture(scope="module")
def run():
    m = mujoco.MjModel.from_xml_string(XML)
    d = mujoco.MjData(m)
    d.qvel[m.joint("wheel_spin").dofadr[0]] = 20.0
    t = np.empty(N)
    pt, pos, quat = [], {b: [] for b in ("rod", "wheel")}, {b: [] for b in ("rod", "wheel")}
    for i in range(N):
        mujoco.mj_step(m, d)
        t[i] = d.time
        if i % STRIDE == 0:
            pt.append(d.time)
            for b in pos:
                pos[b].append(d.xpos[m.body(b).id].copy())
                quat[b].append(d.xquat[m.body(b).id].copy())
    poses = {b: (np.array(pos[b]), np.array(quat[b])) for b in pos}
    pt = np.array(pt)
    rng = np.random.default_rng(3)
    signals = {name: rng.normal(size=N) for name in UNITS}
    f = signals["force_hla"][::STRIDE] * 1e4
    arrows = {
        "hla_force": force_arrow(site_positions(m, "load_cell", *poses["rod"]), f, (0, 0, -1), 5e-5),
        "tire_force": force_arrow(poses["wheel"][0], 2e4 + f, (0, 0, 2), 5e-5, anchor="tip", offset=(0, -0.3, 0)),
    }
    return m, t, pt, poses, signals, arrows


@pytest.fixture(scope="module")
def frames():
    ft = np.array([0.01, 0.05, 0.09])
    img = np.zeros((3, 40, 60, 3), dtype=np.uint8)
    for k in range(3):
        img[k, :, : 20 * (k + 1)] = (200, 40 * k, 30)
    return ft, img


@pytest.fixture(scope="module")
def rrd(run, frames, tmp_path_factory):
    m, t, pt, poses, signals, arrows = run
    path = tmp_path_factory.mktemp("feat") / "run.rrd"
    write_recording(path, m, t, poses, signals, units=UNITS, pose_times=pt, arrows=arrows, groups=GROUPS,
                    images=frames, camera="side", image_format="png", chunk=50, views=VIEWS)
    return path


def _chunks(path):
    return list(RrdReader(path).stream().to_chunks())


def _temporal(chunks, entity):
    rbs = [c.to_record_batch() for c in chunks if c.entity_path == entity and not c.is_static]
    assert rbs, f"no temporal data for {entity}"
    return pa.Table.from_batches(rbs, schema=rbs[0].schema).sort_by("sim_time")


def _flat(col, width=None):
    arr = col.combine_chunks() if isinstance(col, pa.ChunkedArray) else col
    while pa.types.is_list(arr.type) or pa.types.is_large_list(arr.type) or pa.types.is_fixed_size_list(arr.type):
        arr = pc.list_flatten(arr)
    flat = arr.to_numpy(zero_copy_only=False)
    return flat if width is None else flat.reshape(-1, width)


def _blueprint_views(path):
    """display name -> list of ViewContents queries, from the blueprint store of the file."""
    rd = RrdReader(path)
    (bp,) = rd.blueprints()
    names, queries = {}, {}
    for c in rd.stream(store=bp).to_chunks():
        rb = c.to_record_batch()
        ep = c.entity_path
        if ep.startswith("/view/") and "ViewBlueprint:display_name" in rb.schema.names:
            names[ep] = _flat(rb.column("ViewBlueprint:display_name"))[-1]
        if ep.endswith("/ViewContents") and "ViewContents:query" in rb.schema.names:
            queries[ep.rsplit("/", 1)[0]] = list(_flat(rb.column("ViewContents:query")))
    return {names[v]: queries.get(v, []) for v in names}


def test_grouped_entity_paths_and_series_names(rrd):
    chunks = _chunks(rrd)
    paths = {c.entity_path for c in chunks}
    for p in ("/signals/command/force_cmd", "/signals/hla/force_hla", "/signals/hla/hydraulics/p1",
              "/signals/tire/tire_force", "/signals/tire/slip", "/signals/extra"):
        assert p in paths, p
    assert "/signals/force_cmd" not in paths
    names = {c.entity_path: pc.list_flatten(c.to_record_batch().column("SeriesLines:names")).to_pylist()
             for c in chunks if c.is_static and c.entity_path.startswith("/signals/")}
    assert names["/signals/hla/hydraulics/p1"] == ["p1 [Pa]"]
    assert names["/signals/tire/slip"] == ["slip [-]"]
    assert names["/signals/extra"] == ["extra"]                     # empty unit: bare name
    assert signal_entity("p1", GROUPS) == "signals/hla/hydraulics/p1"


def test_grouped_values_round_trip(rrd, run):
    _, t, _, _, signals, _ = run
    chunks = _chunks(rrd)
    tbl = _temporal(chunks, "/signals/tire/tire_force")
    np.testing.assert_array_equal(tbl.column("sim_time").cast(pa.int64()).to_numpy(), np.rint(t * 1e9))
    np.testing.assert_array_equal(_flat(tbl.column("Scalars:scalars")), signals["tire_force"])


def test_arrows_one_row_per_pose_instant(rrd, run):
    _, _, pt, _, _, arrows = run
    chunks = _chunks(rrd)
    for name, (origins, vectors) in arrows.items():
        tbl = _temporal(chunks, f"/rig/arrows/{name}")
        assert tbl.num_rows == pt.size
        np.testing.assert_array_equal(tbl.column("sim_time").cast(pa.int64()).to_numpy(), np.rint(pt * 1e9))
        lengths = pc.list_value_length(tbl.column("Arrows3D:vectors").combine_chunks()).to_numpy()
        assert np.all(lengths == 1)                                  # one arrow per row
        np.testing.assert_allclose(_flat(tbl.column("Arrows3D:vectors"), 3), vectors, rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(_flat(tbl.column("Arrows3D:origins"), 3), origins, rtol=1e-6, atol=1e-6)
    style = {c.entity_path: c.to_record_batch().schema.names for c in chunks
             if c.is_static and c.entity_path.startswith("/rig/arrows/")}
    assert {"Arrows3D:colors", "Arrows3D:radii", "Arrows3D:labels"} <= set(style["/rig/arrows/hla_force"])


def test_images_present(rrd, frames):
    ft, img = frames
    tbl = _temporal(_chunks(rrd), "/rig/camera/side")
    assert tbl.num_rows == ft.size
    np.testing.assert_array_equal(tbl.column("sim_time").cast(pa.int64()).to_numpy(), np.rint(ft * 1e9))
    blobs = pc.list_flatten(tbl.column("EncodedImage:blob").combine_chunks())
    first = Image.open(io.BytesIO(bytes(_flat(blobs[0].values if hasattr(blobs[0], "values") else blobs[0]))))
    np.testing.assert_array_equal(np.asarray(first), img[0])       # PNG: lossless


def test_blueprint_views_follow_the_signals(rrd):
    views = _blueprint_views(rrd)
    assert "rig" in views and "camera side" in views
    assert views["force"] == ["/signals/command/force_cmd", "/signals/hla/force_hla", "/signals/tire/tire_force"]
    assert views["hydraulic pressures"] == ["/signals/hla/hydraulics/p1"]           # p2 missing: skipped
    assert views["slip and mu"] == ["/signals/tire/slip"]
    assert "speeds" not in views and "brake" not in views                            # none of theirs recorded
    assert {"command", "hla", "hla/hydraulics", "tire", "all signals"} <= set(views)
    assert any("- /rig/camera/**" in q for q in views["rig"])                        # no 2-D image in the 3-D view


def test_viz_knows_no_signal_names_of_its_own():
    """viz holds no list of the rig's signals (the views come from the caller, elisa_twin/sim/signals.py); two signals
    of one caller's view get distinct colours."""
    import viz.layout as layout
    assert not any(hasattr(layout, n) for n in ("OVERVIEW", "GROUP_OF"))
    assert layout.series_color("force_hla", VIEWS) != layout.series_color("force_cmd", VIEWS)   # one view, two colours


def test_default_blueprint_builds_for_any_subset():
    # the old no-argument call, a names list, a groups mapping
    assert default_blueprint() is not None
    assert default_blueprint(["brake_cmd", "ema3_iq"], {"ema3_iq": "brake/ema"}, cameras=["side"]) is not None
    assert default_blueprint({"force_cmd": "command"}) is not None
    with pytest.raises(ValueError):
        default_blueprint(["x"], {"x": "a//b"})


def test_force_arrow_math():
    pts = np.array([[0.0, 0, 1], [1, 2, 3]])
    o, v = force_arrow(pts, [1000.0, -2000.0], (0, 0, -2), 1e-3)
    np.testing.assert_array_equal(o, pts)
    np.testing.assert_allclose(v, [[0, 0, -1], [0, 0, 2]])
    o2, v2 = force_arrow(pts, [1000.0, -2000.0], (0, 0, -1), 1e-3, anchor="tip", offset=(0, -1, 0))
    np.testing.assert_allclose(o2 + v2, pts + [0, -1, 0])           # the tip sits on the (offset) point
    for bad in (dict(direction=(0, 0, 0)), dict(force=[1.0]), dict(anchor="middle")):
        kw = dict(points=pts, force=[1.0, 2.0], direction=(0, 0, 1), metres_per_newton=1.0) | bad
        with pytest.raises(ValueError):
            force_arrow(**kw)


def test_site_positions_match_mujoco(run):
    m = run[0]
    d = mujoco.MjData(m)
    d.qpos[:] = [0.2, 0.7]
    mujoco.mj_kinematics(m, d)
    b = m.body("rod").id
    p = site_positions(m, "load_cell", d.xpos[b][None], d.xquat[b][None])
    np.testing.assert_allclose(p[0], d.site_xpos[m.site("load_cell").id], atol=1e-12)
    w = m.body("wheel").id
    q = body_points(d.xpos[w][None], d.xquat[w][None], m.geom_pos[m.geom("wheel_mark").id])
    np.testing.assert_allclose(q[0], d.geom_xpos[m.geom("wheel_mark").id], atol=1e-12)


@pytest.mark.parametrize("case", ["arrow_rows", "arrow_pair", "image_dtype", "image_count", "bad_group"])
def test_bad_new_inputs_raise_and_write_nothing(run, frames, tmp_path, case):
    m, t, pt, poses, signals, arrows = run
    arrows, groups, images = dict(arrows), dict(GROUPS), frames
    if case == "arrow_rows":
        arrows["hla_force"] = (arrows["hla_force"][0][:-1], arrows["hla_force"][1][:-1])
    elif case == "arrow_pair":
        arrows["hla_force"] = arrows["hla_force"][0]
    elif case == "image_dtype":
        images = (frames[0], frames[1].astype(np.float32))
    elif case == "image_count":
        images = (frames[0][:2], frames[1])
    elif case == "bad_group":
        groups["slip"] = "tire//x"
    with pytest.raises(ValueError):
        write_recording(tmp_path / "bad.rrd", m, t, poses, signals, pose_times=pt, arrows=arrows, groups=groups,
                        images=images)
    assert list(tmp_path.iterdir()) == []


def test_jpeg_images_are_small(run, tmp_path):
    m, t, pt, poses, signals, _ = run
    rng = np.random.default_rng(0)
    base = rng.integers(0, 255, size=(1, 120, 160, 3), dtype=np.uint8).repeat(4, axis=0)
    sizes = {}
    for fmt in ("jpeg", "raw"):
        p = tmp_path / f"{fmt}.rrd"
        write_recording(p, m, t, poses, signals, pose_times=pt, images=(np.array([0.0, 0.02, 0.04, 0.06]), base),
                        image_format=fmt)
        sizes[fmt] = p.stat().st_size
        cols = {n for c in _chunks(p) if c.entity_path == "/rig/camera/side" for n in c.to_record_batch().schema.names}
        assert ("EncodedImage:blob" if fmt == "jpeg" else "Image:buffer") in cols
    assert sizes["jpeg"] < sizes["raw"]
