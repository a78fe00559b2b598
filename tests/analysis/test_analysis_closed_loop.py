"""Closed-loop sine tests of the nonlinear twin (paper Fig. 11, R2 of docs/design.md §7)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from elisa_twin.analysis import closed_loop as CL
from elisa_twin.model.params import load_rig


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


def _cases(fg, amp=5e3):
    return [{"amplitude_n": amp, "freq_hz": f, "gain_db": g} for f, g in fg]


def test_refinement_freqs_bracket_the_peak_and_the_first_crossing():
    """Midpoints (geometric) beside each interior local maximum above -2 dB and inside the first -3 dB
    bracket; none for a maximum at an end of the range, a local maximum under -2 dB, or where the points
    are closer than min_ratio."""
    got = CL.refinement_freqs(_cases([(1.0, 0.0), (2.0, 1.5), (4.0, -1.0), (8.0, -6.0), (16.0, -2.0)]))
    assert got == pytest.approx([2 ** 0.5, 8 ** 0.5, 32 ** 0.5])
    got = CL.refinement_freqs(_cases([(1.0, 0.0), (2.0, -1.0), (4.0, -0.5), (8.0, -2.5), (16.0, -2.1), (32, -9.0)]))
    assert got == pytest.approx([8 ** 0.5, 32 ** 0.5, 16 * 2 ** 0.5])      # -0.5 dB at 4 Hz kept, -2.1 at 16 not
    assert CL.refinement_freqs(_cases([(1.0, 0.5), (2.0, 0.0), (4.0, -1.0)])) == []          # max at the start
    assert CL.refinement_freqs(_cases([(1.0, 0.0), (1.01, 2.0), (1.02, -4.0)])) == []        # ratio < 1.03


def test_sine_tests_refinement_finds_a_peak_between_grid_points(monkeypatch):
    """With a synthetic response (a Gaussian peak at 4.6 Hz in log-frequency on a roll-off through -3 dB at
    8.5 Hz; its maximum, 1.75 dB, from a dense grid) the grid 1, 1.4, ... reads the peak 1.3 dB low and the
    crossing at 8.1 Hz; three refinement rounds read them within 0.15 dB and 2 %; the refined cases carry
    their round."""
    def gain(f):
        return 2.0 * math.exp(-(math.log(f / 4.6) / 0.15) ** 2) - 3.0 * (f / 8.5) ** 4
    true_peak = max(gain(f) for f in np.geomspace(4.0, 7.0, 20001))
    monkeypatch.setattr(CL, "_case_worker", lambda job: {
        "amplitude_n": job[2], "freq_hz": job[3], "gain_db": gain(job[3]), "phase_deg": 0.0,
        "contact_lost": False, "valve_saturated_fraction": 0.0})
    grid = CL.default_freqs(1.0, 20.0, 7)
    coarse = CL.summarize(CL.sine_tests(None, amplitudes=(5e3,), freqs=grid, workers=1, progress=False))[0]
    cases = CL.sine_tests(None, amplitudes=(5e3,), freqs=grid, workers=1, progress=False, refine=3)
    fine = CL.summarize(cases)[0]
    assert true_peak - coarse["peak_gain_db"] > 1.0             # what the grid alone reads
    assert fine["peak_gain_db"] == pytest.approx(true_peak, abs=0.15)
    assert fine["bandwidth_hz"] == pytest.approx(8.5, rel=0.02)
    assert {c.get("refined") for c in cases} == {None, 1, 2, 3}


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

    Paper: 8.9 Hz at +-5 kN, below 1 Hz above 40 kN, peaks < 1 dB. Twin (default grid 0.2-30 Hz and three
    refinement rounds, `analyze closed-loop`): 6.45 Hz at +-5 kN with a +1.61 dB peak at 5.42 Hz (the valve
    saturating near the platform-on-leg anti-resonance; the grid alone read +0.72 dB at 5.65 Hz), 0.53 Hz
    at +-50 kN. Here on a coarser grid (0.3-12 Hz, 6 per decade) with the same three rounds: both R2 fails
    (bandwidth, peak) are asserted as measured, not widened."""
    freqs = CL.default_freqs(0.3, 12.0, 6)
    doc = CL.analyze_closed_loop(rig, tmp_path, amplitudes=(5e3, 50e3), freqs=freqs, workers=2, progress=False,
                                 refine=CL.REFINE_ROUNDS)
    print({a["amplitude_n"]: (a["bandwidth_hz"], a["peak_gain_db"], a["peak_freq_hz"]) for a in doc["amplitudes"]})
    saved = json.loads((tmp_path / "closed_loop.json").read_text())
    assert saved["mean_n"] == CL.DEFAULT_MEAN and saved["refine_rounds"] == CL.REFINE_ROUNDS
    lines = (tmp_path / "closed_loop.csv").read_text().splitlines()
    assert lines[0] == "amplitude_n,freq_hz,gain_db,phase_deg" and len(lines) == 1 + len(doc["cases"])
    assert len(doc["cases"]) > 2 * freqs.size                           # refined cases added
    assert (tmp_path / "closed_loop.png").stat().st_size > 10_000
    a5, a50 = doc["amplitudes"]
    assert abs(a5["low_freq_gain_db"]) < 0.5
    assert a5["bandwidth_hz"] == pytest.approx(6.45, abs=0.5)          # paper 8.9 +- 0.9 Hz: not reached
    assert a5["peak_gain_db"] == pytest.approx(1.6, abs=0.5)           # paper < 1 dB: not reached
    assert 5.0 < a5["peak_freq_hz"] < 6.0
    assert a50["contact_lost"]                                          # 30 kN - 50 kN lifts the wheel
    assert a50["bandwidth_hz"] < 1.0                                    # paper: below 1 Hz above 40 kN
    assert a50["bandwidth_hz"] < a5["bandwidth_hz"]                     # decreasing with amplitude
