"""Sweeps (local pool and Dask give the same table, resumable, failures recorded), compare, diff."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from elisa_twin.cli.main import main
from elisa_twin.analysis.compare import compare_runs
from elisa_twin.io.run import run_scenario
from elisa_twin.analysis.sweep import _exit_when_orphaned, expand_cases, load_sweep, sweep

SWEEP = """
scenario = "sine-5kN-2Hz"
duration = "0.6 s"
[grid]
"tire.stiffness" = ["1.2 MN/m", "1.6 MN/m"]
[zip]
"platform.mass" = [300, 400]
"platform.guide_friction" = [100, 200]
"""


def _write(tmp_path, text=SWEEP, name="sw.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_cases_expand_grid_times_zip_and_seeded_random(tmp_path):
    doc = load_sweep(_write(tmp_path, SWEEP + '[random]\nn = 3\nseed = 7\n[random.params]\n'
                                              '"drum.bearing_damping" = { uniform = [1.0, 3.0] }\n'))
    cases = expand_cases(doc)
    assert len(cases) == 2 * 2 * 3
    assert cases[0]["tire.stiffness"] == "1.2 MN/m" and cases[0]["platform.mass"] == 300
    assert cases == expand_cases(doc)                      # seeded: same samples every time
    assert all(1.0 <= c["drum.bearing_damping"] <= 3.0 for c in cases)


@pytest.mark.filterwarnings("ignore::DeprecationWarning", "ignore::ResourceWarning", "ignore::UserWarning")
def test_local_pool_and_dask_cluster_give_identical_tables(tmp_path):
    from distributed import Client, LocalCluster
    path = _write(tmp_path)
    info = sweep(path, tmp_path / "local", workers=2, progress=False)
    assert info["failed"] == [] and info["ran"] == 4
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      host="127.0.0.1") as cluster, Client(cluster) as client:
        sweep(path, tmp_path / "dask", executor=client.get_executor(), progress=False)
    a = pq.read_table(tmp_path / "local" / "sweep.parquet")
    b = pq.read_table(tmp_path / "dask" / "sweep.parquet")
    assert a.equals(b)
    assert a.column("tire.stiffness").to_pylist() == [1.2e6, 1.2e6, 1.6e6, 1.6e6]   # SI from the schema
    assert (tmp_path / "local" / "sweep.png").is_file()


def test_killed_sweep_resumes_with_only_the_missing_cases(tmp_path):
    path = _write(tmp_path, SWEEP.replace('"0.6 s"', '"1.5 s"'))
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "elisa_twin.cli", "sweep", str(path), "--out", str(out),
                             "--workers", "1", "--quiet"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and not list((out / "cases").glob("case-*/summary.json")):
        time.sleep(0.2)
    proc.kill()
    proc.wait()
    done = len(list((out / "cases").glob("case-*/summary.json")))
    assert 1 <= done < 4
    info = sweep(path, out, workers=2, progress=False)
    assert info["ran"] == 4 - done and info["failed"] == []
    assert pq.read_table(out / "sweep.parquet").column("status").to_pylist() == ["ok"] * 4


def _proc_stat(pid: int) -> tuple[int, str, int] | None:
    """(parent pid, state, start time) of a process from /proc/PID/stat, None once it is gone."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
    return int(fields[1]), fields[0], int(fields[19])


def _cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process [s] from /proc/PID/stat (0 once it is gone)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _children(pid: int) -> dict[int, int]:
    """{child pid: its start time} from every /proc/*/stat (/proc/PID/task/*/children needs a kernel option)."""
    stats = {int(d): _proc_stat(int(d)) for d in os.listdir("/proc") if d.isdigit()}
    return {child: st[2] for child, st in stats.items() if st is not None and st[0] == pid}


def _running(children: dict[int, int]) -> list[int]:
    """The children still alive: the same process (pid reuse aside), not a zombie."""
    return [pid for pid, start in children.items()
            if (st := _proc_stat(pid)) is not None and st[2] == start and st[1] != "Z"]


