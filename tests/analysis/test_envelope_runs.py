"""The time-domain envelope check (analysis/envelope_runs.py): the inside/outside rule of the capability
document, the frequency windows, and the verdict on synthetic braking records with a known gain."""

from __future__ import annotations

import math

import numpy as np
import pytest

from elisa_twin.analysis import envelope_runs as E

T = 1e-3


def _cap():
    """A capability document: X0_max 20 mm up to 1.5 Hz, 6 mm up to 3 Hz, 0 above."""
    f = np.round(np.arange(0.2, 8.01, 0.1), 3)
    x0_max = np.where(f <= 1.5, 0.020, np.where(f <= 3.0, 0.006, 0.0))
    x0 = np.array([0.002, 0.006, 0.010, 0.020])
    return {"frequency_hz": f.tolist(), "x0_max_m": x0_max.tolist(), "x0_m": x0.tolist(),
            "min_pitch_m": [20.0, 20.0, 40.0, 40.0], "speed_mps": 60.0}


def test_inside_means_below_x0_max_at_every_frequency_the_pitch_reaches():
    cap = _cap()
    assert E.inside_envelope(cap, 0.006, 20.0)          # up to 3 Hz: 6 mm everywhere
    assert not E.inside_envelope(cap, 0.006, 10.0)      # 6 Hz: above 3 Hz nothing passes
    assert E.inside_envelope(cap, 0.020, 40.0)          # 1.5 Hz
    assert not E.inside_envelope(cap, 0.020, 30.0)      # 2 Hz: 20 mm > 6 mm
    assert not E.inside_envelope(cap, 0.001, 7.0)       # 8.6 Hz: beyond the table (8 Hz), nothing known
    pts = E.default_points(cap)
    assert len(pts) == 5
    assert [E.inside_envelope(cap, *p) for p in pts] == [True, True, True, False, False]


def test_windows_cover_the_sweep_in_ratio_steps():
    w = E.windows(10.0, 60.0)
    assert w[0][0] == E.F_MIN and w[-1][1] == pytest.approx(6.0)
    for (a, b), (c, _) in zip(w, w[1:]):
        assert b == pytest.approx(a * E.WINDOW_RATIO) and c == pytest.approx(b)


def _braking(gain: float, lag_s: float = 0.0, pitch: float = 10.0):
    """Drum from 60 m/s to 0 in 20 s, a runway force of 5 kN at f = v / pitch on a 25 kN mean; the
    measured force is the command scaled by `gain` and delayed by `lag_s`."""
    t = np.arange(0.0, 24.0, T)
    v = np.clip(60.0 * (1 - (t - 2.0) / 20.0), 0.0, 60.0)
    phase = 2 * np.pi * np.cumsum(v / pitch) * T
    cmd = 25e3 + 5e3 * np.sin(phase)
    n = int(round(lag_s / T))
    meas = 25e3 + gain * 5e3 * np.sin(np.concatenate([np.zeros(n), phase[:phase.size - n]]))
    return {"time": t, "force_cmd": cmd, "load_cell_force": meas, "drum_tip_speed": v,
            "valve_cmd": np.full(t.size, 0.2), "phase": np.full(t.size, 4.0), "tire_force": np.full(t.size, 3e4)}


@pytest.mark.parametrize("gain, reproduced", [(1.0, True), (0.8, True), (0.6, False)])
def test_the_verdict_is_the_envelopes_minus_3_db(gain, reproduced):
    j = E.judge(_braking(gain), 0.006, 10.0, 60.0)
    tested = [w for w in j["windows"] if w["tested"]]
    assert len(tested) >= 8
    # each window sees the known gain within 0.2 dB (band-pass edges and the sweep inside a window)
    assert max(abs(w["gain_db"] - 20 * math.log10(gain)) for w in tested) < 0.2
    assert j["reproduced"] is reproduced
    assert j["valve_saturated_s"] == 0.0 and not j["contact_lost"]


def test_a_delay_shows_as_a_lag_growing_with_frequency():
    j = E.judge(_braking(1.0, lag_s=0.01), 0.006, 10.0, 60.0)
    tested = [w for w in j["windows"] if w["tested"]]
    for w in tested:                                     # 360 f tau within 2 deg
        f = math.sqrt(w["f_lo_hz"] * w["f_hi_hz"])
        assert w["phase_lag_deg"] == pytest.approx(360 * f * 0.01, abs=2.0)


