"""What a calibration leaves in its folder, besides `evaluations.jsonl` (the resume log):

- `evaluations.parquet`: one row per evaluation this run asked for (index, stage, the free keys in SI,
  cost, rms residual per target, caveats, error, wall time);
- `result.json`: the spec, the screening, the search's outcome, the best point (or the Pareto set) with
  its residuals and details per target;
- `calibrated.toml`: a rig variant of the calibrated rig with the best values, each line giving its
  reason (targets, method, evaluations, bounds);
- `objectives.png` (cost per evaluation and the best so far), `parameters.png` (each key's trace),
  `screening.png` (mu* per key and objective) and `pareto.png` (nsga2, two targets or more).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq


def evaluations_table(ev, spec) -> pa.Table:
    cols: dict[str, list] = {"index": [], "stage": [], "cost": []}
    for p in spec.parameters:
        cols[p.key] = []
    for t in spec.targets:
        cols[f"rms:{t.name}"] = []
    cols.update(caveats=[], error=[], wall_s=[])
    for r in ev.records:
        cols["index"].append(r["index"])
        cols["stage"].append(r["stage"])
        cols["cost"].append(ev.cost(r))
        for p in spec.parameters:
            cols[p.key].append(float(r["x"][p.key]))
        for t, v in zip(spec.targets, ev.target_rms(r)):
            cols[f"rms:{t.name}"].append(v)
        cav = sorted({c for d in r.get("details", {}).values() for c in d.get("caveats", [])})
        cols["caveats"].append(",".join(cav))
        cols["error"].append(r["error"] or "")
        cols["wall_s"].append(float(r["wall_s"]))
    return pa.table(cols)


def _fmt(value: float, unit: str) -> str | float:
    text = f"{value:.6g}"
    return f"{text} {unit}" if unit else float(text)


def calibrated_rig_text(spec, best: dict, info: dict, out: Path) -> str:
    """A rig variant: `base` the calibrated rig, the free keys at the best values with their reason."""
    ref = spec.rig_ref
    base = os.path.relpath(Path(ref).resolve(), out.resolve()) if ref.endswith(".toml") else ref
    names = ", ".join(t.name for t in spec.targets)
    how = f"calibrate {spec.path.name} ({info['method']}, {info['evaluations']} evaluations, cost {info['best_cost']:.4g})"
    lines = [f"# Calibrated by `elisa-twin calibrate {spec.path.name}` on {names}:",
             f"# {info['method']}, {info['evaluations']} evaluations, cost 0.5 sum r^2 {info['start_cost']:.4g} at the"
             f" start -> {info['best_cost']:.4g}.",
             f'base = "{base}"',
             f'description = "{spec.rig.name} calibrated on {names} ({spec.path.name})"', ""]
    tables: dict[str, list[str]] = {}
    for p in spec.parameters:
        table, leaf = p.key.rsplit(".", 1)
        value = _fmt(best["x"][p.key], p.unit)
        lo, hi = _fmt(p.lo, p.unit), _fmt(p.hi, p.unit)
        reason = f"calibrated on {names}: {how}; bounds {lo} .. {hi}" + (f"; {p.reason}" if p.reason else "")
        rendered = f'"{value}"' if isinstance(value, str) else repr(value)
        tables.setdefault(table, []).append(f"{leaf} = {rendered}    # {reason}")
        for other, factor in p.also.items():
            o_table, o_leaf = other.rsplit(".", 1)
            tied = _fmt(best["x"][p.key] * factor, p.unit)
            tied = f'"{tied}"' if isinstance(tied, str) else repr(tied)
            tables.setdefault(o_table, []).append(f"{o_leaf} = {tied}    # = {factor:g} x {p.key} (tied in the spec)")
    for table, rows in tables.items():
        lines += [f"[{table}]", *rows, ""]
    return "\n".join(lines)


def plot_calibration(ev, spec, out: Path, screening: dict | None, front: list[dict] | None) -> list[str]:
    """The calibration's figures in ``out``: the cost and the parameters per evaluation, the Morris
    screening's effects, the Pareto set per pair of targets (each where its data exists); their names."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    written = []
    if ev.records:
        written += _plot_progress(plt, ev, spec, out)
    if screening and screening.get("effects"):
        written.append(_plot_screening(plt, spec, out, screening["effects"]))
    if front and len(spec.targets) >= 2:
        written.append(_plot_pareto(plt, ev, spec, out, front))
    return written


