"""The calibration's plumbing on an analytic stand-in for the twin (fast: no simulation), its spec checks,
and the CLI's errors. The twin itself is calibrated in tests/api/test_examples.py (a synthetic FRF)."""

from __future__ import annotations

import json

import numpy as np
import pyarrow.parquet as pq
import pytest

import elisa_twin.calibration.evaluator as evaluator_module
from elisa_twin.calibration import calibrate, load_spec
from elisa_twin.calibration.spec import Parameter
from elisa_twin.cli.main import main
from elisa_twin.errors import UserError

# the stand-in: residuals of two "targets" whose optimum is mass 380 kg, guide damping 800 N s/m
TRUE = {"platform.mass": 380.0, "platform.guide_damping": 800.0}


def fake_evaluate(targets, rig_ref, frf, sets):
    fake_evaluate.calls += 1
    m, c = sets["platform.mass"], sets["platform.guide_damping"]
    r_a = [(m - TRUE["platform.mass"]) / 10.0, (c - TRUE["platform.guide_damping"]) / 100.0]
    r_b = [(m + 0.02 * c - 396.0) / 5.0]                       # a second target, consistent with the first
    res = dict(zip([t.name for t in targets], (r_a, r_b)))
    return {"residuals": res, "details": {t.name: {"caveats": []} for t in targets}, "error": None, "wall_s": 0.0}


fake_evaluate.calls = 0

SPEC = """rig = "baseline"
[free."platform.mass"]
bounds = ["250 kg", "450 kg"]
start = "300 kg"
[free."platform.guide_damping"]
bounds = ["100 N*s/m", "3000 N*s/m"]
scale = "{scale}"
[[targets]]
name = "a"
kind = "summary"
scenario = "landing-dry-55"
figure = "stopping_distance_m"
value = 346.0
tolerance = 1.0
[[targets]]
name = "b"
kind = "summary"
scenario = "landing-dry-55"
figure = "stopping_time_s"
value = 12.4
tolerance = 0.1
[method]
name = "{method}"
max_evaluations = {budget}
seed = 3
population = 12
{extra}
"""


@pytest.fixture
def fake(monkeypatch):
    monkeypatch.setattr(evaluator_module, "evaluate", fake_evaluate)
    fake_evaluate.calls = 0
    return fake_evaluate


def write_spec(tmp_path, method="least_squares", budget=60, scale="linear", extra="", name="spec.toml"):
    path = tmp_path / name
    path.write_text(SPEC.format(method=method, budget=budget, scale=scale, extra=extra))
    return path


@pytest.mark.parametrize("scale", ["linear", "log"])
def test_unit_box_round_trip(scale):
    p = Parameter("k", 100.0, 3000.0, 800.0, scale, "N*s/m", "")
    for x in (100.0, 800.0, 2999.0):
        assert p.from_unit(p.to_unit(x)) == pytest.approx(x, rel=1e-12)
    assert p.from_unit(-0.5) == 100.0 and p.from_unit(1.5) == 3000.0     # clipped to the bounds


@pytest.mark.parametrize("scale", ["linear", "log"])
def test_least_squares_finds_the_optimum(tmp_path, fake, scale):
    info = calibrate(write_spec(tmp_path, scale=scale), tmp_path / "out", workers=1, progress=False)
    for key, true in TRUE.items():
        assert info["best"][key] == pytest.approx(true, rel=1e-4)
    assert info["search"]["converged"]
    assert info["best_cost"] < 1e-6 < info["start_cost"]
    table = pq.read_table(tmp_path / "out" / "evaluations.parquet")
    assert table.num_rows == info["evaluations"] and "rms:a" in table.column_names
    text = (tmp_path / "out" / "calibrated.toml").read_text()
    assert 'mass = "380 kg"' in text and "calibrated on a, b" in text
    assert main(["check", str(tmp_path / "out" / "calibrated.toml")]) == 0        # a valid rig variant


def test_differential_evolution_gets_close_in_its_budget(tmp_path, fake):
    info = calibrate(write_spec(tmp_path, method="differential_evolution", budget=400), tmp_path / "out",
                     workers=1, progress=False)
    assert info["evaluations"] <= 400
    assert info["best"]["platform.mass"] == pytest.approx(380.0, abs=5.0)
    assert info["best"]["platform.guide_damping"] == pytest.approx(800.0, abs=60.0)


