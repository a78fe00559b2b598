"""Closed-loop sine tests of the nonlinear twin: the force loop's response vs command amplitude (paper Fig. 11, R2).

For each amplitude A and frequency f the twin starts loaded in static equilibrium at the mean force
(the leg on the stationary drum), the force command is

    F_c(t) = mean + A sin(2 pi f t),

and after a settling time (`settle_periods`, at least `settle_min`) the first harmonic of the
load-cell force (`load_cell_force`, the physical force between rod and platform) and of the command
are fitted by least squares over `periods` whole periods. Gain = |F_1 / F_c1| in dB, phase = its angle.
Per amplitude: the -3 dB bandwidth (first crossing, interpolated in log-frequency), the peak gain and
where it is, and whether the wheel left the drum (`contact_lost`: tire force <= 0 at some instant).

The mean: the paper's Fig. 11 uses a mean of 0 kN, which needs a pull on the leg on the negative
half-waves; in this twin the tire is compressive only (eq. 8) and the moving assembly weighs about
4.5 kN, so a mean of 0 lifts the wheel off the drum. The default mean of 30 kN keeps the leg loaded
up to +-30 kN; the larger amplitudes lose contact on the negative half-waves (reported as
`contact_lost`) and are still measured, the loss of contact being part of what the rig would do.
A case that trips one of the rig's protections (protections.py; at +-40 and +-50 kN below ~0.8 Hz the
platform runs past its over-travel limit once the wheel has left the drum) is recorded with the
monitor's name (`protection_tripped`) and measured again with the protections off.
A mean of 0 kN is the blocked-load set-up (`platform.fixture = "locked"`, `analyze closed-loop --fixture
locked`): the platform held against the frame by a stiff spring, the wheel clear of the drum, the HLA
pushing and pulling on the lock; little flow is needed there, so no roll-off to < 1 Hz (the figures
measured with the rig paper-eq1: docs/analyses.md). The spring fixture (`--fixture spring`, docs/fixtures.md) is a compliant load at
0 kN, where the flow limit gives that roll-off.

The frequency grid (default 0.2-30 Hz, 7 per decade) is followed by `refine` rounds (`REFINE_ROUNDS` in
`analyze closed-loop` and `reproduce`, none with --quick): per amplitude the geometric midpoints beside each
local gain maximum and inside the bracket of the first -3 dB crossing (`refinement_freqs`), so that the
peak and the bandwidth do not depend on where the grid's points fall.

Every (amplitude, frequency) case is independent: cases run on a spawn process pool (sweep.process_pool), longest
first, with a progress line per case on stderr.
"""

from __future__ import annotations

import json
import math
import sys
import time
from concurrent.futures import as_completed
from contextlib import nullcontext
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from elisa_twin.model.params import Rig
from elisa_twin.model.scenario import Scenario
from elisa_twin.analysis.sweep import process_pool
from .frequency_response import first_harmonic

DEFAULT_AMPLITUDES = (5e3, 10e3, 20e3, 30e3, 40e3, 50e3)
DEFAULT_MEAN = 30e3
#: the paper's Fig. 11 (R2 of docs/design.md §7)
PAPER = {"bandwidth_5kN_hz": 8.9, "bandwidth_above_40kN_hz": "< 1", "peak_gain_db": "< 1",
         "mean_n": 0.0, "source": "De Martin et al. 2022, Fig. 11"}


def default_freqs(f_lo: float = 0.2, f_hi: float = 30.0, per_decade: int = 7) -> np.ndarray:
    n = int(round(per_decade * math.log10(f_hi / f_lo))) + 1
    return np.geomspace(f_lo, f_hi, n)


