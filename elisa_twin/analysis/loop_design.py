"""What eq. (1) can do on the measured plant: a gain search against margins and the set response.

The plant of the force loop is nonlinear (HLA seal friction, the strut's seal friction, the
turbulent by-pass, the valve's flow law), so its frequency response depends on the level: a
describing function per valve amplitude. For each level l in `levels` the plant
G_l = F_z / u_valve is measured with the loops bypassed (`margins.plant_frf`, stepped sine from the
loaded equilibrium). For every candidate (K_I, K_P, K_D, K_F) of a grid, with K_x = 0 and the rig's
K_0, delay and derivative filter, the loop and the set response follow by linear composition:

    C(z)   = K_0 [K_I T / (1 - z^-1) + K_P + K_D a (1 - z^-1) / (T (1 - (1 - a) z^-1))]   feedback part
    S(z)   = K_0 [K_I T / (1 - z^-1) + K_F (1 + tau_F D(z))]                               set part, D the
                                                                    filtered derivative, tau_F `k_f_lead`
    L_l    = C z^-n_d G_l,        T_l = S z^-n_d G_l / (1 + L_l)

GM and PM of L_l come from python-control (`margins.margins`); the -3 dB bandwidth (first crossing)
and the peak of |T_l| from the grid. A candidate is admissible when GM >= gm_min and PM >= pm_min at
every level; the best admissible one has the largest worst-level bandwidth among those whose worst
peak is <= peak_max (if none, the smallest worst peak).

What it shows on the baseline: docs/analyses.md.

`analyze_loop_design(rig, out_dir, ...)` writes loop_design.json (levels, constraints, the
baseline's and the best candidate's figures per level), candidates.csv (every candidate, worst-level
figures) and loop_design.png (|T| per level for the baseline and the best candidate, and the
bandwidth-vs-gain-margin cloud of the grid).
"""

from __future__ import annotations

import csv
import dataclasses
import itertools
import json
from pathlib import Path

import numpy as np

from elisa_twin.model.params import Rig
from .margins import DEFAULT_FORCE, PAPER_GAIN_MARGIN_DB, PAPER_PHASE_MARGIN_DEG, Excitation, margins, plant_frf

#: valve-command amplitudes [fraction of rated] of the plant measurements: 1 % is the margins'
#: level (strut held by its seal friction), 3 % and 6 % the level of the +-5 kN sine tests
DEFAULT_LEVELS = (0.01, 0.03, 0.06)
#: the grid, around the calibrated baseline (K_I 2.2e-4 1/(N s), the rest 0)
DEFAULT_GRID = {
    "k_i": (5e-5, 1e-4, 2.2e-4, 4e-4, 7e-4, 1e-3, 2e-3),      # 1/(N s)
    "k_p": (0.0, 1e-6, 2e-6, 5e-6, 1e-5),                      # 1/N
    "k_d": (0.0, 3e-9, 1e-8, 3e-8),                            # s/N
    "k_f": (0.0, 1e-5, 2e-5, 4e-5),                            # 1/N
}
#: the paper's Fig. 11 bandwidth at +-5 kN [Hz]
PAPER_BANDWIDTH_HZ = 8.9


