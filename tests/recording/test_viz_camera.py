"""Off-screen camera frames: automatic MUJOCO_GL choice after `import mujoco`, non-black frames, clear errors."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import viz.camera as cam
from viz.camera import CameraFrames, select_gl_backend

XML = """
<mujoco>
  <visual><global offwidth="320" offheight="240"/></visual>
  <worldbody>
    <light pos="0 -2 3" dir="0 0.5 -1" directional="true"/>
    <camera name="side" pos="0 -3 0.5" xyaxes="1 0 0 0 0 1"/>
    <geom type="box" size="2 2 0.05" rgba="0.2 0.35 0.6 1"/>
    <body name="wheel" pos="0 0 0.6">
      <joint name="spin" type="hinge" axis="0 1 0"/>
      <geom name="tire" type="cylinder" size="0.4 0.1" zaxis="0 1 0" rgba="0.1 0.1 0.1 1"/>
      <geom name="wheel_mark" type="box" pos="0.3 0 0" size="0.08 0.11 0.02" rgba="0.95 0.95 0.95 1"/>
    </body>
  </worldbody>
</mujoco>
"""


@pytest.fixture
def fresh_choice(monkeypatch):
    """Forget the cached choice and restore MUJOCO_GL / PYOPENGL_PLATFORM afterwards."""
    from mujoco.rendering.classic import gl_context

    monkeypatch.setattr(cam, "_chosen", None)
    monkeypatch.setattr(gl_context, "GLContext", gl_context.GLContext)   # restored afterwards
    monkeypatch.setattr(mujoco, "GLContext", getattr(mujoco, "GLContext", None), raising=False)
    for var in ("MUJOCO_GL", "PYOPENGL_PLATFORM"):
        monkeypatch.setenv(var, "x")            # registers the original value for restoring
        monkeypatch.delenv(var)
    return monkeypatch


@pytest.fixture(scope="module")
def frames_or_skip():
    m = mujoco.MjModel.from_xml_string(XML)
    try:
        frames = CameraFrames(m, "side", width=240, height=160)
    except RuntimeError as err:
        pytest.skip(f"no off-screen OpenGL here (neither EGL nor OSMesa): {err}")
    yield m, frames
    frames.close()


def test_render_is_a_non_black_image_of_the_right_size(frames_or_skip):
    m, frames = frames_or_skip
    assert frames.backend in ("egl", "osmesa", "glfw", "glx")
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    img = frames.render(d)
    assert img.shape == (160, 240, 3) and img.dtype == np.uint8
    assert img.max() > 100 and img.std() > 10                      # something lit is in view, not uniform
    # the white wheel mark moves when the wheel turns
    d.qpos[0] = np.pi / 2
    mujoco.mj_forward(m, d)
    img2 = frames.render(d)
    assert np.abs(img2.astype(int) - img).sum() > 0
    # kinematics alone is enough (render places the camera itself)
    d2 = mujoco.MjData(m)
    d2.qpos[0] = np.pi / 2
    mujoco.mj_kinematics(m, d2)
    np.testing.assert_array_equal(frames.render(d2), img2)


def test_capture_collects_images_for_write_recording(frames_or_skip):
    m, frames = frames_or_skip
    d = mujoco.MjData(m)
    start = len(frames.images()[0])
    for k in range(3):
        d.qpos[0] = 0.3 * k
        mujoco.mj_forward(m, d)
        frames.capture(0.1 * k + 1.0, d)
    t, f = frames.images()
    assert f.shape == (start + 3, 160, 240, 3)
    np.testing.assert_allclose(t[-3:], [1.0, 1.1, 1.2])


def test_choice_is_made_after_import_mujoco_and_recorded_in_the_env(fresh_choice):
    import os

    backend = None
    try:
        backend = select_gl_backend()
    except RuntimeError as err:
        pytest.skip(f"no off-screen OpenGL here: {err}")
    assert backend in ("egl", "osmesa")
    assert os.environ["MUJOCO_GL"] == backend
    from mujoco.rendering.classic import gl_context

    assert gl_context.GLContext.__module__.startswith(f"mujoco.{backend}")


def test_existing_mujoco_gl_is_honoured(fresh_choice):
    # (PyOpenGL can bind one platform per process, so the binding itself is recorded, not done)
    bound = []
    fresh_choice.setenv("MUJOCO_GL", "osmesa")
    fresh_choice.setattr(cam, "_probe", lambda b, timeout_s=60.0: pytest.fail("must not probe"))
    fresh_choice.setattr(cam, "_bind", bound.append)
    assert select_gl_backend() == "osmesa"
    assert bound == ["osmesa"]


def test_pyopengl_platform_restricts_the_choice(fresh_choice):
    tried = []
    fresh_choice.setenv("PYOPENGL_PLATFORM", "osmesa")
    fresh_choice.setattr(cam, "_probe", lambda b, timeout_s=60.0: tried.append(b) or True)
    fresh_choice.setattr(cam, "_bind", lambda b: None)
    assert select_gl_backend() == "osmesa"
    assert tried == ["osmesa"]


def test_no_backend_gives_one_line_error_naming_the_packages(fresh_choice):
    fresh_choice.setattr(cam, "_probe", lambda b, timeout_s=60.0: False)
    with pytest.raises(RuntimeError) as info:
        select_gl_backend()
    msg = str(info.value)
    assert "\n" not in msg
    for pkg in ("libegl1", "libegl-mesa0", "libgl1-mesa-dri", "libosmesa6"):
        assert pkg in msg


def test_disabled_and_unknown_camera(fresh_choice):
    fresh_choice.setenv("MUJOCO_GL", "off")
    with pytest.raises(RuntimeError, match="disables"):
        select_gl_backend()
    m = mujoco.MjModel.from_xml_string(XML)
    with pytest.raises(ValueError, match="no camera named 'top'"):
        CameraFrames(m, "top")
