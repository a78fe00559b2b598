"""Render a recording with its default blueprint at one instant to a PNG, headless (no screen, no GPU).

How: start the real viewer binary (``rerun_cli/rerun``) with ``--headless --bind 127.0.0.1`` on a free port in its
own process group, drive it with ``rerun.experimental.ViewerClient``: open the file, poll ``get_state()`` until
nothing is loading, put the ``sim_time`` cursor at T (paused), then take screenshots until two in a row are
identical (the first ones can miss chunks still streaming in from the viewer's catalog, and the start-up toast
fades). The viewer's process group is killed in all cases. The PNG is written to a temporary file next to
``out_png`` and renamed.

Needs Vulkan software rendering (Mesa lavapipe): Debian packages ``mesa-vulkan-drivers libvulkan1``. About
3-5 s per snapshot on 2 CPU cores. Without them the viewer starts, answers once, and exits when it first
draws ("Failed to get render context"): a viewer gone when a call to it fails is reported from its log
(``ViewerCannotRender``, naming the packages), not as the call's "transport error".

CLI (hooked into ``elisa-twin snapshot``)::

    elisa-twin snapshot RECORDING.rrd --at T --out FILE.png [--width 1280] [--height 720] [--timeout 60]
"""

from __future__ import annotations

import io
import math
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .layout import TIMELINE
from .viewer import free_port, viewer_binary, wait_for_port

__all__ = ["snapshot", "snapshot_command", "VULKAN_PACKAGES", "ViewerCannotRender"]

VULKAN_PACKAGES = "mesa-vulkan-drivers libvulkan1"
_GPU_WORDS = ("adapter", "vulkan", "wgpu", "graphics", "gpu", "render context")
_ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")
EXIT_GRACE_S = 2.0                 # a failed call to a crashing viewer comes just before its exit status


class ViewerCannotRender(RuntimeError):
    """The headless viewer has no usable renderer here: the Vulkan packages are missing (a setup to fix)."""


def _log_tail(log_path: Path, n: int = 4000) -> str:
    try:
        return log_path.read_text(errors="replace")[-n:]
    except OSError:
        return ""


def _log_reason(tail: str) -> str:
    """The viewer's own words for its failure: its panic message, else its last log line (colours removed)."""
    lines = [ln.strip() for ln in _ANSI.sub("", tail).splitlines() if ln.strip()]
    panic = next((ln for ln in lines if "panicked at" in ln), None)
    return (panic or (lines[-1] if lines else "no output"))[:200]


def _viewer_failed(log_path: Path, what: str) -> RuntimeError:
    """The error for a viewer that failed (`what`: "exited with status 102"), from its log: a
    ViewerCannotRender when the log speaks of the GPU / renderer, else a RuntimeError."""
    tail = _log_tail(log_path)
    low = tail.lower()
    reason = _log_reason(tail)
    if any(w in low for w in _GPU_WORDS) and ("panic" in low or "error" in low or "no " in low):
        return ViewerCannotRender(f"the rerun viewer could not render headless: install the Debian packages "
                                  f"{VULKAN_PACKAGES} (the viewer {what}: {reason})")
    return RuntimeError(f"the headless rerun viewer {what} ({reason}); it needs Vulkan: Debian packages "
                        f"{VULKAN_PACKAGES}")


def _viewer_gone(proc: subprocess.Popen, log_path: Path, grace_s: float = EXIT_GRACE_S) -> RuntimeError | None:
    """After a failed call to the viewer: `_viewer_failed` if the viewer has exited or exits within grace_s,
    else None (it is alive: the call's own error stands)."""
    try:
        proc.wait(timeout=grace_s)
    except subprocess.TimeoutExpired:
        return None
    return _viewer_failed(log_path, f"exited with status {proc.returncode}")


