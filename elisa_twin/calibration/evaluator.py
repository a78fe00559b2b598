"""Evaluations of a calibration: batches on the sweep's executor, a cache, a log to resume from, a budget.

Each evaluation is one line of `evaluations.jsonl` in the output folder, appended as it completes
(its unit-box point z, the SI values, residuals per target, details, error, wall time). On a rerun the
lines are read back as a cache keyed by z (rounded to 12 digits): the searches are deterministic for a
seed, so they replay the same points, take the finished ones from the cache and continue where the
previous run stopped. Each line carries the spec's fingerprint (rig, free keys, targets and their data:
spec.fingerprint); a folder with another fingerprint is refused rather than mixed. The budget counts every point a search asks for, cached or not, so a resumed
run stops where an uninterrupted one would.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from ..errors import UserError
from .targets import evaluate, n_residuals


class BudgetExhausted(Exception):
    """The search asked for more points than `method.max_evaluations`."""


def point_key(z) -> tuple:
    return tuple(round(float(v), 12) for v in z)


class Evaluator:
    def __init__(self, spec, out: Path, executor, budget: int, progress: bool = True):
        self.spec, self.out, self.executor, self.budget, self.progress = spec, out, executor, budget, progress
        self.log_path = out / "evaluations.jsonl"
        self.cache: dict[tuple, dict] = {}
        if self.log_path.is_file():
            for line in self.log_path.read_text().splitlines():
                try:
                    rec = json.loads(line)
                except ValueError:                 # a line cut by a stop mid-write: evaluated again
                    continue
                if rec.get("spec_sha256") != spec.sha256:
                    raise UserError("holds evaluations of another spec, rig or target data (its fingerprint "
                                    "differs): choose another --out", file=str(self.log_path))
                self.cache[point_key(rec["z"])] = rec
        self.records: list[dict] = []              # this run's requests, in order (cached ones included)
        self.t0 = time.perf_counter()
        self.best: dict | None = None

    # ---- figures of a record
    def vector(self, rec: dict) -> np.ndarray:
        return np.concatenate([np.asarray(rec["residuals"][t.name], float) for t in self.spec.targets])

    def cost(self, rec: dict) -> float:
        return 0.5 * float(np.sum(self.vector(rec) ** 2))

    def target_rms(self, rec: dict) -> list[float]:
        return [float(np.sqrt(np.mean(np.square(rec["residuals"][t.name])))) for t in self.spec.targets]

    @property
    def n_residuals(self) -> int:
        return sum(n_residuals(t, self.spec.data) for t in self.spec.targets)

    # ---- evaluation
    def batch(self, Z, stage: str) -> list[dict]:
        """Evaluate the points (rows of Z, unit box) in parallel; raises BudgetExhausted after evaluating
        those that fit the budget."""
        Z = [np.clip(np.asarray(z, float), 0.0, 1.0) for z in Z]
        room = self.budget - len(self.records)
        over = len(Z) > room
        Z = Z[:max(room, 0)]
        todo, futures = {}, {}
        for z in Z:
            k = point_key(z)
            if k not in self.cache and k not in todo:
                todo[k] = z
        for k, z in todo.items():
            x = [p.from_unit(v) for p, v in zip(self.spec.parameters, z)]
            futures[k] = (x, self.executor.submit(evaluate, self.spec.targets, self.spec.rig_ref, self.spec.data,
                                                  self.spec.sets(x)))
        for k, (x, fut) in futures.items():
            res = fut.result()
            rec = {"z": [float(v) for v in todo[k]], "x": dict(zip([p.key for p in self.spec.parameters], x)),
                   "spec_sha256": self.spec.sha256, **res}
            self.cache[k] = rec
            with self.log_path.open("a") as fh:
                fh.write(json.dumps(rec) + "\n")
        out = []
        for z in Z:
            rec = dict(self.cache[point_key(z)], stage=stage, index=len(self.records))
            self.records.append(rec)
            if rec["error"] is None and (self.best is None or self.cost(rec) < self.cost(self.best)):
                self.best = rec
            out.append(rec)
        if self.progress and Z:
            best = f"{self.cost(self.best):.4g}" if self.best is not None else "-"
            print(f"[{time.perf_counter() - self.t0:7.1f} s] {stage}: {len(self.records)}/{self.budget} evaluations"
                  f" ({len(todo)} run now), best cost {best}", file=sys.stderr, flush=True)
        if over:
            raise BudgetExhausted
        return out
