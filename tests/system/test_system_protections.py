"""Rig protections (protections.py) and the emergency sequence (sequencer.py): each monitor's logic on
synthetic readings, then the shipped faults that a real iron bird's interlocks must catch, asserted on
the physics (figures measured on the twin, the fault and protection work), and healthy runs that must not trip."""

from __future__ import annotations

import math

import numpy as np
import pytest

import elisa_twin as et
from elisa_twin.errors import UserError
from elisa_twin.control.protections import MONITORS, Detector, Protections
from elisa_twin.control.sequencer import EMERGENCY, PHASE_NAMES

T = 1e-3                       # the baseline's controller period
RIG = et.load_rig("baseline")
CFG = RIG.protections
A = math.pi / 4 * (0.100 ** 2 - 0.063 ** 2)       # double-rod HLA: A1 = A2 = the annulus
W_ROD = 45.0 * 9.80665
BOUND = RIG.hydraulics.seal_friction.static_force + CFG.load_cell_plausibility.margin   # the plausibility bound


def _plausible(f: float) -> dict:
    """A load-cell reading f with chamber pressures that agree with it."""
    return {"load_cell": f, "p1": (f - W_ROD) / A + 60e5, "p2": 60e5}


def _win(r, name, t0, t1=1e9):
    t = r["time"]
    return r[name][(t >= t0 - 1e-9) & (t <= t1 + 1e-9)]


def _protections(**over) -> Protections:
    cfg = CFG.model_copy(update=over)
    return Protections(cfg, piston_area=A, annulus_area=A, rod_weight=W_ROD,
                       friction_bound=RIG.hydraulics.seal_friction.static_force, pressures=True)


def _feed(prot: Protections, samples: list[dict], t0: float = 0.0) -> list[float]:
    """Run `check` on successive periods; each sample overrides the healthy readings. Returns the
    times at which check reported the first trip."""
    first = []
    for k, s in enumerate(samples):
        p1, p2 = 120e5, 60e5                                  # 60 bar across: 28.4 kN of hydraulic force
        healthy = dict(load_cell=(p1 - p2) * A + W_ROD, lvdt=0.15, p1=p1, p2=p2, supply=207e5, tip_speed=55.0)
        healthy.update(s)
        if prot.check(t0 + k * T, **healthy):
            first.append(t0 + k * T)
    return first


# ---- the monitors' logic on synthetic readings ---------------------------------------------------------
def test_detector_trips_only_after_its_persistence():
    """5 ms persistence at 1 kHz: an excursion on 5 samples (4 ms held) passes, on 6 it trips at the 6th."""
    d = Detector("x", -1.0, 1.0, 0.005)
    assert not any(d.update(k * T, 2.0) for k in range(5))
    assert not d.update(5 * T, 0.0)                           # back inside: the count restarts
    hits = [k for k in range(10, 20) if d.update(k * T, -3.0)]
    assert hits == [15] and d.trip_time == pytest.approx(0.015) and d.trip_value == -3.0 and d.trip_bound == -1.0
    assert not d.update(0.03, 5.0) and d.trip_time == pytest.approx(0.015)    # trips once per run
    assert (d.min, d.max) == (-3.0, 5.0)
    z = Detector("z", 0.0, math.inf, 0.0)
    assert z.update(0.0, float("nan"))                        # a dead (NaN) reading is outside its band


@pytest.mark.parametrize("monitor, reading, persistence", [
    ("force_limit", _plausible(-88.1e3), 0.005),
    ("overtravel", {"lvdt": -0.2001}, 0.0),                   # the platform 0.2001 m above the touching pose
    ("overtravel", {"lvdt": 0.2601}, 0.0),                    # 0.2601 m below it
    ("load_cell_plausibility", {"load_cell": 60e5 * A + W_ROD + BOUND + 50.0}, 0.020),
    ("drum_overspeed", {"tip_speed": 66.1}, 0.010),
    ("supply_pressure", {"supply": 169e5}, 0.050),
])
def test_each_monitor_trips_beyond_its_threshold_after_its_persistence(monitor, reading, persistence):
    n = int(round(persistence / T))
    prot = _protections()
    hits = _feed(prot, [{}] * 3 + [reading] * (n + 5))
    assert hits == [pytest.approx((3 + n) * T)], hits
    assert prot.first == monitor and prot.code == MONITORS.index(monitor) + 1
    assert prot.events == {f"trip_{monitor}": pytest.approx((3 + n) * T)}
    s = prot.summary()
    assert s["tripped"] and s["first"] == monitor and s["trip_time_s"] == pytest.approx((3 + n) * T)


