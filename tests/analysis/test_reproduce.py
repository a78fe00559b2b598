"""`elisa-twin reproduce` (elisa_twin/analysis/reproduce.py, report.py, paper_results.py): rows judged
from values and tolerances, the row builders on analysis documents, the README markers, bad input in
one line, and a whole `--quick` reproduction into a temporary folder."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

from elisa_twin.analysis import paper_results as P
from elisa_twin.analysis import report as R
from elisa_twin.cli.main import main

# ---- pass / fail from values and tolerances (pure) ---------------------------------------------------


def test_tolerances_judge_values():
    t = R.Tolerance.around(8.9, 0.9, "Hz")
    assert [R.judge(v, t) for v in (8.0, 8.9, 9.8, 7.99, 9.81, None, math.nan)] == \
        ["pass", "pass", "pass", "fail", "fail", "fail", "fail"]
    below = R.Tolerance.below(1.0, "Hz")                           # strict
    assert [R.judge(v, below) for v in (0.84, 0.999, 1.0, 1.2, -5.0)] == ["pass", "pass", "fail", "fail", "pass"]
    lag = R.Tolerance.at_most(15.0, "deg", absolute=True)
    assert [R.judge(v, lag) for v in (0.0, 15.0, -15.0, 15.1, -20.0)] == ["pass", "pass", "pass", "fail", "fail"]
    rel = R.Tolerance.relative(35.9, 0.10, "m")
    assert rel.lo == pytest.approx(32.31) and rel.hi == pytest.approx(39.49)
    assert R.judge(32.4, rel) == "pass" and R.judge(29.2, rel) == "fail" and R.judge(26.6, R.Tolerance.at_most(10.0)) == "fail"
    assert R.judge(None, None) == "pass" and R.judge(None, None, completed=False) == "fail"
    assert R.judge(9.0, t, completed=False) == "fail"


def test_the_issue_tolerances_are_not_widened():
    assert (P.R1_GM.lo, P.R1_GM.hi) == pytest.approx((23.6, 27.6))
    assert (P.R1_PM.lo, P.R1_PM.hi) == pytest.approx((77.7, 87.7))
    assert (P.R2_BW_5KN.lo, P.R2_BW_5KN.hi) == pytest.approx((8.0, 9.8))
    assert P.R2_BW_50KN.hi == 1.0 and P.R2_BW_50KN.strict and P.R2_PEAK.hi == 1.0 and P.R2_PEAK.strict
    assert (P.R3_FREQ.lo, P.R3_FREQ.hi) == pytest.approx((2.20, 2.30))
    assert P.R4_LMIN_6MM.hi == 10.0 and P.R4_LMIN_6MM.lo is None
    (w1, g1, l1), (w2, g2, l2) = P.R6_WINDOWS
    assert w1 == (19.0, 25.0) and (g1.lo, g1.hi, l1.hi) == (-1.0, 1.0, 15.0)
    assert w2 == (45.0, 58.0) and (g2.lo, g2.hi, l2.hi) == (-3.0, 3.0, 45.0)


def test_check_rows_keep_the_reason_of_a_fail_and_the_caveat_of_a_pass():
    ok = R.check_row("R3", "leg resonance", "2.25 Hz", 2.26, P.R3_FREQ, "cmd", unit="Hz", why="because")
    bad = R.check_row("R3", "leg resonance", "2.25 Hz", 2.11, P.R3_FREQ, "cmd", unit="Hz", why="because")
    none = R.check_row("R3", "leg resonance", "2.25 Hz", None, P.R3_FREQ, "cmd")
    assert (ok.status, ok.why, bad.status, bad.why) == ("pass", "because", "fail", "because")   # a pass keeps its caveat
    assert none.status == "fail" and none.twin == "not computed"
    assert R.info_row("R5", "x", "-", "12 s", "cmd").status == "pass"
    assert R.not_run_row("R6", "x", "-", "± 1 dB", "cmd").status == "not run"
    d = bad.as_dict()
    assert d["bounds"] == {"lo": pytest.approx(2.2), "hi": pytest.approx(2.3), "strict": False, "absolute": False}
    json.dumps(d, allow_nan=False)


def _closed_loop_doc(bw5, bw50, peak5=0.5, fixture="free", mean=30e3):
    amps = [{"amplitude_n": a, "bandwidth_hz": bw, "peak_gain_db": pk, "peak_freq_hz": 1.1, "contact_lost": a > 30e3,
             "contact_lost_freqs_hz": [0.5] if a > 30e3 else [], "valve_saturated": False}
            for a, bw, pk in ((5e3, bw5, peak5), (20e3, 2.0, 0.2), (50e3, bw50, 0.1))]
    return {"fixture": fixture, "mean_n": mean, "amplitudes": amps, "cases": [{"freq_hz": 0.2}, {"freq_hz": 30.0}]}


def test_r2_rows_from_a_closed_loop_document():
    rows = P.rows_r2(_closed_loop_doc(8.5, 0.84), "cmd")
    assert [r.status for r in rows] == ["pass", "pass", "pass", "pass"]
    assert rows[0].why is None and "the wheel left the drum" in rows[1].why     # the +-50 kN pass shows its caveat
    assert "caveat: the wheel left the drum" in R.results_table(rows)
    assert "What the passing rows hold only under" in R.report_markdown(rows, {})
    assert "mean 30 kN, leg on the drum" in rows[0].what and rows[3].tolerance == "informational"
    rows = P.rows_r2(_closed_loop_doc(1.9, None, peak5=4.6, fixture="locked", mean=0.0), "cmd")
    assert [r.status for r in rows[:3]] == ["fail", "fail", "fail"]
    assert "locked fixture" in rows[0].what and "mean 0 kN" in rows[0].what
    assert rows[1].twin.startswith("> 30 Hz") and "above -3 dB" in rows[1].why
    assert "+4.6 dB" in rows[0].why and rows[0].why.startswith("a resonant peak")


def test_the_set_ups_r1_r2_are_not_judged_on_are_shown_beside():
    """R1/R2 are judged on P.R12_FIXTURE; another set-up's check rows become informational with their figures
    and the verdict they would have had, so the report shows them without counting them."""
    rows = P.rows_r2(_closed_loop_doc(1.9, None, peak5=4.6, fixture="locked", mean=0.0), "cmd")
    shown = P.beside(rows, "locked")
    assert [r.status for r in shown] == ["pass"] * len(rows) and all(r.tolerance == "informational" for r in shown)
    assert shown[0].twin.startswith(rows[0].twin) and "outside 8.9 ± 0.9 Hz; locked set-up, not judged" in shown[0].twin
    assert shown[0].why == rows[0].why and shown[0].value == rows[0].value
    assert P.R12_FIXTURE == "spring" and "mean of 0 kN" in P.R12_SETUP_WHY
    assert "Set-up: R1/R2 are judged on the spring fixture" in R.report_markdown(rows, {"setup": P.R12_SETUP_WHY})


def test_informational_r1_r2_rows_state_every_operating_point():
    """The amplitude series of R1 and the loop across the mean load: one informational row each, every
    amplitude / mean in its text, sorted by mean, the contact loss marked."""
    mg = [{"operating_point": {"excitation": {"valve_amplitude": a}}, "gain_margin_db": 38.0 + a * 50,
           "phase_margin_deg": 65.0 + a * 400, "gain_crossover_hz": 0.7} for a in (0.01, 0.02, 0.03)]
    (row,) = P.rows_r1_amplitudes(mg, "cmd")
    assert row.tolerance == "informational" and row.status == "pass"
    assert "1 %: 38.5 dB / 69.0 deg" in row.twin and "3 %: 39.5 dB / 77.0 deg" in row.twin
    items = [(30e3, None, _closed_loop_doc(6.8, 0.5), mg[0]), (11.4e3, 60.0, _closed_loop_doc(None, None), mg[1]),
             (22.5e3, 0.0, _closed_loop_doc(7.8, 0.4), mg[2])]
    (row,) = P.rows_loop_means(items, "cmd")
    assert row.tolerance == "informational"
    parts = row.twin.split(" | ")
    assert [p.split(" kN")[0] for p in parts] == ["11.4", "22.5", "30.0"]
    assert "60 m/s" in parts[0] and "at rest" in parts[1] and "R2's mean" in parts[2]
    assert "> 30 Hz" in parts[0] and "±5 kN 7.80 Hz" in parts[1]


def test_r4_rows_judge_the_shortest_pitches():
    f = [0.5 + 0.1 * k for k in range(56)]                    # 0.5-6.0 Hz
    doc = {"frequency_hz": f, "speed_mps": 60.0, "x0_max_up_to_6hz_m": 0.006, "capability_zero_above_hz": 6.0,
           "tested": [{"amplitude_n": 5e3}],
           "x0_max_m": [0.03 if x <= 1.60 else 0.0065 for x in f]}          # 20 mm up to 1.6 Hz, 6.5 mm above
    rows = P.rows_r4(doc, "cmd")
    assert rows[0].value == pytest.approx(10.0) and rows[0].status == "pass"
    assert rows[1].value == pytest.approx(60.0 / 1.6 + 0.0, rel=0.03) and rows[1].status == "pass"
    # §3.3's "IRI > 3.5 mm/m in most instances", informational: pitches under 10 m ask > 6 Hz at 60 m/s (0 here),
    # 6.5 mm at 10.8 m is 3.13 mm/m, 30 mm from 37.5 m on 0.77 mm/m at 38.7 m: none of the 10 pitches
    assert rows[4].value == 0.0 and rows[4].twin.startswith("0/10 (none m)") and rows[4].why
    doc["x0_max_m"] = [0.0 for _ in f]
    rows = P.rows_r4(doc, "cmd")
    assert rows[0].status == rows[1].status == "fail" and rows[0].twin == "not reproduced at any pitch"
    assert all(r.status == "pass" for r in rows[2:])                           # informational


def test_iri_of_the_paper_runways_and_disks_for_mass():
    assert P.sinusoid_iri(0.006, 10.0) > 2.0                   # the paper's 6 mm / 10 m: above 2 mm/m
    assert P.sinusoid_iri(0.0, 10.0) == 0.0
    assert P.sinusoid_iri(0.012, 10.0) == pytest.approx(2 * P.sinusoid_iri(0.006, 10.0), rel=1e-6)
    from elisa_twin.model.params import load_rig
    rig = load_rig("baseline")
    assert P.equivalent_mass(rig, rig.inertia_disks.count) == pytest.approx(3000.0)    # half the 6 t aircraft
    assert P.disks_for_mass(rig, 1.0) == rig.inertia_disks.count
    assert (P.disks_for_mass(rig, 1.15), P.disks_for_mass(rig, 1.30)) == (5, 7)         # 3450 kg -> 5.4, 3900 -> 6.9


def test_the_readme_table_reads_at_a_glance():
    rows = [R.check_row("R1", "gain margin", "25.6 dB (Fig. 10)", 25.8, P.R1_GM, "cmd", unit="dB"),
            R.check_row("R1", "phase margin", "82.7 deg", 50.0, P.R1_PM, "cmd", unit="deg"),
            R.check_row("R2", "bandwidth at ±50 kN", "< 1 Hz", 0.5, P.R2_BW_50KN, "cmd", unit="Hz",
                        why="the wheel left the drum"),
            R.not_run_row("R6", "gain", "follows", "0 ± 1 dB", "cmd")]
    lines = R.readme_table(rows).splitlines()
    assert lines[0] == "| id | result | paper | twin | pass | note |" and len(lines) == 5
    assert "| 1/2 |" in lines[2] and "fails: phase margin: 50 deg, needs" in lines[2]
    assert "| 1/1 |" in lines[3] and "caveat (bandwidth at ±50 kN): the wheel left the drum" in lines[3]
    assert "| 0/0 |" in lines[4] and "not run in --quick" in lines[4]
    assert max(len(x) for x in lines) < 400


def test_rigs_side_by_side_per_id():
    """comparison_table: one line per id over every rig's ids, each rig's rows passed and its first fail
    or caveat; an id a rig lacks says so."""
    base = [R.check_row("R1", "gain margin", "25.6 dB (Fig. 10)", 25.8, P.R1_GM, "cmd", unit="dB"),
            R.check_row("R2", "bandwidth at ±5 kN", "8.9 Hz", 6.5, P.R2_BW_5KN, "cmd", unit="Hz")]
    paper = [R.check_row("R1", "gain margin", "25.6 dB (Fig. 10)", 40.0, P.R1_GM, "cmd", unit="dB")]
    lines = R.comparison_table({"baseline": base, "e-lisa-paper": paper}).splitlines()
    assert lines[0] == ("| id | result | paper | `baseline`: pass | `baseline`: note | `e-lisa-paper`: pass | "
                        "`e-lisa-paper`: note |") and len(lines) == 4
    assert "| 1/1 |" in lines[2] and "| 0/1 | fails: gain margin: 40 dB" in lines[2]
    assert "| 0/1 | fails: bandwidth at ±5 kN" in lines[3] and lines[3].endswith("| - | not in this rig's report |")


def test_readme_markers_and_table():
    rows = [R.check_row("R1", "gain margin", "25.6 dB", 25.8, P.R1_GM, "elisa-twin analyze margins", unit="dB"),
            R.info_row("R1", "check", "-", "0.4 dB", "elisa-twin analyze margins"),
            R.not_run_row("R6", "gain", "follows", "0 ± 1 dB", "elisa-twin run irregular-5mm-10m-60")]
    table = R.results_table(rows)
    lines = table.splitlines()
    assert lines[0] == "| id | result | paper | twin (command) |" and len(lines) == 4
    assert lines[2].startswith("| R1 | open-loop force-loop margins |") and "`elisa-twin analyze margins`" in lines[2]
    assert "not run" in lines[3]
    text = f"intro\n{R.BEGIN}\nold table\n{R.END}\nafter\n"
    new = R.replace_between_markers(text, table)
    assert new.startswith("intro\n" + R.BEGIN + "\n| id |") and new.endswith(R.END + "\nafter\n")
    assert "old table" not in new and R.replace_between_markers(new, table) == new
    for bad in ("no markers", f"{R.END}\n{R.BEGIN}", f"{R.BEGIN}{R.BEGIN}{R.END}"):
        with pytest.raises(ValueError):
            R.replace_between_markers(bad, table)
    from elisa_twin.analysis.reproduce import readme_markers_present
    readme = Path(__file__).resolve().parents[2] / "README.md"   # the checkout's (CI installs the package non-editable)
    readme_markers_present(readme)                    # the repository's README has the markers, once each
    assert "| R1 |" in readme.read_text().split(R.BEGIN)[1].split(R.END)[0]


# ---- bad input: one line, exit code 2, nothing written ---------------------------------------------


@pytest.mark.parametrize("argv", [
    ["--rig", "no-such-rig"],
    ["--workers", "0"],
    ["--quick", "--update-readme"],
    ["--rig", "baseline,baseline"],
    ["--rig", "baseline,no-such-rig"],
])
def test_bad_input_is_one_line(argv, tmp_path, capsys):
    out = tmp_path / "rep"
    assert main(["reproduce", "--out", str(out), *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1, err
    assert not out.exists()


def test_bad_output_folders(tmp_path, capsys):
    a_file = tmp_path / "file"
    a_file.write_text("x")
    busy = tmp_path / "busy"
    busy.mkdir()
    (busy / "notes.txt").write_text("mine")
    cases = [a_file, busy]
    if os.geteuid() != 0:                                   # root writes anywhere
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o555)
        cases.append(ro / "rep")
    for out in cases:
        assert main(["reproduce", "--quick", "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: ") and str(out) in err and err.count("\n") == 1, err
    assert (busy / "notes.txt").read_text() == "mine" and sorted(p.name for p in busy.iterdir()) == ["notes.txt"]


# ---- the whole quick reproduction ------------------------------------------------------------------


def test_quick_reproduction_writes_the_report(tmp_path, capsys):
    out = tmp_path / "rep"
    assert main(["reproduce", "--quick", "--out", str(out)]) == 0
    doc = json.loads((out / "report.json").read_text())
    md = (out / "report.md").read_text()
    table = (out / "results_table.md").read_text()
    assert doc["mode"] == "quick" and doc["machine"]["cores"] and doc["wall_time_s"] > 0
    rows = doc["rows"]
    assert {r["id"] for r in rows} == {f"R{k}" for k in range(1, 8)}
    assert all(r["status"] in ("pass", "fail", "not run") for r in rows)
    assert all(r["command"].startswith("elisa-twin ") for r in rows)
    for r in rows:
        if r["status"] == "not run":
            assert r["twin"] == "not run in --quick"
        assert f"| {r['id']} |" in md
    assert {r["id"] for r in rows if r["status"] == "not run"} >= {"R6", "R7"}
    assert all(r["status"] != "not run" for r in rows if r["id"] in ("R3", "R5"))
    # R4: the capability rows run; the pitch demand's table (~50 s) and its time-domain checks (five landings
    # braking, five quasi-steady) are full mode only
    full_only = [r for r in rows if r["id"] == "R4" and (r["what"].startswith("time-domain") or "--demand pitch" in r["what"])]
    assert all(r["status"] != "not run" for r in rows if r["id"] == "R4" and r not in full_only)
    assert [r["status"] for r in full_only if "--demand pitch" in r["what"]] == ["not run"] * 2
    assert [r["status"] for r in rows if r["what"].startswith("time-domain")] == ["not run"] * 2
    assert all(s["ok"] or s.get("skipped") for s in doc["steps"]), doc["steps"]
    for name in ("fig10_open_loop.png", "fig10_open_loop_locked.png", "fig11_closed_loop.png", "fig11_closed_loop_locked.png",
                 "fig10_open_loop_spring.png", "fig11_closed_loop_spring.png",
                 "fig12_gear_response.png", "fig12-13_capability.png", "fig14-15_landing.png"):
        assert name in doc["figures"] and (out / name).stat().st_size > 10_000, name
    for sub in ("margins/margins.json", "margins-locked/margins.json", "closed-loop/closed_loop.json", "closed-loop-locked/closed_loop.json",
                "margins-spring/margins.json", "closed-loop-spring/closed_loop.json",
                "gear-response/gear_response.json", "capability/capability.json", "runs/landing-dry-55/summary.json",
                "capability/runway-10m.csv"):
        assert (out / sub).is_file(), sub
    assert sum(line.startswith("| R") for line in table.splitlines()) == 7
    # the locked-fixture rows say which rig ran them (paper-eq1: eq. (1) alone, tuned on the blocked load)
    locked = [r for r in rows if r["id"] in ("R1", "R2") and "locked fixture" in r["what"]]
    assert len(locked) >= 5 and all("rig paper-eq1" in r["what"] and "--rig paper-eq1" in r["command"] for r in locked)
    # and reproduce the paper's Figs. 10-11 figures there: GM, PM and the ±5 kN bandwidth within the issue's bounds
    # (the fall below 1 Hz at ±50 kN needs the flow of a soft load: not on a blocked one)
    status = {r["what"].split(" (")[0].split(",")[0]: r["status"] for r in locked if r["status"] != "not run"}
    assert status["gain margin"] == status["phase margin"] == status["-3 dB bandwidth at ±5 kN"] == "pass", status
    assert status["largest closed-loop peak"] == "pass", status
    # the rows' statuses follow from their values and bounds
    for r in rows:
        if r["status"] in ("pass", "fail") and r["bounds"]:
            t = R.Tolerance(**r["bounds"])
            assert R.judge(r["value"], t) == r["status"], r
    # a second run into the same folder is allowed (a previous reproduce)
    capsys.readouterr()


def test_r7_is_judged_against_fig_18(monkeypatch):
    """+15 % mass: R6's tolerances on the heavier run and L_min within 15 % of the baseline mass's (Fig. 18's
    "without significant loss"); +30 % (no figure) stays informational."""
    from collections import namedtuple
    G = namedtuple("G", "gain_db phase_lag_deg")

    class FakeRun:
        def __init__(self, gain, lag):
            self.g, self.summary = G(gain, lag), {"reached_standstill": True, "stopping_time_s": 17.0,
                                                  "stopping_distance_m": 500.0}

        def tracking(self, lo, hi):
            return self.g

    caps = {"heavy": {6: 26.3, 20: 30.4}, "base": {6: 10.0, 20: 29.6}}
    monkeypatch.setattr(P, "min_pitch_for", lambda doc, x0: doc[round(x0 * 1e3)])
    rows = P.rows_r7(1.15, FakeRun(0.3, 11.5), FakeRun(0.07, 9.2), caps["heavy"], caps["base"], 5, 3312.0,
                     lambda lo, hi: "cmd", "cap")
    by = {r.what: r for r in rows}
    assert [r.status for r in rows if "tracking" in r.what] == ["pass", "pass"]
    l6 = by["+15 % mass: capability L_min(6 mm) at 60 m/s"]
    l20 = by["+15 % mass: capability L_min(20 mm) at 60 m/s"]
    assert l6.status == "fail" and "+163 %" in l6.why and l6.tolerance.startswith("<= 1.15 x")
    assert l20.status == "pass"                                   # 30.4 <= 1.15 x 29.6
    bad = P.rows_r7(1.15, FakeRun(-16.0, 86.0), FakeRun(-17.6, 80.0), caps["heavy"], caps["base"], 5, 3312.0,
                    lambda lo, hi: "cmd", "cap")
    assert [r.status for r in bad if "tracking" in r.what] == ["fail", "fail"]   # not judged against its own R6
    info = P.rows_r7(1.30, FakeRun(0.3, 11.5), FakeRun(0.07, 9.2), caps["heavy"], caps["base"], 7, 3938.0,
                     lambda lo, hi: "cmd", "cap")
    assert all(r.tolerance == "informational" for r in info)
    assert len(P.r7_template(1.15)) == len(rows) and len(P.r7_template(1.30)) == len(info)


def test_r7_wet_row_reports_a_lock_as_the_rigs_limit():
    """rows_r7_wet: the time with slip > 0.95 while braking above 10 m/s (1 ms record: 0.3 s locked at 30 m/s
    here, none of the locked samples below 10 m/s counts), informational, the lock named as the rig's limit."""
    class FakeRun:
        def __init__(self, slip):
            n = len(slip)
            self.data = {"time": np.arange(n) * 1e-3, "slip": np.asarray(slip, float),
                         "drum_tip_speed": np.linspace(40.0, 0.0, n), "phase": np.full(n, 4.0)}
            self.summary = {"stopping_time_s": 12.0}

        def __getitem__(self, k):
            return self.data[k]

    slip = np.full(4000, 0.1)
    slip[1000:1300] = 1.0                        # 30-27 m/s
    slip[3900:] = 1.0                            # below 10 m/s: not counted
    row, = P.rows_r7_wet(1.15, FakeRun(slip), 5, "cmd")
    assert row.value == pytest.approx(0.3) and row.status == "pass" and "the rig's limit" in row.why
    row, = P.rows_r7_wet(1.15, FakeRun(np.full(4000, 0.1)), 5, "cmd")
    assert row.value == 0.0 and row.why is None and "largest slip 0.10" in row.twin
