"""Every shipped scenario runs briefly without NaN; the aircraft model gives the force command from
touchdown; the runway, analyze and rerun command lines."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from rerun.chunk import RrdReader

from elisa_twin.command.generator import SIGNALS as GENERATOR_SIGNALS
from elisa_twin.model.paths import DATA_DIR, SCENARIOS_DIR
from elisa_twin.io.run import resolve_inputs, run_scenario, simulate

SCENARIOS = sorted(p.stem for p in SCENARIOS_DIR.glob("*.toml"))


@pytest.mark.parametrize("name", SCENARIOS)
def test_every_scenario_runs_briefly_without_nan(name):
    _, result, summary = simulate(resolve_inputs(name), duration=2.6, progress=False)
    for key, values in result.signals.items():
        assert np.all(np.isfinite(values)), key
    assert summary["sim_time_s"] == pytest.approx(2.6, abs=1e-9)


def test_aircraft_model_gives_the_force_command_after_touchdown():
    twin, result, _ = simulate(resolve_inputs("landing-dry-55"), duration=4.0, progress=False)
    s, ev = result.signals, result.events
    assert set(GENERATOR_SIGNALS) - {"x_rw"} <= set(s)
    after = s["time"] > ev["touchdown"] + 0.01
    offset = twin.rig.platform.mass * twin.rig.simulation.gravity      # weight compensation
    np.testing.assert_allclose(s["force_cmd"][after], s["force_cmd_aircraft"][after] - offset, rtol=0, atol=1e-6)
    before = s["time"] < ev["touchdown"]
    assert np.all(s["force_cmd"][before] == 1000.0)                      # the schedule's touchdown set
    assert 0.3 * 6000 * 9.81 < s["lift"][after].max() < 6000 * 9.81      # lift at 55 m/s, below the weight
    assert 5e3 < s["f_mlg"][after][-500:].mean() < 0.45 * 6000 * 9.81    # the leg's share minus lift


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "elisa_twin.cli", *args], capture_output=True, text=True, cwd=cwd)


def test_runway_iri_command(tmp_path):
    csv = DATA_DIR / "runways" / "synthetic-class-b-300m.csv"
    proc = _cli("runway", "iri", str(csv), "--json")
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert 2.0 < doc["iri_mm_per_m"] < 8.0                       # ISO 8608 class B-C range
    bad = tmp_path / "bad.csv"
    bad.write_text("distance_m,elevation_m\n0,0\n1,abc\n")
    proc = _cli("runway", "iri", str(bad))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.slow
def test_analyze_gear_response_command(tmp_path):
    proc = _cli("analyze", "gear-response", "--out", str(tmp_path / "gr"))
    assert proc.returncode == 0, proc.stderr
    doc = json.loads((tmp_path / "gr" / "gear_response.json").read_text())
    assert doc["first_resonance_hz"] == pytest.approx(2.25, rel=0.08)     # R3: ~2.25 Hz
    assert (tmp_path / "gr" / "gear_response.png").is_file()


def test_rerun_only_rebuilds_the_recording_from_the_parquet(tmp_path):
    out = tmp_path / "run"
    run_scenario("sine-5kN-2Hz", out, duration=0.6, rerun=False, progress=False)
    assert not (out / "recording.rrd").exists()
    proc = _cli("run", "--rerun-only", str(out))
    assert proc.returncode == 0, proc.stderr
    paths = {c.entity_path for c in RrdReader(str(out / "recording.rrd")).stream().to_chunks()}
    assert "/rig/wheel" in paths and "/signals/hla/force_hla" in paths and "/rig/arrows/tire_force" in paths


def test_live_stream_to_a_closed_port_is_refused_cleanly(tmp_path):
    proc = _cli("run", "sine-5kN-2Hz", "--duration", "0.2", "--out", str(tmp_path / "o"),
                "--rerun-connect", "127.0.0.1:9")
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr and "rerun" in proc.stderr
    assert not (tmp_path / "o").exists()