def test_nsga2_gives_a_pareto_set(tmp_path, fake):
    info = calibrate(write_spec(tmp_path, method="nsga2", budget=240), tmp_path / "out", workers=1, progress=False)
    assert info["pareto"] and len(info["pareto"]) >= 1
    best_a = min(p["target_rms"][0] for p in info["pareto"])
    assert best_a < 1.0                                        # within one tolerance of target a
    assert (tmp_path / "out" / "pareto.png").is_file()


def test_morris_screening_ranks_the_keys(tmp_path, fake):
    info = calibrate(write_spec(tmp_path, method="morris", budget=60, extra="[screening]\ntrajectories = 8"),
                     tmp_path / "out", workers=1, progress=False)
    eff = info["screening"]["effects"]["b"]
    # target b: mass over its 200 kg range moves r_b by 40, damping's 2900 N s/m by 11.6
    assert eff["platform.mass"]["mu_star"] > 2 * eff["platform.guide_damping"]["mu_star"]
    assert (tmp_path / "out" / "screening.png").is_file()


def test_a_stopped_calibration_resumes_where_it_stopped(tmp_path, fake):
    """Stopped after 5 evaluations (its budget), rerun with the full budget into the same folder: the 5 come
    from the log, and the result is that of an uninterrupted run."""
    calibrate(write_spec(tmp_path, budget=5), tmp_path / "out", workers=1, progress=False)
    first = fake.calls
    resumed = calibrate(write_spec(tmp_path, budget=60), tmp_path / "out", workers=1, progress=False)
    fresh_calls = fake.calls
    straight = calibrate(write_spec(tmp_path, budget=60), tmp_path / "straight", workers=1, progress=False)
    assert fresh_calls - first == (fake.calls - fresh_calls) - first    # the resumed run skipped the first ones
    assert resumed["best"] == straight["best"]
    lines = (tmp_path / "out" / "evaluations.jsonl").read_text().splitlines()
    assert len(lines) == len({tuple(json.loads(x)["z"]) for x in lines})   # each point evaluated once


def test_a_failed_point_is_infeasible_not_fatal(tmp_path, monkeypatch):
    def flaky(targets, rig_ref, frf, sets):
        if sets["platform.mass"] > 400.0:
            return {"residuals": {t.name: [1e3] for t in targets}, "details": {}, "error": "diverged", "wall_s": 0.0}
        return fake_evaluate(targets, rig_ref, frf, sets)
    monkeypatch.setattr(evaluator_module, "evaluate", flaky)
    info = calibrate(write_spec(tmp_path, method="differential_evolution", budget=120), tmp_path / "out",
                     workers=1, progress=False)
    assert info["failed_evaluations"] > 0
    assert info["best"]["platform.mass"] <= 400.0


@pytest.mark.parametrize("edit, key, reason", [
    (('"450 kg"', '"450 m"'), "free.platform.mass.bounds", "expected kg"),
    (('platform.mass"]', 'platform.masss"]'), "free.platform.masss", "not a rig key"),
    (('start = "300 kg"', 'start = "500 kg"'), "free.platform.mass.start", "outside the bounds"),
    (('["250 kg", "450 kg"]', '["450 kg", "250 kg"]'), "free.platform.mass.bounds", "increasing"),
    (('["250 kg", "450 kg"]', '["-5 kg", "450 kg"]'), "free.platform.mass.bounds", "refused by the rig schema"),
    (('name = "b"', 'name = "a"'), "targets", "unique"),
    (('tolerance = 0.1', 'tolerance = 0'), "targets.1.summary.tolerance", "greater than 0"),
])
def test_a_bad_spec_names_the_file_and_the_key(tmp_path, edit, key, reason):
    path = write_spec(tmp_path)
    path.write_text(path.read_text().replace(*edit, 1))
    with pytest.raises(UserError) as err:
        load_spec(path)
    assert err.value.key == key and reason in err.value.reason and str(path) in err.value.one_line()


