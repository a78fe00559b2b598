"""`elisa-twin analyze margins | closed-loop | loop-design | capability`: argument handling and one-line errors (exit code 2)."""

from __future__ import annotations

import pytest

from elisa_twin.cli.analyze import parse_amplitudes
from elisa_twin.cli.main import main
from elisa_twin.errors import UserError


def test_amplitude_lists():
    assert parse_amplitudes("5,10,20kN") == [5e3, 10e3, 20e3]
    assert parse_amplitudes("5kN, 10 kN") == [5e3, 10e3]
    assert parse_amplitudes("5000,10000") == [5e3, 10e3]
    for bad in ("", "5,-3kN", "five", "5,10 m"):
        with pytest.raises(UserError):
            parse_amplitudes(bad)


@pytest.mark.parametrize("argv", [
    ["analyze", "margins", "--force", "lots"],
    ["analyze", "margins", "--force", "-5kN"],
    ["analyze", "margins", "--amplitude", "2"],
    ["analyze", "margins", "--bogus"],
    ["analyze", "margins", "--rig", "no-such-rig"],
    ["analyze", "closed-loop", "--amplitudes", "5,abc"],
    ["analyze", "closed-loop", "--workers", "0"],
    ["analyze", "closed-loop", "--freqs", "1,-2"],
    ["analyze", "closed-loop", "--mean", "3 m"],
    ["analyze", "closed-loop", "--refine", "x"],
    ["analyze", "closed-loop", "--refine=-1"],
    ["analyze", "closed-loop", "--refine", "11"],
    ["analyze", "loop-design", "--levels", "0.01,0.7"],
    ["analyze", "loop-design", "--levels", "x"],
    ["analyze", "loop-design", "--gm-min", "nan"],
    ["analyze", "loop-design", "--force", "3 m"],
    ["analyze", "loop-design", "--set", "platform.mass=-5 kg"],
    ["analyze", "margins", "--set", "no.such.key=1"],
    ["analyze", "capability"],
    ["analyze", "capability", "--closed-loop", "/no/such/closed_loop.json"],
    ["analyze", "no-such-analysis"],
])
def test_bad_input_is_one_line_and_exit_code_2(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), err


@pytest.mark.parametrize("text", ["{not json", "[1, 2]", '{"amplitudes": []}'])
def test_capability_refuses_a_file_that_is_not_a_closed_loop_result(text, tmp_path, capsys):
    f = tmp_path / "closed_loop.json"
    f.write_text(text)
    assert main(["analyze", "capability", "--closed-loop", str(f), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and str(f) in err[0], err
    assert not (tmp_path / "out").exists()