@dataclass(frozen=True)
class SineTest:
    """Settling `settle_periods` periods, at least `settle_min` and at most `settle_max` seconds (at 0.2 Hz
    two periods would be 10 s), then `periods` analysed periods.

    settle_min is set by a convergence measurement on the loaded leg at +-5 kN (mean 30 kN; 400 N seals), where the
    valve saturates a few % of each period between 5 and 7 Hz and the response takes ~1 s to become
    periodic: against 2 s of settling and 24 analysed periods, 0.3 s / 3 periods read 5.5 Hz at +0.20 dB
    (converged +1.33 dB) and 6.5 Hz at -2.24 dB (-3.23 dB); 1 s / 3 periods read +1.41 and -3.25 dB, and
    within 0.05 dB at 2 and 11 Hz (tests/analysis/test_analysis_closed_loop.py checks 5.5 Hz)."""
    settle_periods: int = 2
    settle_min: float = 1.0         # s
    settle_max: float = 2.5         # s
    periods: int = 3                # analysed whole periods

    @classmethod
    def quick(cls) -> "SineTest":
        """--quick: 1 settling period (at least 0.3 s) + 2 analysed periods, a rough look (not converged
        where the valve saturates, see above)."""
        return cls(settle_periods=1, settle_min=0.3, periods=2)

    def plan(self, f: float) -> tuple[float, int]:
        """(settling time [s], analysed periods)."""
        return min(max(self.settle_periods / f, self.settle_min), max(self.settle_max, self.settle_min)), self.periods

    def duration(self, f: float) -> float:
        t_s, n = self.plan(f)
        return t_s + n / f


def sine_scenario(rig: Rig, mean: float, amplitude: float, freq: float, duration: float) -> Scenario:
    """Loaded at `mean` on the stationary drum (the load cell reading it), command mean + amplitude
    sin(2 pi f t) from t = 0."""
    from .margins import loaded_hla_force
    return Scenario.model_validate({
        "name": "force-loop-sine-test", "description": "closed-loop sine test of the force loop (Fig. 11)",
        "rig": rig.name, "duration": duration, "surface": "dry_asphalt",
        "record_period": rig.simulation.controller_period, "end_when_done": False,
        "initial": {"gap": 0.01, "loaded_force": loaded_hla_force(rig, mean)},
        "descent": {"velocity": 0.04, "touchdown_force": 300.0, "release_rate": 0.5, "release_depth": 0.5},
        "force_command": [{"kind": "constant", "value": mean},
                          {"kind": "sine", "amplitude": amplitude, "frequency": freq}],
    })


#: a case whose load cell carries more than this rms (relative to the command's) outside the fundamental is
#: no sine response: a limit cycle of the loop or a hard saturation (its first-harmonic gain says nothing)
DISTORTION_LIMIT = 0.5

def run_case(rig: Rig, mean: float, amplitude: float, freq: float, test: SineTest = SineTest()) -> dict:
    """One sine test; returns gain_db, phase_deg and the case's diagnostics, among them `distortion`: the
    rms of the load cell off its mean and fundamental over the command's rms (DISTORTION_LIMIT)."""
    from elisa_twin.sim.loop import Twin
    t_s, n_m = test.plan(freq)
    T = rig.simulation.controller_period
    duration = math.ceil((t_s + n_m / freq) / T - 1e-9) * T
    sc = sine_scenario(rig, mean, amplitude, freq, duration)
    result = Twin(rig, sc).run(progress=False)
    tripped = (result.extra.get("protections") or {}).get("first")
    if tripped is not None:
        # an interlock stopped the test (e.g. over-travel: the wheel off the drum at the large amplitudes):
        # the case is recorded as tripped and measured again with the protections off, the characterization
        # a rig engineer runs under supervision with the limit detectors bypassed
        result = Twin(rig.model_copy(update={"protections": None}), sc).run(progress=False)
    s = result.signals
    t = s["time"]
    t0, t1 = duration - n_m / freq, duration
    C = first_harmonic(t, s["force_cmd"], freq, t0, t1)
    F = first_harmonic(t, s["load_cell_force"], freq, t0, t1)
    H = F / C
    win = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    err = s["force_cmd"][win] - s["load_cell_force"][win]
    cell = s["load_cell_force"][win]
    rest = cell - cell.mean() - np.real(F * np.exp(2j * np.pi * freq * t[win]))   # what is not the fundamental
    return {"amplitude_n": float(amplitude), "freq_hz": float(freq), "mean_n": float(mean),
            "gain_db": float(20 * np.log10(abs(H))), "phase_deg": float(np.degrees(np.angle(H))),
            "contact_lost": rig.platform.fixture == "free" and bool(np.min(s["tire_force"]) <= 0.0),
            "protection_tripped": tripped,
            "valve_saturated_fraction": float(np.mean(np.abs(s["valve_cmd"][win]) >= 0.999)),
            "error_rms_n": float(np.sqrt(np.mean((err - err.mean()) ** 2))),
            "distortion": float(np.sqrt(np.mean(rest ** 2)) / (abs(amplitude) / math.sqrt(2.0))),
            "settle_s": float(t0), "periods": n_m, "sim_time_s": float(t[-1]), "wall_time_s": result.wall_time}


