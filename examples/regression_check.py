"""Regression check of a modified rig against the baseline: the same scenario on both, compared signal
by signal with the golden runs' tolerances (bounds that hold across machines, catch a physical change).

    python examples/regression_check.py --set "tire.stiffness=1.68e6 N/m"
"""

import argparse
from pathlib import Path

import elisa_twin as et

TOLERANCES = Path(__file__).resolve().parent.parent / "tests" / "golden" / "tolerances.toml"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="sine-5kN-2Hz")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="the modification")
    p.add_argument("--duration", type=float, default=2.5)
    a = p.parse_args(argv)
    sets = dict(item.split("=", 1) for item in a.set)
    reference = et.run(a.scenario, duration=a.duration, progress=False)
    modified = et.run(a.scenario, duration=a.duration, set=sets, progress=False)
    report = reference.compare(modified, tolerances=TOLERANCES if TOLERANCES.is_file() else None)
    failing = [r for r in report["signals"] if not r["ok"]]
    print(f"{len(failing)} of {len(report['signals'])} signals outside the tolerances")
    for r in failing[:8]:
        print(f"  {r['signal']:<24} max |dev| {r['max_abs_dev']:.4g} at {r['at_time_s']:.3f} s "
              f"(allowed {r['allowed']:.3g})")
    print("same behaviour" if report["ok"] else "the modification changes the dynamics")
    return 0 if report["ok"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
