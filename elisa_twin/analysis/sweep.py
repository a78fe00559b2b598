"""Parameter sweeps: a scenario over a grid, zipped lists or seeded random samples of rig/scenario keys.

A sweep file (TOML):

    scenario = "landing-dry-55"
    duration = "8 s"                  # optional: shorter than the scenario
    rerun = false                     # recordings per case (default off)
    [grid]                            # cartesian product of the axes
    "inertia_disks.count" = [2, 4, 6]
    [zip]                             # lists walked together (one axis of the product)
    "tire.stiffness" = ["1.4 MN/m", "1.6 MN/m"]
    "tire.damping"   = [1000, 1200]
    [random]                          # Monte Carlo: n samples per grid point, seeded
    n = 8
    seed = 1
    [random.params]
    "drum.bearing_damping" = { uniform = [1.0, 3.0] }     # SI numbers
    "platform.guide_friction" = { normal = [150.0, 20.0] }
    [plot]
    x = "inertia_disks.count"         # swept key on the x axis (default: the first grid key)
    hue = "tire.stiffness"            # one line per value (optional)
    figures = ["stopping_distance_m", "stopping_time_s"]

Keys are the `--set` keys of `elisa-twin run` (rig keys, or `scenario.` keys). Cases run on a
`concurrent.futures.Executor`: a local process pool by default, or a Dask cluster
(`--cluster tcp://HOST:PORT`, `pip install "elisa-twin[cluster]"`) through the same interface.
Each case writes `cases/<case_id>/` (a normal run folder); `sweep.parquet` has one row per case
(its swept values, in SI where the key has a unit, and its summary figures; wall-clock figures are
left out so the table is deterministic) and `sweep.png` plots the figures against the swept keys.
Re-running skips complete cases (summary.json of the same case present); a failed or crashed case
is recorded with its error and retried on the next run. The local pool's workers end with the sweep
process however it ends (SIGKILL included); interrupted (Ctrl-C, SIGTERM), it stops them at once.
"""

from __future__ import annotations

import ctypes
import hashlib
import itertools
import json
import math
import multiprocessing
import os
import shutil
import signal
import sys
import threading
import time
import traceback
from concurrent.futures import Executor, Future, ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from elisa_twin.errors import UserError
from elisa_twin.model.params import read_toml

RESERVED = {"scenario", "duration", "rerun", "grid", "zip", "random", "plot"}
NON_DETERMINISTIC = {"wall_time_s", "realtime_factor"}
PR_SET_PDEATHSIG = 1               # <linux/prctl.h>
PARENT_POLL_S = 0.5                # the portable watch on the parent: how often it looks


# ---------------------------------------------------------------------------------------------------
# the sweep file

def _check_list(value, file, key):
    if not isinstance(value, list) or not value:
        raise UserError("must be a non-empty list", file=file, key=key)
    return value