@pytest.mark.parametrize("reading", [
    _plausible(87.9e3), _plausible(-87.9e3),                     # just inside the force limit
    {"lvdt": -0.1999}, {"lvdt": 0.2599},
    {"load_cell": 60e5 * A + W_ROD + BOUND - 50.0},               # friction + inertia inside the bound
    {"load_cell": 60e5 * A + W_ROD - BOUND + 50.0},
    {"tip_speed": 65.9}, {"supply": 171e5},
])
def test_no_monitor_trips_inside_its_band(reading):
    prot = _protections()
    assert _feed(prot, [reading] * 200) == [] and prot.code == 0 and prot.events == {}


def test_a_spike_shorter_than_the_persistence_passes():
    """One to four samples at 95 kN (an impact's spike on the load cell) do not trip the 5 ms force limit,
    nor does a 19 ms plausibility excursion (20 ms), while 6 and 21 samples do."""
    bad = _plausible(95e3)
    assert _feed(_protections(), ([{}] * 5 + [bad] * 4) * 10) == []
    assert _feed(_protections(), [bad] * 6) == [pytest.approx(0.005)]
    off = {"load_cell": 60e5 * A + W_ROD + BOUND + 500.0}
    assert _feed(_protections(), ([{}] + [off] * 20) * 10) == []
    assert _feed(_protections(), [off] * 21) == [pytest.approx(0.020)]


def test_first_trip_starts_the_emergency_once_and_later_trips_are_events():
    prot = _protections()
    hits = _feed(prot, [{"tip_speed": 70.0}] * 12 + [{"tip_speed": 70.0, "lvdt": -0.25}] * 3)
    assert hits == [pytest.approx(0.010)]
    assert prot.first == "drum_overspeed" and set(prot.events) == {"trip_drum_overspeed", "trip_overtravel"}
    assert prot.summary()["trips_s"] == {"overtravel": pytest.approx(0.012), "drum_overspeed": pytest.approx(0.010)}


def test_a_disabled_monitor_never_trips_and_the_pressure_monitors_need_the_chambers():
    off = CFG.force_limit.model_copy(update={"enabled": False})
    prot = _protections(force_limit=off)
    assert _feed(prot, [_plausible(1e6)] * 50) == [] and prot.code == 0
    assert prot.summary()["monitors"]["force_limit"] == {"enabled": False, "unit": "N", "persistence_s": 0.005}
    from elisa_twin.actuation import make_load_actuator
    rig = et.load_rig("ideal-hla")
    ideal = Protections.for_rig(rig, make_load_actuator(rig, 4.7e3))      # no chambers, no transducers
    assert set(ideal.detectors) == {"force_limit", "overtravel", "drum_overspeed"}


@pytest.mark.parametrize("key, value, needle", [
    ("protections.force_limit.limit", "-1 kN", "greater than 0"),
    ("protections.force_limit.limit", float("nan"), "not finite"),
    ("protections.load_cell_plausibility.margin", "2 kg", "dimension"),
    ("protections.drum_overspeed.persistence", "-1 ms", "greater than or equal to 0"),
    ("protections.overtravel.up", "0.35 m", "inside the mechanical travel"),
    ("protections.supply_pressure.limit", "210 bar", "below hydraulics.supply_pressure"),
    ("protections.force_limit.threshold", "1 kN", "unknown key"),
])
def test_bad_protection_keys_are_one_line_errors(key, value, needle):
    with pytest.raises(UserError, match=needle) as err:
        et.load_rig("baseline", {key: value})
    assert "\n" not in str(err.value) and key.rsplit(".", 1)[0] in str(err.value)


# ---- the shipped faults the protections must catch ------------------------------------------------------
@pytest.fixture(scope="module")
def stuck():
    return et.run("fault-load-cell-stuck", duration=4.2, progress=False)


