"""`elisa-twin analyze margins | closed-loop`: argument handling and one-line errors (exit code 2)."""

from __future__ import annotations

import pytest

from elisa_twin.analysis.cli import parse_amplitudes
from elisa_twin.cli import main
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
    ["analyze", "no-such-analysis"],
])
def test_bad_input_is_one_line_and_exit_code_2(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), err
