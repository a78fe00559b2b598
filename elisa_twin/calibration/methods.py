"""The searches of a calibration, all on the unit box z in [0, 1]^n of the free keys (spec.Parameter).

- `morris`: elementary-effects screening (SALib; Morris 1991, Campolongo et al. 2007): mu* and sigma of
  the cost and of each target's rms residual per key, from `trajectories` x (n + 1) points.
- `least_squares`: scipy.optimize.least_squares (trust-region reflective, bounds [0, 1]) on the residual
  vector; its Jacobian by forward differences of `diff_step` (fraction of each key's range), the n
  perturbed points evaluated as one parallel batch.
- `differential_evolution`: scipy.optimize.differential_evolution on the cost 0.5 sum r^2, population
  ceil(population / n) x n, each generation one parallel batch (updating="deferred"), seeded, no polish.
- `nsga2`: pymoo's NSGA-II on one objective per target (its rms residual): the trade-off between
  targets, a Pareto set. Its first population is pymoo's random one; with `warm_start`, the start point,
  the lowest-cost points of earlier calibration folders mapped into this box, then a Latin hypercube.

Each returns a dict for result.json; the budget (`method.max_evaluations`) ends any of them early.
"""

from __future__ import annotations

import math

import numpy as np

from .evaluator import BudgetExhausted, Evaluator


def start_point(spec) -> np.ndarray:
    return np.array([p.to_unit(p.start) for p in spec.parameters])


def morris(ev: Evaluator, spec, trajectories: int, levels: int, seed: int) -> dict:
    from SALib.analyze import morris as morris_analyze
    from SALib.sample import morris as morris_sample
    n = len(spec.parameters)
    problem = {"num_vars": n, "names": [p.key for p in spec.parameters], "bounds": [[0.0, 1.0]] * n}
    Z = morris_sample.sample(problem, N=trajectories, num_levels=levels, seed=seed)
    try:
        recs = ev.batch(Z, "screening")
    except BudgetExhausted:
        return {"method": "morris", "error": f"the budget is smaller than the screening's {len(Z)} points"}
    objectives = {"cost": [ev.cost(r) for r in recs]}
    for i, t in enumerate(spec.targets):
        objectives[t.name] = [ev.target_rms(r)[i] for r in recs]
    out = {"method": "morris", "points": len(Z), "trajectories": trajectories, "levels": levels, "effects": {}}
    for name, y in objectives.items():
        si = morris_analyze.analyze(problem, Z, np.asarray(y), num_levels=levels, print_to_console=False, seed=seed)
        out["effects"][name] = {k: {"mu_star": float(si["mu_star"][j]), "sigma": float(si["sigma"][j]),
                                    "mu_star_conf": float(si["mu_star_conf"][j])}
                                for j, k in enumerate(problem["names"])}
    return out


def least_squares(ev: Evaluator, spec, diff_step: float) -> dict:
    from scipy.optimize import least_squares as scipy_ls
    n = len(spec.parameters)

    last: dict = {}

    def fun(z):
        last["z"], last["f"] = np.array(z), ev.vector(ev.batch([z], "least_squares")[0])
        return last["f"]

    def jac(z):
        f0 = last["f"] if "z" in last and np.array_equal(last["z"], z) else fun(z)   # scipy asks at the last point
        steps = np.where(z + diff_step <= 1.0, diff_step, -diff_step)
        pts = [z + steps[i] * np.eye(n)[i] for i in range(n)]
        recs = ev.batch(pts, "least_squares jacobian")
        return np.column_stack([(ev.vector(r) - f0) / steps[i] for i, r in enumerate(recs)])

    info = {"method": "least_squares", "diff_step": diff_step}
    try:
        res = scipy_ls(fun, start_point(spec), jac=jac, bounds=(0.0, 1.0), method="trf", x_scale="jac",
                       max_nfev=10 * ev.budget)
        info.update(status=int(res.status), message=str(res.message), converged=bool(res.status > 0))
    except BudgetExhausted:
        info.update(status=0, message="the evaluation budget ran out", converged=False)
    return info


