"""The locked fixture (platform blocked against the frame): a second, documented characterization set-up
beside the loaded leg (issue 11, item 4)."""

from __future__ import annotations

import numpy as np
import pytest

from elisa_twin.analysis.closed_loop import run_case, sine_scenario
from elisa_twin.loop import Twin
from elisa_twin.params import load_rig


@pytest.fixture(scope="module")
def locked():
    return load_rig("baseline", {"platform.fixture": "locked"})


def test_locked_fixture_starts_at_rest_holding_the_force(locked):
    """Mean -10 kN (a pull, impossible on the leg): the static equilibrium holds, the platform stays
    within 1 um of its lock position, the load cell reads the command, the wheel stays clear."""
    sc = sine_scenario(locked, -10e3, 1.0, 1.0, 0.3)       # 1 N of sine: the hold itself
    r = Twin(locked, sc).run(progress=False).signals
    assert np.ptp(r["platform_z"]) < 1e-6
    assert np.max(np.abs(r["load_cell_force"] + 10e3)) < 50.0
    assert np.max(r["tire_force"]) == 0.0


def test_blocked_load_follows_a_slow_sine_at_any_mean(locked):
    """+-5 kN at 1 Hz about 0 kN: within R6's 1 dB and 15 deg (measured +0.48 dB, +2.9 deg: the K_F
    feed-forward and its lead, tuned on the loaded leg), no contact flag (the wheel is clear by design)."""
    c = run_case(locked, 0.0, 5e3, 1.0)
    assert abs(c["gain_db"]) < 1.0 and abs(c["phase_deg"]) < 15.0
    assert not c["contact_lost"]


def test_the_cli_takes_the_fixture(tmp_path):
    from elisa_twin.cli import main
    code = main(["analyze", "closed-loop", "--fixture", "locked", "--amplitudes", "5kN", "--freqs", "1",
                 "--quick", "--workers", "1", "--out", str(tmp_path)])
    assert code == 0
    import json
    doc = json.loads((tmp_path / "closed_loop.json").read_text())
    assert doc["fixture"] == "locked" and doc["mean_n"] == 0.0
