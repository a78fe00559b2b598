"""What the 1 kHz record cannot show: the landing recorded at every base step (0.1 ms), its bodies' force
balances, its friction laws at rest, and the same run at half the step.

Before the strut friction became linearly implicit and the tire got its tread state (docs/tire.md), at
10 s into the braking the strut's friction flipped by ~7.8 kN from one step to the next and the axle's
balance spread over -3950..3953 N (5-95 %); under MuJoCo 4.2.0 the tire also chattered from a 4 m/s drum
speed down and the wheel's tip speed changed sign 20510 times in the ascent."""

from __future__ import annotations

import numpy as np
import pytest

from elisa_twin.io.run import resolve_inputs, simulate
from elisa_twin.control.sequencer import PHASE_NAMES

G = 9.80665
M_AXLE = 40.0             # kg: axle 22 kg + wheel 18 kg (mjcf/rig.xml), the mass between tire and strut
BAND = ("shock_friction_force", "shock_force", "traction_force", "tire_force", "load_cell_force")


def landing(**sets):
    _, result, _ = simulate(resolve_inputs("landing-dry-55", {"scenario.record_period": "0.1 ms", **sets}),
                            progress=False)
    return {k: np.asarray(v) for k, v in result.signals.items()}


@pytest.fixture(scope="module")
def fine():
    return landing()


def phase(g, name):
    return g["phase"] == list(PHASE_NAMES).index(name)


def braking_window(g):
    t = g["time"][phase(g, "braking")]
    return phase(g, "braking") & (g["time"] > t[0] + 1.0) & (g["time"] < t[-1] - 1.0)


@pytest.mark.slow
def test_axle_force_balance_closes_at_every_base_step(fine):
    """Through the braking (its first and last second left out), tire - strut - m g on the 40 kg axle
    is its inertia only: median within 50 N, 5-95 % within 150 N (measured: 0 N, -27..27 N)."""
    w = braking_window(fine)
    balance = fine["tire_force"][w] - fine["shock_force"][w] - M_AXLE * G
    assert abs(np.median(balance)) < 50.0
    lo, hi = np.percentile(balance, [5, 95])
    assert -150.0 < lo and hi < 150.0, (lo, hi)


@pytest.mark.slow
def test_no_oscillation_above_the_record_rate(fine):
    """The 1 kHz record's samples against the 0.1 ms record averaged over each 1 ms: within 1 % of
    each signal's range plus 20 N through the braking (a 5 kHz flip of the strut friction gave 3.8 kN).
    The load cell's bound is 150 N: it carries the LVDT-quantization ripple of the velocity
    compensation (measured 116 N within 1 ms; compensation.velocity_estimator = adaptive_window removes
    most of it, not the default: docs/hla.md)."""
    w = braking_window(fine)
    for name in BAND:
        x = fine[name]
        n = (x.size // 10) * 10
        mean_1ms = x[:n].reshape(-1, 10).mean(axis=1)      # rows k .. k+9 around the 1 kHz sample at k
        sample_1khz = x[:n:10]
        sel = w[:n:10]
        dev = np.abs(sample_1khz[sel] - mean_1ms[sel]).max()
        bound = 150.0 if name == "load_cell_force" else 0.01 * np.ptp(x[w]) + 20.0
        assert dev < bound, (name, dev, np.ptp(x[w]))


@pytest.mark.slow
def test_band_limited_records_agree_in_every_loaded_phase(fine):
    """The 0.1 ms record and the 1 kHz record of the same run (its every tenth row), each low-passed at 100 Hz
    (4th-order Butterworth, zero phase): what the 1 kHz record aliases from above its 500 Hz Nyquist shows as
    their difference. From loading to the end of the ascent, the whole braking included, within 1 % of each
    signal's range in the phase plus 20 N. Measured: strut friction 17.7 N in the braking (range 4.8 kN), 7.4 N
    in the ascent; 580 N with the strut friction's slope taken at the step's start alone, which flipped at
    5 kHz between -1.9 and -3.1 kN for 0.8 s after the brake's first torque (plant.py)."""
    from scipy.signal import butter, sosfiltfilt
    n = (fine["time"].size // 10) * 10
    lp_fine, lp_1khz = butter(4, 100, fs=1e4, output="sos"), butter(4, 100, fs=1e3, output="sos")
    ph = fine["phase"][:n]
    for name in BAND:
        x = fine[name][:n]
        dev = np.abs(sosfiltfilt(lp_fine, x)[::10] - sosfiltfilt(lp_1khz, x[::10]))
        for p in ("loading", "braking", "standstill", "ascent"):
            sel = ph == list(PHASE_NAMES).index(p)
            bound = 0.01 * np.ptp(x[sel]) + 20.0
            assert dev[sel[::10]].max() < bound, (name, p, dev[sel[::10]].max(), bound)


@pytest.mark.slow
def test_wheel_held_at_standstill_and_quiet_in_the_ascent(fine):
    """With the brake clamped at standstill the wheel stands still once stopped (|v| < 1 mm/s after the
    first 0.1 s); in the ascent its tip speed changes sign at most 10 times above 1 mm/s and stays
    below 0.5 m/s (measured: 2 sign changes, -0.23 / +0.14 m/s)."""
    t = fine["time"]
    stand = phase(fine, "standstill")
    held = stand & (t > t[stand][0] + 0.1)
    assert np.abs(fine["wheel_tip_speed"][held]).max() < 1e-3
    v = fine["wheel_tip_speed"][phase(fine, "ascent")]
    moving = v[np.abs(v) > 1e-3]
    assert np.sum(np.diff(np.sign(moving)) != 0) <= 10
    assert np.abs(v).max() < 0.5


@pytest.mark.slow
def test_half_the_base_step_gives_the_same_landing(fine):
    """0.05 ms against 0.1 ms: the strut friction's mean through the braking within 20 N (measured
    559 / 557 N), the axle balance's spread alike, the stopping point within 0.05 %."""
    half = landing(**{"simulation.timestep": "0.05 ms"})
    for g in (fine, half):
        g["w"] = braking_window(g)
    f1 = fine["shock_friction_force"][fine["w"]].mean()
    f2 = half["shock_friction_force"][half["w"]].mean()
    assert abs(f1 - f2) < 20.0, (f1, f2)
    b2 = half["tire_force"][half["w"]] - half["shock_force"][half["w"]] - M_AXLE * G
    lo, hi = np.percentile(b2, [5, 95])
    assert -150.0 < lo and hi < 150.0
    def stop(g):
        return np.trapezoid(g["drum_tip_speed"][phase(g, "braking")], g["time"][phase(g, "braking")])
    assert stop(half) == pytest.approx(stop(fine), rel=5e-4)