def test_a_bad_frf_file_is_one_line(tmp_path, capsys):
    (tmp_path / "m.csv").write_text("freq_hz,gain_db,phase_deg,amplitude_n\n1,0,0,5000\n")
    spec = write_spec(tmp_path).read_text().replace(
        'kind = "summary"\nscenario = "landing-dry-55"\nfigure = "stopping_distance_m"\nvalue = 346.0\ntolerance = 1.0',
        'kind = "frf"\nfile = "m.csv"\ngain_tolerance_db = 0.1\nphase_tolerance_deg = 1.0', 1)
    (tmp_path / "f.toml").write_text(spec)
    assert main(["calibrate", str(tmp_path / "f.toml"), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "m.csv" in err and "mean_n" in err
    assert not (tmp_path / "out").exists()                     # nothing half-written


def test_frf_target_runs_the_twin(tmp_path):
    """One real evaluation: an FRF point measured by the twin itself has residual ~0 at the same rig."""
    from elisa_twin.analysis.closed_loop import run_case
    from elisa_twin.calibration.targets import evaluate
    from elisa_twin.model.params import load_rig
    c = run_case(load_rig("paper-eq1"), 30e3, 5e3, 3.0)
    (tmp_path / "m.csv").write_text(f"freq_hz,gain_db,phase_deg,amplitude_n,mean_n\n3.0,{c['gain_db']},"
                                    f"{c['phase_deg']},5000,30000\n")
    spec_text = SPEC.format(method="least_squares", budget=5, scale="linear", extra="").replace(
        'rig = "baseline"', 'rig = "paper-eq1"').replace(
        'kind = "summary"\nscenario = "landing-dry-55"\nfigure = "stopping_distance_m"\nvalue = 346.0\ntolerance = 1.0',
        'kind = "frf"\nfile = "m.csv"\ngain_tolerance_db = 0.1\nphase_tolerance_deg = 1.0', 1)
    (tmp_path / "s.toml").write_text(spec_text)
    spec = load_spec(tmp_path / "s.toml")
    res = evaluate(spec.targets[:1], spec.rig_ref, spec.data, {})
    assert res["error"] is None
    assert np.max(np.abs(res["residuals"]["a"])) < 1e-9
    assert res["details"]["a"]["points"][0]["contact_lost"] is False


def test_tied_keys_take_the_same_value(tmp_path, fake):
    spec_text = write_spec(tmp_path).read_text().replace(
        'bounds = ["100 N*s/m", "3000 N*s/m"]',
        'bounds = ["100 N*s/m", "3000 N*s/m"]\nalso = { "hla.rod_attachment_damping" = 2.0 }')
    (tmp_path / "t.toml").write_text(spec_text)
    spec = load_spec(tmp_path / "t.toml")
    assert spec.sets([300.0, 700.0]) == {"platform.mass": 300.0, "platform.guide_damping": 700.0,
                                         "hla.rod_attachment_damping": 1400.0}
    info = calibrate(tmp_path / "t.toml", tmp_path / "out", workers=1, progress=False)
    assert "rod_attachment_damping = \"1600 N*s/m\"" in (tmp_path / "out" / "calibrated.toml").read_text()
    assert info["best"]["platform.guide_damping"] == pytest.approx(800.0, rel=1e-4)
    (tmp_path / "u.toml").write_text(spec_text.replace('also = { "hla.rod_attachment_damping" = 2.0 }',
                                                       'also = { "hla.rod_mass" = 1.0 }'))
    with pytest.raises(UserError, match="must be a rig key in N\\*s/m"):
        load_spec(tmp_path / "u.toml")


def test_bandwidth_target_on_the_paper_rig(tmp_path):
    """Two sine tests on the locked fixture bracket the paper rig's +-5 kN crossing (8.6 Hz measured with the
    full grid): the interpolated bandwidth lies between them; as an upper limit above it, the residual is 0."""
    from elisa_twin.calibration.spec import BandwidthTarget
    from elisa_twin.calibration.targets import bandwidth_residuals
    t = BandwidthTarget(name="bw", kind="bandwidth", fixture="locked", amplitude=5e3, freqs=[6.0, 12.0],
                        bandwidth_hz=9.0, tolerance_hz=0.5, peak_max_db=1.0)
    res, d = bandwidth_residuals(t, "e-lisa-paper", {})
    assert 6.0 < d["bandwidth_hz"] < 12.0 and len(res) == 3 and res[1] == 0.0 and res[2] == 0.0   # a sine response
    assert res[0] == pytest.approx((d["bandwidth_hz"] - 9.0) / 0.5)
    below = t.model_copy(update={"side": "below", "bandwidth_hz": 12.0})
    assert bandwidth_residuals(below, "e-lisa-paper", {})[0][0] == 0.0


def test_a_limit_cycle_is_a_residual_and_a_caveat():
    """The baseline's gains on the spring fixture (a 50 kg plate) limit-cycle at +-5 kN, 2 Hz (the load cell
    swings +-11 kN, distortion 1.29) while the first harmonic reads -0.03 dB: the bandwidth target counts
    the distortion beyond DISTORTION_LIMIT as a residual and names the caveat."""
    from elisa_twin.calibration.spec import BandwidthTarget
    from elisa_twin.calibration.targets import bandwidth_residuals
    t = BandwidthTarget(name="bw", kind="bandwidth", fixture="spring", amplitude=5e3, freqs=[1.0, 2.0],
                        bandwidth_hz=9.0, tolerance_hz=0.5)
    res, d = bandwidth_residuals(t, "baseline", {})
    assert d["distortion_max"] > 1.0 and res[-1] == pytest.approx((d["distortion_max"] - 0.5) / 0.1)
    assert "no sine response (limit cycle)" in d["caveats"]


def test_the_shipped_paper_calibration_spec_loads():
    from elisa_twin.model.paths import DATA_DIR
    spec = load_spec(DATA_DIR / "calibrations" / "e-lisa-paper.toml")
    assert spec.rig.name == "e-lisa-paper" and len(spec.parameters) == 5
    assert [t.kind for t in spec.targets] == ["margins", "bandwidth", "bandwidth", "summary"]


def test_a_folder_of_another_spec_is_refused(tmp_path, fake):
    calibrate(write_spec(tmp_path, budget=5), tmp_path / "out", workers=1, progress=False)
    other = write_spec(tmp_path, name="other.toml")
    other.write_text(other.read_text().replace('value = 346.0', 'value = 340.0'))
    with pytest.raises(UserError, match="another spec"):
        calibrate(other, tmp_path / "out", workers=1, progress=False)


def test_tracking_target_reads_r6_from_a_run():
    """The 2 Hz sine case (drum at rest: window 0-1 m/s, 2 s) stands in for R6's irregular run (a minute of
    simulation): the target's gain and lag residuals are analysis/tracking's figures on the same run."""
    from elisa_twin.analysis.tracking import force_tracking_gain
    from elisa_twin.calibration.spec import TrackingTarget
    from elisa_twin.calibration.targets import Runs, tracking_residuals
    from elisa_twin.io.run import resolve_inputs, simulate
    t = TrackingTarget(name="r6", kind="tracking", scenario="sine-5kN-2Hz", speeds=(0.0, 1.0), duration=2.0,
                       gain_db=0.0, gain_tolerance_db=1.0, lag_max_deg=0.0, lag_tolerance_deg=5.0)
    runs = Runs("baseline", {})
    res, d = tracking_residuals(t, runs)
    assert tracking_residuals(t.model_copy(update={"name": "again"}), runs)[0] == res and len(runs.done) == 1   # one run
    _, result, _ = simulate(resolve_inputs("sine-5kN-2Hz"), duration=2.0, progress=False)
    g = force_tracking_gain(result.signals, 0.0, 1.0)
    assert d["gain_db"] == pytest.approx(g.gain_db, abs=1e-12) and res[0] == pytest.approx(g.gain_db)
    assert res[1] == pytest.approx(max(g.phase_lag_deg, 0.0) / 5.0)


def test_resonance_target_is_r3s_figure():
    """R3's target: the gear-response analysis' first resonance, residual in tolerances. The +15 % aircraft's is
    higher (measured 2.259 -> 2.298 Hz): the heavier load compresses the gas spring, whose stiffness
    n p A^2 / V grows faster than the mass."""
    from elisa_twin.calibration.spec import ResonanceTarget
    from elisa_twin.calibration.targets import resonance_residuals
    from elisa_twin.command.gear_response import first_resonance
    from elisa_twin.model.params import load_rig
    t = ResonanceTarget(name="r3", kind="resonance", frequency_hz=2.25, tolerance_hz=0.05)
    res, d = resonance_residuals(t, "baseline", {})
    f = first_resonance(None, load_rig("baseline")).frequency_hz
    assert d["frequency_hz"] == pytest.approx(f, rel=1e-12) and res[0] == pytest.approx((f - 2.25) / 0.05)
    heavy, _ = resonance_residuals(t.model_copy(update={"mass_factor": 1.15}), "baseline", {})
    assert 0.5 < heavy[0] - res[0] < 1.5                      # +0.025..0.075 Hz


def _measured_run(path, sets=None):
    """A 2.5 s sine-5kN-2Hz record of the twin (paper-eq1), every 5 ms, as a timeseries file."""
    import elisa_twin as et
    r = et.run("sine-5kN-2Hz", rig="paper-eq1", set=sets or {}, duration=2.5, progress=False)
    t, f, lc = (r.signals[n].to_numpy()[::5] for n in ("time", "force_cmd", "load_cell_force"))
    path.write_text("time_s,force_cmd_n,load_cell_n\n" + "".join(f"{float(a)!r},{float(b)!r},{float(c)!r}\n" for a, b, c in zip(t, f, lc)))


def test_timeseries_target_replays_a_measured_run(tmp_path):
    """The twin stepped with a record's own command reproduces its load cell (within the linear interpolation
    of the 5 ms command: measured 0.4 N rms), and a K_I 23 % off misses it by far more than the tolerance."""
    from elisa_twin.calibration.spec import TimeSeriesTarget
    from elisa_twin.calibration.targets import timeseries_residuals
    from elisa_twin.calibration.spec import read_timeseries_csv
    _measured_run(tmp_path / "m.csv")
    data = read_timeseries_csv(tmp_path / "m.csv", "spec.toml", "targets.0.file")
    t = TimeSeriesTarget(name="ts", kind="timeseries", file="m.csv", scenario="sine-5kN-2Hz", tolerance_n=50.0,
                         start=1.0)
    res, d = timeseries_residuals(t, data, "paper-eq1", {})
    assert d["rows"] == len(res) == 301 and d["rms_error_n"] < 5.0 and d["caveats"] == []
    off, d_off = timeseries_residuals(t, data, "paper-eq1", {"force_loop.k_i": 8e-5})
    assert d_off["rms_error_n"] > 200.0                                # measured 3.6 kN: the K_I is seen


@pytest.mark.parametrize("text, reason", [
    ("time_s,force_cmd_n\n0,1\n", "missing column(s) load_cell_n"),
    ("time_s,force_cmd_n,load_cell_n\n0,1,2\n0,1,2\n", "time_s must start at >= 0 and increase"),
    ("time_s,force_cmd_n,load_cell_n\n0,1,x\n", "line 2: not a number"),
])
def test_a_bad_timeseries_file_is_one_line(tmp_path, capsys, text, reason):
    (tmp_path / "m.csv").write_text(text)
    spec = write_spec(tmp_path).read_text().replace(
        'kind = "summary"\nscenario = "landing-dry-55"\nfigure = "stopping_distance_m"\nvalue = 346.0\ntolerance = 1.0',
        'kind = "timeseries"\nfile = "m.csv"\nscenario = "sine-5kN-2Hz"\ntolerance_n = 50.0', 1)
    (tmp_path / "f.toml").write_text(spec)
    assert main(["calibrate", str(tmp_path / "f.toml"), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "m.csv" in err and reason in err
    assert not (tmp_path / "out").exists()


def test_nsga2_warm_start_begins_with_the_earlier_best_points(tmp_path, fake):
    """An NSGA-II run with `warm_start` evaluates first the start and the lowest-cost points of the earlier
    folder (mapped into its own box), then a Latin hypercube; a key the earlier run did not free takes the
    start, a value outside the bounds is clipped."""
    calibrate(write_spec(tmp_path, method="nsga2", budget=48), tmp_path / "first", workers=1, progress=False)
    earlier = [json.loads(line) for line in (tmp_path / "first" / "evaluations.jsonl").read_text().splitlines()]
    cost = lambda r: sum(sum(v * v for v in res) for res in r["residuals"].values())   # noqa: E731
    best = sorted(earlier, key=cost)[:5]
    spec = write_spec(tmp_path, method="nsga2", budget=12, name="warm.toml")
    spec.write_text(spec.read_text().replace("seed = 3\n", 'seed = 3\nwarm_start = ["first"]\n'))
    from elisa_twin.calibration.methods import warm_points
    s = load_spec(spec)
    w = warm_points(s, s.method.warm_start, 5)
    np.testing.assert_allclose(w, [np.clip(r["z"], 0, 1) for r in best], atol=1e-12)
    calibrate(spec, tmp_path / "warm", workers=1, progress=False)
    recs = [json.loads(line) for line in (tmp_path / "warm" / "evaluations.jsonl").read_text().splitlines()]
    info = json.loads((tmp_path / "warm" / "result.json").read_text())
    assert info["search"]["warm_start_points"] == 11
    firsts = {tuple(np.round(r["z"], 9)) for r in recs}
    assert all(tuple(np.round(z, 9)) in firsts for z in w)        # the earlier best points were evaluated
    bad = write_spec(tmp_path, method="nsga2", name="bad.toml")
    bad.write_text(bad.read_text().replace("seed = 3\n", 'seed = 3\nwarm_start = ["nowhere"]\n'))
    with pytest.raises(UserError) as err:
        load_spec(bad)
    assert err.value.key == "method.warm_start.0" and "no evaluations.jsonl" in err.value.reason
