"""Regression comparison of two runs, signal by signal (DESIGN §8, issue "regression testing").

For every signal present in both runs, run B is interpolated onto run A's instants over their common
time span and the deviation is

    dev(t) = |b(t) - a(t)|,   allowed = abs_tol + rel_tol * max|a|        (per signal)

A signal fails when max dev > allowed. Summary figures (numbers in summary.json, timing excluded)
are compared with `summary_rel` relative tolerance. Tolerances come from a TOML file:

    [default]            abs = 0.0     rel = 1e-9
    [signals.force_hla]  abs = 10.0    rel = 1e-3       (N)
    [summary]            rel = 1e-6

`elisa-twin compare RUN_A RUN_B [--tolerances FILE] [--out DIR]` prints the worst deviations, writes
`compare.json` and overlay plots of the failing signals, and exits 1 when a tolerance is exceeded.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from .errors import UserError
from .params import read_toml

TIMING_KEYS = {"wall_time_s", "realtime_factor", "versions"}


@dataclass
class Tolerances:
    default_abs: float = 0.0
    default_rel: float = 1e-9
    signals: dict[str, tuple[float, float]] = field(default_factory=dict)
    summary_rel: float = 1e-9

    def for_signal(self, name: str) -> tuple[float, float]:
        return self.signals.get(name, (self.default_abs, self.default_rel))


def load_tolerances(path: str | Path | None) -> Tolerances:
    if path is None:
        return Tolerances()
    doc = read_toml(Path(path))
    tol = Tolerances()

    def pair(table: dict, where: str) -> tuple[float, float]:
        unknown = set(table) - {"abs", "rel"}
        if unknown:
            raise UserError("unknown key", file=str(path), key=f"{where}.{sorted(unknown)[0]}")
        out = []
        for k in ("abs", "rel"):
            v = table.get(k, 0.0)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise UserError("must be a finite number >= 0", file=str(path), key=f"{where}.{k}")
            out.append(float(v))
        return out[0], out[1]

    for key in doc:
        if key not in ("default", "signals", "summary"):
            raise UserError("unknown key", file=str(path), key=key)
    if "default" in doc:
        tol.default_abs, tol.default_rel = pair(doc["default"], "default")
    for name, table in doc.get("signals", {}).items():
        tol.signals[name] = pair(table, f"signals.{name}")
    if "summary" in doc:
        _, tol.summary_rel = pair({"rel": doc["summary"].get("rel", 0.0)}, "summary")
    return tol


def read_run(run: str | Path) -> tuple[dict[str, np.ndarray], dict]:
    run = Path(run)
    sig_path = run / "signals.parquet"
    if not sig_path.is_file():
        raise UserError("not a run folder (no signals.parquet)", file=str(run))
    table = pq.read_table(sig_path)
    signals = {n: table.column(n).to_numpy() for n in table.column_names}
    summary_path = run / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.is_file() else {}
    return signals, summary


def _numbers(doc, prefix=""):
    out = {}
    if isinstance(doc, dict):
        for k, v in doc.items():
            if k in TIMING_KEYS:
                continue
            out.update(_numbers(v, f"{prefix}{k}."))
    elif isinstance(doc, (int, float)) and not isinstance(doc, bool):
        out[prefix[:-1]] = float(doc)
    return out


def compare_signals(a: dict[str, np.ndarray], b: dict[str, np.ndarray], tol: Tolerances,
                    summary_a: dict | None = None, summary_b: dict | None = None) -> dict:
    ta, tb = a["time"], b["time"]
    lo, hi = max(ta[0], tb[0]), min(ta[-1], tb[-1])
    if hi <= lo:
        raise UserError("the two runs share no time span")
    sel = (ta >= lo - 1e-12) & (ta <= hi + 1e-12)
    t = ta[sel]
    rows = []
    for name in a:
        if name == "time" or name not in b:
            continue
        va = a[name][sel]
        vb = np.interp(t, tb, b[name]) if not np.array_equal(ta, tb) else b[name][sel]
        dev = np.abs(vb - va)
        i = int(np.argmax(dev)) if dev.size else 0
        abs_tol, rel_tol = tol.for_signal(name)
        allowed = abs_tol + rel_tol * float(np.max(np.abs(va))) if va.size else abs_tol
        worst = float(dev[i]) if dev.size else 0.0
        ratio = worst / allowed if allowed > 0 else (math.inf if worst > 0 else 0.0)
        rows.append({"signal": name, "max_abs_dev": worst, "at_time_s": float(t[i]) if dev.size else 0.0,
                     "allowed": allowed, "ratio": ratio, "ok": bool(worst <= allowed)})
    rows.sort(key=lambda r: -r["ratio"])
    for r in rows:                          # JSON has no infinity: a zero tolerance exceeded reads as null
        r["ratio"] = r["ratio"] if math.isfinite(r["ratio"]) else None
    figures = []
    na, nb = _numbers(summary_a or {}), _numbers(summary_b or {})
    for key in sorted(set(na) & set(nb)):
        x, y = na[key], nb[key]
        allowed = tol.summary_rel * max(abs(x), 1e-300)
        figures.append({"figure": key, "a": x, "b": y, "ok": bool(abs(x - y) <= allowed)})
    missing = sorted(set(a) ^ set(b))
    ok = all(r["ok"] for r in rows) and all(f["ok"] for f in figures) and not missing
    return {"ok": ok, "time_span_s": [float(lo), float(hi)], "signals": rows, "summary": figures,
            "missing_signals": missing}


def plot_overlays(a, b, names, path: Path, label_a="A", label_b="B") -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = list(names)[:12]
    if not names:
        return
    fig, axes = plt.subplots(len(names), 1, figsize=(10, 2.2 * len(names)), sharex=True, squeeze=False)
    for ax, name in zip(axes[:, 0], names):
        ax.plot(a["time"], a[name], lw=1.2, label=label_a)
        ax.plot(b["time"], b[name], lw=1.0, ls="--", label=label_b)
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="upper right")
    axes[-1, 0].set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def compare_runs(run_a, run_b, tolerances=None, out: Path | None = None) -> dict:
    a, sa = read_run(run_a)
    b, sb = read_run(run_b)
    report = compare_signals(a, b, load_tolerances(tolerances), sa, sb)
    report["run_a"], report["run_b"] = str(run_a), str(run_b)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "compare.json").write_text(json.dumps(report, indent=2) + "\n")
        failing = [r["signal"] for r in report["signals"] if not r["ok"]]
        if failing:
            plot_overlays(a, b, failing, out / "compare_overlays.png", Path(run_a).name, Path(run_b).name)
    return report


def format_report(report: dict, n: int = 10) -> str:
    lines = [f"{'signal':<28} {'max |dev|':>12} {'at t [s]':>9} {'allowed':>12}  result"]
    for r in report["signals"][:n]:
        lines.append(f"{r['signal']:<28} {r['max_abs_dev']:12.5g} {r['at_time_s']:9.4f} {r['allowed']:12.5g}  "
                     f"{'ok' if r['ok'] else 'FAIL'}")
    bad = [f for f in report["summary"] if not f["ok"]]
    for f in bad[:n]:
        lines.append(f"summary {f['figure']}: {f['a']:.6g} vs {f['b']:.6g}  FAIL")
    if report["missing_signals"]:
        lines.append(f"signals in only one run: {', '.join(report['missing_signals'])}")
    lines.append("PASS" if report["ok"] else "FAIL: tolerances exceeded")
    return "\n".join(lines)