def test_stuck_load_cell_trips_the_plausibility_and_lifts_the_platform(stuck):
    """The reading freezes at 1.5 s (19.9 kN); the sine starts at touchdown + 1.5 s = 1.77 s and moves
    the true force (and the chamber pressures) off the frozen reading: measured trip at 1.839 s, 69 ms
    into the sine, the residual past the bound (3.125 kN) for 20 ms. Then the position loop alone lifts the platform at
    0.1 m/s: the leg unloads (24 kN -> below 10 kN in 0.35 s, 0 in ~1.2 s), the wheel leaves the drum and
    the platform holds the start height (10 mm). The force on the leg never nears the 88 kN limit: the
    valve's step to null on the moving platform rings the oil column to 9 % above the force at the trip."""
    r, p = stuck, stuck.summary["protections"]
    onset = r.events["fault_load_cell_stuck"]
    assert onset == pytest.approx(1.5, abs=1e-3)
    assert p["first"] == "load_cell_plausibility" and list(p["trips_s"]) == ["load_cell_plausibility"]
    t_trip = p["trip_time_s"]
    assert 0.30 < t_trip - onset < 0.40 and t_trip - (r.events["touchdown"] + 1.5) < 0.1
    assert r.events["trip_load_cell_plausibility"] == r.events["emergency"] == t_trip
    assert abs(p["value"]) > BOUND and abs(p["threshold"]) == pytest.approx(BOUND) and p["unit"] == "N"
    assert np.all(_win(r, "protection_trip", 0, t_trip - T) == 0)
    assert np.all(_win(r, "protection_trip", t_trip) == MONITORS.index("load_cell_plausibility") + 1)
    assert np.all(_win(r, "phase", t_trip) == EMERGENCY) and "emergency" in r.summary["phases_reached"]
    # the physics: the reading is frozen, the true force is not
    assert np.ptp(_win(r, "load_cell_meas", onset + 0.01, t_trip)) == 0.0
    f_trip = float(_win(r, "load_cell_force", t_trip, t_trip)[0])
    assert abs(f_trip - 19.95e3) > 3e3
    assert np.max(r["load_cell_force"]) < RIG.protections.force_limit.limit
    assert p["after_trip"]["peak_load_cell_force_n"] < 1.15 * f_trip
    assert np.max(np.abs(_win(r, "load_cell_force", t_trip + 1.2, t_trip + 1.5))) < 2e3        # unloaded
    assert np.max(_win(r, "tire_force", 4.0)) == 0.0                                     # wheel off the drum
    assert np.mean(_win(r, "platform_z", 4.0)) == pytest.approx(0.010, abs=2e-3)         # at the start height
    lift = np.diff(_win(r, "z_ref", t_trip + 0.01, t_trip + 1.0)) / T
    assert np.allclose(lift, RIG.protections.lift_velocity, rtol=1e-6)
    assert np.max(_win(r, "force_cmd", t_trip)) == 0.0 == np.max(_win(r, "brake_cmd", t_trip))


def test_supply_loss_trips_the_supply_pressure_monitor_and_lifts_on_the_accumulator():
    """Pump trip 1 s after loading, tau 1.5 s: none of the four force / position / speed monitors sees it
    (the force falls short, the load cell and the pressures agree, the platform stays in its band); the
    HPU's low-pressure switch does, when p_r + (p_s0 - p_r) e^(-dt/tau) falls below 170 bar:
    dt = 1.5 ln(204/167) = 0.300 s, plus 50 ms of persistence. The lift then runs on the bleeding
    supply (measured: 164 bar at the trip, 15 bar at the end) and reaches the 40 mm start height within
    5 mm (the position loop's droop with little pressure left); nothing diverges; the run ends once held."""
    r = et.run("fault-supply-loss", duration=9.0, progress=False)
    p = r.summary["protections"]
    t0 = r.events["fault_supply_loss"]
    assert p["first"] == "supply_pressure" and p["unit"] == "Pa"
    assert p["trip_time_s"] - t0 == pytest.approx(1.5 * math.log(204 / 167) + 0.050, abs=2e-3)
    assert p["threshold"] == pytest.approx(170e5) and 160e5 < p["value"] < 170e5
    assert all(np.all(np.isfinite(r[n])) for n in r.signals.column_names)
    assert set(p) >= {"tripped", "first", "trip_time_s", "value", "threshold", "unit", "trips_s", "monitors",
                      "after_trip"}
    assert set(p["monitors"]) == set(MONITORS) and all(m["enabled"] for m in p["monitors"].values())
    after = p["after_trip"]
    assert set(after) >= {"peak_load_cell_force_n", "peak_force_hla_n", "platform_z_min_m", "platform_z_max_m"}
    assert after["peak_load_cell_force_n"] < 30e3 and after["platform_z_min_m"] > -0.17
    assert after["platform_z_end_m"] == pytest.approx(0.040, abs=5e-3)
    assert r.summary["sim_time_s"] < 9.0                      # ended: lifted and held (end_when_done)
    t_trip = p["trip_time_s"]
    assert np.max(_win(r, "brake_cmd", t_trip)) == 0.0 and np.max(np.abs(_win(r, "drum_motor_torque", t_trip))) == 0.0
    assert np.max(_win(r, "tire_force", r.summary["sim_time_s"] - 0.2)) == 0.0


