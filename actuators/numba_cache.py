"""Where numba keeps the compiled kernels: a folder keyed by the source of every kernel module they use.

numba's on-disk cache (`@njit(cache=True)`) revalidates a kernel by the modification time of the one file
that defines it; what it takes from other files (the module constants it reads, e.g. the EMA parameter
offsets built from `bldc_motor.MOT_N_PARAMS`, and the kernels it calls, compiled into it) is frozen into
the cached machine code. After an edit of such a file a stale kernel runs with the old layout: seen as a
"division by zero" divergence when `MOT_N_PARAMS` grew by one. Generated layouts (layout.py) keep a record's
indices from drifting from its packing; they do not stop numba from serving code compiled with the old
ones. So, unless the user sets NUMBA_CACHE_DIR, each package points the cache at

    $XDG_CACHE_HOME (or ~/.cache) / elisa-twin / numba / <sha256 of the sources of the packages it uses>[:16]

when it is imported, before its kernels are defined: `actuators` at its own sources (a leaf library: its
kernels use nothing else), `elisa_twin` at its and `actuators`' (a checkout hashes in ~2 ms). numba may
already be imported (numba reads the folder when a kernel is defined; `configure` reloads its config).
Kernels defined before, a user's, stay where numba put them. If the folder cannot be made, numba's default
(__pycache__ next to the sources) stays. Old folders are not pruned: each is a few MB
(`rm -rf ~/.cache/elisa-twin/numba` is always safe).
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

_ours: str | None = None      # the folder configure() set (the user's NUMBA_CACHE_DIR is any other)


def sources_digest(*packages: Path) -> str:
    """sha256 over the relative paths and contents of the .py files of the package folders, 16 hex digits."""
    h = hashlib.sha256()
    for folder in packages:
        for path in sorted(folder.rglob("*.py")):
            h.update(str(path.relative_to(folder.parent)).encode())
            h.update(path.read_bytes())
    return h.hexdigest()[:16]


def configure(*packages: Path) -> None:
    """Point numba's cache at the folder of the packages' digest (for the kernels defined from now on)."""
    global _ours
    current = os.environ.get("NUMBA_CACHE_DIR")
    if current is not None and current != _ours:
        return                                   # the user's choice
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    try:
        folder = base / "elisa-twin" / "numba" / sources_digest(*(Path(p).resolve() for p in packages))
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return
    if not os.access(folder, os.W_OK):
        return
    _ours = os.environ["NUMBA_CACHE_DIR"] = str(folder)
    if "numba" in sys.modules:
        from numba.core import config
        config.reload_config()
