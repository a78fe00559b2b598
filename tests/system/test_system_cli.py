"""The command line: shipped data load, outputs are complete, bad input is refused cleanly
(one line, exit code 2, no traceback, no output folder)."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from elisa_twin.cli.main import main
from elisa_twin.sim.loop import SIGNALS
from elisa_twin.model.params import load_rig
from elisa_twin.model.paths import DATA_DIR, RIGS_DIR, SCENARIOS_DIR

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


def test_list_describes_each_rig_by_its_hla_and_brake(capsys):
    """`list` calls an actuator ideal only where its model is the ideal one; the baseline names its
    electro-hydraulic HLA and its electromechanical brake."""
    assert main(["list"]) == 0
    lines = {ln.split()[0]: ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("  ")}
    for path in RIGS_DIR.glob("*.toml"):
        rig, line = load_rig(path.stem), lines[path.stem]
        assert ("ideal HLA" in line) == (rig.hla.model == "ideal"), line
        if rig.brake.model != "ideal":
            assert "ideal brake" not in line and "and brake" not in line, line
    assert "electro-hydraulic HLA" in lines["baseline"] and "electromechanical brake" in lines["baseline"]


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
    (["bench", "--duration", "5 m"], "--duration"),
    (["bench", "--duration", "-1"], "--duration"),
    (["check", "missing.toml"], "missing.toml: file not found"),
])
def test_bad_command_line_is_refused_in_one_line(args, needle, tmp_path):
    proc = _cli(*args, "--out", str(tmp_path / "out"), cwd=tmp_path) if args[0] == "run" else _cli(*args, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert needle in proc.stderr
    assert not (tmp_path / "out").exists()


BINARY = b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xd8"    # the start of a PNG: not UTF-8 text


@pytest.mark.parametrize("args,name", [
    (["check"], "sc.toml"),
    (["run"], "sc.toml"),
    (["diff", "baseline"], "rig.toml"),
    (["sweep"], "sw.toml"),
    (["runway", "iri"], "profile.csv"),
], ids=["check", "run", "diff-rig", "sweep", "runway-csv"])
def test_a_binary_input_file_is_refused_in_one_line(args, name, tmp_path, capsys):
    path = tmp_path / name
    path.write_bytes(BINARY)
    out = ["--out", str(tmp_path / "out")] if args[0] in ("run", "sweep") else []
    assert main([*args, str(path), *out]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {path}: not a UTF-8 text file"), err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("workers", ["0", "-1"])
def test_sweep_refuses_fewer_than_one_worker(workers, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["sweep", str(DATA_DIR / "sweeps" / "tiny-test.toml"), "--workers", workers, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: --workers: must be an integer >= 1"), err
    assert not out.exists()


# a rerun viewer without Vulkan: it listens, answers once, then panics on its first frame and exits 102
CRASHING_VIEWER = """\
    #!{python}
    import socket, sys, time
    server = socket.create_server(("127.0.0.1", int(sys.argv[sys.argv.index("--port") + 1])))
    print("WARN egui_wgpu: Software rasterizer detected. backend: Gl", flush=True)
    time.sleep(0.5)
    print("thread 'main' panicked at 'Failed to get render context'", flush=True)
    sys.exit(102)
"""


class _FirstCallOnlyViewerClient:
    """rerun's ViewerClient against a viewer that dies after its first answer."""
    opened: list[str] = []

    @classmethod
    def connect(cls, url):
        return cls()

    def get_state(self):
        return None

    def open(self, path):
        self.opened.append(path)
        raise ConnectionError("transport error")


def test_snapshot_without_vulkan_names_the_debian_packages(tmp_path, monkeypatch, capsys):
    viewer = tmp_path / "rerun"
    viewer.write_text(textwrap.dedent(CRASHING_VIEWER.format(python=sys.executable)))
    viewer.chmod(0o755)
    monkeypatch.setattr("viz.snapshot.viewer_binary", lambda: str(viewer))
    monkeypatch.setattr("rerun.experimental.ViewerClient", _FirstCallOnlyViewerClient)
    monkeypatch.setattr(_FirstCallOnlyViewerClient, "opened", [])
    rrd = tmp_path / "recording.rrd"
    rrd.write_bytes(b"")
    out = tmp_path / "snap.png"
    assert main(["snapshot", str(rrd), "--at", "1", "--out", str(out), "--timeout", "20"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("error: the rerun viewer could not render headless: install the Debian packages "
                             "mesa-vulkan-drivers libvulkan1 ("), err
    assert "exited with status 102" in err[0] and "Failed to get render context" in err[0]
    assert _FirstCallOnlyViewerClient.opened == [str(rrd.resolve())]     # the call that failed, as on a user's PC
    assert not out.exists()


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
