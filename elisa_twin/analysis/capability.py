"""The rig's capability envelope against the runway's demand (paper Fig. 12-13, R4 of docs/design.md §7).

Capability: the closed-loop sine tests (`closed_loop.py`, Fig. 11) give per command amplitude A_i its
bandwidth f_i: by default (`saturation_limit=None`, the paper's method) the -3 dB bandwidth, cut below
the first test that is not a sine response (a limit cycle: `closed_loop.DISTORTION_LIMIT`). With a
`saturation_limit` (e.g. `SATURATION_LIMIT`, 5 %) it is cut at the last tested frequency below the first
test whose valve sat at its stop for more than that fraction of the analysed time: while the valve is
saturated the force loop is open, and the first harmonic can stay within -3 dB while the force is the
valve's flow limit, not the command (docs/analyses.md). The rig reproduces a sinusoidal leg force of amplitude F
at frequency f when a tested amplitude at least as large still passes there:

    F_cap(f) = max { A_i : f_i >= f }          (0 where no tested amplitude passes; a lower bound:
                                                amplitudes between the tested ones are not credited)

Demand: the force amplitude on one main leg for a sinusoidal runway of amplitude X0 at frequency f
(`command/gear_response.required_force`, describing-function linearisation of the aircraft on its
gears; by default the "any speed" envelope: no lift, worst nose-gear phase). The largest reproducible
irregularity at f is

    X0_max(f) = max { X0 : F_req(f, X0) <= F_cap(f) }                 (bisection in X0)

and, for a runway of pitch L0 run at up to speed v (f = v / L0), an irregularity X0 is reproduced at
every speed when X0 <= X0_max(f) for all f <= v / L0:

    L_min(X0) = v / f*(X0),   f*(X0) = sup { f : X0_max(f') >= X0 for all f' <= f }

The demand (`demand=`): "envelope" (default, the paper's figure): the aircraft with no lift and the NLG
phase that maximises the MLG force, one X0_max(f) for any pitch at any speed (an upper bound); "reference":
the aircraft at 22 m/s, its NLG H / v behind; "pitch": what a run on the runway meets in steady state. A
runway of pitch L0 is met at frequency f at the speed v = f L0, where the lift unloads the gear (the gas
spring softens, the resonance falls from 2.3 Hz to ~1.5 Hz at 60 m/s) and the NLG meets each wave H / v
earlier; so X0_max depends on (f, v), tabulated every PITCH_SPEED_STEP up to v_max, and

    reproduced(X0, L0)  <=>  X0 <= X0_max(f, v = f L0)  for every f <= v_max / L0,
    L_min(X0) = the shortest L0 from which every longer pitch is reproduced (`reproduces`, `shortest_pitch`).

The time-domain runs (`envelope_runs.py`, quasi-steady) are judged against this one: the envelope demand
overstates what the same run meets (docs/analyses.md).

Tested amplitudes whose wheel left the drum in the troughs (`contact_lost` in closed_loop.json, from
+-40 kN at the 30 kN mean) still count: their first-harmonic gain is what the load cell saw.

The paper: X0 <= 6 mm at any speed up to 60 m/s on a 10 m pitch (f up to 6 Hz), 20 mm below
1.67 Hz (L0 >= 35.9 m at 60 m/s), IRI > 2 mm/m reproducible.

`analyze_capability(closed_loop_doc, out_dir, ...)` writes capability.json, capability.csv and
capability.png (F_cap against F_req for a few X0; X0_max(f); L_min(X0)).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

#: the paper's statements (R4)
PAPER = {"x0_any_speed_m": 0.006, "pitch_m": 10.0, "speed_mps": 60.0, "x0_low_freq_m": 0.020,
         "f_low_hz": 1.67, "pitch_low_m": 35.9, "source": "De Martin et al. 2022, Fig. 12-13"}
DEFAULT_X0 = (0.002, 0.004, 0.006, 0.010, 0.020)       # m, demand curves drawn
X0_SEARCH_MAX = 0.1                                     # m, top of the X0 bisection (X0_max is capped there)
SATURATION_LIMIT = 0.05     # fraction of a test's time with |valve| at its stop above which it does not pass (option)


def usable_bandwidth(closed_loop_doc: dict, amplitude: float, bandwidth: float | None,
                     saturation_limit: float | None = None) -> tuple[float | None, float | None]:
    """(usable bandwidth [Hz] or None = up to the top tested frequency, first cut frequency [Hz] or None) of
    one tested amplitude: its -3 dB bandwidth cut at the last tested frequency below the first case that is
    not a sine response (distortion > DISTORTION_LIMIT: a limit cycle, whose first harmonic means nothing;
    always) or whose valve saturated more than `saturation_limit` (None: no saturation cut)."""
    from .closed_loop import DISTORTION_LIMIT
    cases = sorted((c for c in closed_loop_doc["cases"]
                    if "amplitude_n" in c and abs(c["amplitude_n"] - amplitude) <= 1e-6 * amplitude),
                   key=lambda c: c["freq_hz"])
    below = []
    for c in cases:
        saturated = saturation_limit is not None and c.get("valve_saturated_fraction", 0.0) > saturation_limit
        if saturated or c.get("distortion", 0.0) > DISTORTION_LIMIT:
            cut = below[-1] if below else 0.0
            return (cut if bandwidth is None else min(bandwidth, cut)), float(c["freq_hz"])
        below.append(float(c["freq_hz"]))
    return bandwidth, None


def capability_force(bandwidths: list[tuple[float, float | None]], freqs: np.ndarray, f_top: float) -> np.ndarray:
    """F_cap(f) [N] from (amplitude [N], -3 dB bandwidth [Hz] or None) pairs; None means the gain stayed
    above -3 dB up to the top tested frequency `f_top`."""
    f = np.asarray(freqs, float)
    cap = np.zeros(f.size)
    for amp, bw in bandwidths:
        reach = f_top if bw is None else bw
        cap = np.where(f <= reach, np.maximum(cap, amp), cap)
    return cap


def max_irregularity(f: float, force_cap: float, demand, x0_hi: float = 0.1, tol: float = 1e-5) -> float:
    """X0_max [m] at f: the largest X0 in [0, x0_hi] with demand(f, X0) <= force_cap, to within `tol` (the
    demand grows with X0). A safeguarded secant on g = demand - F_cap inside the bracket [lo, hi] (g(lo) <= 0
    < g(hi)); a step outside the bracket is a bisection; once a step is below tol / 2 the point tol / 2 on the
    other side closes the bracket. The demand is nearly proportional to X0 (its damping is a describing
    function), so this takes ~5 evaluations where bisection takes 14; the lower end is returned."""
    if force_cap <= 0.0:
        return 0.0
    g_hi = demand(f, x0_hi) - force_cap
    if g_hi <= 0.0:
        return x0_hi
    lo, hi = 0.0, x0_hi
    xa, ga, xb, gb = 0.0, -force_cap, x0_hi, g_hi          # the last two evaluated points
    while hi - lo > tol:
        x = xb - gb * (xb - xa) / (gb - ga) if gb != ga else 0.5 * (lo + hi)
        if abs(x - xb) < 0.5 * tol:                         # converged: close the bracket across the root
            x = xb - 0.5 * tol if gb > 0.0 else xb + 0.5 * tol
        if not lo < x < hi:
            x = 0.5 * (lo + hi)
        g = demand(f, x) - force_cap
        if g <= 0.0:
            lo = x
        else:
            hi = x
        xa, ga, xb, gb = xb, gb, x, g
    return lo


def min_pitch(freqs: np.ndarray, x0_max: np.ndarray, x0: float, speed: float) -> float:
    """L_min(X0) [m] at speed v: v / f*, f* the first frequency where X0_max falls below X0 (linear
    interpolation between grid points); inf if X0 fails already at the lowest frequency."""
    f, xm = np.asarray(freqs, float), np.asarray(x0_max, float)
    bad = np.nonzero(xm < x0)[0]
    if bad.size == 0:
        return speed / f[-1]                 # reproduced over the whole grid: at least this short
    i = int(bad[0])
    if i == 0:
        return math.inf
    x = (xm[i - 1] - x0) / (xm[i - 1] - xm[i])
    return speed / (f[i - 1] + x * (f[i] - f[i - 1]))


PITCH_SPEED_STEP = 5.0      # m/s, speed grid of the pitch demand's table, interpolated linearly between rows; measured
                            # on the 30 kN leg tests, 5 -> 2.5 m/s: L_min(20 mm) 16.27 -> 16.31 m, L_min(30 mm) 23.35 -> 23.47 m


def pitch_table(freqs: np.ndarray, cap: np.ndarray, speeds: np.ndarray, generator, progress=None) -> np.ndarray:
    """X0_max [m] per (speed, frequency): the demand of the aircraft rolling at speeds[i] (its lift and the
    NLG's delay H / v, nose "delayed") against F_cap(freqs[j]); row i, column j."""
    from ..command.gear_response import NO_LIFT_SPEED, linearise, required_force
    table = np.zeros((len(speeds), len(freqs)))
    for i, v in enumerate(speeds):
        lm = linearise(speed=max(float(v), NO_LIFT_SPEED), generator=generator)
        demand = lambda f, x0, lm=lm: float(required_force([f], x0, model=lm, nose="delayed")[0])  # noqa: E731
        table[i] = [max_irregularity(float(f), float(c), demand, X0_SEARCH_MAX) for f, c in zip(freqs, cap)]
        if progress:
            progress(f"capability, pitch demand: {v:g} m/s done ({i + 1}/{len(speeds)})")
    return table


def reproduces(doc: dict, x0: float, pitch: float) -> bool:
    """Is a sinusoidal runway of amplitude X0 [m] and pitch L0 [m] reproduced at every speed up to the
    document's v_max? Every tabulated f <= v_max / L0 must have X0 <= X0_max(f), where X0_max(f) is, for a
    "pitch" document, that of the aircraft at the speed v = f L0 the runway is met at (its table
    interpolated linearly in speed), else the document's X0_max(f) (one speed for all f). A pitch whose top
    frequency lies beyond the table is not reproduced (nothing is known there)."""
    f = np.asarray(doc["frequency_hz"], float)
    top = doc["speed_mps"] / pitch
    if top > f[-1] + 1e-9:
        return False
    sel = np.nonzero(f <= top + 1e-9)[0]
    if "x0_max_by_speed_m" in doc:
        speeds = np.asarray(doc["pitch_speeds_mps"], float)
        table = np.asarray(doc["x0_max_by_speed_m"], float)
        reach = np.array([np.interp(f[j] * pitch, speeds, table[:, j]) for j in sel])
    else:
        reach = np.asarray(doc["x0_max_m"], float)[sel]
    return bool(np.all(x0 <= reach + 1e-9))


def shortest_pitch(doc: dict, x0: float, tol: float = 0.01) -> float:
    """L_min(X0) [m] of a capability document: the shortest pitch from which every longer pitch is
    reproduced (`reproduces`), to `tol`; inf if not even v_max / f_min is; v_max / f_max if the shortest
    tabulated pitch already is. One-speed documents give `min_pitch` on their X0_max(f) (the same
    boundary, interpolated between frequencies)."""
    f = np.asarray(doc["frequency_hz"], float)
    v = float(doc["speed_mps"])
    if "x0_max_by_speed_m" not in doc:
        return min_pitch(f, np.asarray(doc["x0_max_m"], float), x0, v)
    grid = v / f[::-1]                                  # ascending pitches: each top frequency a grid point
    ok = [reproduces(doc, x0, float(L)) for L in grid]
    if not ok[-1]:
        return math.inf
    k = len(ok) - 1
    while k > 0 and ok[k - 1]:
        k -= 1
    if k == 0:
        return float(grid[0])
    return _bisect(lambda L: reproduces(doc, x0, L), float(grid[k - 1]), float(grid[k]), tol, at_lo=False)[1]


def _bisect(predicate, lo: float, hi: float, tol: float, at_lo: bool) -> tuple[float, float]:
    """[lo, hi] narrowed to `tol` around the switch of `predicate`, which is `at_lo` at lo and not at hi."""
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if predicate(mid) == at_lo:
            lo = mid
        else:
            hi = mid
    return lo, hi


def largest_reproduced(doc: dict, pitch: float, tol: float = 1e-5) -> float:
    """The largest X0 [m] that `reproduces` on pitch L0: the smallest X0_max(f) over f <= v_max / L0 for a
    one-speed document, a bisection (to `tol`, up to X0_SEARCH_MAX) on `reproduces` for a pitch document;
    0 when the pitch's top frequency lies beyond the table."""
    f = np.asarray(doc["frequency_hz"], float)
    top = doc["speed_mps"] / pitch
    if top > f[-1] + 1e-9:
        return 0.0
    if "x0_max_by_speed_m" not in doc:
        sel = f <= top + 1e-9
        return float(np.min(np.asarray(doc["x0_max_m"], float)[sel])) if sel.any() else X0_SEARCH_MAX
    if reproduces(doc, X0_SEARCH_MAX, pitch):
        return X0_SEARCH_MAX
    return _bisect(lambda x0: reproduces(doc, x0, pitch), 0.0, X0_SEARCH_MAX, tol, at_lo=True)[0]


DEMANDS = {"envelope": "no lift, worst NLG phase (any speed)",
           "reference": "reference speed {ref:g} m/s",
           "pitch": "the runway's own speeds: f met at v = f L0 (lift and NLG delay at v), up to {v:g} m/s"}


def capability(closed_loop_doc: dict, *, speed: float = 60.0, x0_grid=None, freqs=None, demand: str = "envelope",
               rig=None, aircraft=None, saturation_limit: float | None = None, progress=None) -> dict:
    """The capability document (module docstring) from a closed_loop.json document. demand: "envelope"
    (no lift, the worst NLG phase: any pitch at any speed), "reference" (the aircraft at 22 m/s, the NLG
    delayed) or "pitch" (per pitch L0, each frequency f at the speed v = f L0 where the runway is met there:
    the lift and the NLG delay of that speed; what a run on that runway meets in steady state; a table of
    X0_max over speeds every PITCH_SPEED_STEP up to v_max, `reproduces` interpolates it)."""
    from ..command.gear_response import NO_LIFT_SPEED, DEFAULT_SPEED, linearise, required_force
    from ..command.generator import ForceCommandGenerator
    from ..command.aircraft import load_aircraft
    from elisa_twin.model.params import load_rig
    if demand not in DEMANDS:
        raise ValueError(f"demand must be one of {', '.join(DEMANDS)}, got {demand!r}")
    per_amp = closed_loop_doc["amplitudes"]
    f_top = max(c["freq_hz"] for c in closed_loop_doc["cases"])
    usable = [usable_bandwidth(closed_loop_doc, float(s["amplitude_n"]), s["bandwidth_hz"], saturation_limit)
              for s in per_amp]
    pairs = [(float(s["amplitude_n"]), u[0]) for s, u in zip(per_amp, usable)]
    freqs = np.linspace(0.2, 6.0, 59) if freqs is None else np.asarray(freqs, float)
    cap = capability_force(pairs, freqs, f_top)
    aircraft = aircraft or load_aircraft()
    rig = rig or load_rig("baseline")
    gen = ForceCommandGenerator(aircraft, rig)
    curve_speed = {"envelope": NO_LIFT_SPEED, "reference": DEFAULT_SPEED, "pitch": speed}[demand]
    lm = linearise(speed=curve_speed, generator=gen)
    nose = "worst" if demand == "envelope" else "delayed"
    demand_at = lambda f, x0: float(required_force([f], x0, model=lm, nose=nose)[0])  # noqa: E731
    doc = {"frequency_hz": [float(x) for x in freqs], "speed_mps": speed}
    if demand == "pitch":
        speeds = np.unique(np.r_[np.arange(0.0, speed, PITCH_SPEED_STEP), speed])
        table = pitch_table(freqs, cap, speeds, gen, progress)
        x0_max = table[-1]                                   # at v_max
        doc |= {"pitch_speeds_mps": [float(v) for v in speeds], "x0_max_by_speed_m": table.tolist()}
    else:
        x0_max = np.array([max_irregularity(float(f), float(c), demand_at, X0_SEARCH_MAX) for f, c in zip(freqs, cap)])
    doc["x0_max_m"] = [float(x) for x in x0_max]
    x0_grid = np.linspace(0.001, 0.030, 30) if x0_grid is None else np.asarray(x0_grid, float)
    lmin = [shortest_pitch(doc, float(x)) for x in x0_grid]
    curves = [{"x0_m": float(x), "force_amplitude_n": [demand_at(float(f), float(x)) for f in freqs]}
              for x in DEFAULT_X0]
    i_ref = int(np.argmin(np.abs(freqs - PAPER["speed_mps"] / PAPER["pitch_m"])))
    up_to_6hz = largest_reproduced(doc, speed / (PAPER["speed_mps"] / PAPER["pitch_m"]))   # every f <= 6 Hz
    return doc | {
        "mean_n": closed_loop_doc.get("mean_n"),
        "aircraft": aircraft.name, "aircraft_mass_kg": float(aircraft.mass.total),
        "tested": [{"amplitude_n": float(s["amplitude_n"]), "bandwidth_hz": s["bandwidth_hz"],
                    "usable_bandwidth_hz": u[0], "cut_from_hz": u[1],    # the first test saturated or not a sine response
                    "contact_lost": bool(s.get("contact_lost", False))} for s, u in zip(per_amp, usable)],
        "saturation_limit": saturation_limit,
        "top_tested_frequency_hz": f_top,
        "demand_kind": demand, "demand": DEMANDS[demand].format(ref=DEFAULT_SPEED, v=speed),
        "force_capability_n": [float(x) for x in cap],
        "x0_search_max_m": X0_SEARCH_MAX,
        "x0_m": [float(x) for x in x0_grid],
        "min_pitch_m": [None if not math.isfinite(v) else float(v) for v in lmin],
        "x0_max_up_to_6hz_m": up_to_6hz,
        "x0_max_at_paper_frequency_m": float(x0_max[i_ref]),
        "capability_zero_above_hz": _zero_above(pairs, f_top),
        "demand_curves": curves, "demand_curves_speed_mps": float(curve_speed), "paper": PAPER,
        "method": "F_cap(f) = max tested amplitude whose usable bandwidth (-3 dB, cut below the first test with "
                  f"the valve saturated > {saturation_limit} of the time; None: no cut) >= f (closed_loop.json); X0_max by "
                  "a safeguarded secant on the gear-response demand; L_min = the shortest pitch from which every "
                  "longer one is reproduced (elisa_twin/analysis/capability.py)",
    }


def _zero_above(pairs, f_top: float) -> float:
    """Above this frequency no tested amplitude passes: F_cap is below the smallest one tested (the
    staircase's 0 is a lower bound, not a measurement of zero)."""
    return float(max(f_top if b is None else b for _, b in pairs))


def plot_capability(path: Path, doc: dict) -> None:
    import matplotlib.pyplot as plt
    fig = capability_figure(doc)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def capability_figure(doc: dict):
    """Capability vs demand (Fig. 12), X0_max(f) and L_min(X0) (Fig. 13), a matplotlib Figure."""
    import matplotlib.pyplot as plt
    f = np.array(doc["frequency_hz"])
    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(15, 4.6))
    a1.step(f, np.array(doc["force_capability_n"]) / 1e3, where="post", color="k", lw=2, label="rig capability (twin)")
    for i, c in enumerate(doc["demand_curves"]):
        a1.plot(f, np.array(c["force_amplitude_n"]) / 1e3, color=f"C{i}", label=f"demand X0 = {c['x0_m'] * 1e3:g} mm")
    a1.set_xlabel("frequency [Hz]")
    a1.set_ylabel("force amplitude per main leg [kN]")
    a1.set_title("capability vs demand (Fig. 12)" + (f", demand at {doc['demand_curves_speed_mps']:g} m/s"
                                                      if doc.get("demand_kind") == "pitch" else ""))
    a1.legend(fontsize=7)
    if "x0_max_by_speed_m" in doc:                       # pitch demand: X0_max(f) of the aircraft at a few speeds
        speeds, table = doc["pitch_speeds_mps"], np.array(doc["x0_max_by_speed_m"])
        for k in sorted({len(speeds) - 1, len(speeds) // 3, 2 * len(speeds) // 3}):
            a2.plot(f, table[k] * 1e3, ".-", ms=3, label=f"aircraft at {speeds[k]:g} m/s")
    else:
        a2.plot(f, np.array(doc["x0_max_m"]) * 1e3, "k.-")
    a2.axhline(PAPER["x0_any_speed_m"] * 1e3, color="C3", ls=":", label="paper: 6 mm up to 6 Hz")
    a2.axvline(PAPER["f_low_hz"], color="C2", ls=":", label="paper: 20 mm below 1.67 Hz")
    a2.set_xlabel("frequency [Hz]")
    a2.set_ylabel("largest reproducible X0 [mm]")
    a2.set_title("X0_max(f)")
    a2.legend(fontsize=7)
    x0 = np.array(doc["x0_m"]) * 1e3
    lm = np.array([np.nan if v is None else v for v in doc["min_pitch_m"]], float)
    a3.plot(x0, lm, "k.-", label=f"twin, up to {doc['speed_mps']:g} m/s")
    a3.plot([PAPER["x0_any_speed_m"] * 1e3, PAPER["x0_low_freq_m"] * 1e3], [PAPER["pitch_m"], PAPER["pitch_low_m"]],
            "r*", ms=10, label="paper")
    a3.set_xlabel("irregularity amplitude X0 [mm]")
    a3.set_ylabel("shortest reproducible pitch L_min [m]")
    a3.set_title("operating envelope (Fig. 13)")
    a3.legend(fontsize=7)
    for a in (a1, a2, a3):
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig


def analyze_capability(closed_loop_doc: dict, out_dir, **kwargs) -> dict:
    """Write capability.json, capability.csv and capability.png into out_dir; returns the document."""
    doc = capability(closed_loop_doc, **kwargs)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    lines = ["freq_hz,force_capability_n,x0_max_m"]
    lines += [f"{a:.6g},{b:.6g},{c:.6g}" for a, b, c in zip(doc["frequency_hz"], doc["force_capability_n"], doc["x0_max_m"])]
    (out / "capability.csv").write_text("\n".join(lines) + "\n")
    (out / "capability.json").write_text(json.dumps(doc, indent=2) + "\n")
    plot_capability(out / "capability.png", doc)
    return doc
