"""The examples/ scripts run (short durations) and produce what they say."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest


EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _load(name):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_design_variant_study(tmp_path, capsys):
    _load("design_variant_study").main(["--disks", "4,6", "--mass-factors", "1.0", "--duration", "5.5",
                                       "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert "4 disks" in out and "6 disks" in out
    assert (tmp_path / "stopping_distance.png").is_file()


def test_regression_check_catches_a_stiffer_tire_and_passes_the_baseline(capsys):
    check = _load("regression_check")
    assert check.main(["--duration", "2.5"]) == 0
    assert check.main(["--duration", "2.5", "--set", "tire.stiffness=1.68e6 N/m"]) == 1
    assert "changes the dynamics" in capsys.readouterr().out


def test_read_signals(tmp_path, capsys):
    import elisa_twin as et
    et.run("sine-5kN-2Hz", duration=0.5, progress=False).save(tmp_path / "run", rerun=False)
    _load("read_signals").main([str(tmp_path / "run")])
    assert "force_hla in N" in capsys.readouterr().out


def test_custom_runway(tmp_path, capsys):
    _load("custom_runway").main(["--duration", "2.5", "--out", str(tmp_path)])
    assert (tmp_path / "profile.csv").is_file() and (tmp_path / "forces.png").is_file()
    assert "landing-dry-55" in capsys.readouterr().out


@pytest.mark.slow
def test_calibrate_frf_recovers_the_true_values(tmp_path, capsys):
    """Two keys (platform mass, tire stiffness) from a synthetic FRF made with known values, from a start 14 % /
    19 % off: recovered within 2 % (measured: exactly, 28 evaluations, ~36 s on 2 cores)."""
    example = _load("calibrate_frf")
    result = example.main(["--out", str(tmp_path), "--budget", "40", "--workers", "2"])
    for key, true in example.TRUTH.items():
        assert result["best"][key] == pytest.approx(true, rel=0.02), key
    assert (tmp_path / "calibration" / "calibrated.toml").is_file()
    assert "platform.mass: calibrated" in capsys.readouterr().out


@pytest.mark.slow
def test_calibrate_timeseries_recovers_the_true_values(tmp_path, capsys):
    """K_I and the platform mass from a synthetic sine run (command in, load cell out, 20 N noise) made with
    known values, from a start 19 % / 8 % off: recovered within 2 % (measured: 0.02 % / 0.07 %, 40
    evaluations, 28 s on 2 cores)."""
    example = _load("calibrate_timeseries")
    result = example.main(["--out", str(tmp_path), "--budget", "40", "--workers", "2"])
    for key, true in example.TRUTH.items():
        assert result["best"][key] == pytest.approx(true, rel=0.02), key
    assert "force_loop.k_i: calibrated" in capsys.readouterr().out


def test_example_block_runs_compiled_and_lags_by_its_time_constant(capsys):
    """examples/example_block.py: a block defined outside the package runs in the compiled loop with no
    edit of it, bit-identical to the Python loop; its torque follows the ideal brake's ramp tau late
    (30 ms; +-3 ms: the 1 ms record and the tanh near the ramp's start)."""
    import re
    assert _load("example_block").main(["--duration", "5.6", "--tau", "0.03"]) == 0
    out = capsys.readouterr().out
    assert "ran in the compiled loop" in out and "bit-identical" in out
    late = float(re.search(r"peak ([\d.]+) ms after", out).group(1))
    assert abs(late - 30.0) <= 3.0, out
