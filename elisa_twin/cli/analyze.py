"""The handlers of `elisa-twin analyze NAME` (declared in elisa_twin/cli/registry.py) and their argument helpers.

Forces accept plain newtons or units (`30kN`, `"30 kN"`); `--amplitudes` is a comma list whose
unit, if any, may be given once at the end (`5,10,20kN`). Bad input is one line `error: ...` and
exit code 2 (a `UserError`, printed by `elisa_twin.cli.main`). Figures go to files: each handler runs
with matplotlib's Agg backend.
"""

from __future__ import annotations

import functools
import math
import re
import sys
from pathlib import Path

from elisa_twin.errors import UserError
from elisa_twin.model.paths import check_writable


def _force(text: str, key: str) -> float:
    from elisa_twin.model.units import to_si
    s = str(text).strip()
    m = re.fullmatch(r"([-+]?[0-9.]+(?:[eE][-+]?[0-9]+)?)\s*([A-Za-z]*)", s)
    try:
        if m and not m.group(2):
            v = float(m.group(1))
        elif m:
            v = to_si(f"{m.group(1)} {m.group(2)}", "N")
        else:
            v = to_si(s, "N")
    except (ValueError, TypeError) as exc:
        raise UserError(f"not a force: {text!r} ({exc})", key=key) from None
    if not math.isfinite(v):
        raise UserError(f"not a finite force: {text!r}", key=key)
    return float(v)


def parse_amplitudes(text: str) -> list[float]:
    """'5,10,20kN' or '5kN,10kN' or '5000,10000' -> [N, ...] (a trailing unit applies to bare numbers)."""
    parts = [p.strip() for p in str(text).split(",") if p.strip()]
    if not parts:
        raise UserError("needs at least one amplitude", key="--amplitudes")
    m = re.fullmatch(r"[-+]?[0-9.]+(?:[eE][-+]?[0-9]+)?\s*([A-Za-z]+)", parts[-1])
    unit = m.group(1) if m else ""
    out = []
    for p in parts:
        bare = re.fullmatch(r"[-+]?[0-9.]+(?:[eE][-+]?[0-9]+)?", p)
        out.append(_force(p + unit if bare and unit else p, "--amplitudes"))
    if any(a <= 0 for a in out):
        raise UserError("amplitudes must be positive", key="--amplitudes")
    return out


def _freqs(text: str | None):
    if text is None:
        return None
    try:
        f = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise UserError(f"not a list of frequencies in Hz: {text!r}", key="--freqs") from None
    if not f or any(not (math.isfinite(x) and x > 0) for x in f):
        raise UserError("frequencies must be positive numbers in Hz", key="--freqs")
    return sorted(f)


def _workers(n: int) -> int:
    if n < 1:
        raise UserError("must be at least 1", key="--workers")
    return n


def _fraction_or_none(text: str, key: str) -> float | None:
    """A fraction in [0, 1) from the command line, or None for 'none'."""
    if text.strip().lower() == "none":
        return None
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not 0.0 <= v < 1.0:
        raise UserError(f"must be a fraction in [0, 1) or 'none', got {text!r}", key=key)
    return v


