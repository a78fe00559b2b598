"""Import every module of the packages on its own, each in a fresh interpreter, and list those that fail.

    .venv/bin/python tools/import_each.py        # exit 1 if any module fails to import by itself

A module that imports only after another one has been imported hides an import-order dependency (or a
cycle held apart by import order); the static cycle check is tests/system/test_system_import_graph.py.
"""

from __future__ import annotations

import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("elisa_twin", "actuators", "viz")
SKIP = {"elisa_twin.cli.__main__"}            # runs the command line when imported


def modules() -> list[str]:
    names = []
    for pkg in PACKAGES:
        for f in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(f.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            names.append(".".join(parts))
    return [n for n in names if n not in SKIP]


def import_alone(name: str) -> str | None:
    proc = subprocess.run([sys.executable, "-c", f"import {name}"], cwd=ROOT, capture_output=True, text=True)
    return None if proc.returncode == 0 else (proc.stderr.strip().splitlines() or ["?"])[-1]


def main() -> int:
    names = modules()
    with ThreadPoolExecutor(max_workers=2) as pool:
        errors = dict(zip(names, pool.map(import_alone, names)))
    failed = {n: e for n, e in errors.items() if e is not None}
    for n, e in failed.items():
        print(f"{n}: {e}")
    print(f"{len(names) - len(failed)} of {len(names)} modules import on their own")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