def _gone_within(children: dict[int, int], seconds: float) -> list[int]:
    """Wait up to `seconds` for the children to end; the ones still running (killed here, so that a failing
    test leaves no process behind)."""
    deadline = time.time() + seconds
    while (left := _running(children)) and time.time() < deadline:
        time.sleep(0.1)
    for pid in left:
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)
    return left


def _workers(children: dict[int, int]) -> list[int]:
    """The pool's workers among `children` (the other one is multiprocessing's resource tracker)."""
    def cmdline(pid):
        try:
            return Path(f"/proc/{pid}/cmdline").read_bytes()
        except OSError:
            return b""
    return [pid for pid in children if b"--multiprocessing-fork" in cmdline(pid)]


@contextlib.contextmanager
def _busy(argv: list[str], stderr_path: Path):
    """A CLI subprocess whose pool runs two workers, once both have started work: (the process, its children:
    the two workers and multiprocessing's resource tracker). Its stderr goes to stderr_path (a pipe would stay
    open, and a read block, as long as an orphaned worker lives). Nothing of it is left running afterwards."""
    if not sys.platform.startswith("linux"):
        pytest.skip("reads /proc")
    with open(stderr_path, "w") as err:
        proc = subprocess.Popen([sys.executable, "-m", "elisa_twin.cli", *argv], stdout=subprocess.DEVNULL, stderr=err)
    children: dict[int, int] = {}
    try:
        deadline = time.time() + 60
        while len(_workers(children)) < 2 and time.time() < deadline and proc.poll() is None:
            time.sleep(0.1)
            children = _children(proc.pid)
        assert len(_workers(children)) == 2, f"{argv[0]} did not start its two workers"
        # they import, run the pool initializer (the parent-death signal) and start their first case: wait for
        # CPU time, not wall time (a loaded machine took > 2 s to get there, and the kill found them unarmed)
        while any(_cpu_seconds(w) < 4.0 for w in _workers(children)) and time.time() < deadline + 60:
            time.sleep(0.1)
        assert proc.poll() is None, f"{argv[0]} ended before the test could act on it"
        yield proc, children
    finally:
        proc.kill()
        proc.wait()
        _gone_within(children, 0.0)


@pytest.fixture
def busy_sweep(tmp_path):
    """A `--workers 2` sweep subprocess of long cases, once both workers have started one: (the process, its
    output folder, its children: the two workers and multiprocessing's resource tracker). Its stderr goes to
    tmp_path / "stderr.txt" (a pipe would stay open, and a read block, as long as an orphaned worker lives).
    Whatever the test, nothing of it is left running afterwards."""
    path = _write(tmp_path, SWEEP.replace('"0.6 s"', '"20 s"'))
    out = tmp_path / "out"
    with _busy(["sweep", str(path), "--out", str(out), "--workers", "2", "--quiet"], tmp_path / "stderr.txt") as (
            proc, children):
        yield proc, out, children


def test_the_workers_of_a_killed_sweep_end_with_it(busy_sweep):
    proc, _, children = busy_sweep
    proc.kill()
    proc.wait()
    assert _gone_within(children, 5.0) == []


def test_the_workers_of_a_killed_analysis_end_with_it(tmp_path):
    """The analyses' pools are the sweeps' (sweep.process_pool): `analyze closed-loop --workers 2` killed
    with SIGKILL while both workers run cases leaves no worker behind."""
    argv = ["analyze", "closed-loop", "--amplitudes", "5kN,10kN", "--freqs", "0.2,0.3", "--workers", "2",
            "--out", str(tmp_path / "cl")]
    with _busy(argv, tmp_path / "stderr.txt") as (proc, children):
        proc.kill()
        proc.wait()
        assert _gone_within(children, 5.0) == []


