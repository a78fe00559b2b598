"""Print the golden report of every golden case (pass or fail): what a dependency upgrade or a physics
change moves, signal by signal. Usage: python tools/golden_report.py   (run from any folder)."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "system"))

from test_system_golden import CASES, golden_report   # noqa: E402  (the golden test's own comparison)

from elisa_twin.analysis.compare import format_report         # noqa: E402


def main() -> int:
    failed = 0
    for scenario in CASES:
        report = golden_report(scenario)
        print(f"== golden {scenario}: {'PASS' if report['ok'] else 'FAIL'}")
        print(format_report(report, n=15))
        failed += not report["ok"]
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
