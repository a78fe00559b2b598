"""Where numba keeps the compiled kernels: a folder keyed by the source of every kernel module.

numba's on-disk cache (`@njit(cache=True)`) revalidates a kernel by the modification time of the one file
that defines it; the module constants it reads from other files (e.g. the EMA parameter offsets built from
`bldc_motor.MOT_N_PARAMS`, the state indices) are frozen into the cached machine code. After an edit of
such a file a stale kernel runs with the old layout: seen as a "division by zero" divergence when
`MOT_N_PARAMS` grew by one. So, unless the user sets NUMBA_CACHE_DIR, the cache lives in

    NUMBA_CACHE_DIR = $XDG_CACHE_HOME (or ~/.cache) / elisa-twin / numba / <sha256 of the sources>[:16]

where the sources are every .py file of the `actuators` and `elisa_twin` packages (a checkout hashes in
~2 ms). Set before numba is first imported (by both packages' __init__); if numba was imported already, or
the folder cannot be made, numba's default (__pycache__ next to the sources) stays. Old folders are not
pruned: each is a few MB (`rm -rf ~/.cache/elisa-twin/numba` is always safe).
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

_PACKAGES = ("actuators", "elisa_twin")


def sources_digest(root: Path) -> str:
    """sha256 over the relative paths and contents of the packages' .py files under root, 16 hex digits."""
    h = hashlib.sha256()
    for pkg in _PACKAGES:
        for path in sorted((root / pkg).rglob("*.py")):
            h.update(str(path.relative_to(root)).encode())
            h.update(path.read_bytes())
    return h.hexdigest()[:16]


def configure() -> None:
    if "NUMBA_CACHE_DIR" in os.environ or "numba" in sys.modules:
        return
    root = Path(__file__).resolve().parents[1]
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    try:
        folder = base / "elisa-twin" / "numba" / sources_digest(root)
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return
    if os.access(folder, os.W_OK):
        os.environ["NUMBA_CACHE_DIR"] = str(folder)
