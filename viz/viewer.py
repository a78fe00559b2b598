"""Finding and starting the rerun viewer binary (shared by :mod:`viz.live` and :mod:`viz.snapshot`)."""

from __future__ import annotations

import importlib.util
import os
import shutil
import socket
import time
from pathlib import Path
from urllib.parse import urlsplit

__all__ = ["viewer_binary", "free_port", "grpc_url", "host_port", "wait_for_port", "port_open"]

DEFAULT_PORT = 9876


def viewer_binary() -> str:
    """Path of the real rerun viewer executable (``rerun_cli/rerun`` of rerun-sdk), else ``rerun`` on PATH.

    The ``rerun`` console script is a Python shim that forks the real binary; killing the shim orphans the
    viewer, so the real one is preferred. Raises RuntimeError if neither exists.
    """
    spec = importlib.util.find_spec("rerun_cli")
    if spec is not None and spec.origin:
        exe = Path(spec.origin).parent / "rerun"
        if exe.is_file() and os.access(exe, os.X_OK):
            return str(exe)
    exe = shutil.which("rerun")
    if exe:
        return exe
    raise RuntimeError("the rerun viewer binary was not found (package rerun-sdk, module rerun_cli); "
                       "install rerun-sdk 0.41 in this environment")


def free_port(host: str = "127.0.0.1") -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


def grpc_url(addr: str | int) -> str:
    """A ``rerun+http://HOST:PORT/proxy`` URL from a port, ``HOST:PORT`` or a full rerun URL."""
    if isinstance(addr, int) or str(addr).isdigit():
        return f"rerun+http://127.0.0.1:{int(addr)}/proxy"
    addr = str(addr).strip()
    if "://" not in addr:
        return f"rerun+http://{addr}/proxy"
    parts = urlsplit(addr)
    if parts.scheme not in ("rerun", "rerun+http", "rerun+https"):
        raise ValueError(f"bad rerun URL {addr!r}: the scheme must be rerun://, rerun+http:// or rerun+https://")
    if parts.path not in ("/proxy", ""):
        raise ValueError(f"bad rerun URL {addr!r}: the path must be /proxy")
    return addr if parts.path == "/proxy" else addr.rstrip("/") + "/proxy"


def host_port(url: str) -> tuple[str, int]:
    parts = urlsplit(url)
    default = 443 if parts.scheme == "rerun+https" else DEFAULT_PORT
    return parts.hostname or "127.0.0.1", parts.port or default


def port_open(host: str, port: int, timeout_s: float = 1.0) -> bool:
    try:
        with socket.create_connection((host, port), timeout=timeout_s):
            return True
    except OSError:
        return False


def wait_for_port(host: str, port: int, timeout_s: float, proc=None) -> bool:
    """Wait until something listens on host:port (False on timeout or if ``proc`` exited)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc is not None and proc.poll() is not None:
            return False
        if port_open(host, port, 0.2):
            return True
        time.sleep(0.05)
    return False