def bandwidth(freqs: np.ndarray, gain_db: np.ndarray, level: float = -3.0) -> float | None:
    """First frequency where the gain falls below `level` dB (log-frequency interpolation); None if it
    never does in the range (and the first frequency if it is already below)."""
    freqs, gain_db = np.asarray(freqs), np.asarray(gain_db)
    below = np.nonzero(gain_db < level)[0]
    if below.size == 0:
        return None
    i = int(below[0])
    if i == 0:
        return float(freqs[0])
    x = (gain_db[i - 1] - level) / (gain_db[i - 1] - gain_db[i])
    return float(np.exp(np.log(freqs[i - 1]) + x * (np.log(freqs[i]) - np.log(freqs[i - 1]))))


def summarize_amplitude(cases: list[dict]) -> dict:
    cases = sorted(cases, key=lambda c: c["freq_hz"])
    f = np.array([c["freq_hz"] for c in cases])
    g = np.array([c["gain_db"] for c in cases])
    bw = bandwidth(f, g)
    below = f <= (bw if bw is not None else f[-1])
    k = int(np.argmax(g))
    kb = int(np.argmax(np.where(below, g, -np.inf)))
    return {"amplitude_n": cases[0]["amplitude_n"], "bandwidth_hz": bw,
            "bandwidth_note": None if bw is not None else f"gain stays above -3 dB up to {f[-1]:g} Hz",
            "peak_gain_db": float(g[k]), "peak_freq_hz": float(f[k]),
            "peak_gain_below_bandwidth_db": float(g[kb]), "peak_freq_below_bandwidth_hz": float(f[kb]),
            "low_freq_gain_db": float(g[0]),
            "contact_lost": any(c["contact_lost"] for c in cases),
            "contact_lost_freqs_hz": [c["freq_hz"] for c in cases if c["contact_lost"]],
            "valve_saturated": any(c["valve_saturated_fraction"] > 0 for c in cases),
            "distorted_freqs_hz": [c["freq_hz"] for c in cases if c.get("distortion", 0.0) > DISTORTION_LIMIT],
            "protection_tripped_freqs_hz": [c["freq_hz"] for c in cases if c.get("protection_tripped")]}


#: refinement rounds of `analyze closed-loop` and `reproduce` (full mode): three rounds put the peaks and the
#: first -3 dB crossing within ~4 % in frequency on the default grid's 1.4 ratio
REFINE_ROUNDS = 3


