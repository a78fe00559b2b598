"""Golden regression runs: short, decimated runs of the shipped scenarios compared signal by signal with
tests/golden/<name>/ (tolerances in tests/golden/tolerances.toml). Regenerate on purpose only, after a
change of the physics or the parameters, with `pytest tests/system/test_system_golden.py --update-golden`,
and say in the commit why the goldens moved."""

from __future__ import annotations

import json
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from elisa_twin.compare import compare_signals, format_report, load_tolerances
from elisa_twin.outputs import signals_table
from elisa_twin.run import resolve_inputs, simulate

GOLDEN = Path(__file__).resolve().parent.parent / "golden"
CASES = {"sine-5kN-2Hz": 2.5, "landing-dry-55": 5.0}   # scenario: simulated seconds
DECIMATE = 10                                          # keep every 10th row (10 ms)
SUMMARY_KEYS = ("peak_force_hla_n", "peak_tire_force_n", "peak_shock_stroke_m", "force_tracking_rms_n",
                "touchdown_tip_speed_m_s", "wheel_spin_up_time_s")


@pytest.mark.parametrize("scenario", CASES)
def test_golden_run(scenario, update_golden):
    _, result, summary = simulate(resolve_inputs(scenario), duration=CASES[scenario], progress=False)
    for name in result.signals:
        result.signals[name] = result.signals[name][::DECIMATE]
    figures = {k: summary[k] for k in SUMMARY_KEYS if k in summary}
    folder = GOLDEN / scenario
    if update_golden:
        folder.mkdir(parents=True, exist_ok=True)
        pq.write_table(signals_table(result), folder / "signals.parquet", compression="zstd")
        (folder / "summary.json").write_text(json.dumps(figures, indent=2) + "\n")
        pytest.skip(f"golden run {scenario} regenerated")
    table = pq.read_table(folder / "signals.parquet")
    golden = {n: table.column(n).to_numpy() for n in table.column_names}
    report = compare_signals(golden, result.signals, load_tolerances(GOLDEN / "tolerances.toml"),
                             json.loads((folder / "summary.json").read_text()), figures)
    assert report["ok"], format_report(report)
