"""Regression comparison of two runs, signal by signal (docs/design.md §8, issue "regression testing").

Run A is the reference (a golden run): every signal of A must be in B; signals that only B has (added
since A was made) are listed and not compared. For every signal present in both runs, run B is
interpolated onto run A's instants over their common time span. Two runs of one machine are bit-identical; across machines (another CPU, another MuJoCo
or numba code path) the last bits differ, and where the physics has a discontinuity (a Coulomb
friction sign at zero sliding speed, the stick/slip chatter of the strut's seals at touchdown, a
contact opening, a phase switch of the sequencer) a last-bit difference moves the switch by a step,
and a decimated sample can land on either side. So the comparison has two regions:

* **Discontinuity windows** (only when the tolerance file has a `[windows]` table): ±`half_width_s`
  around every change of run A's `phase` signal and around every sample where any signal of run A
  jumps by more than `jump` × its full scale in one record sample. Inside them no pointwise bound
  holds (the switch's instant is chaotic); what they produce is still checked by the summary figures
  (peaks) and by every sample after them.
* **Everywhere else**, per signal, with `scale = max|a|`:

      max   dev_shift(t) <= abs + rel * scale            (dev_shift: distance of b(t) from the range of
                                                          a over [t - shift_s, t + shift_s])
      rms   sqrt(mean (b - a)^2) <= rms * scale          (when `rms` is given; pointwise, no shift)

  `dev_shift` with `shift_s = 0` is the plain |b - a|; with a shift it lets B match A at an instant up
  to `shift_s` away, which covers a switch that moved by less than one record sample.

Summary figures (numbers in summary.json, timing and provenance excluded) must agree within
`rel` × |a|, or within an absolute bound per figure (`[summary.abs]`, keys are fnmatch patterns of the
dotted figure names, e.g. "events_s.*" for the event times). Tolerances come from a TOML file:

    [default]            abs = 0.0     rel = 1e-9     rms = 1e-3      (rms optional)
    [signals.force_hla]  abs = 10.0    rel = 1e-3                     (N)
    [windows]            half_width_s = 0.05   jump = 0.25   shift_s = 0.01
    [summary]            rel = 1e-6
    [summary.abs]        "events_s.*" = 0.002

`elisa-twin compare RUN_A RUN_B [--tolerances FILE] [--out DIR]` prints the worst deviations, writes
`compare.json` and overlay plots of the failing signals, and exits 1 when a tolerance is exceeded.
"""

from __future__ import annotations

import fnmatch
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
from scipy.ndimage import binary_dilation, maximum_filter1d, minimum_filter1d

from elisa_twin.errors import UserError
from elisa_twin.model.params import read_toml

#: summary keys that say how or where a run was computed, not what it computed: never compared
TIMING_KEYS = {"wall_time_s", "realtime_factor", "inner_loop", "versions", "machine"}


@dataclass
class Windows:
    half_width_s: float
    jump: float
    shift_s: float


@dataclass
class Tolerances:
    default_abs: float = 0.0
    default_rel: float = 1e-9
    default_rms: float | None = None
    signals: dict[str, tuple[float, float, float | None]] = field(default_factory=dict)
    summary_rel: float = 1e-9
    summary_abs: dict[str, float] = field(default_factory=dict)
    windows: Windows | None = None

    def for_signal(self, name: str) -> tuple[float, float, float | None]:
        return self.signals.get(name, (self.default_abs, self.default_rel, self.default_rms))

    def for_figure(self, name: str, a: float) -> float:
        for pattern, bound in self.summary_abs.items():
            if fnmatch.fnmatchcase(name, pattern):
                return bound
        return self.summary_rel * max(abs(a), 1e-300)


def _number(value, path, key) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
        raise UserError("must be a finite number >= 0", file=str(path), key=key)
    return float(value)


def _only(table, allowed: set[str], path, where: str) -> None:
    if not isinstance(table, dict):
        raise UserError("must be a table", file=str(path), key=where)
    unknown = set(table) - allowed
    if unknown:
        raise UserError("unknown key", file=str(path), key=f"{where}.{sorted(unknown)[0]}")


