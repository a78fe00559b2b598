"""The signal registry (elisa_twin/sim/signals.py) is the one declaration: the loop's columns, the blocks' signals,
the recording's groups and docs/signals.md all come from it."""

from __future__ import annotations

from pathlib import Path

from elisa_twin.sim import loop, signals as SIG
from elisa_twin.actuation.electrohydraulic_hla import ElectroHydraulicHla
from elisa_twin.actuation.electromechanical_brake import ElectromechanicalBrake
from elisa_twin.command.generator import SIGNALS as AIRCRAFT_SIGNALS
from elisa_twin.io.run import build_twin, resolve_inputs

DOC = Path(__file__).resolve().parents[2] / "docs" / "signals.md"


def test_a_run_records_the_registry_in_its_order():
    """The landing (electro-hydraulic HLA, E-brake, aircraft model) records every registered signal, in order,
    with the registry's units."""
    twin = build_twin(resolve_inputs("landing-dry-55"))
    assert list(twin.signal_units) == list(SIG.REGISTRY)
    assert twin.signal_units == {s.name: s.unit for s in SIG.REGISTRY.values()}


def test_each_block_declares_what_the_registry_says():
    assert ElectroHydraulicHla.SIGNALS == SIG.of(SIG.HLA) and len(ElectroHydraulicHla.SIGNALS) == 11
    assert ElectromechanicalBrake.SIGNALS == SIG.of(SIG.BRAKE) and len(ElectromechanicalBrake.SIGNALS) == 14
    assert AIRCRAFT_SIGNALS == SIG.of(SIG.AIRCRAFT) and len(AIRCRAFT_SIGNALS) == 19
    assert all(SIG.REGISTRY[n].plant_output for n in loop.PLANT_SIGNALS)
    assert loop._TICK_HELD == ("phase", "force_cmd", "brake_cmd", "z_ref", "drum_motor_torque", "antiskid_cmd",
                               "fault_active", "protection_trip")


def test_every_signal_has_a_unit_a_group_a_rate_and_a_meaning():
    for s in SIG.REGISTRY.values():
        assert s.unit and s.doc and s.rate in ("step", "tick") and (s.group or s.name == "time"), s
    assert SIG.group("an_old_column") == "other" and SIG.group("q_new_joint") == "joints"
    assert "time" not in SIG.groups(["time", "p1"]) and SIG.groups(["p1"]) == {"p1": "hydraulics"}
    for _, names in SIG.VIEWS:
        assert all(n in SIG.REGISTRY for n in names)


def test_the_signal_list_in_docs_is_current():
    assert DOC.read_text() == SIG.markdown(), "regenerate: python -m elisa_twin.sim.signals > docs/signals.md"