def refinement_freqs(cases: list[dict], min_ratio: float = 1.03, peak_floor: float = -2.0) -> list[float]:
    """Frequencies that sharpen one amplitude's peaks and first -3 dB crossing on a grid (`cases` of one
    amplitude): the geometric midpoints between each interior local maximum of the gain at or above
    `peak_floor` [dB] and its two neighbours, and between the two points that bracket the first crossing;
    none where two points are already closer than `min_ratio`.

    Why: where the valve saturates the gain moves several dB between the default grid's points (+-5 kN on
    the leg: 4.78 Hz -1.56, 5.42 Hz +1.59, 5.65 Hz +0.72 dB), so a peak read on the grid alone passes or fails
    R2's < 1 dB by where the grid falls; a local maximum 2 dB under the largest can hide such a peak too."""
    cases = sorted(cases, key=lambda c: c["freq_hz"])
    f = np.array([c["freq_hz"] for c in cases])
    g = np.array([c["gain_db"] for c in cases])
    pairs = []
    for k in range(1, f.size - 1):
        if g[k] >= peak_floor and g[k] >= g[k - 1] and g[k] >= g[k + 1]:
            pairs += [(f[k - 1], f[k]), (f[k], f[k + 1])]
    below = np.nonzero(g < -3.0)[0]
    if below.size and below[0] > 0:
        i = int(below[0])
        pairs.append((f[i - 1], f[i]))
    out = []
    for lo, hi in pairs:
        mid = float(math.sqrt(lo * hi))
        if hi / lo >= min_ratio and not any(abs(mid / m - 1) < 1e-9 for m in out):
            out.append(mid)
    return sorted(out)


def _case_worker(args):
    rig, mean, amplitude, freq, test = args
    return run_case(rig, mean, amplitude, freq, test)


def sine_tests(rig: Rig, amplitudes=DEFAULT_AMPLITUDES, freqs=None, mean: float = DEFAULT_MEAN,
               test: SineTest = SineTest(), workers: int = 2, progress: bool = True, refine: int = 0) -> list[dict]:
    """All (amplitude, frequency) cases, in parallel, then `refine` rounds of `refinement_freqs` per amplitude
    (each round's cases added to the grid's); returns the case dicts sorted by amplitude, frequency (a
    refined case carries `refined`: its round)."""
    freqs = default_freqs() if freqs is None else np.asarray(freqs, float)
    out: list[dict] = []
    t0 = time.perf_counter()
    with process_pool(workers) if workers > 1 else nullcontext() as ex:
        out += _run_jobs(ex, [(rig, float(mean), float(a), float(f), test) for a in amplitudes for f in freqs],
                         test, progress, t0, "grid")
        for r in range(1, refine + 1):
            jobs = [(rig, float(mean), float(a), f, test) for a in amplitudes
                    for f in refinement_freqs([c for c in out if c["amplitude_n"] == float(a)])]
            if not jobs:
                break
            new = _run_jobs(ex, jobs, test, progress, t0, f"refinement {r}/{refine}")
            out += [dict(c, refined=r) for c in new]
    return sorted(out, key=lambda c: (c["amplitude_n"], c["freq_hz"]))


def _run_jobs(ex, jobs: list, test: SineTest, progress: bool, t0: float, stage: str) -> list[dict]:
    """Run the cases (longest first) on the pool `ex` (None: here), a progress line per case on stderr."""
    jobs = sorted(jobs, key=lambda j: -test.duration(j[3]))
    out: list[dict] = []

    def report(c):
        if progress:
            flags = (" contact lost" if c["contact_lost"] else "") + \
                    (" valve saturated" if c["valve_saturated_fraction"] > 0 else "") + \
                    (f" NOT A SINE RESPONSE (distortion {c['distortion']:.2f})" if c["distortion"] > DISTORTION_LIMIT
                     else "")
            sys.stderr.write(f"[{stage} {len(out):3d}/{len(jobs)}] {c['amplitude_n'] / 1e3:5.1f} kN "
                             f"{c['freq_hz']:7.3f} Hz  gain {c['gain_db']:+6.2f} dB  phase {c['phase_deg']:+7.1f} deg"
                             f"{flags}  ({time.perf_counter() - t0:5.0f} s)\n")
            sys.stderr.flush()

    if ex is None:
        for j in jobs:
            out.append(_case_worker(j))
            report(out[-1])
    else:
        for fu in as_completed([ex.submit(_case_worker, j) for j in jobs]):
            out.append(fu.result())
            report(out[-1])
    return out


def summarize(cases: list[dict]) -> list[dict]:
    amps = sorted({c["amplitude_n"] for c in cases})
    return [summarize_amplitude([c for c in cases if c["amplitude_n"] == a]) for a in amps]


