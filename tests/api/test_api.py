"""The Python API (elisa_twin/__init__.py, api.py): run, inspect, plot, save/load, compare, and the
README's Python example, executed."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import elisa_twin as et
from elisa_twin.errors import UserError

README = Path(__file__).resolve().parents[2] / "README.md"


@pytest.fixture(scope="module")
def short_run():
    return et.run("sine-5kN-2Hz", duration=1.0, progress=False)


def test_run_explains_itself_and_its_signals_carry_units(short_run):
    r = short_run
    assert "sine-5kN-2Hz" in repr(r) and r.summary["sim_time_s"] == pytest.approx(1.0)
    assert r.units["force_hla"] == "N" and r.units["p1"] == "Pa"
    assert r["time"][-1] == pytest.approx(1.0)
    assert r.events["touchdown"] == pytest.approx(r.summary["events_s"]["touchdown"])
    assert r.params["rig"]["name"] == "baseline"
    if importlib.util.find_spec("pandas") is not None:       # an optional dependency
        assert list(r.to_pandas().columns) == r.signals.column_names


def test_save_load_round_trip_is_exact_and_compares_equal(short_run, tmp_path):
    out = short_run.save(tmp_path / "a")
    assert {p.name for p in out.iterdir()} == {"signals.parquet", "summary.json", "params.resolved.toml",
                                               "recording.rrd"}
    loaded = et.Run.load(out)
    for name in short_run.signals.column_names:
        assert np.array_equal(loaded[name], short_run[name]), name
    assert loaded.compare(short_run)["ok"]
    loaded.save(tmp_path / "b")                                   # a loaded run saves its four files too
    assert (tmp_path / "b" / "signals.parquet").read_bytes() == (out / "signals.parquet").read_bytes()
    assert (tmp_path / "b" / "recording.rrd").is_file()


def test_plot_has_the_default_views_or_the_named_signals(short_run):
    fig = short_run.plot()
    assert [a.get_ylabel().split("\n")[0] for a in fig.axes][:2] == ["force", "hydraulic pressures"]
    fig = short_run.plot(["force_cmd", "load_cell_force"], t=(0.2, 0.8))
    assert len(fig.axes) == 2
    x = fig.axes[0].lines[0].get_xdata()
    assert x.min() >= 0.2 and x.max() <= 0.8
    with pytest.raises(UserError, match="no signal 'nope'"):
        short_run.plot(["nope"])


def test_rig_diff_and_overrides():
    six = et.load_rig("six-disks")
    rows = et.load_rig("baseline").diff(six)
    assert ("inertia_disks.count", 4, 6, "") in rows
    assert et.load_rig("baseline", set={"drum.diameter": "2.2 m"}).drum.diameter == pytest.approx(2.2)
    assert et.load_scenario("landing-dry-55", set={"surface": "wet_asphalt"}).surface == "wet_asphalt"
    with pytest.raises(UserError, match="duration"):
        et.run("sine-5kN-2Hz", duration=-1)


def test_version_and_the_plot_command(short_run, tmp_path):
    assert re.fullmatch(r"\d+\.\d+\.\d+.*", et.__version__)
    cli = [sys.executable, "-m", "elisa_twin.cli"]
    proc = subprocess.run([*cli, "--version"], capture_output=True, text=True)
    assert proc.returncode == 0 and et.__version__ in proc.stdout
    run_dir = short_run.save(tmp_path / "run", rerun=False)
    proc = subprocess.run([*cli, "plot", str(run_dir), "--signals", "force_cmd,force_hla", "--out",
                           str(tmp_path / "f.png")], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "f.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    proc = subprocess.run([*cli, "plot", str(run_dir), "--signals", "nope"], capture_output=True, text=True)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1 and "nope" in proc.stderr


def test_a_stepped_twin_gives_the_runs_bits(short_run):
    """et.twin takes run's arguments; reset, stepped to the end by advance_to, its signals are run's, bit for bit."""
    from elisa_twin.io.outputs import signals_table
    twin = et.twin("sine-5kN-2Hz")
    twin.reset(duration=1.0)
    out = twin.step(10)                          # ten 1 ms periods: the last row recorded is the tick at 9 ms
    assert twin.time == pytest.approx(0.010) and out["time"] == pytest.approx(0.009)
    twin.advance_to(1.0)
    assert signals_table(twin.result()).equals(short_run.signals)
    with pytest.raises(UserError, match="unknown scenario 'no-such-scenario'"):
        et.twin("no-such-scenario")


def test_the_readme_python_example_runs(tmp_path, monkeypatch):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert blocks, "the README has a Python example"
    monkeypatch.chdir(tmp_path)
    for code in blocks:
        exec(compile(code, "README.md", "exec"), {"__name__": "readme"})
    assert (tmp_path / "sine.png").is_file()


def test_sweep_from_a_dict_gives_a_table_and_a_plot(tmp_path):
    sw = et.sweep({"scenario": "sine-5kN-2Hz", "duration": "0.6 s", "rerun": False,
                   "grid": {"tire.stiffness": ["1.4 MN/m", "1.8 MN/m"]}}, out=tmp_path / "sw", workers=1,
                  progress=False)
    assert sw.info["cases"] == 2 and not sw.info["failed"] and "2 cases" in repr(sw)
    k = sw.table.column("tire.stiffness").to_pylist()
    peak = sw.table.column("peak_tire_force_n").to_pylist()
    assert sorted(k) == [1.4e6, 1.8e6] and all(p > 0 for p in peak)
    fig = sw.plot(["peak_tire_force_n"])
    assert fig.axes[0].get_xlabel() == "tire.stiffness"
    with pytest.raises(UserError, match="not a sweep table"):
        et.sweep({"scenario": object()}, out=tmp_path / "bad")


@pytest.mark.slow
def test_analyses_return_results_that_plot(tmp_path):
    """closed_loop -> capability on the blocked load (two tones, quick), and gear_response: each an
    Analysis with its document, its files and a Figure (margins: same shape, tested by its CLI)."""
    cl = et.closed_loop(fixture="locked", amplitudes=[5e3], freqs=[1.0, 5.0], quick=True, out=tmp_path / "cl",
                        workers=1)
    assert cl["fixture"] == "locked" and len(cl["cases"]) == 2 and (tmp_path / "cl" / "closed_loop.json").is_file()
    assert len(cl.plot().axes) == 2
    cap = et.capability(cl, out=tmp_path / "cap")
    assert "x0_max_m" in cap.doc and len(cap.plot().axes) == 3
    g = et.gear_response(out=tmp_path / "g")
    assert 2.0 < g["first_resonance_hz"] < 2.3 and g.plot().axes
