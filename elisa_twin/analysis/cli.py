"""`elisa-twin analyze margins | closed-loop | loop-design | capability | envelope-runs | tracking`: the force-loop analyses.

    elisa-twin analyze margins [--rig RIG] [--set KEY=VALUE ...] [--out DIR] [--force F] [--amplitude A]
                               [--no-check] [--workers N]
    elisa-twin analyze closed-loop [--rig RIG] [--set KEY=VALUE ...] [--amplitudes 5,10,20,30,40,50kN] [--mean M] [--out DIR]
    (margins, closed-loop, loop-design: --fixture locked for the blocked-load set-up, default force/mean 0 kN)
                                   [--workers N] [--freqs F1,F2,...] [--quick]
    elisa-twin analyze loop-design [--rig RIG] [--set KEY=VALUE ...] [--force F] [--levels 0.01,0.03,0.06] [--gm-min DB]
                                   [--pm-min DEG] [--peak-max DB] [--out DIR] [--workers N]
    elisa-twin analyze capability --closed-loop CLOSED_LOOP.json [--speed 60] [--demand envelope|reference|pitch]
                                  [--saturation-limit none|FRACTION]
                                  [--mass-factor F] [--out DIR]
    elisa-twin analyze envelope-runs --capability CAPABILITY.json [--points X0:L0,...] [--deceleration braking|quasi-steady]
                                     [--out DIR] [--workers N]
    elisa-twin analyze tracking RUN_DIR --speeds LO,HI [--band F1,F2] [--measured NAME] [--json]

Forces accept plain newtons or units (`30kN`, `"30 kN"`); `--amplitudes` is a comma list whose
unit, if any, may be given once at the end (`5,10,20kN`). Bad input is one line `error: ...` and
exit code 2 (a `UserError`, printed by `elisa_twin.cli`).
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path

from ..errors import ArgumentParser, UserError
from ..paths import check_writable


_Parser = ArgumentParser          # errors.ArgumentParser: bad options are one UserError line


def _force(text: str, key: str) -> float:
    from ..units import to_si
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


def _parse(p: argparse.ArgumentParser, rest: list[str]):
    """An analysis' options, its --out checked writable before any work."""
    a = p.parse_args(rest)
    check_writable(a.out)
    return a


def _workers(n: int) -> int:
    if n < 1:
        raise UserError("must be at least 1", key="--workers")
    return n


def _rig_options(p: argparse.ArgumentParser, out: str) -> None:
    """The options every simulating analysis takes: the rig, its overrides, the output folder, workers."""
    p.add_argument("--rig", default="baseline")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a rig parameter")
    p.add_argument("--out", default=out)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--fixture", choices=("free", "locked", "spring"), default="free",
                   help="free: the loaded leg on the drum (default); locked: the platform blocked against the "
                        "frame (blocked-load characterization, the paper's Fig. 11 mean of 0 kN); spring: a light "
                        "plate on a bilateral spring, the leg parked (platform.spring_*, mean 0 kN)")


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
    from ..params import load_rig
    from ..inputs import parse_set
    sets = parse_set(a.set or [])
    if getattr(a, "fixture", "free") != "free":
        sets["platform.fixture"] = a.fixture
    return load_rig(a.rig, sets)


def _analyze_margins(rest: list[str]) -> int:
    """`elisa-twin analyze margins`: open-loop force-loop response and margins (Fig. 10); api.margins."""
    from .. import api
    from ..inputs import parse_set
    p = _Parser(prog="elisa-twin analyze margins",
                description="force-loop open-loop response and stability margins (paper Fig. 10)")
    _rig_options(p, "runs/margins")
    p.add_argument("--force", help="operating point, N or with unit (default 30 kN; 0 on the locked and spring fixtures)")
    p.add_argument("--amplitude", type=float, default=None,
                   help="valve-command amplitude of the stepped sine (fraction of rated, default 0.01)")
    p.add_argument("--no-check", action="store_true", help="skip the closed-loop injection cross-check")
    a = _parse(p, rest)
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


def _analyze_closed_loop(rest: list[str]) -> int:
    """`elisa-twin analyze closed-loop`: closed-loop sine tests vs amplitude (Fig. 11); api.closed_loop."""
    from .. import api
    from ..inputs import parse_set
    from .closed_loop import DEFAULT_AMPLITUDES, REFINE_ROUNDS
    p = _Parser(prog="elisa-twin analyze closed-loop",
                description="closed-loop sine tests vs command amplitude (paper Fig. 11)")
    _rig_options(p, "runs/closed-loop")
    p.add_argument("--amplitudes", help="comma list, N or with a unit (default "
                   + ",".join(f"{a / 1e3:g}" for a in DEFAULT_AMPLITUDES) + "kN)")
    p.add_argument("--mean", help="mean force, N or with unit (default 30 kN; 0 on the locked and spring fixtures)")
    p.add_argument("--freqs", help="comma list of frequencies in Hz (default 0.2-30 Hz, 7 per decade)")
    p.add_argument("--quick", action="store_true", help="1 settling + 2 analysed periods (rough look), no refinement")
    p.add_argument("--refine", type=int, default=None,
                   help=f"rounds sharpening each amplitude's peak and -3 dB crossing (default {REFINE_ROUNDS}, "
                        "0 with --quick)")
    a = _parse(p, rest)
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