def load_sweep(path: str | Path) -> dict:
    path = Path(path)
    doc = read_toml(path)
    file = str(path)
    for key in doc:
        if key not in RESERVED:
            raise UserError("unknown key", file=file, key=key)
    if not isinstance(doc.get("scenario"), str):
        raise UserError("missing key (a scenario name or path)", file=file, key="scenario")
    for key in ("grid", "zip", "random", "plot"):
        if key in doc and not isinstance(doc[key], dict):
            raise UserError("must be a table", file=file, key=key)
    grid = doc.get("grid", {})
    zipped = doc.get("zip", {})
    for k, v in grid.items():
        _check_list(v, file, f"grid.{k}")
    lengths = {len(_check_list(v, file, f"zip.{k}")) for k, v in zipped.items()}
    if len(lengths) > 1:
        raise UserError("zipped lists must have equal lengths", file=file, key="zip")
    rnd = doc.get("random")
    if rnd is not None:
        for k in rnd:
            if k not in ("n", "seed", "params"):
                raise UserError("unknown key", file=file, key=f"random.{k}")
        if not isinstance(rnd.get("n"), int) or rnd["n"] < 1:
            raise UserError("must be an integer >= 1", file=file, key="random.n")
        if not isinstance(rnd.get("seed"), int) or rnd["seed"] < 0:
            raise UserError("must be an integer >= 0 (the random generator's seed)", file=file, key="random.seed")
        if not isinstance(rnd.get("params", {}), dict):
            raise UserError("must be a table", file=file, key="random.params")
        for k, dist in rnd.get("params", {}).items():
            if not isinstance(dist, dict) or len(dist) != 1 or next(iter(dist)) not in ("uniform", "normal", "choice"):
                raise UserError("must be {uniform=[lo, hi]}, {normal=[mean, std]} or {choice=[...]}",
                                file=file, key=f"random.params.{k}")
            kind, arg = next(iter(dist.items()))
            numbers = isinstance(arg, list) and len(arg) == 2 and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in arg)
            if kind == "choice" and not (isinstance(arg, list) and arg) or kind != "choice" and not numbers:
                raise UserError("must be a non-empty list" if kind == "choice" else "must be two finite numbers",
                                file=file, key=f"random.params.{k}.{kind}")
            if kind == "normal" and arg[1] < 0:
                raise UserError("the standard deviation must be >= 0", file=file, key=f"random.params.{k}.normal")
    overlap = set(grid) & set(zipped) | (set(grid) | set(zipped)) & set((rnd or {}).get("params", {}))
    if overlap:
        raise UserError("key swept twice", file=file, key=sorted(overlap)[0])
    if not grid and not zipped and not (rnd or {}).get("params"):
        raise UserError("nothing to sweep: give [grid], [zip] or [random.params]", file=file)
    plot = doc.get("plot", {})
    for k in plot:
        if k not in ("x", "hue", "figures"):
            raise UserError("unknown key", file=file, key=f"plot.{k}")
        if k != "figures" and not isinstance(plot[k], str):
            raise UserError("must be a swept key", file=file, key=f"plot.{k}")
    figures = plot.get("figures", [])
    if not (isinstance(figures, list) and all(isinstance(f, str) for f in figures)):
        raise UserError("must be a list of summary figure names", file=file, key="plot.figures")
    doc["_file"] = file
    doc["_dir"] = str(path.parent)
    return doc


def expand_cases(doc: dict) -> list[dict[str, Any]]:
    """The list of cases, each a dict of --set overrides, in a fixed order."""
    axes = [[{k: v} for v in values] for k, values in doc.get("grid", {}).items()]
    zipped = doc.get("zip", {})
    if zipped:
        keys = list(zipped)
        axes.append([dict(zip(keys, row)) for row in zip(*zipped.values())])
    base = [{k: v for part in combo for k, v in part.items()} for combo in itertools.product(*axes)] if axes else [{}]
    rnd = doc.get("random")
    if rnd is None:
        return base
    rng = np.random.default_rng(rnd["seed"])
    cases = []
    for point in base:
        for _ in range(rnd["n"]):
            sample = dict(point)
            for key, dist in rnd.get("params", {}).items():
                kind, arg = next(iter(dist.items()))
                if kind == "uniform":
                    sample[key] = float(rng.uniform(arg[0], arg[1]))
                elif kind == "normal":
                    sample[key] = float(rng.normal(arg[0], arg[1]))
                else:
                    sample[key] = arg[int(rng.integers(len(arg)))]
            cases.append(sample)
    return cases


def case_id(index: int, sets: dict) -> str:
    digest = hashlib.sha256(json.dumps(sets, sort_keys=True, default=str).encode()).hexdigest()[:10]
    return f"case-{index:04d}-{digest}"


# ---------------------------------------------------------------------------------------------------
# one case (runs in a worker process)

def run_case(scenario: str, sets: dict, duration: float | None, out: str, rerun: bool) -> dict:
    """Run one case into `out`; returns its summary or {'error': ...}. Never raises for a bad case."""
    from elisa_twin.io.run import run_scenario
    try:
        summary = run_scenario(scenario, Path(out), sets=sets, duration=duration, rerun=rerun, progress=False,
                               extra_summary={"sweep_case": sets})
        return {"summary": summary}
    except UserError as exc:
        return {"error": exc.one_line()}
    except Exception as exc:  # a bug in one case must not stop the others
        return {"error": f"{type(exc).__name__}: {exc}", "traceback": traceback.format_exc()}


