"""The R6 tracking metric (elisa_twin/analysis/tracking.py): a measured force that is the command scaled
by k and delayed by tau gives |H| = k and a lag of 360 f tau, in the speed window only."""

from __future__ import annotations

import math

import numpy as np
import pyarrow as pa
import pytest

from elisa_twin.analysis.tracking import force_tracking_gain

T = 1e-3


def _tone(t, f, amp=8e3):
    """A tone with a slow amplitude swell (as the irregularity's force) on a static load."""
    return 26e3 + amp * (1 + 0.3 * np.sin(2 * np.pi * 0.07 * t)) * np.sin(2 * np.pi * f * t + 0.4)


def _signals(f=2.2, k=0.7, tau=0.02, duration=40.0):
    t = np.arange(int(round(duration / T))) * T
    speed = 60.0 - 1.5 * t                       # 60 -> 0 m/s: 19-25 m/s is t = 23.3-27.3 s
    return {"time": t, "drum_tip_speed": speed, "phase": np.full(t.size, 4.0),
            "force_cmd": _tone(t, f), "load_cell_force": 26e3 + k * (_tone(t - tau, f) - 26e3)}


@pytest.mark.parametrize("f,k,tau", [(2.2, 0.7, 0.020), (2.2, 1.25, 0.005), (5.0, 0.5, 0.030), (1.2, 1.0, 0.0)])
def test_scaled_delayed_command_gives_its_gain_and_lag(f, k, tau):
    """Gain within 0.01 dB of 20 log10 k, lag within 0.05 deg of 360 f tau (exact delay, not a sample
    shift; measured: 0.006 dB, 0.005 deg at 5 Hz near the band's 6 Hz edge)."""
    g = force_tracking_gain(_signals(f, k, tau), 19.0, 25.0)
    assert g.samples == pytest.approx(4.0 / T, abs=2)
    assert g.gain_db == pytest.approx(20 * math.log10(k), abs=0.01)
    assert g.phase_lag_deg == pytest.approx(360.0 * f * tau, abs=0.05)


def test_lead_is_a_negative_lag_and_a_table_works():
    s = _signals(2.2, 1.0, -0.01)
    g = force_tracking_gain(pa.table(s), 19.0, 25.0)
    assert g.phase_lag_deg == pytest.approx(-360 * 2.2 * 0.01, abs=0.2)
    gain_db, lag, n = g                                  # unpacks as the tuple of the brief
    assert n == g.samples and gain_db == g.gain_db


def test_only_the_window_counts():
    """Two halves with different gains: each window sees its own."""
    s = _signals(2.2, 0.5, 0.0)
    late = s["time"] > 20.0                             # speeds below 30 m/s
    s["load_cell_force"] = np.where(late, s["force_cmd"], s["load_cell_force"])
    assert force_tracking_gain(s, 19.0, 25.0).gain_db == pytest.approx(0.0, abs=0.02)
    assert force_tracking_gain(s, 40.0, 55.0).gain_db == pytest.approx(20 * math.log10(0.5), abs=0.02)


def test_phase_filter_and_empty_window():
    s = _signals()
    s["phase"][:] = 1.0                                   # never loaded
    g = force_tracking_gain(s, 19.0, 25.0)
    assert g.samples == 0 and math.isnan(g.gain_db) and math.isnan(g.phase_lag_deg)
    assert force_tracking_gain(s, 19.0, 25.0, phases=None).samples > 0
    assert force_tracking_gain(_signals(), 70.0, 80.0).samples == 0


def test_bad_input():
    s = _signals(duration=5.0)
    with pytest.raises(ValueError):
        force_tracking_gain(s, 25.0, 19.0)
    with pytest.raises(ValueError):
        force_tracking_gain(s, 19.0, 25.0, band=(0.8, 600.0))
    with pytest.raises(KeyError):
        force_tracking_gain(s, 19.0, 25.0, measured="no_such_signal")


def test_run_tracking_is_the_metric():
    from elisa_twin.api import Run
    s = _signals(2.2, 0.7, 0.02)
    assert Run(pa.table(s), {}, {}).tracking(19.0, 25.0) == force_tracking_gain(s, 19.0, 25.0)


def test_analyze_tracking_command(tmp_path, capsys):
    """`elisa-twin analyze tracking RUN_DIR --speeds 19,25` prints the metric of the saved run; bad input
    is one line with exit code 2."""
    import json

    from elisa_twin.api import Run
    from elisa_twin.cli.main import main
    s = _signals(2.2, 0.7, 0.02)
    Run(pa.table(s), {"events_s": {}}, {}).save(tmp_path / "run", rerun=False)
    assert main(["analyze", "tracking", str(tmp_path / "run"), "--speeds", "19,25", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["gain_db"] == pytest.approx(20 * math.log10(0.7), abs=0.01)
    assert doc["phase_lag_deg"] == pytest.approx(360 * 2.2 * 0.02, abs=0.05)
    for argv in (["--speeds", "25,19"], ["--speeds", "x"], ["--speeds", "19,25", "--measured", "nope"],
                 ["--speeds", "19,25", "--band", "1,900"]):
        assert main(["analyze", "tracking", str(tmp_path / "run"), *argv]) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: ") and err.count("\n") == 1, err
    assert main(["analyze", "tracking", str(tmp_path / "nothing"), "--speeds", "19,25"]) == 2
