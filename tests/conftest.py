"""Shared fixtures: the baseline rig, shipped scenarios, short runs."""

from __future__ import annotations

import pytest

from elisa_twin.model.params import load_rig
from elisa_twin.io.run import resolve_inputs, simulate


@pytest.fixture(scope="session")
def baseline():
    return load_rig("baseline")


@pytest.fixture(scope="session")
def landing_run():
    """The whole landing-dry-55 scenario (about 5 s of wall time)."""
    inputs = resolve_inputs("landing-dry-55")
    twin, result, summary = simulate(inputs, progress=False)
    return twin, result, summary


def pytest_addoption(parser):
    parser.addoption("--update-golden", action="store_true", default=False,
                     help="regenerate the golden runs in tests/golden (on purpose only)")


@pytest.fixture
def update_golden(request):
    return request.config.getoption("--update-golden")