def case_complete(out: Path, sets: dict) -> dict | None:
    """The summary of a finished case, or None when it must (re)run."""
    try:
        summary = json.loads((out / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    if summary.get("sweep_case") != json.loads(json.dumps(sets)) or not (out / "signals.parquet").is_file():
        return None
    return summary


# ---------------------------------------------------------------------------------------------------
# the local pool's workers end with the sweep process

def _end_with_parent(parent_pid: int) -> None:
    """Pool initializer: end this worker when the sweep process that started it dies, however it dies
    (SIGKILL included), instead of running on as an orphan. On Linux the kernel sends SIGTERM at the
    parent's death; elsewhere a daemon thread watches the parent pid. A parent already gone before
    this ran (the worker was re-parented) ends the worker at once."""
    if not _kernel_signals_parent_death(signal.SIGTERM):
        threading.Thread(target=_exit_when_orphaned, args=(parent_pid,), daemon=True,
                         name="sweep-parent-watch").start()
    if os.getppid() != parent_pid:
        os._exit(1)


def _kernel_signals_parent_death(sig: int) -> bool:
    """Ask Linux to send `sig` to this process when its parent dies (prctl PR_SET_PDEATHSIG); False where
    that is not available. The parent is the thread that spawned the worker: the sweep's main thread."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        return ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def _exit_when_orphaned(parent_pid: int, period_s: float = PARENT_POLL_S) -> None:
    """The portable watch: poll the parent pid, which changes when the parent dies; then exit at once."""
    while os.getppid() == parent_pid:
        time.sleep(period_s)
    os._exit(1)


def _stop_pool(pool: ProcessPoolExecutor) -> None:
    """End a local pool now: cancel the queued cases, SIGTERM the workers still running one and reap them
    (`shutdown()` alone would wait for the running cases and start the queued ones)."""
    workers = list((pool._processes or {}).values())    # no public way before Python 3.14's terminate_workers
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in workers:
        proc.terminate()
    for proc in workers:
        proc.join(timeout=5.0)


# ---------------------------------------------------------------------------------------------------

#: one thread per worker process: n workers on n cores, no oversubscription from numba's or BLAS's pools
_SINGLE_THREAD = ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


class InProcessExecutor(Executor):
    """Runs each submitted case at once in this process, one after the other: `sweep(..., executor=
    InProcessExecutor())` for debugging a case or in tests (a process pool costs seconds to start)."""

    def submit(self, fn, /, *args, **kwargs):
        future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - handed to the sweep as a pool would
            future.set_exception(exc)
        return future


def make_executor(workers: int | None, cluster: str | None):
    """(executor, closer). A local process pool, or a Dask cluster through the Executor interface.

    closer(abort=False) waits for the cases submitted; closer(abort=True) stops a local pool at once."""
    if cluster:
        try:
            from distributed import Client
        except ImportError:
            raise UserError('--cluster needs Dask: pip install "elisa-twin[cluster]"') from None
        try:
            client = Client(cluster, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise UserError(f"cannot reach the Dask scheduler at {cluster}: {exc}", file="--cluster") from None
        return client.get_executor(), lambda abort=False: client.close()
    pool = process_pool(workers or os.cpu_count() or 1)
    return pool, lambda abort=False: _stop_pool(pool) if abort else pool.shutdown()


def process_pool(workers: int) -> ProcessPoolExecutor:
    """A local pool of `workers` spawned processes, one thread each (`_SINGLE_THREAD`, inherited: a value
    the user set wins), that end with this process however it ends (`_end_with_parent`): the sweeps' and
    the analyses' pools."""
    for var in _SINGLE_THREAD:
        os.environ.setdefault(var, "1")
    return ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_end_with_parent, initargs=(os.getpid(),))


@contextmanager
def _executor(given: Executor | None, workers: int | None, cluster: str | None):
    """The executor the cases run on: `given` as is (its owner closes it), else one of `make_executor`,
    closed on the way out: after its cases, or at once when the sweep is interrupted (Ctrl-C, SIGTERM
    raised as an exception by the CLI) or fails."""
    if given is not None:
        yield given
        return
    ex, close = make_executor(workers, cluster)
    try:
        yield ex
    except BaseException:
        close(abort=True)
        raise
    close()


def _check_workers(workers) -> None:
    """--workers: None (all cores) or an integer >= 1."""
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise UserError(f"must be an integer >= 1, got {workers!r}", file="--workers")


def _si_value(key: str, value):
    """A swept value as an SI float for the table and the plot (units from the schema), else as text."""
    from elisa_twin.model.params import Rig, unit_of
    from elisa_twin.model.scenario import Scenario
    from elisa_twin.model.units import to_si
    unit = unit_of(Scenario, key[len("scenario."):]) if key.startswith("scenario.") else unit_of(Rig, key)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    if isinstance(value, str) and unit is not None:
        try:
            return to_si(value, unit)
        except ValueError:
            return value
    return value if isinstance(value, str) else json.dumps(value)


def sweep(path: str | Path, out: Path, workers: int | None = None, cluster: str | None = None,
          executor: Executor | None = None, progress: bool = True) -> dict:
    """Run the sweep file's cases into out/cases/<id> (the complete ones of an earlier run skipped), then
    write sweep.parquet, sweep.png and sweep.json; returns sweep.json's content."""
    _check_workers(workers)
    doc = load_sweep(path)
    scenario, duration = _sweep_scenario(doc)
    rerun = bool(doc.get("rerun", False))
    cases = expand_cases(doc)
    # validate every case before starting any (bad keys fail fast, nothing written)
    from elisa_twin.io.inputs import resolve_inputs
    for sets in cases:
        resolve_inputs(scenario, sets)

    from elisa_twin.model.paths import check_writable
    check_writable(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "cases").mkdir(exist_ok=True)
    ids = [case_id(i, s) for i, s in enumerate(cases)]
    results: dict[int, dict] = {}
    todo = []
    for i, (cid, sets) in enumerate(zip(ids, cases)):
        done = case_complete(out / "cases" / cid, sets)
        if done is not None:
            results[i] = {"summary": done, "skipped": True}
        else:
            todo.append(i)
    t0 = time.perf_counter()
    n_total = len(cases)
    if progress:
        print(f"sweep: {n_total} cases, {n_total - len(todo)} already complete, {len(todo)} to run", file=sys.stderr)

    def report(i, res):
        results[i] = res
        if progress:
            status = "ok" if "summary" in res else f"FAILED: {res['error']}"
            print(f"[{len(results):>4}/{n_total}] {ids[i]} {status}", file=sys.stderr)
        if "error" in res:
            (out / "cases" / f"{ids[i]}.error.txt").write_text(res["error"] + "\n" + res.get("traceback", ""))
        else:
            (out / "cases" / f"{ids[i]}.error.txt").unlink(missing_ok=True)

    def submit(ex, i):
        return ex.submit(run_case, scenario, cases[i], duration, str(out / "cases" / ids[i]), rerun)

    if todo:
        _run_cases(todo, submit, report, executor, workers, cluster, out)
    table = sweep_table(cases, ids, results)
    pq.write_table(table, out / "sweep.parquet")
    _sweep_figure(doc, table, out / "sweep.png")
    failed = [ids[i] for i, r in sorted(results.items()) if "error" in r]
    info = {"sweep": doc["_file"], "cases": n_total, "ran": len(todo), "failed": failed,
            "wall_time_s": time.perf_counter() - t0}
    (out / "sweep.json").write_text(json.dumps(info, indent=2) + "\n")
    return info


def _sweep_scenario(doc: dict) -> tuple[str, float | None]:
    """The sweep's scenario (a relative .toml found beside the sweep file) and its duration [s] (None: the
    scenario's)."""
    scenario = doc["scenario"]
    if scenario.endswith(".toml") and not Path(scenario).is_absolute():
        candidate = Path(doc["_dir"]) / scenario
        scenario = str(candidate) if candidate.is_file() else scenario
    if "duration" not in doc:
        return scenario, None
    from elisa_twin.model.units import to_si
    try:
        duration = to_si(doc["duration"], "s")
    except ValueError as exc:
        raise UserError(str(exc), file=doc["_file"], key="duration") from None
    if not duration > 0:
        raise UserError("must be positive", file=doc["_file"], key="duration")
    return scenario, duration


def _run_cases(todo, submit, report, executor, workers, cluster, out: Path) -> None:
    """The cases `todo` on the executor, each result to `report`; the cases that crashed the process pool
    rerun one by one, alone; an interruption removes the half-written case folders."""
    crashed = []
    try:
        with _executor(executor, workers, cluster) as ex:
            pending = {submit(ex, i): i for i in todo}
            for fut in as_completed(pending):
                i = pending[fut]
                try:
                    report(i, fut.result())
                except BrokenProcessPool:
                    crashed.append(i)
                except Exception as exc:  # a worker lost on a cluster
                    report(i, {"error": f"{type(exc).__name__}: {exc}"})
    except BaseException:              # interrupted: a worker stopped while writing leaves its temporary folder
        for partial in (out / "cases").glob(".*.partial-*"):
            shutil.rmtree(partial, ignore_errors=True)
        raise
    for i in crashed:                  # which case crashed the pool: rerun them one by one, alone
        with _executor(None, 1, None) as solo:
            try:
                report(i, submit(solo, i).result())
            except BrokenProcessPool:
                report(i, {"error": "the worker process crashed (no Python exception)"})


def _sweep_figure(doc: dict, table: pa.Table, path: Path) -> None:
    """sweep.png: the sweep file's [plot] figures (default: two of the landing figures) against its x (default
    the first swept key)."""
    plot = doc.get("plot", {})
    default = ("stopping_distance_m", "stopping_time_s", "peak_tire_force_n", "force_tracking_rms_n")
    figures = plot.get("figures") or [n for n in default if n in table.column_names][:2]
    x = plot.get("x") or (list(doc.get("grid", {})) + list(doc.get("zip", {})) + list(doc.get("random", {}).get("params", {})))[0]
    plot_sweep(table, x, plot.get("hue"), figures, path)


def sweep_table(cases, ids, results) -> pa.Table:
    keys = sorted({k for c in cases for k in c})
    figure_keys: list[str] = []
    for r in results.values():
        for k, v in r.get("summary", {}).items():
            if isinstance(v, (int, float)) and not isinstance(v, bool) and k not in NON_DETERMINISTIC and k not in figure_keys:
                figure_keys.append(k)
    cols: dict[str, list] = {"case_id": ids, "status": [], "error": []}
    for k in keys:
        cols[k] = []
    for k in figure_keys:
        cols[k] = []
    for i, sets in enumerate(cases):
        res = results.get(i, {"error": "not run"})
        cols["status"].append("ok" if "summary" in res else "failed")
        cols["error"].append(res.get("error", ""))
        for k in keys:
            v = _si_value(k, sets.get(k)) if k in sets else None
            cols[k].append(v)
        summ = res.get("summary", {})
        for k in figure_keys:
            v = summ.get(k)
            cols[k].append(float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else math.nan)
    arrays = {}
    for k, v in cols.items():
        if all(isinstance(x, float) or x is None for x in v):
            arrays[k] = pa.array(v, type=pa.float64())
        else:
            arrays[k] = pa.array([None if x is None else str(x) for x in v], type=pa.string())
    return pa.table(arrays)


def plot_sweep(table: pa.Table, x: str, hue: str | None, figures: list[str], path: Path) -> None:
    import matplotlib.pyplot as plt
    fig = sweep_figure(table, x, hue, figures)
    if fig is not None:
        fig.savefig(path, dpi=90)
        plt.close(fig)


def sweep_figure(table: pa.Table, x: str, hue: str | None, figures: list[str]):
    """The figures of a sweep table against the swept key x (one line per hue value); None when there
    is nothing to plot."""
    import matplotlib.pyplot as plt
    figures = [f for f in figures if f in table.column_names]
    if not figures or x not in table.column_names:
        return None
    data = table.to_pydict()
    fig, axes = plt.subplots(len(figures), 1, figsize=(7, 3 * len(figures)), squeeze=False)
    groups = sorted(set(data[hue]), key=str) if hue and hue in data else [None]
    for ax, name in zip(axes[:, 0], figures):
        for g in groups:
            pts = sorted((xv, yv) for xv, yv, hv in zip(data[x], data[name], data[hue] if g is not None else data[x])
                         if (g is None or hv == g) and xv is not None and isinstance(xv, float) and yv == yv)
            if pts:
                ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label=f"{hue} = {g}" if g is not None else None)
        ax.set_xlabel(x)
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
        if g is not None:
            ax.legend(fontsize=8)
    fig.tight_layout()
    return fig