def test_the_scenario_variant_replaces_the_runway(tmp_path):
    from elisa_twin.api import load_scenario
    path = tmp_path / "envelope-6mm-20m.toml"
    path.write_text(E.scenario_text(0.006, 20.0, "envelope-6mm-20m"))
    sc = load_scenario(path)
    (el,) = sc.aircraft_model.runway_elements
    el = el if isinstance(el, dict) else el.model_dump()
    assert el["kind"] == "sinusoid" and str(el["amplitude"]) in ("0.006 m", "0.006") and str(el["wavelength"]) in ("20.0 m", "20.0")
    assert sc.name == "envelope-6mm-20m" and sc.duration == 40.0


def test_a_window_with_the_valve_saturated_fails_when_the_envelope_counts_saturation():
    """Gain 1 everywhere, the valve at its stop 10 % of the time between 30 and 40 m/s (3-4 Hz on a 10 m
    pitch): reproduced by the -3 dB criterion alone; not with a 5 % saturation limit (the capability
    document's), and only the windows that saturate fail."""
    s = _braking(1.0)
    v = s["drum_tip_speed"]
    sat = (v >= 30.0) & (v <= 40.0) & (np.arange(v.size) % 10 == 0)
    s["valve_cmd"] = np.where(sat, 1.0, s["valve_cmd"])
    plain = E.judge(s, 0.006, 10.0, 60.0)
    strict = E.judge(s, 0.006, 10.0, 60.0, saturation_limit=0.05)
    assert plain["reproduced"] and not strict["reproduced"]
    failed = [w for w in strict["windows"] if w["tested"] and not w["passed"]]
    assert failed and all(w["valve_saturated_fraction"] > 0.05 and 2.9 <= w["f_lo_hz"] <= 4.0 for w in failed)
    assert strict["largest_window_saturation"] == pytest.approx(0.1, abs=0.02)


def test_the_quasi_steady_variant_brakes_gently_for_longer(tmp_path):
    """--deceleration quasi-steady: the same runway, the brake ramped to 250 N m (not 2500), a 200 s limit."""
    from elisa_twin.api import load_scenario
    path = tmp_path / "envelope-6mm-20m-quasi-steady.toml"
    path.write_text(E.scenario_text(0.006, 20.0, "envelope-6mm-20m-quasi-steady", "quasi-steady"))
    sc = load_scenario(path)
    (b,) = sc.brake_command
    b = b if isinstance(b, dict) else b.model_dump()
    assert str(b["value"]).replace(" ", "") in ("250N*m", "250.0") and sc.duration == 200.0
    with pytest.raises(ValueError, match="deceleration must be one of"):
        E.analyze_envelope_runs({"speed_mps": 60.0}, tmp_path / "x", points=[(0.006, 20.0)], deceleration="fast")


def test_a_run_with_no_window_of_irregularity_force_is_untested_not_failed():
    """A runway too gentle to give MIN_FORCE of command in any window tests nothing: reproduced and agrees
    are None (not a contradiction of the envelope)."""
    s = _braking(1.0)
    s["force_cmd"] = 25e3 + (s["force_cmd"] - 25e3) * 0.05         # 250 N of runway force
    s["load_cell_force"] = s["force_cmd"].copy()
    j = E.judge(s, 0.002, 10.0, 60.0)
    assert not any(w["tested"] for w in j["windows"]) and j["reproduced"] is None
    assert E.verdict(j["reproduced"]) == "untested"


def test_the_cli_runs_a_point_and_names_the_envelope_it_judged(tmp_path, capsys):
    """`analyze envelope-runs --points 6:10` on a pitch-demand capability document: one braking run from 60 m/s,
    its verdict printed with the document and its demand; the JSON says it was judged against that demand."""
    import json

    from elisa_twin.cli.main import main
    cap = _cap() | {"demand_kind": "pitch", "pitch_speeds_mps": [0.0, 60.0],
                    "x0_max_by_speed_m": [_cap()["x0_max_m"]] * 2}
    src = tmp_path / "capability.json"
    src.write_text(json.dumps(cap))
    assert main(["analyze", "envelope-runs", "--capability", str(src), "--points", "6:20", "--workers", "1",
                 "--out", str(tmp_path / "er")]) == 0
    out = capsys.readouterr().out
    assert f"the envelope: {src} (demand: pitch)" in out and "6.0 mm /  20.00 m: inside " in out
    doc = json.loads((tmp_path / "er" / "envelope_runs.json").read_text())
    assert doc["capability_demand"] == "pitch" and [p["inside_envelope"] for p in doc["points"]] == [True]
    assert doc["points"][0]["reproduced"] is not None and (tmp_path / "er" / "runs" / "envelope-6mm-20m" / "signals.parquet").exists()
