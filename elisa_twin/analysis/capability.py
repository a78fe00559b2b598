"""The rig's capability envelope against the runway's demand (paper Fig. 12-13, R4 of DESIGN §7).

Capability: the closed-loop sine tests (`closed_loop.py`, Fig. 11) give per command amplitude A_i its
bandwidth f_i: by default (`saturation_limit=None`, the paper's method) the -3 dB bandwidth. With a
`saturation_limit` (e.g. `SATURATION_LIMIT`, 5 %) it is cut at the last tested frequency below the first
test whose valve sat at its stop for more than that fraction of the analysed time: while the valve is
saturated the force loop is open, and the first harmonic can stay within -3 dB while the force is the
valve's flow limit, not the command (measured on the leg at 30 kN: ±20 kN at 4 Hz -2.0 dB with the valve
saturated 40 % of the time; in the time domain, 20 mm / 10 m from 60 m/s stays within -2.8 dB with the
valve saturated in 17-43 % of its windows' time). The rig reproduces a sinusoidal leg force of amplitude F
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
    """(usable bandwidth [Hz] or None = up to the top tested frequency, first saturated frequency [Hz] or
    None) of one tested amplitude: its -3 dB bandwidth cut at the last tested frequency below the first
    case whose valve saturated more than `saturation_limit` (None: the -3 dB bandwidth alone)."""
    if saturation_limit is None:
        return bandwidth, None
    cases = sorted((c for c in closed_loop_doc["cases"] if abs(c["amplitude_n"] - amplitude) <= 1e-6 * amplitude),
                   key=lambda c: c["freq_hz"])
    below = []
    for c in cases:
        if c.get("valve_saturated_fraction", 0.0) > saturation_limit:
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
    """X0_max [m] at f: the largest X0 in [0, x0_hi] with demand(f, X0) <= force_cap (bisection; the
    demand grows with X0)."""
    if force_cap <= 0.0:
        return 0.0
    if demand(f, x0_hi) <= force_cap:
        return x0_hi
    lo, hi = 0.0, x0_hi
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if demand(f, mid) <= force_cap:
            lo = mid
        else:
            hi = mid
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


def capability(closed_loop_doc: dict, *, speed: float = 60.0, x0_grid=None, freqs=None,
               envelope: bool = True, rig=None, aircraft=None, saturation_limit: float | None = None) -> dict:
    """The capability document (module docstring) from a closed_loop.json document."""
    from ..command.gear_response import NO_LIFT_SPEED, DEFAULT_SPEED, linearise, required_force
    from ..command.generator import ForceCommandGenerator
    from ..command.aircraft import load_aircraft
    from ..params import load_rig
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
    lm = linearise(speed=NO_LIFT_SPEED if envelope else DEFAULT_SPEED, generator=gen)
    nose = "worst" if envelope else "delayed"
    demand = lambda f, x0: float(required_force([f], x0, model=lm, nose=nose)[0])  # noqa: E731
    x0_max = np.array([max_irregularity(float(f), float(c), demand, X0_SEARCH_MAX) for f, c in zip(freqs, cap)])
    x0_grid = np.linspace(0.001, 0.030, 30) if x0_grid is None else np.asarray(x0_grid, float)
    lmin = [min_pitch(freqs, x0_max, float(x), speed) for x in x0_grid]
    curves = [{"x0_m": float(x), "force_amplitude_n": [demand(float(f), float(x)) for f in freqs]}
              for x in DEFAULT_X0]
    i_ref = int(np.argmin(np.abs(freqs - PAPER["speed_mps"] / PAPER["pitch_m"])))
    return {
        "mean_n": closed_loop_doc.get("mean_n"),
        "aircraft": aircraft.name, "aircraft_mass_kg": float(aircraft.mass.total),
        "tested": [{"amplitude_n": float(s["amplitude_n"]), "bandwidth_hz": s["bandwidth_hz"],
                    "usable_bandwidth_hz": u[0], "saturated_from_hz": u[1],
                    "contact_lost": bool(s.get("contact_lost", False))} for s, u in zip(per_amp, usable)],
        "saturation_limit": saturation_limit,
        "top_tested_frequency_hz": f_top, "speed_mps": speed,
        "demand": "no lift, worst NLG phase (any speed)" if envelope else f"reference speed {DEFAULT_SPEED} m/s",
        "frequency_hz": [float(x) for x in freqs], "force_capability_n": [float(x) for x in cap],
        "x0_max_m": [float(x) for x in x0_max], "x0_search_max_m": X0_SEARCH_MAX,
        "x0_m": [float(x) for x in x0_grid],
        "min_pitch_m": [None if not math.isfinite(v) else float(v) for v in lmin],
        "x0_max_up_to_6hz_m": float(np.min(x0_max[freqs <= PAPER["speed_mps"] / PAPER["pitch_m"] + 1e-9])),
        "x0_max_at_paper_frequency_m": float(x0_max[i_ref]),
        "capability_zero_above_hz": _zero_above(pairs, f_top),
        "demand_curves": curves, "paper": PAPER,
        "method": "F_cap(f) = max tested amplitude whose usable bandwidth (-3 dB, cut below the first test with "
                  f"the valve saturated > {saturation_limit} of the time; None: no cut) >= f (closed_loop.json); X0_max by "
                  "bisection on the gear-response demand; L_min = v / f* (elisa_twin/analysis/capability.py)",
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
    a1.set_title("capability vs demand (Fig. 12)")
    a1.legend(fontsize=7)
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
