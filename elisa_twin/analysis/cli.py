"""`elisa-twin analyze margins | closed-loop`: the force-loop analyses from the command line.

    elisa-twin analyze margins [--rig RIG] [--out DIR] [--force F] [--amplitude A] [--no-check] [--workers N]
    elisa-twin analyze closed-loop [--rig RIG] [--amplitudes 5,10,20,30,40,50kN] [--mean M] [--out DIR]
                                   [--workers N] [--freqs F1,F2,...] [--quick]

Forces accept plain newtons or units (`30kN`, `"30 kN"`); `--amplitudes` is a comma list whose
unit, if any, may be given once at the end (`5,10,20kN`). Bad input is one line `error: ...` and
exit code 2 (a `UserError`, printed by `elisa_twin.cli`).
"""

from __future__ import annotations

import argparse
import math
import re
from pathlib import Path

from ..errors import UserError


class _Parser(argparse.ArgumentParser):
    """argparse that reports bad options as a UserError (one line, exit code 2) instead of exiting."""

    def error(self, message):
        raise UserError(message, file=self.prog)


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


def _workers(n: int) -> int:
    if n < 1:
        raise UserError("must be at least 1", key="--workers")
    return n


def main_analyze(argv: list[str]) -> int:
    from ..params import load_rig
    argv = list(argv or [])
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__.strip())
        return 0 if argv else 2
    what, rest = argv[0], argv[1:]
    if what == "margins":
        from .margins import DEFAULT_FORCE, Excitation, analyze_margins
        p = _Parser(prog="elisa-twin analyze margins",
                    description="force-loop open-loop response and stability margins (paper Fig. 10)")
        p.add_argument("--rig", default="baseline")
        p.add_argument("--out", default="runs/margins")
        p.add_argument("--force", default=str(DEFAULT_FORCE), help="operating point, N or with unit (default 30 kN)")
        p.add_argument("--amplitude", type=float, default=Excitation().amplitude,
                       help="valve-command amplitude of the stepped sine (fraction of rated, default 0.01)")
        p.add_argument("--no-check", action="store_true", help="skip the closed-loop injection cross-check")
        p.add_argument("--workers", type=int, default=2)
        a = p.parse_args(rest)
        force = _force(a.force, "--force")
        if not (0 < a.amplitude < 0.5):
            raise UserError("must be in (0, 0.5)", key="--amplitude")
        rig = load_rig(a.rig)
        doc = analyze_margins(rig, Path(a.out), force=force, exc=Excitation(amplitude=a.amplitude),
                              check=not a.no_check, workers=_workers(a.workers))
        fmt = lambda v, u: "n/a" if v is None else f"{v:.2f} {u}"  # noqa: E731
        print(f"wrote {a.out}/ (margins.json, open_loop.csv, open_loop.png)")
        print(f"  gain margin   {fmt(doc['gain_margin_db'], 'dB')} at {fmt(doc['phase_crossover_hz'], 'Hz')}"
              f"   (paper {doc['paper']['gain_margin_db']} dB)")
        print(f"  phase margin  {fmt(doc['phase_margin_deg'], 'deg')} at {fmt(doc['gain_crossover_hz'], 'Hz')}"
              f"   (paper {doc['paper']['phase_margin_deg']} deg)")
        if "closed_loop_check" in doc:
            c = doc["closed_loop_check"]
            print(f"  closed-loop check near crossover: max |dL| {c['max_abs_mag_diff_db']:.2f} dB, "
                  f"{c['max_abs_phase_diff_deg']:.2f} deg")
        return 0
    if what == "closed-loop":
        from .closed_loop import DEFAULT_AMPLITUDES, DEFAULT_MEAN, SineTest, analyze_closed_loop, default_freqs
        p = _Parser(prog="elisa-twin analyze closed-loop",
                    description="closed-loop sine tests vs command amplitude (paper Fig. 11)")
        p.add_argument("--rig", default="baseline")
        p.add_argument("--amplitudes", default=",".join(f"{a / 1e3:g}" for a in DEFAULT_AMPLITUDES) + "kN")
        p.add_argument("--mean", default=str(DEFAULT_MEAN), help="mean force, N or with unit (default 30 kN)")
        p.add_argument("--out", default="runs/closed-loop")
        p.add_argument("--workers", type=int, default=2)
        p.add_argument("--freqs", help="comma list of frequencies in Hz (default 0.2-30 Hz, 7 per decade)")
        p.add_argument("--quick", action="store_true", help="1 settling + 2 analysed periods (rough look)")
        a = p.parse_args(rest)
        amps = parse_amplitudes(a.amplitudes)
        mean = _force(a.mean, "--mean")
        freqs = _freqs(a.freqs)
        test = SineTest(settle_periods=1, periods=2) if a.quick else SineTest()
        rig = load_rig(a.rig)
        doc = analyze_closed_loop(rig, Path(a.out), amps, mean, freqs if freqs else default_freqs(), test,
                                  _workers(a.workers))
        print(f"wrote {a.out}/ (closed_loop.json, closed_loop.csv, closed_loop.png), mean {mean / 1e3:g} kN")
        for s in doc["amplitudes"]:
            bw = "n/a" if s["bandwidth_hz"] is None else f"{s['bandwidth_hz']:.2f} Hz"
            print(f"  ±{s['amplitude_n'] / 1e3:5.1f} kN  -3 dB bandwidth {bw:>9}  peak {s['peak_gain_db']:+.2f} dB "
                  f"at {s['peak_freq_hz']:.2f} Hz{'  contact lost' if s['contact_lost'] else ''}")
        return 0
    raise UserError(f"unknown analysis {what!r} (known: margins, closed-loop, gear-response)")