def plot_closed_loop(path: Path, cases: list[dict], per_amp: list[dict], mean: float) -> None:
    import matplotlib.pyplot as plt
    fig = closed_loop_figure(cases, per_amp, mean)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def closed_loop_figure(cases: list[dict], per_amp: list[dict], mean: float):
    """Gain and phase per amplitude against frequency (Fig. 11 analogue), a matplotlib Figure."""
    import matplotlib.pyplot as plt
    fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(8, 7))
    for i, s in enumerate(per_amp):
        cs = [c for c in cases if c["amplitude_n"] == s["amplitude_n"]]
        f = [c["freq_hz"] for c in cs]
        bw = f", BW {s['bandwidth_hz']:.2f} Hz" if s["bandwidth_hz"] else ""
        lab = f"±{s['amplitude_n'] / 1e3:g} kN{bw}{' (contact lost)' if s['contact_lost'] else ''}"
        a1.semilogx(f, [c["gain_db"] for c in cs], ".-", color=f"C{i}", label=lab)
        a2.semilogx(f, [c["phase_deg"] for c in cs], ".-", color=f"C{i}")
    a1.axhline(-3, color="k", ls="--", lw=0.8)
    a1.axhline(0, color="k", lw=0.5)
    a1.set_ylabel("|F_z / F_c| [dB]")
    a2.set_ylabel("phase [deg]")
    a2.set_xlabel("frequency [Hz]")
    for a in (a1, a2):
        a.grid(True, which="both", alpha=0.3)
    a1.legend(fontsize=8, loc="lower left")
    a1.set_title(f"Closed-loop force response, mean {mean / 1e3:g} kN (paper Fig. 11: mean 0, 8.9 Hz at ±5 kN)")
    fig.tight_layout()
    return fig


def analyze_closed_loop(rig: Rig, out_dir, amplitudes=DEFAULT_AMPLITUDES, mean: float = DEFAULT_MEAN,
                        freqs=None, test: SineTest = SineTest(), workers: int = 2, progress: bool = True,
                        refine: int = 0) -> dict:
    """Run the sine tests (with `refine` rounds of refinement_freqs) and write closed_loop.json,
    closed_loop.csv and closed_loop.png into out_dir."""
    from ..errors import UserError
    amplitudes = [float(a) for a in amplitudes]
    if not amplitudes or any(not (math.isfinite(a) and a > 0) for a in amplitudes):
        raise UserError("amplitudes must be positive forces", key="--amplitudes")
    if not math.isfinite(mean):
        raise UserError("must be a finite force", key="--mean")
    if workers < 1:
        raise UserError("must be at least 1", key="--workers")
    if not (isinstance(refine, int) and 0 <= refine <= 10):
        raise UserError("must be a whole number of rounds from 0 to 10", key="--refine")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    cases = sine_tests(rig, amplitudes, freqs, mean, test, workers, progress, refine)
    per_amp = summarize(cases)
    doc = {"rig": rig.name, "mean_n": float(mean), "fixture": rig.platform.fixture,
           "bypass_diameter_m": rig.hydraulics.bypass.diameter,
           "force_loop": {k: float(v) for k, v in rig.force_loop.model_dump().items()},
           "test": asdict(test), "refine_rounds": refine, "signal": "load_cell_force (physical) vs force_cmd, first harmonics",
           "amplitudes": per_amp, "paper": PAPER, "cases": cases,
           "wall_time_s": time.perf_counter() - t0}
    with open(out / "closed_loop.csv", "w") as fh:
        fh.write("amplitude_n,freq_hz,gain_db,phase_deg\n")
        for c in cases:
            fh.write(f"{c['amplitude_n']:.6g},{c['freq_hz']:.6g},{c['gain_db']:.6g},{c['phase_deg']:.6g}\n")
    (out / "closed_loop.json").write_text(json.dumps(doc, indent=2) + "\n")
    plot_closed_loop(out / "closed_loop.png", cases, per_amp, mean)
    return doc