def load_tolerances(path: str | Path | None) -> Tolerances:
    if path is None:
        return Tolerances()
    doc = read_toml(Path(path))
    tol = Tolerances()

    def triple(table, where: str, base: tuple[float, float, float | None]):
        _only(table, {"abs", "rel", "rms"}, path, where)
        abs_, rel, rms = (_number(table[k], path, f"{where}.{k}") if k in table else b
                          for k, b in zip(("abs", "rel", "rms"), base))
        return abs_, rel, rms

    _only(doc, {"default", "signals", "summary", "windows"}, path, "")
    if "default" in doc:
        tol.default_abs, tol.default_rel, tol.default_rms = triple(doc["default"], "default", (0.0, 0.0, None))
    defaults = (tol.default_abs, tol.default_rel, tol.default_rms)
    _only(doc.get("signals", {}), set(doc.get("signals", {})), path, "signals")
    for name, table in doc.get("signals", {}).items():
        tol.signals[name] = triple(table, f"signals.{name}", defaults)
    if "summary" in doc:
        summary = doc["summary"]
        _only(summary, {"rel", "abs"}, path, "summary")
        tol.summary_rel = _number(summary.get("rel", 0.0), path, "summary.rel")
        _only(summary.get("abs", {}), set(summary.get("abs", {})), path, "summary.abs")
        tol.summary_abs = {k: _number(v, path, f"summary.abs.{k}") for k, v in summary.get("abs", {}).items()}
    if "windows" in doc:
        w = doc["windows"]
        _only(w, {"half_width_s", "jump", "shift_s"}, path, "windows")
        for k in ("half_width_s", "jump"):
            if k not in w:
                raise UserError("missing key", file=str(path), key=f"windows.{k}")
        tol.windows = Windows(*(_number(w.get(k, 0.0), path, f"windows.{k}")
                                for k in ("half_width_s", "jump", "shift_s")))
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


def discontinuity_windows(a: dict[str, np.ndarray], t: np.ndarray, sel: np.ndarray, w: Windows) -> np.ndarray:
    """Mask of run A's samples (on `t`) within `half_width_s` of a phase change or of a jump of any
    signal by more than `jump` x its full scale between two record samples."""
    marks = np.zeros(t.size, dtype=bool)
    for name, values in a.items():
        if name == "time":
            continue
        v = np.asarray(values, dtype=float)[sel]
        if v.size < 2:
            continue
        step = np.abs(np.diff(v))
        if name == "phase":
            hit = step > 0
        else:
            scale = float(np.max(np.abs(v)))
            hit = step > w.jump * scale if scale > 0 else np.zeros(step.size, dtype=bool)
        marks[:-1] |= hit
        marks[1:] |= hit
    if t.size < 2 or not marks.any():
        return marks
    half = int(round(w.half_width_s / float(np.median(np.diff(t)))))
    return binary_dilation(marks, np.ones(2 * half + 1, dtype=bool)) if half > 0 else marks


def _shifted_deviation(va: np.ndarray, vb: np.ndarray, half: int) -> np.ndarray:
    """Distance of vb from the range of va over ±half samples (|vb - va| for half = 0)."""
    if half <= 0:
        return np.abs(vb - va)
    hi = maximum_filter1d(va, 2 * half + 1, mode="nearest")
    lo = minimum_filter1d(va, 2 * half + 1, mode="nearest")
    return np.maximum(0.0, np.maximum(vb - hi, lo - vb))