def _plot_progress(plt, ev, spec, out: Path) -> list[str]:
    cost = np.array([ev.cost(r) for r in ev.records])
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.semilogy(cost, ".", ms=4, label="evaluation")
    ax.semilogy(np.minimum.accumulate(cost), "-", label="best so far")
    ax.set_xlabel("evaluation")
    ax.set_ylabel("cost 0.5 sum r^2")
    ax.set_title(f"calibrate {spec.path.name}: {spec.method.name}")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "objectives.png", dpi=110)
    plt.close(fig)
    n = len(spec.parameters)
    fig, axes = plt.subplots(n, 1, figsize=(7, 1.8 * n + 0.6), sharex=True, squeeze=False)
    for ax, p in zip(axes[:, 0], spec.parameters):
        ax.plot([r["x"][p.key] for r in ev.records], ".-", ms=3, lw=0.5)
        ax.axhline(p.lo, color="0.6", lw=0.8, ls=":")
        ax.axhline(p.hi, color="0.6", lw=0.8, ls=":")
        ax.set_ylabel(f"{p.key}\n[{p.unit or '-'}]", fontsize=8)
    axes[-1, 0].set_xlabel("evaluation")
    fig.tight_layout()
    fig.savefig(out / "parameters.png", dpi=80)
    plt.close(fig)
    return ["objectives.png", "parameters.png"]


def _plot_screening(plt, spec, out: Path, effects: dict) -> str:
    objs = list(effects)
    keys = [p.key for p in spec.parameters]
    fig, ax = plt.subplots(figsize=(7, 0.5 * len(keys) * len(objs) + 1.2))
    height = 0.8 / len(objs)
    for j, name in enumerate(objs):
        mu = [effects[name][k]["mu_star"] for k in keys]
        ax.barh(np.arange(len(keys)) + j * height, mu, height=height, label=name)
    ax.set_yticks(np.arange(len(keys)) + 0.4 - height / 2, keys, fontsize=8)
    ax.set_xlabel("Morris mu* (elementary effect over the unit range)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "screening.png", dpi=110)
    plt.close(fig)
    return "screening.png"


def _plot_pareto(plt, ev, spec, out: Path, front: list[dict]) -> str:
    """Every pair of targets (lower triangle); points with a failed target (rms >= FAILED_RESIDUAL / 10) left out."""
    from .targets import FAILED_RESIDUAL
    names = [t.name for t in spec.targets]
    ok = [r for r in ev.records if r["error"] is None and max(ev.target_rms(r)) < FAILED_RESIDUAL / 10]
    floor = 1e-2                                   # a target met exactly (one-sided: 0) is drawn at the floor
    F_all = np.maximum(np.array([ev.target_rms(r) for r in ok]), floor)
    F = np.maximum(np.array([ev.target_rms(r) for r in front if max(ev.target_rms(r)) < FAILED_RESIDUAL / 10]),
                   floor)
    m = len(names)
    fig, axes = plt.subplots(m - 1, m - 1, figsize=(2.6 * (m - 1) + 1.0, 2.6 * (m - 1) + 0.6), squeeze=False)
    for i in range(1, m):
        for j in range(m - 1):
            ax = axes[i - 1, j]
            if j >= i:
                ax.axis("off")
                continue
            if F_all.size:
                ax.loglog(F_all[:, j], F_all[:, i], ".", color="0.75", ms=3)
            if F.size:
                ax.loglog(F[:, j], F[:, i], "o", color="C3", ms=3.5)
            ax.axhline(1.0, color="0.4", lw=0.6, ls=":")
            ax.axvline(1.0, color="0.4", lw=0.6, ls=":")
            if i == m - 1:
                ax.set_xlabel(names[j], fontsize=8)
            if j == 0:
                ax.set_ylabel(names[i], fontsize=8)
            ax.tick_params(labelsize=7)
    fig.suptitle("rms residual per target (1 = at tolerance, 0 drawn at 0.01): evaluations (grey), Pareto set (red)",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "pareto.png", dpi=110)
    plt.close(fig)
    return "pareto.png"


def write_outputs(ev, spec, out: Path, info: dict, screening: dict | None, front: list[dict] | None) -> None:
    pq.write_table(evaluations_table(ev, spec), out / "evaluations.parquet")
    if ev.best is not None:
        (out / "calibrated.toml").write_text(calibrated_rig_text(spec, ev.best, info, out))
    info["figures"] = plot_calibration(ev, spec, out, screening, front)
    (out / "result.json").write_text(json.dumps(info, indent=2, default=str) + "\n")