def test_drum_overspeed_trips_and_switches_the_drive_off():
    """The drum drive's speed set raised to 70 m/s from 65.5 m/s (a runaway set point): the drum passes
    66 m/s at ~1.06 s on the 110 kW power limit (1.7 kN m on 3000 kg m^2), the monitor trips 10 ms later,
    the drive's torque goes to 0 in that same period and the drum coasts down on its bearings; the
    hovering platform holds its height, the brake stays released."""
    r = et.run("landing-dry-55", duration=2.0, progress=False,
               set={"scenario.spin_up.target_tip_speed": "70 m/s", "scenario.initial.drum_tip_speed": "65.5 m/s"})
    p = r.summary["protections"]
    assert p["first"] == "drum_overspeed" and p["unit"] == "m/s" and p["threshold"] == 66.0
    t_trip = p["trip_time_s"]
    t_over = float(r["time"][np.argmax(r["drum_tip_speed"] > 66.0)])
    assert t_trip - t_over == pytest.approx(0.010, abs=1.1e-3) and 0.9 < t_trip < 1.2
    assert np.min(_win(r, "drum_motor_torque", 0.0, t_trip - T)) > 1.6e3               # on its power limit
    assert np.max(np.abs(_win(r, "drum_motor_torque", t_trip))) == 0.0
    v = _win(r, "drum_tip_speed", t_trip + 0.002)
    assert np.all(np.diff(v) <= 1e-12) and v[0] - v[-1] > 0                             # coasting down
    assert p["after_trip"]["peak_drum_tip_speed_m_s"] < 66.01
    assert np.ptp(_win(r, "platform_z", t_trip)) < 1e-3 and np.max(r["brake_cmd"]) == 0.0


# ---- healthy runs -------------------------------------------------------------------------------------
def test_healthy_landing_does_not_trip_and_keeps_its_margins():
    """Touchdown, loading and 3.5 s of braking: no trip, and every monitor keeps at least 15 % of its
    threshold (measured peaks: force 28.7 of 88 kN, platform -0.207 of -0.26 m, residual 2.41 of 3.125 kN,
    drum 54.94 of 66 m/s)."""
    r = et.run("landing-dry-55", duration=9.0, progress=False)
    p = r.summary["protections"]
    assert not p["tripped"] and p["first"] is None and np.all(r["protection_trip"] == 0)
    assert "braking" in r.events and not any(e.startswith("trip_") or e == "emergency" for e in r.events)
    assert "emergency" not in r.summary["phases_reached"]
    for name, m in p["monitors"].items():
        if name == "supply_pressure":
            assert m["min"] > m["lower"]
            continue
        assert m["max"] < 0.85 * m["upper"] and m["min"] > 0.85 * m["lower"], (name, m)


def test_the_monitors_leave_a_healthy_run_bit_identical():
    """Monitors read, never write: a healthy run with all of them off is the same run, bit for bit."""
    off = {f"protections.{m}.enabled": False for m in MONITORS}
    on, bare = et.run("sine-5kN-2Hz", duration=1.0, progress=False), et.run("sine-5kN-2Hz", duration=1.0, set=off,
                                                                             progress=False)
    for name in on.signals.column_names:
        assert np.array_equal(on[name], bare[name]), name
    assert PHASE_NAMES[EMERGENCY] == "emergency"