def _read_document(path: str, kind: str, keys: tuple[str, ...]) -> dict:
    """An analysis' JSON output given on the command line, with the keys the next analysis needs."""
    import json
    src = Path(path)
    if not src.is_file():
        raise UserError("no such file", file=str(src))
    try:
        doc = json.loads(src.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise UserError(f"not JSON ({exc})", file=str(src)) from None
    if not (isinstance(doc, dict) and all(doc.get(k) not in (None, [], {}) for k in keys)):
        raise UserError(f"not a {kind} (needs {', '.join(repr(k) for k in keys)})", file=str(src))
    return doc


def _fmt(v, unit: str) -> str:
    return "n/a" if v is None else f"{v:.2f} {unit}"


def _rig(a):
    """The rig of an analysis: --rig with its --set KEY=VALUE overrides."""
    from elisa_twin.model.params import load_rig
    from elisa_twin.io.inputs import parse_set
    sets = parse_set(a.set or [])
    if getattr(a, "fixture", "free") != "free":
        sets["platform.fixture"] = a.fixture
    return load_rig(a.rig, sets)


def _headless(handler):
    """An analysis' handler, run with matplotlib's Agg backend (its figures go to files, no display needed)."""
    @functools.wraps(handler)
    def run(a) -> int:
        import matplotlib
        matplotlib.use("Agg")
        return handler(a)
    return run


@_headless
def margins_command(a) -> int:
    """`elisa-twin analyze margins`: open-loop force-loop response and margins (Fig. 10); api.margins."""
    from elisa_twin import api
    from elisa_twin.io.inputs import parse_set
    check_writable(a.out)
    force = None if a.force is None else _force(a.force, "--force")
    doc = api.margins(a.rig, set=parse_set(a.set or []), force=force, fixture=a.fixture, amplitude=a.amplitude,
                      check=not a.no_check, out=Path(a.out), workers=_workers(a.workers)).doc
    print(f"wrote {a.out}/ (margins.json, open_loop.csv, open_loop.png)")
    print(f"  gain margin   {_fmt(doc['gain_margin_db'], 'dB')} at {_fmt(doc['phase_crossover_hz'], 'Hz')}"
          f"   (paper {doc['paper']['gain_margin_db']} dB)")
    print(f"  phase margin  {_fmt(doc['phase_margin_deg'], 'deg')} at {_fmt(doc['gain_crossover_hz'], 'Hz')}"
          f"   (paper {doc['paper']['phase_margin_deg']} deg)")
    if "closed_loop_check" in doc:
        c = doc["closed_loop_check"]
        print(f"  closed-loop check near crossover: max |dL| {c['max_abs_mag_diff_db']:.2f} dB, "
              f"{c['max_abs_phase_diff_deg']:.2f} deg")
    return 0


@_headless
def closed_loop_command(a) -> int:
    """`elisa-twin analyze closed-loop`: closed-loop sine tests vs amplitude (Fig. 11); api.closed_loop."""
    from elisa_twin import api
    from elisa_twin.io.inputs import parse_set
    check_writable(a.out)
    amps = None if a.amplitudes is None else parse_amplitudes(a.amplitudes)
    mean = None if a.mean is None else _force(a.mean, "--mean")
    res = api.closed_loop(a.rig, set=parse_set(a.set or []), amplitudes=amps, mean=mean, freqs=_freqs(a.freqs),
                          fixture=a.fixture, quick=a.quick, out=Path(a.out), workers=_workers(a.workers),
                          progress=True, refine=a.refine)
    doc = res.doc
    print(f"wrote {a.out}/ (closed_loop.json, closed_loop.csv, closed_loop.png), mean {doc['mean_n'] / 1e3:g} kN, "
          f"{a.fixture} fixture")
    for s in doc["amplitudes"]:
        bw = "n/a" if s["bandwidth_hz"] is None else f"{s['bandwidth_hz']:.2f} Hz"
        print(f"  ±{s['amplitude_n'] / 1e3:5.1f} kN  -3 dB bandwidth {bw:>9}  peak {s['peak_gain_db']:+.2f} dB "
              f"at {s['peak_freq_hz']:.2f} Hz{'  contact lost' if s['contact_lost'] else ''}")
    return 0


@_headless
def loop_design_command(a) -> int:
    """`elisa-twin analyze loop-design`: eq. (1) gain search on the measured plant."""
    from elisa_twin.analysis.loop_design import analyze_loop_design
    check_writable(a.out)
    force = _force(a.force, "--force")
    try:
        levels = [float(x) for x in a.levels.split(",") if x.strip()]
    except ValueError:
        raise UserError(f"not a list of valve fractions: {a.levels!r}", key="--levels") from None
    if not levels or any(not (0 < x < 0.5) for x in levels):
        raise UserError("valve levels must be in (0, 0.5)", key="--levels")
    for key, v in (("--gm-min", a.gm_min), ("--pm-min", a.pm_min), ("--peak-max", a.peak_max)):
        if not math.isfinite(v):
            raise UserError("must be a finite number", key=key)
    rig = _rig(a)
    doc = analyze_loop_design(rig, Path(a.out), force, levels, gm_min=a.gm_min, pm_min=a.pm_min,
                              peak_max=a.peak_max, workers=_workers(a.workers))
    print(f"wrote {a.out}/ (loop_design.json, candidates.csv, loop_design.png): {doc['candidates']} candidates, "
          f"{doc['admissible']} with GM >= {a.gm_min:g} dB and PM >= {a.pm_min:g} deg at every level, "
          f"{doc['admissible_with_peak_below_max']} of them with peaks <= {a.peak_max:g} dB")
    for name in ("baseline", "best"):
        c = doc[name]
        if c is None:
            print(f"  {name:8s} none")
            continue
        w = c["worst"]
        gains = " ".join(f"{k}={v:g}" for k, v in c["gains"].items())
        print(f"  {name:8s} {gains}: worst GM {_fmt(w['gain_margin_db'], 'dB')}, PM {_fmt(w['phase_margin_deg'], 'deg')}, "
              f"bandwidth {_fmt(w['bandwidth_hz'], 'Hz')}, peak {_fmt(w['peak_db'], 'dB')}")
    return 0


@_headless
def capability_command(a) -> int:
    """`elisa-twin analyze capability`: capability envelope vs runway demand (Fig. 12-13)."""
    from elisa_twin.analysis.capability import analyze_capability
    check_writable(a.out)
    cl = _read_document(a.closed_loop, "closed_loop.json", ("amplitudes", "cases"))
    sat = _fraction_or_none(a.saturation_limit, "--saturation-limit")
    if not (math.isfinite(a.speed) and a.speed > 0):
        raise UserError("must be a positive speed in m/s", key="--speed")
    if not (math.isfinite(a.mass_factor) and a.mass_factor > 0):
        raise UserError("must be a positive factor", key="--mass-factor")
    aircraft = None
    if a.mass_factor != 1.0:
        from elisa_twin.command.aircraft import load_aircraft, with_mass_factor
        aircraft = with_mass_factor(load_aircraft(), a.mass_factor)
    doc = analyze_capability(cl, Path(a.out), speed=a.speed, demand=a.demand, aircraft=aircraft,
                             saturation_limit=sat, progress=lambda m: print(m, file=sys.stderr, flush=True))
    print(f"wrote {a.out}/ (capability.json, capability.csv, capability.png), demand: {doc['demand']}")
    print(f"  largest irregularity reproduced at every frequency up to 6 Hz: {doc['x0_max_up_to_6hz_m'] * 1e3:.2f} mm "
          f"(paper 6 mm); above {doc['capability_zero_above_hz']:.2f} Hz no tested amplitude "
          f"(smallest {min(t['amplitude_n'] for t in doc['tested']) / 1e3:g} kN) passes")
    for x0 in (0.006, 0.020):
        i = min(range(len(doc["x0_m"])), key=lambda k: abs(doc["x0_m"][k] - x0))
        lm = doc["min_pitch_m"][i]
        print(f"  X0 = {x0 * 1e3:g} mm: shortest pitch at up to {a.speed:g} m/s "
              f"{'not reproduced' if lm is None else f'{lm:.1f} m'}"
              f"   (paper {'10 m' if x0 < 0.01 else '35.9 m'})")
    return 0


@_headless
def envelope_runs_command(a) -> int:
    """`elisa-twin analyze envelope-runs`: the capability envelope checked in the time domain."""
    from elisa_twin.analysis.envelope_runs import MIN_FORCE, verdict, analyze_envelope_runs
    check_writable(a.out)
    cap = _read_document(a.capability, "capability.json", ("frequency_hz", "x0_max_m", "x0_m", "min_pitch_m", "speed_mps"))
    points = None
    if a.points:
        try:
            points = [(float(x) * 1e-3, float(y)) for x, y in (q.split(":") for q in a.points.split(","))]
        except ValueError:
            raise UserError(f"expected X0:L0 pairs in mm:m, got {a.points!r}", key="--points") from None
        if not all(math.isfinite(x) and math.isfinite(y) and x > 0 and y > 0 for x, y in points):
            raise UserError("X0 and L0 must be positive", key="--points")
    doc = analyze_envelope_runs(cap, Path(a.out), points=points, workers=_workers(a.workers),
                                progress=lambda m: print(m, file=sys.stderr), deceleration=a.deceleration)
    print(f"wrote {a.out}/ (envelope_runs.json, .csv, .png, runs/); the envelope: {a.capability} "
          f"(demand: {doc['capability_demand']})")
    for q in doc["points"]:
        print(f"  {q['x0_m'] * 1e3:5.1f} mm / {q['pitch_m']:6.2f} m: {'inside ' if q['inside_envelope'] else 'outside'} "
              f"the envelope, {verdict(q['reproduced']).replace('not', 'NOT')} (worst gain "
              f"{q['worst_gain_db']:+.2f} dB, largest lag {q['largest_lag_deg']:.0f} deg, valve saturated "
              f"{q['valve_saturated_s']:.2f} s)"
              + {True: "", False: "   <- contradicts the envelope",
                 None: f"   (no window with {MIN_FORCE:g} N of command: nothing tested)"}[q["agrees"]])
    return 0


@_headless
def gear_response_command(a) -> int:
    """`elisa-twin analyze gear-response`: the leg's resonance and the aircraft model's demand (Fig. 12)."""
    import json
    from elisa_twin.command.aircraft import load_aircraft
    from elisa_twin.command.gear_response import write_gear_response
    from elisa_twin.model.params import load_rig
    paths = write_gear_response(Path(a.out), aircraft=load_aircraft(a.aircraft), rig=load_rig(a.rig))
    result = json.loads(Path(paths["json"]).read_text()) if isinstance(paths, dict) and "json" in paths else {}
    print(f"wrote {a.out}/ (gear_response.json, .csv, .png)"
          + (f"; first resonance {result['first_resonance_hz']:.3f} Hz" if "first_resonance_hz" in result else ""))
    return 0


@_headless
def tracking_command(a) -> int:
    """`elisa-twin analyze tracking`: load-cell / command gain and lag in a drum-speed window (R6)."""
    import json
    from elisa_twin.analysis.tracking import force_tracking_gain

    def pair(text, key):
        try:
            x, y = (float(s) for s in text.split(","))
        except ValueError:
            raise UserError(f"expected two numbers A,B, got {text!r}", key=key) from None
        if not (math.isfinite(x) and math.isfinite(y) and x < y):
            raise UserError(f"expected A < B, got {text!r}", key=key)
        return x, y

    lo, hi = pair(a.speeds, "--speeds")
    band = pair(a.band, "--band")
    from elisa_twin.io.outputs import read_signals
    signals = read_signals(Path(a.run_dir))
    try:
        g = force_tracking_gain(signals, lo, hi, band, measured=a.measured)
    except KeyError as exc:
        raise UserError(str(exc.args[0]), file=a.run_dir) from None
    except ValueError as exc:
        raise UserError(str(exc), file=a.run_dir) from None
    doc = {"run": str(a.run_dir), "speeds_mps": [lo, hi], "band_hz": list(band), "measured": a.measured,
           "gain_db": g.gain_db, "phase_lag_deg": g.phase_lag_deg, "samples": g.samples}
    if a.json:
        print(json.dumps(doc))
    elif g.samples == 0:
        print(f"{a.run_dir}: the drum tip speed is never within {lo:g}-{hi:g} m/s while loaded")
    else:
        print(f"{a.measured} / force_cmd at {lo:g}-{hi:g} m/s drum tip speed ({g.samples} samples, "
              f"band {band[0]:g}-{band[1]:g} Hz): gain {g.gain_db:+.2f} dB, phase lag {g.phase_lag_deg:.1f} deg")
    return 0