def set_response_frf(gains, T: float, n_delay: int, freqs: np.ndarray, G: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(L, T_set) of eq. (1) with K_x = 0 on the plant FRF G (module docstring)."""
    from .frequency_response import force_controller_frf
    f = np.asarray(freqs, float)
    delay = np.exp(-2j * np.pi * f * T * n_delay)
    C = force_controller_frf(gains, T, f)
    z1 = np.exp(-2j * np.pi * f * T)
    a = T / (gains.derivative_filter + T) if gains.derivative_filter > 0 else 1.0
    lead = 1.0 + gains.k_f_lead * a * (1 - z1) / (T * (1 - (1 - a) * z1))   # K_F (F_c + tau_F dF_c/dt)
    S = force_controller_frf(dataclasses.replace(gains, k_p=0.0, k_d=0.0), T, f) + gains.k_0 * gains.k_f * lead
    L = C * delay * G
    return L, S * delay * G / (1.0 + L)


def bandwidth_and_peak(freqs: np.ndarray, H: np.ndarray, level_db: float = -3.0) -> tuple[float | None, float]:
    """(first frequency where |H| < level_db, log-interpolated, None if never; peak of |H| [dB])."""
    from .closed_loop import bandwidth
    g = 20 * np.log10(np.abs(H))
    return bandwidth(np.asarray(freqs), g, level_db), float(np.max(g))


def evaluate(gains, T: float, n_delay: int, plants: dict) -> dict:
    """Per level: GM, PM, crossovers, predicted bandwidth and peak; plus the worst over the levels."""
    per = {}
    for level, (freqs, G) in plants.items():
        L, Tset = set_response_frf(gains, T, n_delay, freqs, G)
        m = margins(freqs, L)
        bw, peak = bandwidth_and_peak(freqs, Tset)
        per[level] = {**m, "bandwidth_hz": bw, "peak_db": peak}
    vals = lambda k, bad: [bad if r[k] is None else r[k] for r in per.values()]  # noqa: E731
    # no phase crossover: an infinite gain margin; no gain crossover in the range: no phase margin
    worst = {"gain_margin_db": min(vals("gain_margin_db", np.inf)),
             "phase_margin_deg": min(vals("phase_margin_deg", -np.inf)),
             # no -3 dB crossing in the measured range: the bandwidth is at least its top
             "bandwidth_hz": min(vals("bandwidth_hz", float(max(f[-1] for f, _ in plants.values())))),
             "peak_db": max(vals("peak_db", np.inf))}
    return {"per_level": per, "worst": worst}


def search(rig: Rig, plants: dict, grid: dict = DEFAULT_GRID, gm_min: float = PAPER_GAIN_MARGIN_DB,
           pm_min: float = 60.0, peak_max: float = 1.0) -> dict:
    """Evaluate every grid candidate; returns {'candidates': [...], 'best': ..., 'baseline': ...}."""
    from ..actuation.electrohydraulic_hla import force_loop_gains
    T = rig.simulation.controller_period
    n_delay = int(round(rig.rt_computer.transport_delay / T))
    g0 = dataclasses.replace(force_loop_gains(rig), k_x=0.0)
    keys = ("k_i", "k_p", "k_d", "k_f")
    unknown = set(grid) - set(keys)
    if unknown:
        raise ValueError(f"unknown gains in the grid: {sorted(unknown)}")
    axes = [tuple(grid.get(k, (getattr(g0, k),))) for k in keys]
    cands = []
    for values in itertools.product(*axes):
        g = dataclasses.replace(g0, **dict(zip(keys, values)))
        ev = evaluate(g, T, n_delay, plants)
        w = ev["worst"]
        cands.append({"gains": dict(zip(keys, values)), **ev,
                      "admissible": bool(w["gain_margin_db"] >= gm_min and w["phase_margin_deg"] >= pm_min)})
    ok = [c for c in cands if c["admissible"]]
    flat = [c for c in ok if c["worst"]["peak_db"] <= peak_max]
    if flat:
        best = max(flat, key=lambda c: c["worst"]["bandwidth_hz"])
    elif ok:
        best = min(ok, key=lambda c: c["worst"]["peak_db"])
    else:
        best = None
    base = {"gains": {k: getattr(g0, k) for k in keys}, **evaluate(g0, T, n_delay, plants)}
    return {"candidates": cands, "best": best, "baseline": base, "admissible": len(ok), "admissible_flat": len(flat)}


def _finite(r: dict) -> dict:
    return {k: (None if isinstance(v, float) and not np.isfinite(v) else v) for k, v in r.items()}


def _jsonable(c: dict | None) -> dict | None:
    if c is None:
        return None
    return {"gains": c["gains"], "worst": _finite(c["worst"]),
            "per_level": {f"{lvl:g}": _finite(r) for lvl, r in c["per_level"].items()}}


def plot_loop_design(path: Path, plants: dict, rig: Rig, result: dict, title: str = "") -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from ..actuation.electrohydraulic_hla import force_loop_gains
    T = rig.simulation.controller_period
    n_delay = int(round(rig.rt_computer.transport_delay / T))
    g0 = dataclasses.replace(force_loop_gains(rig), k_x=0.0)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.8))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, (level, (freqs, G)) in enumerate(plants.items()):
        c = colours[i % len(colours)]
        _, Tb = set_response_frf(g0, T, n_delay, freqs, G)
        ax1.semilogx(freqs, 20 * np.log10(np.abs(Tb)), color=c, label=f"baseline, valve {level:.0%}")
        if result["best"] is not None:
            gb = dataclasses.replace(g0, **result["best"]["gains"])
            _, Tt = set_response_frf(gb, T, n_delay, freqs, G)
            ax1.semilogx(freqs, 20 * np.log10(np.abs(Tt)), "--", color=c, label=f"best, valve {level:.0%}")
    ax1.axhline(-3, color="grey", lw=0.8)
    ax1.axvline(PAPER_BANDWIDTH_HZ, color="k", ls=":", lw=0.8, label="paper 8.9 Hz (±5 kN)")
    ax1.set_ylim(-30, 15)
    ax1.set_xlabel("frequency [Hz]")
    ax1.set_ylabel("|F_z / F_c| predicted [dB]")
    ax1.grid(True, which="both", alpha=0.3)
    ax1.legend(fontsize=7)
    gm = np.array([c["worst"]["gain_margin_db"] for c in result["candidates"]], float)
    bw = np.array([c["worst"]["bandwidth_hz"] for c in result["candidates"]], float)
    pk = np.array([c["worst"]["peak_db"] for c in result["candidates"]], float)
    fin = np.isfinite(gm) & np.isfinite(bw)
    sc = ax2.scatter(gm[fin], bw[fin], c=np.clip(pk[fin], 0, 10), s=10, cmap="viridis")
    fig.colorbar(sc, ax=ax2, label="worst peak [dB] (clipped 0-10)")
    ax2.axvline(PAPER_GAIN_MARGIN_DB, color="k", ls=":", lw=0.8)
    ax2.axhline(PAPER_BANDWIDTH_HZ, color="k", ls=":", lw=0.8)
    ax2.plot([PAPER_GAIN_MARGIN_DB], [PAPER_BANDWIDTH_HZ], "r*", ms=12, label="paper (GM 25.6 dB, 8.9 Hz)")
    ax2.set_yscale("log")
    ax2.set_xlabel("worst-level gain margin [dB]")
    ax2.set_ylabel("worst-level -3 dB bandwidth [Hz]")
    ax2.grid(True, which="both", alpha=0.3)
    ax2.legend(fontsize=8)
    fig.suptitle(title or "eq. (1) gain search on the measured plant")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def analyze_loop_design(rig: Rig, out_dir, force: float = DEFAULT_FORCE, levels=DEFAULT_LEVELS,
                        grid: dict = DEFAULT_GRID, gm_min: float = PAPER_GAIN_MARGIN_DB, pm_min: float = 60.0,
                        peak_max: float = 1.0, workers: int = 2, exc: Excitation = Excitation(), progress=print) -> dict:
    """Measure the plant at each level, search the grid, write the files; returns the JSON document."""
    plants = {}
    for level in levels:
        if progress:
            progress(f"measuring the plant at {force / 1e3:g} kN, valve amplitude {level:.1%} ...")
        m = plant_frf(rig, force, dataclasses.replace(exc, amplitude=float(level)), workers=workers)
        plants[float(level)] = (m.freqs, m.H)
    result = search(rig, plants, grid, gm_min, pm_min, peak_max)
    doc = {"operating_point_force_n": float(force), "levels_valve_fraction": [float(x) for x in levels],
           "constraints": {"gain_margin_db_min": gm_min, "phase_margin_deg_min": pm_min, "peak_db_max": peak_max},
           "grid": {k: list(v) for k, v in grid.items()}, "candidates": len(result["candidates"]),
           "admissible": result["admissible"], "admissible_with_peak_below_max": result["admissible_flat"],
           "baseline": _jsonable(result["baseline"]), "best": _jsonable(result["best"]),
           "paper": {"gain_margin_db": PAPER_GAIN_MARGIN_DB, "phase_margin_deg": PAPER_PHASE_MARGIN_DEG,
                     "bandwidth_5kN_hz": PAPER_BANDWIDTH_HZ, "peak_db": "< 1"},
           "method": "linear composition of eq. (1) (K_x = 0) with the plant's describing functions; "
                     "see elisa_twin/analysis/loop_design.py"}
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "candidates.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["k_i", "k_p", "k_d", "k_f", "worst_gain_margin_db", "worst_phase_margin_deg",
                    "worst_bandwidth_hz", "worst_peak_db", "admissible"])
        for c in result["candidates"]:
            g, r = c["gains"], c["worst"]
            w.writerow([g["k_i"], g["k_p"], g["k_d"], g["k_f"], r["gain_margin_db"], r["phase_margin_deg"],
                        r["bandwidth_hz"], r["peak_db"], c["admissible"]])
    (out / "loop_design.json").write_text(json.dumps(doc, indent=2) + "\n")
    plot_loop_design(out / "loop_design.png", plants, rig, result,
                     f"eq. (1) gain search, plant at {force / 1e3:g} kN, valve levels "
                     + ", ".join(f"{x:.0%}" for x in levels))
    return doc
