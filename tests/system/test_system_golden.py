"""Golden regression runs: short, decimated runs of the shipped scenarios compared signal by signal with
tests/golden/<name>/ (tolerances and their measured basis in tests/golden/tolerances.toml: bounds that
hold on another machine and still catch a physical change). Regenerate on purpose only, after a change
of the physics or the parameters, with `pytest tests/system/test_system_golden.py --update-golden`, and
say in the commit why the goldens moved. The summary records the package versions and the machine.

The tolerances were checked across machines against goldens made on another machine than the one that
found the failure (one Coulomb sign at touchdown flipped a base step apart, 15.7 kN in one
sample): they passed there unchanged. The goldens were then regenerated on purpose when the E-brake's
substep count went from 10 to 2 (a 3 mA change of the EMA currents at engagement, 5 N of clamp force);
`test_golden_holds_when_the_last_bits_change` keeps checking that last-bit changes pass."""

from __future__ import annotations

import json
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from elisa_twin.analysis.compare import compare_signals, format_report, load_tolerances, version_mismatch
from elisa_twin.io.outputs import machine_info, package_versions, signals_table
from elisa_twin.io.run import resolve_inputs, simulate

GOLDEN = Path(__file__).resolve().parent.parent / "golden"
CASES = {"sine-5kN-2Hz": 2.5, "landing-dry-55": 5.0}   # scenario: simulated seconds
DECIMATE = 10                                          # keep every 10th row (10 ms)
SUMMARY_KEYS = ("peak_force_hla_n", "peak_tire_force_n", "peak_shock_stroke_m", "force_tracking_rms_n",
                "touchdown_tip_speed_m_s", "wheel_spin_up_time_s", "events_s")


def golden_report(scenario: str, sets: dict | None = None, update: bool = False) -> dict | None:
    """Run `scenario` (with rig/scenario overrides `sets`) and compare it with its golden run."""
    _, result, summary = simulate(resolve_inputs(scenario, sets), duration=CASES[scenario], progress=False)
    for name in result.signals:
        result.signals[name] = result.signals[name][::DECIMATE]
    figures = {k: summary[k] for k in SUMMARY_KEYS if k in summary}
    folder = GOLDEN / scenario
    if update:
        folder.mkdir(parents=True, exist_ok=True)
        pq.write_table(signals_table(result), folder / "signals.parquet", compression="zstd")
        provenance = {"versions": package_versions(), "machine": machine_info()}
        (folder / "summary.json").write_text(json.dumps({**figures, **provenance}, indent=2) + "\n")
        return None
    table = pq.read_table(folder / "signals.parquet")
    golden = {n: table.column(n).to_numpy() for n in table.column_names}
    made = json.loads((folder / "summary.json").read_text())
    report = compare_signals(golden, result.signals, load_tolerances(GOLDEN / "tolerances.toml"), made, figures)
    report["version_mismatch"] = version_mismatch(made.get("versions", {}), package_versions())
    return report


@pytest.mark.parametrize("scenario", CASES)
def test_golden_run(scenario, update_golden):
    report = golden_report(scenario, update=update_golden)
    if report is None:
        pytest.skip(f"golden run {scenario} regenerated")
    assert report["ok"], format_report(report)


def test_golden_holds_when_the_last_bits_change():
    """A 1e-12 relative change of the start gap (40 mm -> 40.00000000004 mm) changes every later bit and
    the instant of the strut's first stick/slip flips, as another machine does: the golden still passes."""
    report = golden_report("landing-dry-55", {"scenario.initial.gap": "0.04000000000004 m"})
    assert report["ok"], format_report(report)


def test_a_version_mismatch_is_named_first():
    """A golden made with another MuJoCo than this run's: the failure message starts with both versions,
    before the signal table; equal versions add nothing."""
    made = json.loads((GOLDEN / "sine-5kN-2Hz" / "summary.json").read_text())["versions"]
    assert version_mismatch(made, made) is None
    other = {**made, "mujoco": "9.9.9"}
    report = {"ok": False, "signals": [], "summary": [], "missing_signals": [],
              "version_mismatch": version_mismatch(made, other)}
    first = format_report(report).splitlines()[0]
    assert first.startswith(f"goldens made with mujoco {made['mujoco']}, this run 9.9.9"), first
    assert "numpy" not in first


def test_golden_catches_a_physical_change():
    """Tire stiffness +5 % (1.6e6 -> 1.68e6 N/m) must fail the golden: in the tire deflection, the
    load-cell force, the tire's peak and the tracking, not only somewhere. (The HLA's peak force moves only
    17 N, inside its 0.1 %: with the position bound released faster than the HLA can move, the peak follows
    the aircraft model's command, which the rig's tire does not change.)"""
    report = golden_report("landing-dry-55", {"tire.stiffness": "1.68e6 N/m"})
    assert not report["ok"]
    failing = {r["signal"] for r in report["signals"] if not r["ok"]}
    assert {"tire_deflection", "load_cell_meas", "force_hla", "platform_z"} <= failing, format_report(report)
    assert {f["figure"] for f in report["summary"] if not f["ok"]} >= {"peak_tire_force_n", "force_tracking_rms_n"}
