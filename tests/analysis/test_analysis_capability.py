"""Rig capability envelope (elisa_twin/analysis/capability.py, paper Fig. 12-13): the staircase
capability, the bisection on the demand, the shortest pitch, and the document from a closed-loop
result on the real aircraft model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from elisa_twin.analysis import capability as C


def test_capability_is_the_largest_amplitude_still_within_its_bandwidth():
    f = np.array([0.5, 1.0, 2.0, 3.0, 5.0])
    cap = C.capability_force([(5e3, 4.0), (20e3, 2.0), (50e3, 0.8), (10e3, None)], f, f_top=3.0)
    # 50 kN up to 0.8 Hz, 20 kN up to 2 Hz, 10 kN (never below -3 dB) up to the top tested 3 Hz, 5 kN to 4 Hz
    assert cap.tolist() == [50e3, 20e3, 20e3, 10e3, 0.0]


def test_max_irregularity_inverts_a_linear_demand():
    k = 2.0e6                                             # N per m of X0
    demand = lambda f, x0: k * x0 * (1 + f)               # noqa: E731
    for f, cap in ((0.5, 12e3), (2.0, 30e3)):
        assert C.max_irregularity(f, cap, demand) == pytest.approx(cap / (k * (1 + f)), abs=2e-5)
    assert C.max_irregularity(1.0, 0.0, demand) == 0.0
    assert C.max_irregularity(1.0, 1e12, demand, x0_hi=0.1) == 0.1


def test_min_pitch_is_speed_over_the_first_failing_frequency():
    f = np.linspace(0.5, 6.0, 12)
    x0_max = 0.03 - 0.004 * f                             # falls linearly: 6 mm reached at 6 Hz
    assert C.min_pitch(f, x0_max, 0.010, 60.0) == pytest.approx(60.0 / 5.0, rel=1e-9)
    assert C.min_pitch(f, x0_max, 0.001, 60.0) == pytest.approx(60.0 / 6.0)      # never fails on the grid
    assert math.isinf(C.min_pitch(f, x0_max, 0.05, 60.0))                          # fails at once


def test_capability_document_on_the_aircraft_model(tmp_path):
    """With a synthetic closed-loop result, X0_max(f) is where the demand meets the capability."""
    cl = {"mean_n": 30e3, "amplitudes": [{"amplitude_n": 10e3, "bandwidth_hz": 4.0},
                                         {"amplitude_n": 30e3, "bandwidth_hz": 2.5}],
          "cases": [{"freq_hz": 0.2}, {"freq_hz": 30.0}]}
    freqs = np.array([2.25, 3.0, 5.0])
    doc = C.analyze_capability(cl, tmp_path, freqs=freqs, x0_grid=[0.002, 0.006])
    assert {p.name for p in tmp_path.iterdir()} == {"capability.json", "capability.csv", "capability.png"}
    assert doc["force_capability_n"] == [30e3, 10e3, 0.0]
    from elisa_twin.command.gear_response import NO_LIFT_SPEED, linearise, required_force
    from elisa_twin.command.generator import ForceCommandGenerator
    from elisa_twin.command.aircraft import load_aircraft
    from elisa_twin.model.params import load_rig
    lm = linearise(speed=NO_LIFT_SPEED, generator=ForceCommandGenerator(load_aircraft(), load_rig("baseline")))
    for f, cap, x0 in zip(freqs[:2], doc["force_capability_n"][:2], doc["x0_max_m"][:2]):
        assert 0 < x0 < 0.1
        assert required_force([f], x0, model=lm, nose="worst")[0] == pytest.approx(cap, rel=2e-3)
    assert doc["x0_max_m"][2] == 0.0 and doc["x0_max_up_to_6hz_m"] == 0.0


def test_a_heavier_aircraft_demands_more_and_the_cli_takes_its_mass_factor(tmp_path):
    """`analyze capability --mass-factor 1.3` (R7): the demand of the heavier aircraft against the same
    closed-loop capability; X0_max falls (or stays) at every frequency, the document names the mass."""
    import json

    from elisa_twin.cli.main import main
    cl = {"mean_n": 30e3, "cases": [{"freq_hz": 10.0}],
          "amplitudes": [{"amplitude_n": 5e3, "bandwidth_hz": 3.0}, {"amplitude_n": 20e3, "bandwidth_hz": 1.5}]}
    src = tmp_path / "closed_loop.json"
    src.write_text(json.dumps(cl))
    assert main(["analyze", "capability", "--closed-loop", str(src), "--mass-factor", "1.3",
                 "--out", str(tmp_path / "heavy")]) == 0
    heavy = json.loads((tmp_path / "heavy" / "capability.json").read_text())
    base = C.capability(cl)
    assert heavy["aircraft_mass_kg"] == pytest.approx(1.3 * base["aircraft_mass_kg"])
    assert all(h <= b + 1e-5 for h, b in zip(heavy["x0_max_m"], base["x0_max_m"]))
    assert any(h < b - 1e-4 for h, b in zip(heavy["x0_max_m"], base["x0_max_m"]))
    assert main(["analyze", "capability", "--closed-loop", str(src), "--mass-factor", "-1"]) == 2


def _saturating_doc():
    """±10 kN passes -3 dB up to 4 Hz but saturates the valve 10 % of the time from 2 Hz; ±5 kN never."""
    freqs = [0.5, 1.0, 2.0, 4.0, 8.0]
    sat10 = [0.0, 0.01, 0.10, 0.30, 0.20]
    cases = ([{"amplitude_n": 10e3, "freq_hz": f, "valve_saturated_fraction": s} for f, s in zip(freqs, sat10)]
             + [{"amplitude_n": 5e3, "freq_hz": f, "valve_saturated_fraction": 0.0} for f in freqs])
    return {"mean_n": 30e3, "cases": cases,
            "amplitudes": [{"amplitude_n": 10e3, "bandwidth_hz": 4.0}, {"amplitude_n": 5e3, "bandwidth_hz": 6.0}]}


def test_a_saturated_test_cuts_the_bandwidth_at_the_last_tested_frequency_below_it():
    cl = _saturating_doc()
    assert C.usable_bandwidth(cl, 10e3, 4.0, None) == (4.0, None)          # the paper's -3 dB alone
    assert C.usable_bandwidth(cl, 10e3, 4.0, 0.05) == (1.0, 2.0)           # 10 % at 2 Hz > 5 %: credited to 1 Hz
    assert C.usable_bandwidth(cl, 10e3, 4.0, 0.15) == (2.0, 4.0)           # 10 % tolerated, 30 % at 4 Hz is not
    assert C.usable_bandwidth(cl, 10e3, None, 0.005) == (0.5, 1.0)         # 1 % at 1 Hz: only 0.5 Hz
    assert C.usable_bandwidth(cl, 5e3, 6.0, 0.05) == (6.0, None)
    first_saturated = {**cl, "cases": [dict(c, valve_saturated_fraction=0.5) for c in cl["cases"]]}
    assert C.usable_bandwidth(first_saturated, 10e3, 4.0, 0.05) == (0.0, 0.5)


def test_a_limit_cycle_cuts_the_bandwidth_always():
    """A test that is not a sine response (distortion > DISTORTION_LIMIT) is not credited, saturation limit or
    not: the amplitude's bandwidth stops at the last tested frequency below it."""
    from elisa_twin.analysis.closed_loop import DISTORTION_LIMIT
    cl = _saturating_doc()
    for c in cl["cases"]:
        c["distortion"] = DISTORTION_LIMIT + 0.05 if (c["amplitude_n"], c["freq_hz"]) == (5e3, 2.0) else 0.01
    assert C.usable_bandwidth(cl, 5e3, 6.0, None) == (1.0, 2.0)
    assert C.usable_bandwidth(cl, 5e3, 6.0, 0.05) == (1.0, 2.0)
    assert C.usable_bandwidth(cl, 10e3, 4.0, None) == (4.0, None)          # its sine responses: unchanged


