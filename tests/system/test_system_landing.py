"""System behaviour of the shipped scenarios: the procedure of §3.2, the tire never pulls,
static balance of the loaded leg, the leg's spring-mass frequency on the tire."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import eigh

from elisa_twin.sim.loop import shock_absorber_params
from elisa_twin.io.run import resolve_inputs, simulate
from elisa_twin.control.sequencer import PHASES
from elisa_twin.test_article import gas_force, stroke_at_static_load

G = 9.80665


def test_landing_goes_through_every_phase(landing_run):
    _, result, summary = landing_run
    assert summary["phases_reached"] == list(PHASES)
    ev = result.events
    assert ev["descent"] < ev["touchdown"] < ev["loaded"] < ev["braking"] < ev["standstill"] < ev["ascent"]
    # the phase signal is monotonic: the procedure never goes back
    assert np.all(np.diff(result.signals["phase"]) >= 0)
    assert summary["reached_standstill"] is True
    assert summary["touchdown_tip_speed_m_s"] == pytest.approx(55.0, abs=0.3)


def test_tire_never_pulls_and_touchdown_spins_the_wheel_up(landing_run):
    _, result, summary = landing_run
    s = result.signals
    assert np.min(s["tire_force"]) >= 0.0
    off = s["tire_deflection"] <= 0
    assert np.all(s["tire_force"][off] == 0.0)
    # free rolling 0.05 slip within a few tenths of a second of touchdown (wheel inertia 0.6 kg m^2)
    assert 0.0 < summary["wheel_spin_up_time_s"] < 0.3


def test_touchdown_switches_the_set_bumplessly_and_the_position_bound_lets_go(landing_run):
    """At touchdown the set switches from the descent's +1 kN to the aircraft model's first command (-3.8 kN,
    the hanging reading less the virtual tire's first load): the load cell does not dip below its
    hanging reading by more than 300 N (the unswitched lead kicked it to -5.9 kN, 1.8 kN below); the
    position set's release (2 m/s, faster than the HLA at full flow) never has the valve in the window
    (at 0.5 m/s it had it 0.3 s). Measured: load-cell min -4.01 kN, hanging -4.07 kN, rms 5.5 kN."""
    _, result, summary = landing_run
    s, td = result.signals, summary["touchdown"]
    t0 = result.events["touchdown"]
    assert td["start_s"] == t0 and td["end_s"] == pytest.approx(t0 + 1.0, abs=1e-9)
    hanging = float(np.interp(t0, s["time"], s["load_cell_force"]))
    assert hanging < -3500.0                                          # the wheel just touched
    assert td["min_load_cell_n"] > hanging - 300.0
    assert td["command_step_n"] > 4000.0                              # the set did switch by ~4.8 kN
    assert td["position_bound_capped_s"] == 0.0
    assert 0.0 < td["tracking_rms_n"] < td["tracking_max_abs_n"] < td["peak_force_cmd_n"]
    # the summary's tracking starts after this window
    loaded = (s["phase"] >= 3) & (s["phase"] <= 5) & (s["time"] >= t0 + 1.0)
    err = s["load_cell_force"][loaded] - s["force_cmd"][loaded]
    assert summary["force_tracking_rms_n"] == pytest.approx(float(np.sqrt(np.mean(err ** 2))), rel=1e-12)


def test_descent_follows_the_position_ramp(landing_run):
    twin, result, _ = landing_run
    s, ev = result.signals, result.events
    sc = twin.scenario
    sel = (s["time"] > ev["descent"] + 0.3) & (s["time"] < ev["touchdown"] - 0.05)
    v = np.gradient(s["platform_z"][sel], s["time"][sel])
    assert np.median(v) == pytest.approx(-sc.descent.velocity, rel=0.02)


def test_loaded_leg_balances_the_static_load(landing_run):
    """Over the last 0.5 s of loading the tire carries the load-cell force (HLA on the platform) plus the
    weight of platform, leg and unsprung mass, within the Coulomb band of the guides; the shock absorber sits where its gas spring, within the
    seal-friction band, carries the load-cell force and the weight of platform and leg."""
    twin, result, _ = landing_run
    s, ev = result.signals, result.events
    sel = (s["time"] > ev["braking"] - 0.5) & (s["time"] < ev["braking"])
    rig = twin.rig
    below = rig.platform.mass + rig.leg.mass + rig.shock_absorber.axle_mass + rig.wheel.mass
    lc = s["load_cell_force"][sel].mean()
    assert abs(s["tire_force"][sel].mean() - (lc + below * G)) <= rig.platform.guide_friction + 1e-3 * lc
    strut_load = lc + (rig.platform.mass + rig.leg.mass) * G
    sa = shock_absorber_params(rig)
    seal = rig.shock_absorber.seal_friction_coefficient * strut_load
    s_lo, s_hi = stroke_at_static_load(sa, strut_load - seal), stroke_at_static_load(sa, strut_load + seal)
    stroke = s["shock_stroke"][sel].mean()
    assert s_lo - 1e-4 <= stroke <= s_hi + 1e-4
    assert abs(stroke - stroke_at_static_load(sa, strut_load)) < 0.01


def test_braking_decelerates_the_drum_as_the_tire_force_says(landing_run):
    """Mid-braking: I_eq dw/dt = -F_t R - rolling and bearing losses (eq. 10)."""
    twin, result, summary = landing_run
    s, ev = result.signals, result.events
    rig = twin.rig
    sel = (s["time"] > ev["braking"] + 2.0) & (s["time"] < ev["braking"] + 4.0)
    t, w = s["time"][sel], s["drum_speed"][sel]
    dwdt = np.polyfit(t, w, 1)[0]
    R = rig.drum.diameter / 2
    r2c = rig.inertia_disks.gear_ratio ** 2 * rig.inertia_disks.bearing_damping
    torque = (-s["traction_force"][sel] * R + s["drum_rolling_resistance"][sel]
              - (rig.drum.bearing_damping + r2c) * w).mean()
    assert dwdt == pytest.approx(torque / rig.equivalent_inertia, rel=0.01)
    assert summary["mean_deceleration_m_s2"] > 2.0


def test_leg_spring_mass_frequency_on_the_tire():
    """Free vibration of the loaded leg: the sprung mass (rod, platform, leg) on the gas spring,
    the unsprung mass (axle, wheel) on the tire. Friction and damping switched off; the measured
    spectral peak of the platform motion matches the 2-DOF eigenfrequency within 1.5 %."""
    sets = {"shock_absorber.seal_friction_coefficient": 0, "shock_absorber.bearing_friction_coefficient": 0,
            "platform.guide_friction": 0, "platform.guide_damping": 0, "tire.damping": 0, "hla.model": "ideal",
            "scenario.duration": 12.0}
    # the step to 20 kN at touchdown + 0.1 s excites the leg; 11 s of free vibration follow
    inputs2 = resolve_inputs("sine-5kN-2Hz", {**sets, "scenario.force_command": [
        {"kind": "constant", "value": "1 kN"},
        {"kind": "ramp", "anchor": "touchdown", "start": 0.1, "duration": 0.0, "value": "19 kN"}]})
    twin, result2, _ = simulate(inputs2, progress=False)
    rig = twin.rig
    s = result2.signals
    sel = s["time"] > result2.events["touchdown"] + 0.5
    z = s["platform_z"][sel] - s["platform_z"][sel].mean()
    dt = s["time"][1] - s["time"][0]
    n = 1 << 20
    spec = np.abs(np.fft.rfft(z * np.hanning(z.size), n))
    f = np.fft.rfftfreq(n, dt)
    band = (f > 0.5) & (f < 10)
    f_meas = f[band][np.argmax(spec[band])]

    sa = shock_absorber_params(rig)
    m_s = rig.hla.rod_mass + rig.platform.mass + rig.leg.mass
    m_u = rig.shock_absorber.axle_mass + rig.wheel.mass
    f_hla = float(s["force_hla"][sel].mean())
    s0 = stroke_at_static_load(sa, f_hla + m_s * G)
    k_sa = (gas_force(s0 + 1e-6, sa.as_array()) - gas_force(s0 - 1e-6, sa.as_array())) / 2e-6
    k_t = rig.tire.stiffness
    K = np.array([[k_sa, -k_sa], [-k_sa, k_sa + k_t]])
    M = np.diag([m_s, m_u])
    f_modes = np.sqrt(eigh(K, M, eigvals_only=True)) / (2 * np.pi)
    assert f_meas == pytest.approx(f_modes[0], rel=0.015)
    assert 3.0 < f_meas < 8.0             # the rig's own sprung mass is only ~420 kg


def test_baseline_leg_under_the_aircraft_share_is_near_the_papers_resonance(baseline):
    """Design check of the baseline leg: 0.45 of 6 t on one main leg, gas spring linearised at the static
    stroke in series with the tire, gives the first mode within 10 % of the paper's 2.25 Hz (§3.1, R3).
    (On the rig the aircraft's mass is not on the leg: the force command stands for it.)"""
    sa = shock_absorber_params(baseline)
    load = 0.45 * 6000 * G
    s0 = stroke_at_static_load(sa, load)
    p = sa.as_array()
    k_sa = (gas_force(s0 + 1e-6, p) - gas_force(s0 - 1e-6, p)) / 2e-6
    m_u = baseline.shock_absorber.axle_mass + baseline.wheel.mass
    K = np.array([[k_sa, -k_sa], [-k_sa, k_sa + baseline.tire.stiffness]])
    f1 = np.sqrt(eigh(K, np.diag([load / G, m_u]), eigvals_only=True))[0] / (2 * np.pi)
    assert f1 == pytest.approx(2.25, rel=0.10)
    assert 0.1 < s0 < baseline.shock_absorber.stroke_max      # static point inside the stroke
