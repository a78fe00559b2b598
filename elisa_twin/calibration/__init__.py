"""`elisa-twin calibrate SPEC.toml`: fit the rig keys a paper or a drawing leaves open to targets.

    spec (spec.py) ──► [screening: Morris] ──► search (methods.py) ──► result.json, calibrated.toml, plots
                              │                      │
                              └──── Evaluator (evaluator.py): batches on the sweep's executor (local
                                    pool or Dask), a cache and a log to resume from, a budget
                                          │
                                          └── targets.py: FRF points (closed-loop sine tests), summary figures

`calibrate(spec, out, workers=None, cluster=None, progress=True)` returns result.json's content.
"""

from __future__ import annotations

import time
from concurrent.futures import Executor
from pathlib import Path

from elisa_twin.model.paths import check_writable
from elisa_twin.analysis.sweep import InProcessExecutor, _check_workers, _executor
from . import methods
from .evaluator import Evaluator
from .report import write_outputs
from .spec import Screening, load_spec

__all__ = ["calibrate", "load_spec"]


def calibrate(spec_path: str | Path, out: str | Path, workers: int | None = None, cluster: str | None = None,
              executor: Executor | None = None, progress: bool = True) -> dict:
    _check_workers(workers)
    spec = load_spec(spec_path)
    out = Path(out)
    check_writable(out)
    out.mkdir(parents=True, exist_ok=True)
    m = spec.method
    given = executor if executor is not None else (InProcessExecutor() if workers == 1 else None)
    t0 = time.perf_counter()
    with _executor(given, workers, cluster) as ex:
        ev = Evaluator(spec, out, ex, m.max_evaluations, progress)
        start = ev.batch([methods.start_point(spec)], "start")[0]
        screening = None
        if spec.doc.screening is not None or m.name == "morris":
            sc = spec.doc.screening or Screening()
            screening = methods.morris(ev, spec, sc.trajectories, sc.levels, m.seed)
        if m.name == "least_squares":
            search = methods.least_squares(ev, spec, m.diff_step)
        elif m.name == "differential_evolution":
            search = methods.differential_evolution(ev, spec, m.population, m.seed)
        elif m.name == "nsga2":
            search = methods.nsga2(ev, spec, m.population, m.seed)
        else:
            search = {"method": "morris", "message": "screening only"}
    front = methods.pareto_front(ev) if m.name == "nsga2" else None
    best = ev.best
    info = {
        "spec": str(spec.path), "rig": spec.rig_ref, "method": m.name, "evaluations": len(ev.records),
        "wall_time_s": time.perf_counter() - t0, "start_cost": ev.cost(start),
        "best_cost": ev.cost(best) if best is not None else None,
        "start": start["x"], "best": best["x"] if best is not None else None,
        "best_residuals": best["residuals"] if best is not None else None,
        "best_details": best["details"] if best is not None else None,
        "best_target_rms": dict(zip([t.name for t in spec.targets], ev.target_rms(best))) if best else None,
        "search": search, "screening": screening,
        "pareto": [{"x": r["x"], "target_rms": ev.target_rms(r)} for r in front] if front is not None else None,
        "failed_evaluations": sum(1 for r in ev.records if r["error"]),
    }
    write_outputs(ev, spec, out, info, screening, front)
    return info