def differential_evolution(ev: Evaluator, spec, population: int, seed: int) -> dict:
    from scipy.optimize import differential_evolution as scipy_de
    n = len(spec.parameters)

    def mapper(_func, points):
        return [ev.cost(r) for r in ev.batch(list(points), "differential_evolution")]

    info = {"method": "differential_evolution", "population": math.ceil(population / n) * n, "seed": seed}
    try:
        res = scipy_de(lambda z: 0.0, [(0.0, 1.0)] * n, popsize=math.ceil(population / n), seed=seed,
                       x0=start_point(spec), workers=mapper, updating="deferred", polish=False, maxiter=10**6,
                       init="latinhypercube")
        info.update(message=str(res.message), converged=bool(res.success))
    except BudgetExhausted:
        info.update(message="the evaluation budget ran out", converged=False)
    return info


def warm_points(spec, folders, count: int) -> np.ndarray:
    """The `count` lowest-cost successful evaluations of earlier calibration folders (their own targets'
    cost), as points of this spec's unit box: a key they did not free takes this spec's start, a value
    outside this spec's bounds is clipped to them. Duplicates dropped."""
    import json
    recs = []
    for folder in folders:
        for line in (spec.path.parent / folder / "evaluations.jsonl").read_text().splitlines():
            try:
                rec = json.loads(line)
            except ValueError:
                continue
            if rec.get("error") is None:
                recs.append(rec)
    recs.sort(key=lambda r: sum(float(np.sum(np.square(v))) for v in r["residuals"].values()))
    out, seen = [], set()
    for r in recs:
        z = np.clip([p.to_unit(min(max(r["x"].get(p.key, p.start), p.lo), p.hi)) for p in spec.parameters], 0.0, 1.0)
        key = tuple(np.round(z, 9))
        if key not in seen:
            seen.add(key)
            out.append(z)
        if len(out) == count:
            break
    return np.array(out).reshape(len(out), len(spec.parameters))


def nsga2(ev: Evaluator, spec, population: int, seed: int) -> dict:
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.operators.sampling.lhs import LHS
    from pymoo.optimize import minimize
    n, m = len(spec.parameters), len(spec.targets)
    warm = warm_points(spec, spec.method.warm_start, population - 1)
    sampling = None
    if spec.method.warm_start:
        sampling = np.vstack([start_point(spec)[None, :], warm])
        if len(sampling) < population:                  # the rest: a Latin hypercube of this seed
            rest = LHS().do(Problem(n_var=n, xl=0.0, xu=1.0), population - len(sampling),
                            random_state=np.random.default_rng(seed)).get("X")
            sampling = np.vstack([sampling, rest])

    class Calibration(Problem):
        def __init__(self):
            super().__init__(n_var=n, n_obj=m, xl=0.0, xu=1.0)

        def _evaluate(self, X, out, *args, **kwargs):
            out["F"] = np.array([ev.target_rms(r) for r in ev.batch(list(X), "nsga2")])

    generations = max(ev.budget // population, 1)
    info = {"method": "nsga2", "population": population, "generations": generations, "seed": seed,
            "warm_start_points": len(warm)}
    try:
        algorithm = NSGA2(pop_size=population) if sampling is None else NSGA2(pop_size=population, sampling=sampling)
        minimize(Calibration(), algorithm, ("n_gen", generations), seed=seed, verbose=False)
        info.update(converged=False, message=f"{generations} generations")
    except BudgetExhausted:
        info.update(converged=False, message="the evaluation budget ran out")
    return info


def pareto_front(ev: Evaluator) -> list[dict]:
    """The non-dominated evaluations of this run on the targets' rms residuals (failed ones left out)."""
    recs = [r for r in ev.records if r["error"] is None]
    F = np.array([ev.target_rms(r) for r in recs]) if recs else np.empty((0, 0))
    keep, seen = [], set()
    for i, f in enumerate(F):
        dominated = np.any(np.all(F <= f, axis=1) & np.any(F < f, axis=1))
        key = tuple(np.round(recs[i]["z"], 12))
        if not dominated and key not in seen:
            seen.add(key)
            keep.append(recs[i])
    return keep
