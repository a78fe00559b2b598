"""Determinism (bit-identical Parquet) and convergence in the base time step."""

from __future__ import annotations

import numpy as np
import pytest

from elisa_twin.io.run import resolve_inputs, run_scenario, simulate


def test_identical_inputs_give_bit_identical_parquet(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    for out in (a, b):
        run_scenario("sine-5kN-2Hz", out, duration=2.5, rerun=False, progress=False)
    assert (a / "signals.parquet").read_bytes() == (b / "signals.parquet").read_bytes()
    assert (a / "params.resolved.toml").read_bytes() == (b / "params.resolved.toml").read_bytes()


def test_a_reused_twin_repeats_its_run_bit_for_bit():
    """Twin.run twice on one Twin (aircraft model, touchdown at 1.83 s, braking not reached): every signal
    equal, the aircraft-model generator's included (it is reset with the run, not left at the last
    run's end state until the next touchdown)."""
    from elisa_twin.sim.loop import Twin
    inputs = resolve_inputs("landing-dry-55")
    twin = Twin(inputs.rig, inputs.scenario)
    first = twin.run(duration=2.2, progress=False).signals
    second = twin.run(duration=2.2, progress=False).signals
    assert "aircraft_speed" in first
    for name in first:
        assert np.array_equal(first[name], second[name]), name


def test_rerun_from_resolved_parameters_is_exact(tmp_path):
    run_scenario("sine-5kN-2Hz", tmp_path / "a", duration=2.0, rerun=False, progress=False,
                 sets={"tire.stiffness": "1.5 MN/m"})
    run_scenario(tmp_path / "a" / "params.resolved.toml", tmp_path / "b", duration=2.0, rerun=False, progress=False)
    assert (tmp_path / "a" / "signals.parquet").read_bytes() == (tmp_path / "b" / "signals.parquet").read_bytes()


def _run(scenario, dt, duration, extra=None):
    sets = {"simulation.timestep": dt, **(extra or {})}
    _, result, _ = simulate(resolve_inputs(scenario, sets), duration=duration, progress=False)
    return result.signals


def _compare(coarse, fine, keys_tol):
    """Fine run sampled at the coarse run's instants. For each key, (max, rms) tolerances on the
    deviation relative to the signal's range: the max bounds the touchdown transient, the rms the rest."""
    t = coarse["time"]
    idx = np.searchsorted(fine["time"], t - 1e-12)
    assert np.allclose(fine["time"][idx], t, atol=1e-9)
    for key, (tol_max, tol_rms) in keys_tol.items():
        span = np.ptp(coarse[key]) or 1.0
        dev = np.abs(fine[key][idx] - coarse[key]) / span
        assert dev.max() < tol_max, f"{key}: halving the step moved it by {dev.max():.2%} of its range (max)"
        rms = float(np.sqrt(np.mean(dev ** 2)))
        assert rms < tol_rms, f"{key}: halving the step moved it by {rms:.3%} of its range (rms)"


def test_halving_the_step_moves_the_loaded_sine_response_little():
    """sine-5kN-2Hz to 3 s (touchdown, loading, sine): 0.1 ms vs 0.05 ms base step, with the velocity
    compensation off (eq. (1) alone on the same gains): the integration's own convergence (measured:
    HLA force 0.15 % max, 0.023 % rms of its range)."""
    off = {"compensation.velocity_gain": 0.0}
    coarse = _run("sine-5kN-2Hz", 1e-4, 3.0, off)
    fine = _run("sine-5kN-2Hz", 5e-5, 3.0, off)
    _compare(coarse, fine, {"force_hla": (0.01, 0.001), "tire_force": (0.05, 0.005), "platform_z": (0.01, 0.005),
                            "shock_stroke": (0.015, 0.005)})


def test_halving_the_step_with_the_velocity_compensation():
    """The baseline (velocity compensation on) on the same case. Its loop carries ~165 N rms of 30-120 Hz
    in the HLA force (48 N with the compensation off: the differentiated LVDT and the 7 ms lead feed the
    oil column's ~35-65 Hz motion back to the valve), whose phase a halved step changes. Measured: 786 N
    max = 2.55 % of the HLA force's 30.8 kN range, 0.47 % rms (112 / 105 N of 30-120 Hz). Before the
    bumpless start the range also held the start-up dip to -12.6 kN (38.3 kN): 939 N = 2.45 %, 0.42 % rms,
    under bounds of 2.5 % / 0.5 % = 958 / 192 N. The bounds, 3 % / 0.6 % of 30.8 kN = 924 / 185 N, keep
    those absolute figures."""
    coarse = _run("sine-5kN-2Hz", 1e-4, 3.0)
    fine = _run("sine-5kN-2Hz", 5e-5, 3.0)
    _compare(coarse, fine, {"force_hla": (0.03, 0.006), "tire_force": (0.05, 0.005), "platform_z": (0.01, 0.005),
                            "shock_stroke": (0.015, 0.005)})


@pytest.mark.slow
def test_halving_the_step_moves_the_landing_little():
    """landing-dry-55 through touchdown (wheel spin-up at slip 1) and into braking. The HLA force's bounds
    are 3 % (max) and 0.5 % (rms) of its range, and 1 % (max) below 20 Hz (zero-phase 4th-order
    Butterworth of both runs). Measured 0.1 vs 0.05 ms: 2.56 % max at 3.57 s (loading), 0.29 % rms, 0.56 %
    below 20 Hz; 0.05 vs 0.025 ms: 2.25 %, 0.26 %, 0.88 %: the raw maximum is the phase of the compensated
    loop's 30-120 Hz oil-column content, which a smaller step does not remove (with the former 400 N seal
    friction and K_I 5e-5: 2.16 / 2.03 % raw, 1.50 / 1.50 % below 20 Hz; 2.05 % when the 2.5 % bound was set).
    The hydraulic actuator meets the touchdown impact with its stiff oil column, and the aircraft model's
    command follows the touchdown instant."""
    coarse = _run("landing-dry-55", 1e-4, 7.0)
    fine = _run("landing-dry-55", 5e-5, 7.0)
    _compare(coarse, fine, {"force_hla": (0.03, 0.005), "tire_force": (0.05, 0.005), "platform_z": (0.01, 0.005),
                            "shock_stroke": (0.015, 0.005), "drum_tip_speed": (0.002, 0.0005),
                            "wheel_tip_speed": (0.02, 0.002), "slip": (0.02, 0.002)})
    from scipy.signal import butter, sosfiltfilt
    t = coarse["time"]
    idx = np.searchsorted(fine["time"], t - 1e-12)
    sos = butter(4, 20.0, fs=1.0 / (t[1] - t[0]), output="sos")
    lo_c, lo_f = sosfiltfilt(sos, coarse["force_hla"]), sosfiltfilt(sos, fine["force_hla"][idx])
    assert np.max(np.abs(lo_f - lo_c)) / np.ptp(coarse["force_hla"]) < 0.01
