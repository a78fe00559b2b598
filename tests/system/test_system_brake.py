"""The E-brake in the loop: engagement delay, braking to standstill, anti-skid on dry and wet,
lock-up without it."""

from __future__ import annotations

import numpy as np
import pytest

from elisa_twin.io.run import resolve_inputs, simulate


def _braking(result, min_speed):
    s = result.signals
    return (s["phase"] == 4) & (s["drum_tip_speed"] > min_speed)


def test_dry_landing_brakes_to_standstill_without_skidding(landing_run):
    _, result, summary = landing_run
    s, ev = result.signals, result.events
    assert summary["reached_standstill"]
    assert np.max(s["slip"][_braking(result, 2.0)]) < 0.1          # 3 kN m demand: far below the dry peak
    # the brake engages after the EMAs close the 0.5 mm pad gap (Fig. 15): a delay, then torque
    i0 = np.searchsorted(s["time"], ev["braking"])
    first = np.nonzero(s["clamp_force"][i0:] > 100.0)[0][0] * (s["time"][1] - s["time"][0])
    assert 0.01 < first < 0.5
    for i in range(1, 5):                                            # four EMAs share the clamp force
        assert np.max(s[f"ema{i}_iq"]) > 0.5


def test_brake_control_unit_limits_the_clamp_command_to_the_emas_rating():
    """F_cmd = min(T / (f_eb r N), F_max): 3 kN m asks 21.4 kN (below the 40 kN rating, unchanged), 8 kN m 57.1 kN,
    limited to 40 kN and reported with its time (one controller period per call) and the largest demand."""
    from elisa_twin.actuation.electromechanical_brake import ElectromechanicalBrake
    from elisa_twin.model.params import load_rig
    rig = load_rig("baseline")
    brake = ElectromechanicalBrake(rig)
    brake.control(0.0, 3000.0, None)
    assert brake.clamp_cmd == pytest.approx(3000.0 / 0.14) and brake.limit_summary() is None
    for k in range(5):
        brake.control(1.0 + k * 1e-3, 8000.0, None)
    assert brake.clamp_cmd == 40e3
    assert brake.f_cmds == pytest.approx([10e3] * 4)                  # shared by the four EMAs
    lim = brake.limit_summary()
    assert lim == pytest.approx({"total_s": 5 * rig.simulation.controller_period, "first_s": 1.0,
                                 "max_demand_n": 8000.0 / 0.14, "limit_n": 40e3})


@pytest.mark.slow
def test_wet_landing_with_antiskid_never_locks_above_walking_pace():
    _, result, summary = simulate(resolve_inputs("landing-wet-55"), progress=False)
    s = result.signals
    assert summary["reached_standstill"]
    fast = _braking(result, 10.0)
    assert np.max(s["slip"][fast]) < 0.8               # the wheel never locks (slip 1) at speed
    dt = s["time"][1] - s["time"][0]
    settled = _braking(result, 5.0) & (s["time"] > result.events["braking"] + 1.0)
    assert np.sum(s["slip"][settled] > 0.3) * dt < 0.1  # after the first cycles (~0.7 s) no excursion beyond 0.3
    assert 0.08 < np.mean(s["slip"][fast]) < 0.14      # held near its target 0.8 x 0.131 = 0.105
    assert np.min(s["antiskid_cmd"][fast]) < 0.5       # it really modulated the 8 kN m demand
    # the force loop follows the aircraft model through the anti-skid's cycling: measured 147 N rms; with the HLA
    # seal friction at 100 N the platform-on-leg mode limit-cycles at 7.8 Hz under the anti-skid (593 N rms), the
    # reason for the shipped 150 N (data/rigs/baseline.toml, [hydraulics.seal_friction])
    err = (s["load_cell_force"] - s["force_cmd"])[settled]
    assert np.sqrt(np.mean(err ** 2)) < 300.0
    # below the anti-skid's 2 m/s the full 8 kN m demand asks 57 kN of clamp: the brake control unit limits it
    # to the four EMAs' 40 kN rating (measured: 1.07 s limited from 14.45 s, clamp force peak 41.2 kN, each EMA
    # 10.3 kN: their force loops' overshoot; before the limit 58.7 kN, 14.7 kN each)
    lim = summary["brake_clamp_limited"]
    assert lim["limit_n"] == 40e3 and lim["max_demand_n"] == pytest.approx(8000.0 / (0.35 * 0.1 * 4))
    assert 0.5 < lim["total_s"] < 2.0
    assert np.max(s["clamp_force"]) < 1.05 * 40e3 and np.max(s["ema1_force"]) < 1.05 * 10e3


@pytest.mark.slow
def test_wet_landing_without_antiskid_locks_the_wheel():
    _, result, summary = simulate(resolve_inputs("landing-wet-55", {"antiskid.enabled": False}), progress=False)
    s = result.signals
    locked = _braking(result, 5.0) & (s["slip"] > 0.95)
    dt = s["time"][1] - s["time"][0]
    assert np.sum(locked) * dt > 2.0                   # seconds of sliding on a locked wheel
    assert summary["reached_standstill"]               # the drum still stops (sliding friction mu(1))
