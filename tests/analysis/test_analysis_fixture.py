"""The characterization fixtures beside the loaded leg: locked (platform blocked against the frame) and
spring (a light plate on a bilateral spring, the leg parked on the frame: Figs. 10-11 at a mean of 0 kN)."""

from __future__ import annotations

import numpy as np
import pytest

from elisa_twin.analysis.closed_loop import run_case, sine_scenario
from elisa_twin.sim.loop import Twin
from elisa_twin.model.params import load_rig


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


@pytest.mark.parametrize("fixture", ["locked", "spring"])
def test_the_cli_takes_the_fixture(tmp_path, fixture):
    from elisa_twin.cli.main import main
    code = main(["analyze", "closed-loop", "--fixture", fixture, "--amplitudes", "5kN", "--freqs", "1",
                 "--quick", "--workers", "1", "--out", str(tmp_path)])
    assert code == 0
    import json
    doc = json.loads((tmp_path / "closed_loop.json").read_text())
    assert doc["fixture"] == fixture and doc["mean_n"] == 0.0


@pytest.fixture(scope="module")
def spring():
    return load_rig("baseline", {"platform.fixture": "spring"})


@pytest.mark.parametrize("f_cell", [10e3, -10e3])
def test_spring_fixture_holds_on_its_spring_with_the_leg_parked(spring, f_cell):
    """At rest the spring carries the load-cell force plus the plate's weight: the plate sits at
    lock_gap - (F + m g) / k within 5 um (measured 1.7 um) and does not move (< 1 um); the load cell reads
    the set within 50 N; the leg stays where the frame parks it (q_leg_mount + platform_z = lock_gap
    within 5 um: the weld's sag, 0.7 um) with the wheel clear (tire force 0)."""
    pl = spring.platform
    r = Twin(spring, sine_scenario(spring, f_cell, 1.0, 1.0, 0.3)).run(progress=False).signals
    rest = pl.lock_gap - (f_cell + pl.spring_mass * spring.simulation.gravity) / pl.spring_stiffness
    assert np.max(np.abs(r["platform_z"] - rest)) < 5e-6 and np.ptp(r["platform_z"]) < 1e-6
    assert np.max(np.abs(r["load_cell_force"] - f_cell)) < 50.0
    assert np.max(np.abs(r["q_leg_mount"] + r["platform_z"] - pl.lock_gap)) < 5e-6
    assert np.max(r["tire_force"]) == 0.0


def test_the_spring_fixture_is_flow_limited_where_the_locked_one_needs_no_flow(locked):
    """Fig. 11's reading: on a spring the force amplitude F at f needs rod speed 2 pi f F / k. +-40 kN at
    2 Hz on 2.9e5 N/m needs 1.7 m/s, beyond the HLA at full flow: on e-lisa-paper with K_I and K_F 15 x
    their blocked-load values (the spring's plant gain is ~80 x lower) the valve saturates most of the cycle
    and the gain falls below -3 dB while the load cell still follows a sine (measured -3.94 dB, 84 %,
    distortion 0.08); on the locked fixture the same force needs almost no flow: the paper rig's own gains
    never saturate the valve (measured -2.2 dB, 0 %)."""
    fl = load_rig("e-lisa-paper").force_loop
    spring = load_rig("e-lisa-paper", {"platform.fixture": "spring", "force_loop.k_i": 15 * fl.k_i,
                                       "force_loop.k_f": 15 * fl.k_f})
    big = run_case(spring, 0.0, 40e3, 2.0)
    assert big["gain_db"] < -3.0 and big["valve_saturated_fraction"] > 0.5 and big["distortion"] < 0.5
    assert not big["contact_lost"] and big["protection_tripped"] is None
    blocked = run_case(load_rig("e-lisa-paper", {"platform.fixture": "locked"}), 0.0, 40e3, 2.0)
    assert blocked["valve_saturated_fraction"] == 0.0 and blocked["distortion"] < 0.5