def _kill_group(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        for sig, wait in ((signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
            try:
                os.killpg(proc.pid, sig)
            except ProcessLookupError:
                break
            try:
                proc.wait(timeout=wait)
                break
            except subprocess.TimeoutExpired:
                continue
    else:
        try:                                           # children left in the group (none expected)
            os.killpg(proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
    try:
        proc.wait(timeout=5.0)
    except subprocess.TimeoutExpired:
        pass


def _connect(proc: subprocess.Popen, port: int, deadline: float, log_path: Path):
    """The started viewer's client, once its gRPC server answers."""
    from rerun.experimental import ViewerClient
    if not wait_for_port("127.0.0.1", port, max(1.0, deadline - time.monotonic()), proc):
        raise _viewer_failed(log_path, "did not start" if proc.poll() is None else
                             f"exited with status {proc.returncode}")
    url = f"rerun+http://127.0.0.1:{port}/proxy"
    while True:
        try:
            client = ViewerClient.connect(url)
            client.get_state()
            return client
        except Exception:  # noqa: BLE001 - the gRPC server is up, the viewer may not answer yet
            if proc.poll() is not None:
                raise _viewer_failed(log_path, f"exited with status {proc.returncode}") from None
            if time.monotonic() > deadline:
                raise _viewer_failed(log_path, "did not answer") from None
            time.sleep(0.1)


def _open_recording(client, proc: subprocess.Popen, rec_path: Path, timeline: str, deadline: float,
                    timeout_s: float, log_path: Path):
    """Open the recording in the viewer and wait until it is loaded; its entry with `timeline`."""
    try:
        opened = client.open(str(rec_path.resolve()))
    except Exception as err:  # noqa: BLE001 - the viewer's one-line reason, unless it died
        raise _viewer_gone(proc, log_path) or ValueError(
            f"the viewer cannot open {rec_path}: {str(err).splitlines()[0][:200]}") from None
    idle_since = None
    while True:
        state = client.get_state()
        recs = [r for r in state.recordings if not opened.store_ids or r.store_id in opened.store_ids]
        rec = next((r for r in recs if any(tl.name == timeline for tl in r.timelines)), None)
        if not state.loading and rec is not None:
            return rec
        if not state.loading:                  # loaded, but no such timeline (yet): give it a moment
            idle_since = idle_since or time.monotonic()
            if time.monotonic() - idle_since > 3.0:
                raise ValueError(f"{rec_path} is not a rerun recording with a '{timeline}' timeline")
        if proc.poll() is not None:
            raise _viewer_failed(log_path, f"exited with status {proc.returncode} while loading")
        if time.monotonic() > deadline:
            raise RuntimeError(f"timed out after {timeout_s:g} s loading {rec_path} into the viewer")
        time.sleep(0.05)


def _settled_screenshot(client, max_size: int, deadline: float) -> bytes:
    """A screenshot once two in a row are equal (the first is thrown away: it may miss data), or the last
    one at the deadline."""
    client.take_screenshot()
    time.sleep(1.0)
    prev = None
    while True:
        png = client.take_screenshot(max_size=max_size)
        if (prev is not None and png == prev) or time.monotonic() > deadline:
            return png
        prev = png
        time.sleep(0.3)


def snapshot(recording_path, at_time_s: float, out_png, width: int = 1280, height: int = 720,
             timeout_s: float = 60.0, *, timeline: str = TIMELINE) -> Path:
    """Render ``recording_path`` with its default blueprint at ``at_time_s`` on ``timeline`` to ``out_png``.

    Raises FileNotFoundError (no such recording), ValueError (bad time, outside the recording, or not a
    recording), ViewerCannotRender (no Vulkan), RuntimeError (one line: viewer binary missing, viewer failed
    or timed out).
    Returns the path written.
    """
    rec_path = Path(recording_path)
    if not rec_path.is_file():
        raise FileNotFoundError(f"no such recording: {rec_path}")
    t = float(at_time_s)
    if not math.isfinite(t) or t < 0:
        raise ValueError(f"the time must be a finite number of seconds >= 0, got {at_time_s!r}")
    width, height = int(width), int(height)
    if width < 64 or height < 64:
        raise ValueError(f"the image must be at least 64x64 pixels, got {width}x{height}")
    out = Path(out_png)
    out.parent.mkdir(parents=True, exist_ok=True)

    from PIL import Image

    exe = viewer_binary()
    deadline = time.monotonic() + float(timeout_s)
    port = free_port()
    log_fd, log_name = tempfile.mkstemp(prefix="rerun-snapshot-", suffix=".log")
    log_path = Path(log_name)
    cmd = [exe, "--headless", "--bind", "127.0.0.1", "--port", str(port), "--hide-welcome-screen",
           "--window-size", f"{width}x{height}"]
    # The headless viewer announces itself with an INFO log line that becomes a toast over the top-right corner
    # of the picture; keep that one target at WARN.
    rust_log = os.environ.get("RUST_LOG", "info")
    env = dict(os.environ, RUST_LOG=f"{rust_log},re_viewer::headless=warn")
    tmp = None
    try:
        try:
            proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=log_fd, stderr=subprocess.STDOUT,
                                    start_new_session=True, env=env)
        except OSError as err:
            raise RuntimeError(f"cannot start the rerun viewer {exe}: {err}") from None
        try:
            client = _connect(proc, port, deadline, log_path)
            rec = _open_recording(client, proc, rec_path, timeline, deadline, timeout_s, log_path)
            tl = next(tl for tl in rec.timelines if tl.name == timeline)
            start, end = (tl.start or 0) * 1e-9, (tl.end or 0) * 1e-9
            if not (start - 1e-9 <= t <= end + 1e-9):
                raise ValueError(f"{t:g} s is outside the recording's {timeline} range {start:g} .. {end:g} s")
            client.set_time(timeline, duration=t, play_state="paused", recording=rec.store_id)
            png = _settled_screenshot(client, max(width, height), deadline)
        except ConnectionError as err:                 # a call while loading or rendering: did the viewer die?
            raise _viewer_gone(proc, log_path) or RuntimeError(
                f"the headless rerun viewer stopped answering: {str(err).splitlines()[0][:200]}") from None
        finally:
            _kill_group(proc)

        img = Image.open(io.BytesIO(png))
        img.load()
        img = img.convert("RGB")
        if img.size != (width, height):
            img = img.resize((width, height), Image.LANCZOS)
        fd, tmp_name = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".part", dir=out.parent)
        os.close(fd)
        tmp = Path(tmp_name)
        img.save(tmp, format="PNG")
        os.replace(tmp, out)
        tmp = None
        return out
    finally:
        os.close(log_fd)
        log_path.unlink(missing_ok=True)
        if tmp is not None:
            tmp.unlink(missing_ok=True)


def _seconds(text: str) -> float:
    s = str(text).strip()
    for suffix in (" s", "s"):
        if s.endswith(suffix):
            s = s[: -len(suffix)].strip()
            break
    return float(s)


def snapshot_command(recording, at, out, width: int = 1280, height: int = 720, timeout: float = 60.0) -> int:
    """``elisa-twin snapshot RECORDING.rrd --at T --out FILE.png`` (its options are declared in the
    `elisa-twin` command registry): 0 on success, 2 on a usage error (missing file, bad time) or a missing
    setup (no Vulkan: the packages to install), 1 if the viewer fails otherwise. Errors are one line
    ``error: ...`` on stderr, as for every ``elisa-twin`` command (viz does not import elisa_twin, so not
    its UserError). ``at``: seconds, a number or text such as ``"2 s"``."""

    def fail(code: int, msg: str) -> int:
        print(f"error: {msg}", file=sys.stderr)
        return code

    try:
        at = _seconds(at)
    except ValueError:
        return fail(2, f"--at: not a time in seconds: {at!r}")
    if not Path(recording).is_file():
        return fail(2, f"no such recording: {recording}")
    try:
        path = snapshot(recording, at, out, width=width, height=height, timeout_s=timeout)
    except (FileNotFoundError, ValueError, ViewerCannotRender) as e:
        return fail(2, str(e))
    except RuntimeError as e:
        return fail(1, str(e))
    print(f"wrote {path}")
    return 0
