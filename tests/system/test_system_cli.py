"""The command line: shipped data load, outputs are complete, bad input is refused cleanly
(one line, exit code 2, no traceback, no output folder)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from elisa_twin.cli import main
from elisa_twin.loop import SIGNALS
from elisa_twin.paths import RIGS_DIR, SCENARIOS_DIR

SHIPPED = sorted(RIGS_DIR.glob("*.toml")) + sorted(SCENARIOS_DIR.glob("*.toml"))
STABLE = ["time", "phase", "force_cmd", "force_hla", "platform_z", "shock_stroke", "tire_force", "drum_speed",
          "drum_tip_speed", "wheel_speed", "slip", "mu", "brake_torque", "brake_cmd"]


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_every_shipped_file_checks(path, capsys):
    assert main(["check", str(path)]) == 0
    assert capsys.readouterr().out.startswith("ok")


def test_list_names_the_shipped_scenarios_and_rigs(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for name in ("landing-dry-55", "sine-5kN-2Hz", "baseline", "six-disks"):
        assert name in out


def test_run_writes_complete_outputs(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "sine-5kN-2Hz", "--out", str(out), "--duration", "1.5 s", "--quiet"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["params.resolved.toml", "recording.rrd", "signals.parquet",
                                                     "summary.json"]
    table = pq.read_table(out / "signals.parquet")
    assert table.column_names[: len(STABLE)] == STABLE
    assert set(SIGNALS) <= set(table.column_names)          # plus the actuators' own signals
    for field in table.schema:
        unit = field.metadata[b"unit"].decode()
        assert unit == SIGNALS.get(field.name, unit) and unit
    for name in ("p1", "p2", "valve_cmd", "ema1_iq", "clamp_force"):   # EHSA and E-brake signals
        assert name in table.column_names
    assert table.column("time").to_numpy()[-1] == pytest.approx(1.5)
    summary = json.loads((out / "summary.json").read_text())
    for key in ("sim_time_s", "wall_time_s", "realtime_factor", "params_sha256", "versions"):
        assert key in summary
    assert summary["versions"]["mujoco"].startswith("4.")
    assert not list(tmp_path.glob(".*partial*"))


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "elisa_twin.cli", *args], capture_output=True, text=True, cwd=cwd)


BAD_RIG_VALUES = {
    "unknown key": ('[wheel]\ncolour = "red"\n', "wheel.colour", "unknown key"),
    "wrong unit": ('[wheel]\nmass = "18 m"\n', "wheel.mass", "dimension"),
    "negative mass": ('[platform]\nmass = -350\n', "platform.mass", "greater than 0"),
    "nan": ('[drum]\ninertia = nan\n', "drum.inertia", "finite"),
    "bad unit": ('[drum]\ninertia = "3 foos"\n', "drum.inertia", "unknown unit"),
}


@pytest.mark.parametrize("case", BAD_RIG_VALUES, ids=list(BAD_RIG_VALUES))
def test_bad_rig_variant_is_refused_in_one_line(case, tmp_path):
    body, key, reason = BAD_RIG_VALUES[case]
    rig = tmp_path / "bad-rig.toml"
    rig.write_text(f'base = "baseline"\n{body}')
    scenario = tmp_path / "sc.toml"
    text = (SCENARIOS_DIR / "sine-5kN-2Hz.toml").read_text().replace('rig = "baseline"', f'rig = "{rig}"')
    scenario.write_text(text)
    out = tmp_path / "out"
    proc = _cli("run", str(scenario), "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert str(rig) in lines[0] and key in lines[0] and reason in lines[0]
    assert not out.exists()
    assert list(tmp_path.iterdir()) == sorted([rig, scenario]) or set(tmp_path.iterdir()) == {rig, scenario}


@pytest.mark.parametrize("args,needle", [
    (["run", "no-such-scenario"], "unknown scenario 'no-such-scenario'"),
    (["run", "missing.toml"], "missing.toml: file not found"),
    (["run", "sine-5kN-2Hz", "--set", "drum.colour=1"], "key 'drum.colour': unknown key"),
    (["run", "sine-5kN-2Hz", "--set", "drum.diameter=2 kg"], "key 'drum.diameter'"),
    (["run", "sine-5kN-2Hz", "--set", "scenario.surface=lava"], "unknown surface 'lava'"),
    (["run", "sine-5kN-2Hz", "--set", "simulation.timestep=3e-4", "--set", "simulation.controller_period=1e-3"],
     "integer multiple"),
    (["run", "sine-5kN-2Hz", "--duration", "5 m"], "--duration"),
    (["check", "missing.toml"], "missing.toml: file not found"),
])
def test_bad_command_line_is_refused_in_one_line(args, needle, tmp_path):
    proc = _cli(*args, "--out", str(tmp_path / "out"), cwd=tmp_path) if args[0] == "run" else _cli(*args, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert needle in proc.stderr
    assert not (tmp_path / "out").exists()


def test_bad_scenario_file_names_file_and_key(tmp_path):
    text = (SCENARIOS_DIR / "sine-5kN-2Hz.toml").read_text().replace('velocity = "40 mm/s"', 'velocity = "40 mm"')
    path = tmp_path / "sc.toml"
    path.write_text(text)
    proc = _cli("check", str(path), cwd=tmp_path)
    assert proc.returncode == 2
    assert f"{path}: key 'descent.velocity'" in proc.stderr and "dimension" in proc.stderr


def test_out_folder_that_is_not_a_run_is_not_clobbered(tmp_path):
    out = tmp_path / "precious"
    out.mkdir()
    (out / "thesis.tex").write_text("keep me")
    proc = _cli("run", "sine-5kN-2Hz", "--out", str(out), "--duration", "0.1", cwd=tmp_path)
    assert proc.returncode == 2 and "not a previous run folder" in proc.stderr
    assert (out / "thesis.tex").read_text() == "keep me"
    assert sorted(p.name for p in out.iterdir()) == ["thesis.tex"]


def test_console_script_is_installed():
    proc = subprocess.run([Path(sys.executable).with_name("elisa-twin"), "list"], capture_output=True, text=True)
    assert proc.returncode == 0 and "landing-dry-55" in proc.stdout
