"""The regression comparison's windows, shift and rms bounds on signals whose answer is known."""

from __future__ import annotations

import numpy as np
import pytest

from elisa_twin.analysis.compare import Tolerances, Windows, compare_signals, load_tolerances
from elisa_twin.errors import UserError

T = np.arange(0.0, 2.0, 0.01)                       # 10 ms samples, as the goldens


def _runs(step_at_b: float, offset_b: float = 0.0):
    """A Coulomb-like sign flip at 1.0 s in A and at `step_at_b` in B, plus a smooth 2 Hz signal."""
    phase = np.where(T >= 0.5, 1.0, 0.0)
    a = {"time": T, "phase": phase, "friction": np.where(T >= 1.0, -800.0, 800.0),
         "force": 2e4 + 5e3 * np.sin(2 * np.pi * 2 * T)}
    b = {"time": T, "phase": phase, "friction": np.where(T >= step_at_b, -800.0, 800.0),
         "force": a["force"] + offset_b}
    return a, b


def _tol(windows: bool) -> Tolerances:
    w = Windows(half_width_s=0.05, jump=0.25, shift_s=0.01) if windows else None
    return Tolerances(default_abs=0.0, default_rel=2e-3, default_rms=1e-3, windows=w)


def test_a_switch_moved_by_one_sample_fails_pointwise_and_passes_in_its_window():
    a, b = _runs(1.01)
    assert not compare_signals(a, b, _tol(windows=False))["ok"]
    report = compare_signals(a, b, _tol(windows=True))
    assert report["ok"]
    assert any(lo <= 1.0 <= hi for lo, hi in report["excluded_windows_s"])
    assert any(lo <= 0.5 <= hi for lo, hi in report["excluded_windows_s"])     # the phase change


def test_a_switch_moved_beyond_its_window_fails():
    a, b = _runs(1.2)
    report = compare_signals(a, b, _tol(windows=True))
    assert not report["ok"] and not next(r for r in report["signals"] if r["signal"] == "friction")["ok"]


def test_a_sustained_offset_fails_the_rms_bound_below_the_max_bound():
    # 0.15 % of full scale: inside the 0.2 % max bound, outside the 0.1 % rms bound
    a, b = _runs(1.0, offset_b=0.0015 * 2.5e4)
    row = next(r for r in compare_signals(a, b, _tol(windows=True))["signals"] if r["signal"] == "force")
    assert row["max_abs_dev"] <= row["allowed"] and row["rms_dev"] > row["rms_allowed"] and not row["ok"]


def test_summary_absolute_bounds_by_pattern(tmp_path):
    f = tmp_path / "tol.toml"
    f.write_text('[summary]\nrel = 1e-3\n[summary.abs]\n"events_s.*" = 0.002\n')
    tol = load_tolerances(f)
    a, _ = _runs(1.0)
    ok = compare_signals(a, a, tol, {"events_s": {"touchdown": 1.834}}, {"events_s": {"touchdown": 1.835}})
    bad = compare_signals(a, a, tol, {"events_s": {"touchdown": 1.834}}, {"events_s": {"touchdown": 1.837}})
    assert ok["ok"] and not bad["ok"]


@pytest.mark.parametrize("text, key", [("[windows]\nhalf_width_s = 0.05\n", "windows.jump"),
                                       ("[windows]\nhalf_width_s = 0.05\njump = 0.2\nwidth = 1\n", "windows.width"),
                                       ("[default]\nrms = -1\n", "default.rms"),
                                       ("[summary.abs]\nx = nan\n", "summary.abs.x")])
def test_bad_tolerance_files_name_the_key(tmp_path, text, key):
    f = tmp_path / "tol.toml"
    f.write_text(text)
    with pytest.raises(UserError, match=key.replace(".", r"\.")):
        load_tolerances(f)