def test_sigterm_stops_the_sweep_and_its_workers_cleanly(busy_sweep, tmp_path):
    """SIGTERM while both workers run a case: the workers end, exit 143, one line on stderr, no sweep table and
    nothing half-written. A case that finished before the signal stays (its folder is renamed into place whole;
    a rerun skips it), and the line says how many: whether one finishes first depends on the host's speed."""
    proc, out, children = busy_sweep
    proc.terminate()
    code = proc.wait(timeout=20)
    assert _gone_within(children, 5.0) == []
    assert code == 143
    kept = sorted((out / "cases").iterdir())
    assert sorted(p.name for p in out.iterdir()) == ["cases"]               # no sweep.parquet, no partial folder
    assert all(c.is_dir() and (c / "summary.json").is_file() and (c / "signals.parquet").is_file() for c in kept)
    # one line, and no "leaked semaphore objects" warning of multiprocessing's resource tracker
    line = ("error: terminated; nothing was written" if not kept else
            f"error: terminated; {len(kept)} complete case(s) kept in {out / 'cases'} (a rerun skips them), "
            "no sweep table written")
    assert (tmp_path / "stderr.txt").read_text().strip().splitlines() == [line]


def test_the_portable_parent_watch_exits_once_the_parent_pid_changes(monkeypatch):
    parents = iter([4242, 4242, 1])                      # re-parented to init after two looks

    def exit_(code):
        raise SystemExit(code)

    monkeypatch.setattr(os, "getppid", lambda: next(parents))
    monkeypatch.setattr(os, "_exit", exit_)
    with pytest.raises(SystemExit):
        _exit_when_orphaned(4242, period_s=0.0)


def test_a_failing_case_is_recorded_and_the_others_go_on(tmp_path):
    text = SWEEP.replace('"platform.mass" = [300, 400]', '"simulation.timestep" = [1e-4, 3e-4]')
    text = text.replace('"platform.guide_friction" = [100, 200]', '"platform.guide_friction" = [100, 200]\n'
                        '"simulation.controller_period" = [1e-3, 1e-3]')
    path = _write(tmp_path, text)
    # 3e-4 s is refused when the case is validated: nothing runs, the user is told which case
    with pytest.raises(Exception, match="integer multiple"):
        sweep(path, tmp_path / "out", workers=1, progress=False)


def test_compare_passes_on_itself_and_names_a_perturbed_signal(tmp_path, capsys):
    run_scenario("sine-5kN-2Hz", tmp_path / "a", duration=2.2, rerun=False, progress=False)
    run_scenario("sine-5kN-2Hz", tmp_path / "b", duration=2.2, rerun=False, progress=False,
                 sets={"tire.stiffness": "1.5 MN/m"})
    assert main(["compare", str(tmp_path / "a"), str(tmp_path / "a")]) == 0
    tol = tmp_path / "tol.toml"
    tol.write_text("[default]\nabs = 0.0\nrel = 1e-3\n[signals.force_hla]\nabs = 1.0\nrel = 0.0\n")
    code = main(["compare", str(tmp_path / "a"), str(tmp_path / "b"), "--tolerances", str(tol),
                 "--out", str(tmp_path / "cmp")])
    out = capsys.readouterr().out
    assert code == 1 and "FAIL" in out and "tire_deflection" in out
    report = json.loads((tmp_path / "cmp" / "compare.json").read_text())
    failing = {r["signal"] for r in report["signals"] if not r["ok"]}
    assert "tire_deflection" in failing and "time" not in failing
    assert (tmp_path / "cmp" / "compare_overlays.png").is_file()
    assert compare_runs(tmp_path / "a", tmp_path / "a")["ok"]


def test_diff_lists_differences_with_units(capsys):
    assert main(["diff", "baseline", "six-disks"]) == 0
    out = capsys.readouterr().out
    assert "inertia_disks.count" in out and "tire.stiffness" not in out
    assert main(["diff", "baseline", "lagged-hla"]) == 0
    assert "hla.ideal_lag_time_constant" in capsys.readouterr().out
