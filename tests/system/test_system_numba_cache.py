"""numba's kernel cache is keyed by the sources (actuators/numba_cache.py): an edit of any kernel module,
including one that only defines constants another kernel reads, gives a fresh cache folder."""

from __future__ import annotations

import os
import subprocess
import sys

from actuators.numba_cache import sources_digest


def test_the_digest_follows_every_source_file(tmp_path):
    for pkg in ("actuators", "elisa_twin"):
        (tmp_path / pkg / "sub").mkdir(parents=True)
        (tmp_path / pkg / "sub" / "consts.py").write_text("N = 15\n")
    before = sources_digest(tmp_path)
    assert sources_digest(tmp_path) == before                       # deterministic
    (tmp_path / "actuators" / "sub" / "consts.py").write_text("N = 16\n")
    assert sources_digest(tmp_path) != before
    (tmp_path / "actuators" / "sub" / "consts.py").write_text("N = 15\n")
    assert sources_digest(tmp_path) == before
    (tmp_path / "elisa_twin" / "notes.txt").write_text("not a source")
    assert sources_digest(tmp_path) == before


def _cache_dir(env) -> str:
    code = "import elisa_twin, os; print(os.environ.get('NUMBA_CACHE_DIR', ''))"
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout.strip()


def test_the_cache_folder_is_named_by_the_digest_unless_the_user_names_one(tmp_path):
    from pathlib import Path
    import actuators
    root = Path(actuators.__file__).resolve().parents[1]
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path / "cache")
    assert _cache_dir(env) == str(tmp_path / "cache" / "elisa-twin" / "numba" / sources_digest(root))
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "mine")
    assert _cache_dir(env) == str(tmp_path / "mine")
