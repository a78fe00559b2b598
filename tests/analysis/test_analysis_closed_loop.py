"""Closed-loop sine tests of the nonlinear twin (paper Fig. 11, R2 of DESIGN §7)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from elisa_twin.analysis import closed_loop as CL
from elisa_twin.params import load_rig


@pytest.fixture(scope="module")
def rig():
    return load_rig("baseline")


def test_bandwidth_interpolates_the_first_crossing():
    f = np.array([1.0, 2.0, 4.0, 8.0])
    g = np.array([0.0, -1.0, -5.0, -2.0])              # crosses -3 dB between 2 and 4 Hz, recovers after
    assert CL.bandwidth(f, g) == pytest.approx(2.0 * 2 ** 0.5)   # halfway in log-frequency
    assert CL.bandwidth(f, np.zeros(4)) is None
    assert CL.bandwidth(f, np.full(4, -4.0)) == 1.0


def test_summary_per_amplitude():
    cases = [{"amplitude_n": 5e3, "freq_hz": f, "gain_db": g, "contact_lost": False, "valve_saturated_fraction": 0.0}
             for f, g in ((0.5, 0.1), (1.0, 0.8), (2.0, -1.0), (4.0, -6.0), (8.0, 2.0))]
    s = CL.summarize(cases)[0]
    assert s["bandwidth_hz"] == pytest.approx(2.0 * 2 ** ((3 - 1) / 5))
    assert s["peak_gain_db"] == 2.0 and s["peak_gain_below_bandwidth_db"] == 0.8
    assert s["low_freq_gain_db"] == 0.1 and s["contact_lost"] is False


def test_sine_test_plan():
    t = CL.SineTest()
    assert t.plan(10.0) == (1.0, 3)                    # 2 periods are 0.2 s: the 1 s minimum
    assert t.plan(1.0) == (2.0, 3)
    assert t.plan(0.2) == (2.5, 3)                     # capped: the loop has settled long before 2 periods
    assert t.duration(1.0) == pytest.approx(5.0)
    assert CL.SineTest.quick().plan(10.0) == (0.3, 2)


def test_default_sine_test_is_converged_where_the_valve_saturates(rig):
    """+-5 kN on the loaded leg at 5.5 Hz, where the valve saturates ~7 % of each period and the response
    takes ~1 s to become periodic: the default settling and window read the first harmonic within
    0.15 dB / 2 deg of 2 s of settling and 24 analysed periods (measured +1.41 / +1.33 dB; the former
    0.3 s minimum read +0.20 dB)."""
    got = CL.run_case(rig, 30e3, 5e3, 5.5, CL.SineTest())
    ref = CL.run_case(rig, 30e3, 5e3, 5.5, CL.SineTest(settle_min=2.0, periods=24))
    assert ref["valve_saturated_fraction"] > 0.02        # the case this is about
    assert got["gain_db"] == pytest.approx(ref["gain_db"], abs=0.15)
    assert got["phase_deg"] == pytest.approx(ref["phase_deg"], abs=2.0)


def test_low_frequency_gain_is_unity(rig):
    """The integrator holds the set: at 0.25 Hz the first harmonic of the load-cell force is the command's
    within 0.5 dB, at +-5 kN and +-20 kN about the 30 kN mean, with the wheel on the drum."""
    cases = CL.sine_tests(rig, amplitudes=(5e3, 20e3), freqs=[0.25], test=CL.SineTest(periods=2), workers=2,
                          progress=False)
    for c in cases:
        assert abs(c["gain_db"]) < 0.5, c
        assert abs(c["phase_deg"]) < 20, c
        assert not c["contact_lost"], c


@pytest.mark.slow
def test_closed_loop_bandwidths(rig, tmp_path):
    """R2 on the loaded leg (mean 30 kN; see [force_loop] and [compensation] in data/rigs/baseline.toml).

    Paper: 8.9 Hz at +-5 kN, below 1 Hz above 40 kN, peaks < 1 dB. Twin (default grid, 0.2-30 Hz):
    7.0 Hz at +-5 kN with peaks < 0.2 dB, 0.94 Hz at +-40 kN, 0.53 Hz at +-50 kN. Above ~6 Hz (the
    platform-on-leg mode) the +-5 kN response sits at -2..-4.5 dB up to 21 Hz, so its first -3 dB
    crossing is the number a small change moves: 7.0 Hz is a fail of R2's 8.9 +- 0.9 Hz, not widened."""
    freqs = CL.default_freqs(0.3, 12.0, 6)
    doc = CL.analyze_closed_loop(rig, tmp_path, amplitudes=(5e3, 50e3), freqs=freqs, workers=2, progress=False)
    print({a["amplitude_n"]: (a["bandwidth_hz"], a["peak_gain_db"]) for a in doc["amplitudes"]})
    assert json.loads((tmp_path / "closed_loop.json").read_text())["mean_n"] == CL.DEFAULT_MEAN
    lines = (tmp_path / "closed_loop.csv").read_text().splitlines()
    assert lines[0] == "amplitude_n,freq_hz,gain_db,phase_deg" and len(lines) == 1 + 2 * freqs.size
    assert (tmp_path / "closed_loop.png").stat().st_size > 10_000
    a5, a50 = doc["amplitudes"]
    assert abs(a5["low_freq_gain_db"]) < 0.5
    assert a5["bandwidth_hz"] == pytest.approx(7.0, abs=0.7)          # paper 8.9 +- 0.9 Hz: not reached
    assert a5["peak_gain_db"] < 1.0                                     # paper < 1 dB
    assert a50["contact_lost"]                                          # 30 kN - 50 kN lifts the wheel
    assert a50["bandwidth_hz"] < 1.0                                    # paper: below 1 Hz above 40 kN
    assert a50["bandwidth_hz"] < a5["bandwidth_hz"]                     # decreasing with amplitude