def test_the_saturation_limit_shrinks_the_capability(tmp_path):
    """F_cap at 1.5 Hz: 10 kN by -3 dB alone, 5 kN when the ±10 kN test saturated above 1 Hz does not pass;
    the document says which criterion made it."""
    cl = _saturating_doc()
    f = np.array([0.8, 1.5, 5.0])
    plain = C.capability(cl, freqs=f, x0_grid=[0.006])
    strict = C.capability(cl, freqs=f, x0_grid=[0.006], saturation_limit=0.05)
    assert plain["force_capability_n"] == [10e3, 10e3, 5e3] and plain["saturation_limit"] is None
    assert strict["force_capability_n"] == [10e3, 5e3, 5e3] and strict["saturation_limit"] == 0.05
    assert [t["usable_bandwidth_hz"] for t in strict["tested"]] == [1.0, 6.0]
    assert all(a <= b for a, b in zip(strict["x0_max_m"], plain["x0_max_m"]))


def _pitch_doc():
    """X0_max 10 mm with the aircraft at rest, 1 mm at 60 m/s, at every frequency (a synthetic table)."""
    return {"frequency_hz": [1.0, 2.0, 3.0], "speed_mps": 60.0, "pitch_speeds_mps": [0.0, 60.0],
            "x0_max_by_speed_m": [[0.010, 0.010, 0.010], [0.001, 0.001, 0.001]], "x0_max_m": [0.001] * 3}


