"""A test that is invalid says so: the wheel off the drum while the command loads the leg is a summary block
(outputs.contact_lost), with its intervals, the command and the virtual tire force in them."""

from __future__ import annotations

import numpy as np

from elisa_twin.io.outputs import contact_lost
from elisa_twin.control.sequencer import LOADING, STANDSTILL


def test_the_landing_reports_its_contact_loss(landing_run):
    """landing-dry-55 loses the drum for ~50 ms after touchdown (measured 2.554-2.605 s, the command at
    up to 3.95 kN and the virtual tire at 7.8 kN): the block names it and agrees with the signals."""
    _, result, summary = landing_run
    lost = summary["contact_lost"]
    s = result.signals
    assert lost["intervals"] >= 1 and 0.02 < lost["total_s"] < 0.2
    iv = lost["first_intervals"][0]
    sel = (s["time"] >= iv["start_s"]) & (s["time"] < iv["end_s"] - 1e-9)
    assert np.all(s["tire_force"][sel] <= 0.0) and np.all(s["force_cmd"][sel] > 0.0)
    assert iv["max_virtual_tire_force_n"] > iv["max_force_cmd_n"] > 0.0


def test_no_block_when_the_wheel_stays_on_the_drum():
    t = np.arange(0.0, 1.0, 1e-3)
    s = {"time": t, "phase": np.full_like(t, LOADING), "tire_force": np.full_like(t, 2e4),
         "force_cmd": np.full_like(t, 2e4)}
    assert contact_lost(s) is None
    s["tire_force"][100:150] = 0.0                   # 50 ms off the drum, loaded
    s["phase"][400:] = STANDSTILL + 1                # after standstill (ascent): not counted
    s["tire_force"][500:] = 0.0
    lost = contact_lost(s)
    assert lost["intervals"] == 1 and abs(lost["total_s"] - 0.05) < 1e-12
    assert lost["first_intervals"][0]["start_s"] == t[100] and "max_virtual_tire_force_n" not in lost["first_intervals"][0]
