"""Look under the record: one scenario recorded at every base step, its figures that a 1 kHz record hides.

Usage: python tools/base_step_audit.py [SCENARIO] [key=value ...]     (default landing-dry-55)
       e.g.  python tools/base_step_audit.py landing-dry-55 simulation.timestep="0.05 ms"

Prints the start-up drop, the axle's force balance and the strut friction's step-to-step change
through the braking, the lowest drum speed with a steady traction (chatter onset), the wheel at
standstill and in the ascent, the 1 kHz samples against the 1 ms means (what the record would hide),
and the summary's tracking and stopping figures. The numbers in docs/tire.md come from this.
"""

from __future__ import annotations

import sys

import numpy as np

from elisa_twin.io.run import resolve_inputs, simulate
from elisa_twin.control.sequencer import PHASE_NAMES

G = 9.80665
M_AXLE = 40.0      # kg: axle 22 kg + wheel 18 kg (mjcf/rig.xml), the mass between tire and strut


def _phase(s, name):
    return s["phase"] == list(PHASE_NAMES).index(name)


def audit(scenario: str, sets: dict[str, str]) -> None:
    sets = {"scenario.record_period": "0.1 ms", **sets}
    _, result, summary = simulate(resolve_inputs(scenario, sets), progress=False)
    s = {k: np.asarray(v) for k, v in result.signals.items()}
    t = s["time"]
    dt = t[1] - t[0]
    print(f"{scenario} {sets}: record {dt * 1e3:.3f} ms, {t.size} rows")

    start = t < 0.1
    print(f"start-up 0-0.1 s: platform_z drop {(s['platform_z'][0] - s['platform_z'][start].min()) * 1e3:.2f} mm, "
          f"load_cell_force min {s['load_cell_force'][start].min():.0f} N")

    brk = _phase(s, "braking")
    if brk.any():
        w = brk & (t > t[brk][0] + 1.0) & (t < t[brk][-1] - 1.0)
        bal = s["tire_force"][w] - s["shock_force"][w] - M_AXLE * G
        lo, hi = np.percentile(bal, [5, 95])
        flip = np.abs(np.diff(s["shock_friction_force"][w]))
        print(f"braking (first/last 1 s left out): axle balance median {np.median(bal):.0f} N, 5-95 % {lo:.0f}..{hi:.0f} N;"
              f" strut friction mean {s['shock_friction_force'][w].mean():.0f} N, step change median {np.median(flip):.1f} N,"
              f" max {flip.max():.0f} N")
        ft = s["traction_force"][brk]
        big = np.flatnonzero(np.abs(np.diff(ft)) > 2000.0)          # a > 2 kN traction jump in one base step
        onset = s["drum_tip_speed"][brk][big[0]] if big.size else None
        print(f"  traction chatter (> 2 kN per step): {big.size} steps"
              + (f", first at drum tip speed {onset:.2f} m/s" if big.size else ""))
        print(f"  max slip above 4.5 m/s {s['slip'][brk & (s['drum_tip_speed'] > 4.5)].max():.3f}, "
              f"brake torque max {s['brake_torque'][brk].max():.0f} N m")
        for name in ("shock_friction_force", "traction_force", "tire_force", "load_cell_force"):
            x = s[name]
            n = (x.size // 10) * 10
            dev = np.abs(x[:n:10] - x[:n].reshape(-1, 10).mean(axis=1))[w[:n:10]].max()
            print(f"  1 kHz sample vs 1 ms mean, {name}: {dev:.0f} N")
    for name in ("standstill", "ascent"):
        sel = _phase(s, name)
        if not sel.any():
            continue
        v = s["wheel_tip_speed"][sel]
        moving = v[np.abs(v) > 1e-3]
        flips = int(np.sum(np.diff(np.sign(moving)) != 0))
        held = sel & (t > t[sel][0] + 0.1)
        print(f"{name}: wheel tip speed {v.min():.3f}..{v.max():.3f} m/s, sign changes above 1 mm/s {flips},"
              f" |v| after its first 0.1 s {np.abs(s['wheel_tip_speed'][held]).max():.4f} m/s,"
              f" traction {s['traction_force'][sel].min():.0f}..{s['traction_force'][sel].max():.0f} N")
    keys = ("force_tracking_rms_n", "wheel_spin_up_time_s", "stopping_distance_m", "stopping_time_s",
            "max_slip_braking", "peak_brake_torque_n_m", "peak_tire_force_n")
    print("summary: " + ", ".join(f"{k} {summary[k]:.4g}" for k in keys if isinstance(summary.get(k), (int, float))))


def main(argv: list[str]) -> int:
    scenario = argv[0] if argv and "=" not in argv[0] else "landing-dry-55"
    sets = dict(a.split("=", 1) for a in argv if "=" in a)
    audit(scenario, sets)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