def _analyze_loop_design(rest: list[str]) -> int:
    """`elisa-twin analyze loop-design`: eq. (1) gain search on the measured plant."""
    from .loop_design import DEFAULT_LEVELS, analyze_loop_design
    from .margins import DEFAULT_FORCE, PAPER_GAIN_MARGIN_DB
    p = _Parser(prog="elisa-twin analyze loop-design",
                description="eq. (1) gain search on the plant measured at several valve levels")
    _rig_options(p, "runs/loop-design")
    p.add_argument("--force", default=str(DEFAULT_FORCE), help="operating point, N or with unit (default 30 kN)")
    p.add_argument("--levels", default=",".join(f"{x:g}" for x in DEFAULT_LEVELS),
                   help="valve-command amplitudes of the plant measurements, fractions of rated")
    p.add_argument("--gm-min", type=float, default=PAPER_GAIN_MARGIN_DB, help="dB (default the paper's 25.6)")
    p.add_argument("--pm-min", type=float, default=60.0, help="deg (default 60)")
    p.add_argument("--peak-max", type=float, default=1.0, help="dB, closed-loop peak (default 1)")
    a = _parse(p, rest)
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


def _analyze_capability(rest: list[str]) -> int:
    """`elisa-twin analyze capability`: capability envelope vs runway demand (Fig. 12-13)."""
    from .capability import analyze_capability
    p = _Parser(prog="elisa-twin analyze capability",
                description="rig capability envelope vs runway demand (paper Fig. 12-13) from closed-loop tests")
    p.add_argument("--closed-loop", required=True, help="closed_loop.json of `analyze closed-loop`")
    p.add_argument("--speed", type=float, default=60.0, help="highest runway speed [m/s] (default 60)")
    p.add_argument("--demand", choices=("envelope", "reference", "pitch"), default="envelope",
                   help="envelope: no lift, worst nose-gear phase (any speed); reference: 22 m/s; pitch: each "
                        "frequency at the speed the runway meets it (f L0), as a run on that runway")
    p.add_argument("--mass-factor", type=float, default=1.0,
                   help="aircraft landing mass and pitch inertia scaled (as scenario.aircraft_model.mass_factor)")
    p.add_argument("--saturation-limit", default="none",
                   help="a test with the valve saturated more than this fraction of its time does not pass "
                        "(e.g. 0.05; default 'none': the paper's -3 dB criterion alone)")
    p.add_argument("--out", default="runs/capability")
    a = _parse(p, rest)
    cl = _read_document(a.closed_loop, "closed_loop.json", ("amplitudes", "cases"))
    sat = _fraction_or_none(a.saturation_limit, "--saturation-limit")
    if not (math.isfinite(a.speed) and a.speed > 0):
        raise UserError("must be a positive speed in m/s", key="--speed")
    if not (math.isfinite(a.mass_factor) and a.mass_factor > 0):
        raise UserError("must be a positive factor", key="--mass-factor")
    aircraft = None
    if a.mass_factor != 1.0:
        from ..command.aircraft import load_aircraft, with_mass_factor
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


def _analyze_envelope_runs(rest: list[str]) -> int:
    """`elisa-twin analyze envelope-runs`: the capability envelope checked in the time domain."""
    from .envelope_runs import MIN_FORCE, verdict, analyze_envelope_runs
    p = _Parser(prog="elisa-twin analyze envelope-runs",
                description="the capability envelope checked in the time domain: sinusoidal runways braking from 60 m/s")
    p.add_argument("--capability", required=True, help="capability.json of `analyze capability`")
    p.add_argument("--points", help="X0:L0 pairs in mm:m, e.g. 6:10,20:35.9 (default: 3 inside, 2 outside)")
    p.add_argument("--deceleration", choices=("braking", "quasi-steady"), default="braking",
                   help="braking: 2500 N m, ~0.37 g (Fig. 17); quasi-steady: 250 N m, ~0.06 g, the leg resonance "
                        "reaches the steady state the envelope's demand assumes")
    p.add_argument("--out", default="runs/envelope-runs")
    p.add_argument("--workers", type=int, default=2)
    a = _parse(p, rest)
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


def _analyze_tracking(rest: list[str]) -> int:
    """`elisa-twin analyze tracking`: load-cell / command gain and lag in a drum-speed window (R6)."""
    from .tracking import main_tracking
    return main_tracking(rest)


#: `elisa-twin analyze NAME`: each analysis' command (gear-response is the command package's, cli.py)
ANALYSES = {
    "margins": _analyze_margins,
    "closed-loop": _analyze_closed_loop,
    "loop-design": _analyze_loop_design,
    "capability": _analyze_capability,
    "envelope-runs": _analyze_envelope_runs,
    "tracking": _analyze_tracking,
}


def main_analyze(argv: list[str]) -> int:
    import matplotlib
    matplotlib.use("Agg")                      # figures go to files: no display needed
    argv = list(argv or [])
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__.strip())
        return 0 if argv else 2
    what, rest = argv[0], argv[1:]
    if what not in ANALYSES:
        raise UserError(f"unknown analysis {what!r} (known: {', '.join(['gear-response', *ANALYSES])})")
    return ANALYSES[what](rest)
