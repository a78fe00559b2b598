"""Off-screen MuJoCo camera frames on a machine without a screen (EGL or OSMesa, both Mesa llvmpipe here).

MuJoCo picks its OpenGL platform from ``MUJOCO_GL`` once, when ``mujoco.rendering.classic.gl_context`` is first
imported, and ``import mujoco`` already imports it. So setting ``os.environ["MUJOCO_GL"]`` after
``import mujoco`` changes nothing by itself. :func:`select_gl_backend` therefore

1. honours an existing ``MUJOCO_GL`` (``egl``, ``osmesa``, ``glfw``, ...), else
2. tries EGL, then OSMesa: the shared library must load and a tiny context must be created in a child process
   (a failed try in this process would pin PyOpenGL to the wrong platform: ``PYOPENGL_PLATFORM`` is read once),
3. sets ``MUJOCO_GL`` (for child processes) and binds the chosen ``GLContext`` class into
   ``mujoco.rendering.classic.gl_context`` (and ``mujoco.GLContext``), which ``mujoco.Renderer`` reads each
   time it is constructed -- so it works after ``import mujoco``.

If neither works it raises ``RuntimeError`` with a one-line message naming the Debian packages
(``libegl1 libegl-mesa0 libgl1-mesa-dri`` for EGL, ``libosmesa6`` for OSMesa).

Cost on 2 CPU cores with llvmpipe: about 60 ms per 480x320 frame (EGL and OSMesa alike), so record frames at a
low rate (e.g. 10 per simulated second) and pass them to :func:`viz.write_recording` ``images=``.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import subprocess
import sys

import mujoco
import numpy as np

__all__ = ["select_gl_backend", "CameraFrames", "GL_PACKAGES"]

GL_PACKAGES = "libegl1 libegl-mesa0 libgl1-mesa-dri (EGL) or libosmesa6 (OSMesa)"
_LIBS = {"egl": ("EGL", ("libEGL.so.1", "libEGL.so")),
         "osmesa": ("OSMesa", ("libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"))}
_DISABLED = ("disable", "disabled", "off", "false", "0")
_chosen: str | None = None

_PROBE = (
    "import os, sys\n"
    "os.environ['MUJOCO_GL'] = sys.argv[1]\n"
    "from mujoco.rendering.classic import gl_context\n"
    "c = gl_context.GLContext(8, 8)\n"
    "c.make_current()\n"
    "c.free()\n"
)


def _library_present(backend: str) -> bool:
    name, candidates = _LIBS[backend]
    found = ctypes.util.find_library(name)
    for lib in ([found] if found else []) + list(candidates):
        try:
            ctypes.CDLL(lib)
            return True
        except OSError:
            continue
    return False


def _probe(backend: str, timeout_s: float = 60.0) -> bool:
    if not _library_present(backend):
        return False
    env = dict(os.environ, MUJOCO_GL=backend)
    try:
        r = subprocess.run([sys.executable, "-c", _PROBE, backend], env=env, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL, timeout=timeout_s, check=False)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return r.returncode == 0


def _context_class(backend: str):
    if backend == "egl":
        from mujoco.egl import GLContext
    elif backend == "osmesa":
        from mujoco.osmesa import GLContext
    elif backend in ("glfw", "glx", "enable", "enabled", "on", "true", "1"):
        from mujoco.glfw import GLContext
    else:
        raise RuntimeError(f"MUJOCO_GL={backend!r} is not an OpenGL backend MuJoCo can render with on Linux "
                           f"(use egl or osmesa)")
    return GLContext


def _bind(backend: str) -> None:
    try:
        cls = _context_class(backend)
    except (ImportError, OSError, AttributeError) as err:
        msg = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise RuntimeError(f"cannot use MUJOCO_GL={backend}: {msg}; install the Debian packages {GL_PACKAGES}") \
            from None
    from mujoco.rendering.classic import gl_context

    gl_context.GLContext = cls
    mujoco.GLContext = cls


def select_gl_backend(candidates: tuple[str, ...] = ("egl", "osmesa")) -> str:
    """Choose (once per process) and activate MuJoCo's off-screen OpenGL backend; returns its name.

    An existing ``MUJOCO_GL`` is honoured. Otherwise the first of ``candidates`` that works is chosen; an existing
    ``PYOPENGL_PLATFORM`` (egl/osmesa) restricts the choice to itself, since PyOpenGL cannot switch platforms.
    Raises RuntimeError (one line, naming the Debian packages) if none works.
    """
    global _chosen
    existing = os.environ.get("MUJOCO_GL", "").strip().lower()
    if existing in _DISABLED:
        raise RuntimeError(f"MUJOCO_GL={existing} disables MuJoCo rendering; unset it or set egl/osmesa")
    if _chosen is not None and (not existing or existing == _chosen):
        return _chosen
    if existing:
        backend = existing
    else:
        pyopengl = os.environ.get("PYOPENGL_PLATFORM", "").strip().lower()
        if pyopengl in _LIBS:
            candidates = tuple(c for c in candidates if c == pyopengl)
        backend = next((c for c in candidates if c in _LIBS and _probe(c)), None)
        if backend is None:
            raise RuntimeError(f"no off-screen OpenGL for MuJoCo (tried {', '.join(candidates) or 'nothing'}): "
                               f"install the Debian packages {GL_PACKAGES}, or set MUJOCO_GL")
        os.environ["MUJOCO_GL"] = backend
    _bind(backend)
    _chosen = backend
    return backend


class CameraFrames:
    """RGB frames of one MuJoCo camera, rendered off-screen.

    ``render(data)`` -> uint8 (height, width, 3) for the state in ``data``. It uses the kinematics already in
    ``data`` (after ``mj_kinematics``, ``mj_forward`` or ``mj_step1``) and updates the camera and light poses
    itself (``mj_camlight``). ``capture(t, data)`` renders and keeps the frame;
    ``images()`` returns ``(times (K,), frames (K,H,W,3))`` for :func:`viz.write_recording` ``images=``.
    The model's ``<visual><global offwidth/offheight>`` must be at least ``width``/``height``.
    """

    def __init__(self, model: mujoco.MjModel, camera: str = "side", width: int = 480, height: int = 320):
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
            cams = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, i) for i in range(model.ncam)]
            raise ValueError(f"no camera named {camera!r} in the model (cameras: {cams})")
        self.backend = select_gl_backend()
        self.model, self.camera = model, camera
        self.width, self.height = int(width), int(height)
        self._renderer = mujoco.Renderer(model, height=self.height, width=self.width)
        self._times: list[float] = []
        self._frames: list[np.ndarray] = []

    def render(self, data: mujoco.MjData) -> np.ndarray:
        if self._renderer is None:
            raise RuntimeError("CameraFrames is closed")
        mujoco.mj_camlight(self.model, data)        # camera/light poses from the kinematics (mj_kinematics is enough)
        self._renderer.update_scene(data, camera=self.camera)
        return np.array(self._renderer.render(), dtype=np.uint8, copy=True)

    def capture(self, t: float, data: mujoco.MjData) -> np.ndarray:
        frame = self.render(data)
        self._times.append(float(t))
        self._frames.append(frame)
        return frame

    def images(self) -> tuple[np.ndarray, np.ndarray]:
        frames = (np.stack(self._frames) if self._frames
                  else np.zeros((0, self.height, self.width, 3), dtype=np.uint8))
        return np.asarray(self._times, dtype=np.float64), frames

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __enter__(self) -> CameraFrames:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
