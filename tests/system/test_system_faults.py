"""Faults as scenario data (faults.py) and the shipped fault scenarios: each asserts the physics of its
fault against the healthy run (figures measured on the twin, the fault and protection work)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import elisa_twin as et
from elisa_twin.errors import UserError
from elisa_twin.model.scenario import load_scenario


def _win(r, name, t0, t1):
    t = r["time"]
    return r[name][(t >= t0) & (t <= t1)]


@pytest.fixture(scope="module")
def sine_healthy():
    return et.run("sine-5kN-2Hz", progress=False)


@pytest.fixture(scope="module")
def landing_healthy():
    return et.run("landing-dry-55", progress=False)


@pytest.mark.slow
def test_one_ema_unpowered_brakes_with_three_quarters_and_stops_later(landing_healthy):
    """Measured: clamp 22.2 -> 16.5 kN, torque 3.10 -> 2.32 kN m, stop 12.5 -> 16.2 s (346 -> 447 m)."""
    healthy, faulty = landing_healthy, et.run("fault-ema-unpowered", progress=False)
    onset = faulty.events["fault_ema_unpowered"]
    assert onset == pytest.approx(faulty.events["braking"], abs=1e-3)
    assert np.max(_win(faulty, "ema2_force", onset + 0.01, 1e9)) == 0.0
    assert faulty["clamp_force"].max() / healthy["clamp_force"].max() == pytest.approx(0.75, abs=0.03)
    ratio = faulty.summary["stopping_time_s"] / healthy.summary["stopping_time_s"]
    assert ratio == pytest.approx(4 / 3, abs=0.06)           # a 3/4 torque on the same inertia
    assert faulty.summary["reached_standstill"]


@pytest.mark.slow
def test_an_open_motor_phase_before_braking_leaves_that_ema_without_force(landing_healthy):
    """Phase a of EMA 3 opens 0.5 s after touchdown: on two phases its rotor parks at a dead spot of the
    torque (actuators/ema: test_an_ema_with_an_open_phase_parks_at_a_dead_spot...) and it brakes with no
    force (measured 0 N against the others' 5357 N), so the brake has 3/4 of its clamp and the stop
    lengthens as with one EMA unpowered (measured 12.47 -> 16.20 s, 346 -> 447 m)."""
    healthy, f = landing_healthy, et.run("fault-ema-phase-open", progress=False)
    assert f.events["fault_ema_phase_open"] == pytest.approx(f.events["touchdown"] + 0.5, abs=2e-3)
    t_b = f.events["braking"] + 1.0
    others = [np.mean(_win(f, f"ema{i}_force", t_b, f.events["standstill"])) for i in (1, 2, 4)]
    assert np.mean(_win(f, "ema3_force", t_b, f.events["standstill"])) < 0.05 * min(others)
    assert all(o == pytest.approx(others[0], rel=1e-3) for o in others)
    ratio = f.summary["stopping_time_s"] / healthy.summary["stopping_time_s"]
    assert ratio == pytest.approx(4 / 3, abs=0.06) and f.summary["reached_standstill"]


def test_a_jammed_ema_keeps_its_clamp_when_the_brake_opens():
    """EMA 1 seizes 1 s into the braking: its motor stands still from then on, and when the brake opens at
    the ascent the three healthy EMAs release to 0 while the jammed one still clamps (measured: 5.37 kN at
    the jam, 9.0 kN at the end: the stack's floating disks shift as the others retract), its motor current
    driving against the jam (-8 A)."""
    f = et.run("fault-ema-jammed", progress=False)
    t0 = f.events["fault_ema_jammed"]
    assert t0 == pytest.approx(f.events["braking"] + 1.0, abs=2e-3)
    assert np.max(np.abs(_win(f, "ema1_speed", t0 + 0.002, 1e9))) == 0.0
    end = {i: float(f[f"ema{i}_force"][-1]) for i in range(1, 5)}
    assert f["clamp_cmd"][-1] == 0.0 and all(end[i] < 50.0 for i in (2, 3, 4))
    assert end[1] > 0.9 * float(np.interp(t0, f["time"], f["ema1_force"])) > 4e3
    assert f["clamp_force"][-1] == pytest.approx(end[1], rel=1e-6)
    assert f["ema1_iq"][-1] < -1.0                    # its force loop pushes back against the jam


def test_load_cell_bias_puts_the_true_force_below_the_command():
    """+2 kN zero shift: the loop regulates the reading, so the force on the leg is 2 kN low (+-150 N)."""
    healthy = et.run("landing-dry-55", duration=4.8, progress=False)
    faulty = et.run("fault-load-cell-bias", duration=4.8, progress=False)
    err = {n: np.mean(_win(r, "load_cell_force", 3.5, 4.8) - _win(r, "force_cmd", 3.5, 4.8))
           for n, r in (("h", healthy), ("f", faulty))}
    assert err["f"] - err["h"] == pytest.approx(-2000.0, abs=150.0)
    assert np.max(faulty["fault_active"]) == 1.0 and np.max(healthy["fault_active"]) == 0.0


def test_valve_null_bias_is_taken_up_by_the_integral(sine_healthy):
    """+2 % null shift: eq. (1)'s output settles 0.02 lower, the mean load-cell force is the healthy one
    within 50 N (1 % of the sine's amplitude; measured -5 N over 4-6 s, +4 N over 3-4 s) and the tracking
    error's rms changes by less than 10 %. The rms bound: with the slow integral (K_I 2.5e-5) the error's
    slow part differs between the two runs by window, not by a trend (measured over 12 s: +4.7 / -6.9 /
    -5.9 / +2.6 / -1.6 / -3.2 % in 3-4 / 4-5 / 5-6 / 6-8 / 8-10 / 10-12 s, -6.4 % in 4-6 s; the healthy rms
    itself moves 770-916 N between windows); with K_I 5e-5 it was +2.9 / -1.8 % (K_F 6.2e-6 / 6.0e-6)."""
    faulty = et.run("fault-valve-null-bias", progress=False)
    shift = np.mean(_win(faulty, "force_loop_cmd", 5, 6)) - np.mean(_win(sine_healthy, "force_loop_cmd", 5, 6))
    assert shift == pytest.approx(-0.02, abs=0.002)
    offset = np.mean(_win(faulty, "load_cell_force", 4, 6)) - np.mean(_win(sine_healthy, "load_cell_force", 4, 6))
    assert abs(offset) < 50.0
    rms = [np.sqrt(np.mean((_win(r, "load_cell_force", 4, 6) - _win(r, "force_cmd", 4, 6)) ** 2))
           for r in (faulty, sine_healthy)]
    assert abs(rms[0] / rms[1] - 1.0) < 0.10


def _first_harmonics(r, f0=2.0, t0=4.0, t1=6.0):
    """(command, load-cell force) first harmonics at f0 over whole periods (complex, arbitrary scale)."""
    t = _win(r, "time", t0, t1)
    e = np.exp(-2j * np.pi * f0 * t)
    return [np.sum((_win(r, n, t0, t1) - np.mean(_win(r, n, t0, t1))) * e) for n in ("force_cmd", "load_cell_force")]


def test_rt_overrun_overshoots_a_little_and_stays_stable(sine_healthy):
    """One more controller period (1 ms) between the readings and the valve. The velocity compensation's
    lead (7 ms) was set for the nominal delays; 1 ms more leaves a flow error ~ A1 tau a on the moving leg,
    which at 2 Hz (a = -omega^2 x) is in phase with the leg's displacement and so with the force: more force,
    not more lag. Measured at 2 Hz: +1.03 dB and +3.2 deg (the healthy -0.95 dB / -9.4 deg to +0.08 dB /
    -6.2 deg), the tracking rms 15 % lower (the extra force fills the healthy gain's deficit; with 400 N seal
    friction and K_I 5e-5: +0.90 dB, -3.3 deg, the rms within 1 %). Bounds: +0.3..+1.5 dB, the phase within
    5 deg, the rms at most 15 % higher (no worse tracking), finite."""
    faulty = et.run("fault-rt-overrun", progress=False)
    (cf, lf), (ch, lh) = _first_harmonics(faulty), _first_harmonics(sine_healthy)
    d_gain = 20 * np.log10(abs(lf / cf) / abs(lh / ch))
    d_phase = float(np.degrees(np.angle((lf / cf) / (lh / ch))))
    assert 0.3 < d_gain < 1.5
    assert abs(d_phase) < 5.0
    rms = [np.sqrt(np.mean((_win(r, "load_cell_force", 4, 6) - _win(r, "force_cmd", 4, 6)) ** 2))
           for r in (faulty, sine_healthy)]
    assert rms[0] < 1.15 * rms[1]
    assert np.all(np.isfinite(faulty["force_hla"]))


def test_stuck_load_cell_lets_the_force_run_away(sine_healthy):
    """The reading freezes at 1.5 s: the integral winds the true force off the command, 4.7 kN within
    one second, 2.8 x the healthy run's largest error (1.67 kN; K_I 2.5e-5: 7.7 kN with 5e-5, the rate
    follows K_I) — what the plausibility monitor catches (test_system_protections.py); here it is off, to
    see the unprotected rig."""
    faulty = et.run("fault-load-cell-stuck", set={"protections.load_cell_plausibility.enabled": False}, progress=False)
    assert np.ptp(_win(faulty, "load_cell_meas", 1.51, 2.5)) == 0.0
    off = np.max(np.abs(_win(faulty, "load_cell_force", 1.6, 2.5) - _win(faulty, "force_cmd", 1.6, 2.5)))
    healthy = np.max(np.abs(_win(sine_healthy, "load_cell_force", 1.6, 2.5) - _win(sine_healthy, "force_cmd", 1.6, 2.5)))
    assert off > 3.5e3 and off > 2 * healthy


def test_supply_loss_bleeds_the_chambers_down_with_the_supply():
    """Pump trip 2 s after touchdown, tau 1.5 s: at 8 s the supply is p_r + (p_s - p_r) e^(-(8 - t0)/tau);
    the cap-side chamber stays below it (+2 bar), the HLA force falls short of the command, nothing diverges.
    Unprotected: the supply-pressure monitor, which trips 0.35 s into the bleed-down, is off here."""
    r = et.run("fault-supply-loss", duration=10.0, set={"protections.supply_pressure.enabled": False}, progress=False)
    t0 = r.events["fault_supply_loss"]
    assert t0 == pytest.approx(r.events["touchdown"] + 2.0, abs=2e-3)
    p_s = 3e5 + (207e5 - 3e5) * math.exp(-(8.0 - t0) / 1.5)
    assert np.max(_win(r, "p1", 8.0, 10.0)) < p_s + 2e5
    assert np.mean(_win(r, "force_hla", 9, 10)) < 0.5 * np.mean(_win(r, "force_cmd", 9, 10))
    assert all(np.all(np.isfinite(r[n])) for n in r.signals.column_names)


@pytest.mark.parametrize("fault, needle", [
    ({"kind": "load_cell_bias", "start": 1.0}, "needs bias"),
    ({"kind": "lvdt_stuck", "start": 1.0, "after": "touchdown"}, "one of them"),
    ({"kind": "ema_unpowered", "start": 1.0, "ema": 5}, "1..4"),
    ({"kind": "valve_meltdown", "start": 1.0}, "faults.0.kind"),
    ({"kind": "load_cell_bias", "start": 1.0, "bias": "2 kg"}, "faults.0.bias"),
])
def test_a_bad_fault_is_refused_with_its_key(fault, needle):
    with pytest.raises(UserError, match=needle):
        load_scenario("sine-5kN-2Hz", {"faults": [fault]})


def test_a_variant_is_its_base_with_its_own_name():
    """Scenario and rig variants take the variant file's name, not the base's (six-disks ran as
    "baseline" before); a scenario variant may add sections the base lacks ([[faults]])."""
    sc = et.load_scenario("fault-load-cell-bias")
    assert sc.name == "fault-load-cell-bias" and sc.faults[0].bias == 2000.0
    assert sc.descent == et.load_scenario("landing-dry-55").descent
    assert et.load_rig("six-disks").name == "six-disks"


def test_a_fault_the_chosen_model_cannot_have_is_refused():
    with pytest.raises(UserError, match="needs hla.model = electrohydraulic"):
        et.run("fault-valve-null-bias", rig="ideal-hla", duration=0.1, progress=False)
