"""Headless PNG snapshots of a recording (rerun viewer on lavapipe) and the `elisa-twin snapshot` exit codes.

The recording is a 3 s "sample run" of the rig's own MJCF (mjcf/rig.xml, loaded with MuJoCo alone so the test
does not depend on the co-simulation): a sine force command around 20 kN at 2 Hz, the drum at 30 m/s, the
platform and the shock absorber breathing with the load; joint coordinates -> poses with viz.rebuild, force
arrows, grouped signals of every overview view, and side-camera frames when off-screen GL works.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
from PIL import Image

from viz import force_arrow, site_positions, write_recording
from viz.rebuild import poses_from_joint_signals
from viz.snapshot import VULKAN_PACKAGES, snapshot, snapshot_command

RIG_XML = Path(__file__).resolve().parents[2] / "mjcf" / "rig.xml"
UNITS = {"force_cmd": "N", "force_hla": "N", "tire_force": "N", "p1": "Pa", "p2": "Pa", "drum_tip_speed": "m/s",
         "wheel_tip_speed": "m/s", "slip": "-", "mu": "-", "brake_cmd": "N*m", "brake_torque": "N*m",
         "platform_z": "m", "shock_stroke": "m"}
GROUPS = {"force_cmd": "command", "brake_cmd": "command", "force_hla": "hla", "p1": "hydraulics",
          "p2": "hydraulics", "tire_force": "tire", "slip": "tire", "mu": "tire", "brake_torque": "brake",
          "drum_tip_speed": "mechanics", "wheel_tip_speed": "mechanics", "platform_z": "mechanics",
          "shock_stroke": "mechanics"}


def sample_run(n_sig=3001, pose_every=10):
    """Signals at 1 kHz and rig poses at 100 Hz for 3 s, kinematically consistent with the MJCF."""
    m = mujoco.MjModel.from_xml_path(str(RIG_XML))
    t = np.linspace(0.0, 3.0, n_sig)
    ramp = np.clip(t / 0.5, 0, 1)
    f_cmd = ramp * (20e3 + 5e3 * np.sin(2 * np.pi * 2 * t) * (t > 1))
    f_hla = np.interp(t - 0.004, t, f_cmd)
    tire = 1.1 * f_hla + 4.5e3 * ramp
    v_drum = 30.0 * ramp
    slip = 0.02 * ramp * (1 + 0.3 * np.sin(2 * np.pi * 2 * t))
    sig = {"force_cmd": f_cmd, "force_hla": f_hla, "tire_force": tire, "p1": 8e6 + 60 * f_hla, "p2": 8e6 - 40 * f_hla,
           "drum_tip_speed": v_drum, "wheel_tip_speed": v_drum * (1 - slip), "slip": slip, "mu": 0.6 * slip / 0.05,
           "brake_cmd": np.where(t > 2.5, 3e3, 0.0), "brake_torque": np.where(t > 2.52, 3e3, 0.0)}
    stroke = 0.08 * tire / 30e3
    sig["shock_stroke"], sig["platform_z"] = stroke, -0.02 * ramp - tire / 2e6
    drum_angle = np.concatenate([[0], np.cumsum(np.diff(t) * v_drum[1:])]) / 1.0
    wheel_angle = np.concatenate([[0], np.cumsum(np.diff(t) * sig["wheel_tip_speed"][1:])]) / 0.25
    q = {"cylinder_mount": f_hla / 1.5e8, "rod_slide": sig["platform_z"] + f_hla / 1.5e8,
         "platform_slide": sig["platform_z"], "leg_mount": -tire / 5e7, "shock_stroke": stroke,
         "wheel_spin": wheel_angle, "drum_spin": drum_angle, "flywheel_spin": 2.5 * drum_angle}
    pi = np.arange(0, n_sig, pose_every)
    poses = poses_from_joint_signals(m, {j: v[pi] for j, v in q.items()})
    return m, t, sig, t[pi], poses, {j: v[pi] for j, v in q.items()}


@pytest.fixture(scope="module")
def sample_rrd(tmp_path_factory):
    m, t, s, pt, poses, q = sample_run()
    at_pose = np.searchsorted(t, pt - 1e-12)
    rod = site_positions(m, "load_cell_site", *poses["hla_rod"])
    contact = poses["axle"][0] - np.array([0, 0, 0.25])
    beside = (0.0, -0.35, 0.0)                    # in front of the drum face, towards the default eye
    arrows = {"hla_force": force_arrow(rod, s["force_hla"][at_pose], (0, 0, -1), 5e-5, anchor="tip", offset=beside),
              "tire_force": force_arrow(contact, s["tire_force"][at_pose], (0, 0, 1), 5e-5, anchor="tip",
                                        offset=beside)}
    images = None
    try:
        from viz.camera import CameraFrames

        d = mujoco.MjData(m)
        with CameraFrames(m, "side", width=240, height=160) as cam:
            for k in range(0, pt.size, 25):        # 4 frames per second
                d.qpos[:] = [q[mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)][k] for j in range(m.njnt)]
                mujoco.mj_kinematics(m, d)
                cam.capture(pt[k], d)
            images = cam.images()
    except RuntimeError:
        pass                                       # no off-screen GL: the snapshot is still meaningful
    path = tmp_path_factory.mktemp("snap") / "recording.rrd"
    write_recording(path, m, t, poses, s, units=UNITS, recording_id="snapshot-test", pose_times=pt, arrows=arrows,
                    groups=GROUPS, images=images)
    return path, images is not None


def _shoot(*args, **kw):
    try:
        return snapshot(*args, **kw)
    except RuntimeError as err:
        if VULKAN_PACKAGES in str(err):
            pytest.skip(f"headless rerun viewer unavailable: {err}")
        raise


def test_snapshot_at_2s_is_a_png_of_the_requested_size_showing_rig_and_plots(sample_rrd, tmp_path):
    rrd, has_images = sample_rrd
    out = tmp_path / "deep" / "snap.png"
    assert _shoot(rrd, 2.0, out, width=1280, height=720) == out
    assert [p.name for p in out.parent.iterdir()] == ["snap.png"]            # no temporary left behind
    img = np.asarray(Image.open(out).convert("RGB")).astype(np.int16)
    assert img.shape == (720, 1280, 3)
    assert img.std() > 10
    rig, plots = img[60:420, 20:740], img[80:680, 800:1260]                 # the 3-D view and the plot stack
    assert rig.std() > 10 and plots.std() > 10
    # the rig's blue frame (rgba 0.20 0.35 0.60) is drawn in the 3-D view
    blue = (rig[..., 2] > rig[..., 0] + 40) & (rig[..., 2] > 80)
    assert blue.mean() > 0.01
    if has_images:                                                          # the camera view below the 3-D view
        assert img[470:680, 220:540].std() > 10


def test_snapshot_command_exit_codes(sample_rrd, tmp_path, capsys):
    sample_rrd, _ = sample_rrd
    out = tmp_path / "x.png"
    assert snapshot_command(str(tmp_path / "missing.rrd"), "2", str(out)) == 2
    assert snapshot_command(str(sample_rrd), "two", str(out)) == 2
    assert snapshot_command(str(sample_rrd), "-1", str(out)) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(line.startswith("error: ") for line in err)
    code = snapshot_command(str(sample_rrd), "99 s", str(out), width=320, height=200)
    msg = capsys.readouterr().err
    if code == 2 and VULKAN_PACKAGES in msg:
        pytest.skip(f"headless rerun viewer unavailable: {msg.strip()}")
    assert code == 2 and "outside" in msg and msg.count("\n") == 1
    assert not out.exists()
