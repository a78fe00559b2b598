"""numba's kernel cache is keyed by the sources (actuators/numba_cache.py): an edit of any kernel module,
including one that only defines constants another kernel reads, gives a fresh cache folder; each package's
kernels go to the folder of the sources they use, whatever was imported first."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import actuators
from actuators.numba_cache import sources_digest

ROOT = Path(actuators.__file__).resolve().parents[1]


def test_the_digest_follows_every_source_file(tmp_path):
    pkgs = [tmp_path / "actuators", tmp_path / "elisa_twin"]
    for pkg in pkgs:
        (pkg / "sub").mkdir(parents=True)
        (pkg / "sub" / "consts.py").write_text("N = 15\n")
    before = sources_digest(*pkgs)
    assert sources_digest(*pkgs) == before                       # deterministic
    assert sources_digest(pkgs[0]) != before                     # the packages it covers are part of the key
    (tmp_path / "actuators" / "sub" / "consts.py").write_text("N = 16\n")
    assert sources_digest(*pkgs) != before
    (tmp_path / "actuators" / "sub" / "consts.py").write_text("N = 15\n")
    assert sources_digest(*pkgs) == before
    (tmp_path / "elisa_twin" / "notes.txt").write_text("not a source")
    assert sources_digest(*pkgs) == before


def _cache_paths(env, first="") -> list[str]:
    code = (f"{first}import os, elisa_twin, elisa_twin.sim.plant as p, actuators.hydraulics as h; "
            "print(os.environ.get('NUMBA_CACHE_DIR', '')); "
            "print(p.plant_step._cache._cache_path); print(h.hla_substeps._cache._cache_path)")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    return out.split()


def test_each_package_caches_by_the_sources_it_uses_unless_the_user_names_a_folder(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path / "cache")
    base = tmp_path / "cache" / "elisa-twin" / "numba"
    both = str(base / sources_digest(ROOT / "actuators", ROOT / "elisa_twin"))
    leaf = str(base / sources_digest(ROOT / "actuators"))
    # numba imported before the packages, too; actuators' kernels defined before elisa_twin is imported (a
    # leaf library used alone) go to its own sources' folder, those defined after to elisa_twin's
    for first, hydraulics in (("", both), ("import numba; ", both), ("import numba, actuators.hydraulics; ", leaf)):
        cache_dir, plant_path, hydraulics_path = _cache_paths(env, first)
        assert cache_dir == both and plant_path.startswith(both + os.sep), first
        assert hydraulics_path.startswith(hydraulics + os.sep), first
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "mine")
    cache_dir, plant_path, hydraulics_path = _cache_paths(env)
    assert cache_dir == str(tmp_path / "mine") and plant_path.startswith(cache_dir) and hydraulics_path.startswith(cache_dir)