def compare_signals(a: dict[str, np.ndarray], b: dict[str, np.ndarray], tol: Tolerances,
                    summary_a: dict | None = None, summary_b: dict | None = None) -> dict:
    ta, tb = a["time"], b["time"]
    lo, hi = max(ta[0], tb[0]), min(ta[-1], tb[-1])
    if hi <= lo:
        raise UserError("the two runs share no time span")
    sel = (ta >= lo - 1e-12) & (ta <= hi + 1e-12)
    t = ta[sel]
    w = tol.windows
    if w is not None:
        excluded = discontinuity_windows(a, t, sel, w)
        shift = int(round(w.shift_s / float(np.median(np.diff(t))))) if t.size > 1 else 0
    else:
        excluded, shift = np.zeros(t.size, dtype=bool), 0
    keep = ~excluded
    rows = []
    for name in a:
        if name == "time" or name not in b:
            continue
        va = np.asarray(a[name][sel], dtype=float)
        vb = np.interp(t, tb, b[name]) if not np.array_equal(ta, tb) else np.asarray(b[name][sel], dtype=float)
        dev = np.where(keep, _shifted_deviation(va, vb, shift), 0.0)
        i = int(np.argmax(dev)) if dev.size else 0
        abs_tol, rel_tol, rms_tol = tol.for_signal(name)
        scale = float(np.max(np.abs(va))) if va.size else 0.0
        allowed = abs_tol + rel_tol * scale
        worst = float(dev[i]) if dev.size else 0.0
        ratio = worst / allowed if allowed > 0 else (math.inf if worst > 0 else 0.0)
        row = {"signal": name, "max_abs_dev": worst, "at_time_s": float(t[i]) if dev.size else 0.0,
               "allowed": allowed, "ok": bool(worst <= allowed)}
        if rms_tol is not None and keep.any():
            rms = float(np.sqrt(np.mean((vb - va)[keep] ** 2)))
            rms_allowed = rms_tol * scale
            row.update(rms_dev=rms, rms_allowed=rms_allowed, ok=row["ok"] and rms <= rms_allowed)
            rms_ratio = rms / rms_allowed if rms_allowed > 0 else (math.inf if rms > 0 else 0.0)
            ratio = max(ratio, rms_ratio)
        row["ratio"] = ratio
        rows.append(row)
    rows.sort(key=lambda r: -r["ratio"])
    for r in rows:                          # JSON has no infinity: a zero tolerance exceeded reads as null
        r["ratio"] = r["ratio"] if math.isfinite(r["ratio"]) else None
    figures = []
    na, nb = _numbers(summary_a or {}), _numbers(summary_b or {})
    for key in sorted(set(na) & set(nb)):
        x, y = na[key], nb[key]
        allowed = tol.for_figure(key, x)
        figures.append({"figure": key, "a": x, "b": y, "allowed": allowed, "ok": bool(abs(x - y) <= allowed)})
    missing = sorted(set(a) - set(b))        # a signal of the reference that disappeared fails
    new = sorted(set(b) - set(a))            # one added since the reference is listed only
    ok = all(r["ok"] for r in rows) and all(f["ok"] for f in figures) and not missing
    windows = [[float(t[s]), float(t[e - 1])] for s, e in _runs(excluded)]
    return {"ok": ok, "time_span_s": [float(lo), float(hi)], "excluded_windows_s": windows, "signals": rows,
            "summary": figures, "missing_signals": missing, "new_signals": new}


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, end) index pairs of the True runs of a boolean mask."""
    edges = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    return list(zip(np.where(edges == 1)[0], np.where(edges == -1)[0]))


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


# Packages whose releases change a run's numbers (MuJoCo's integrator and contact, numba's codegen, numpy's
# and scipy's kernels): a golden made with other versions is named first when it fails.
PHYSICS_PACKAGES = ("mujoco", "numba", "numpy", "scipy")


def version_mismatch(made_with: dict, this_run: dict, packages=PHYSICS_PACKAGES) -> str | None:
    """"goldens made with mujoco 4.1.0, this run 4.2.0" for each physics package whose version differs."""
    diffs = [f"{p} {made_with[p]}, this run {this_run.get(p, 'not installed')}" for p in packages
             if p in made_with and made_with[p] != this_run.get(p)]
    if not diffs:
        return None
    return ("goldens made with " + "; ".join(diffs)
            + " (install the lock: pip install -r requirements.lock; upgrading: tools/upgrade-deps, README)")


def format_report(report: dict, n: int = 10) -> str:
    lines = [report["version_mismatch"]] if report.get("version_mismatch") else []
    lines += [f"{'signal':<28} {'max |dev|':>12} {'at t [s]':>9} {'allowed':>12} {'rms dev':>11} {'allowed':>11}  result"]
    for r in report["signals"][:n]:
        rms = (f"{r['rms_dev']:11.4g} {r['rms_allowed']:11.4g}" if "rms_dev" in r else f"{'-':>11} {'-':>11}")
        lines.append(f"{r['signal']:<28} {r['max_abs_dev']:12.5g} {r['at_time_s']:9.4f} {r['allowed']:12.5g} {rms}  "
                     f"{'ok' if r['ok'] else 'FAIL'}")
    if report.get("excluded_windows_s"):
        spans = ", ".join(f"{a:.3f}-{b:.3f}" for a, b in report["excluded_windows_s"])
        lines.append(f"discontinuity windows (no pointwise bound) [s]: {spans}")
    bad = [f for f in report["summary"] if not f["ok"]]
    for f in bad[:n]:
        lines.append(f"summary {f['figure']}: {f['a']:.6g} vs {f['b']:.6g} (allowed ±{f['allowed']:.3g})  FAIL")
    if report["missing_signals"]:
        lines.append(f"signals of run A missing in run B: {', '.join(report['missing_signals'])}")
    if report.get("new_signals"):
        lines.append(f"signals new in run B (not compared): {', '.join(report['new_signals'])}")
    lines.append("PASS" if report["ok"] else "FAIL: tolerances exceeded")
    return "\n".join(lines)