def test_a_pitch_document_judges_each_frequency_at_the_speed_the_runway_meets_it():
    """L0 = 30 m: 1 Hz at 30 m/s (X0_max 5.5 mm), 2 Hz at 60 m/s (1 mm); L0 = 60 m: 1 Hz at 60 m/s only;
    a pitch whose top frequency (v_max / L0) is above the table is not reproduced."""
    doc = _pitch_doc()
    assert C.reproduces(doc, 0.001, 30.0) and not C.reproduces(doc, 0.0011, 30.0)
    assert C.reproduces(doc, 0.001, 60.0) and not C.reproduces(doc, 0.0011, 60.0)
    doc["x0_max_by_speed_m"][1] = [0.001, 0.008, 0.008]             # only 1 Hz at 60 m/s limits it
    assert C.reproduces(doc, 0.0069, 20.0)                          # 1 Hz at 20 m/s: 7 mm; 2 Hz at 40: 8.7 mm
    assert not C.reproduces(doc, 0.0071, 20.0)
    assert C.reproduces(doc, 0.0055, 30.0) and not C.reproduces(doc, 0.0056, 30.0)  # 1 Hz at 30 m/s: 5.5 mm
    assert not C.reproduces(doc, 0.0, 19.9)                         # 3.02 Hz: beyond the table


def test_the_shortest_pitch_of_a_pitch_document_is_where_longer_pitches_all_pass():
    """The lift eases the demand with speed: X0_max(1 Hz, v) = 1 mm + 9 mm v / 60 m/s (8 mm at 2-3 Hz). A runway
    of pitch L0 meets 1 Hz at v = L0 * 1 Hz, so L_min(X0) = 60 m (X0 - 1 mm) / 9 mm where that is above 20 m
    (top frequency 3 Hz, the shortest tabulated pitch)."""
    doc = _pitch_doc()
    doc["x0_max_by_speed_m"] = [[0.001, 0.008, 0.008], [0.010, 0.008, 0.008]]
    for x0 in (0.005, 0.007):
        assert C.shortest_pitch(doc, x0) == pytest.approx(60.0 * (x0 - 0.001) / 0.009, abs=0.02)
    assert C.shortest_pitch(doc, 0.002) == pytest.approx(20.0)       # every tabulated pitch passes
    assert math.isinf(C.shortest_pitch(doc, 0.011))                  # not even the longest
    assert C.largest_reproduced(doc, 30.0) == pytest.approx(0.0055, abs=2e-5)


def test_the_pitch_demand_is_the_aircraft_at_the_runways_speed_and_below_the_envelope():
    """Each cell of the pitch table is where the demand of the aircraft at that speed (lift, NLG delayed)
    meets F_cap; the envelope (no lift, worst NLG phase) is an upper bound of every speed's demand, so its
    X0_max is nowhere larger."""
    from elisa_twin.command.gear_response import linearise, required_force
    from elisa_twin.command.generator import ForceCommandGenerator
    from elisa_twin.command.aircraft import load_aircraft
    from elisa_twin.model.params import load_rig
    cl = {"mean_n": 30e3, "cases": [{"freq_hz": 0.2}, {"freq_hz": 30.0}],
          "amplitudes": [{"amplitude_n": 10e3, "bandwidth_hz": 4.0}, {"amplitude_n": 30e3, "bandwidth_hz": 2.5}]}
    freqs = [1.6, 2.25]
    pitch = C.capability(cl, freqs=freqs, speed=20.0, demand="pitch", x0_grid=[0.006])
    env = C.capability(cl, freqs=freqs, speed=20.0, x0_grid=[0.006])
    assert pitch["pitch_speeds_mps"] == [0.0, 5.0, 10.0, 15.0, 20.0] and pitch["demand_kind"] == "pitch"
    table = np.array(pitch["x0_max_by_speed_m"])
    assert np.all(table >= np.array(env["x0_max_m"]) - 1e-5)
    gen = ForceCommandGenerator(load_aircraft(), load_rig("baseline"))
    lm = linearise(speed=15.0, generator=gen)
    for j, f in enumerate(freqs):
        x0 = table[3, j]
        assert 0 < x0 < 0.1
        assert required_force([f], x0, model=lm, nose="delayed")[0] == pytest.approx(30e3, rel=2e-3)
    assert pitch["min_pitch_m"][0] == pytest.approx(C.shortest_pitch(pitch, 0.006))


def test_the_cli_writes_a_pitch_document(tmp_path, capsys):
    """`analyze capability --demand pitch`: the table over speeds (0 and 5 m/s here), the shortest pitches from it."""
    import json

    from elisa_twin.cli.main import main
    src = tmp_path / "closed_loop.json"
    src.write_text(json.dumps({"mean_n": 30e3, "cases": [{"freq_hz": 10.0}],
                               "amplitudes": [{"amplitude_n": 20e3, "bandwidth_hz": 3.0}]}))
    assert main(["analyze", "capability", "--closed-loop", str(src), "--demand", "pitch", "--speed", "5",
                 "--out", str(tmp_path / "p")]) == 0
    doc = json.loads((tmp_path / "p" / "capability.json").read_text())
    assert doc["demand_kind"] == "pitch" and doc["pitch_speeds_mps"] == [0.0, 5.0]
    assert len(doc["x0_max_by_speed_m"]) == 2 and len(doc["x0_max_by_speed_m"][0]) == len(doc["frequency_hz"])
    assert doc["min_pitch_m"][5] == pytest.approx(C.shortest_pitch(doc, doc["x0_m"][5]))
    assert "pitch demand: 5 m/s done (2/2)" in capsys.readouterr().err
