"""The twin driven tick by tick (Twin.reset / step / advance_to / set_input / outputs): the same bits as
`run`, named inputs over the scenario's commands, clear errors."""

from __future__ import annotations

import numpy as np
import pytest

from elisa_twin.analysis.closed_loop import sine_scenario
from elisa_twin.sim.loop import Twin
from elisa_twin.model.params import load_rig
from elisa_twin.io.run import resolve_inputs


def _twin(duration=2.6, **kw):
    inp = resolve_inputs("landing-dry-55")
    return Twin(inp.rig, inp.scenario.model_copy(update={"duration": duration}), **kw)


def test_stepping_tick_by_tick_gives_runs_bits():
    """landing-dry-55 through touchdown (2.08 s) and the set switch: run() on the Python inner loop and
    reset() + step(1) to the end + advance_to(duration) give every signal and event bit for bit; the
    stepped run stops at its duration."""
    ref = _twin(inner_loop="python").run(progress=False)
    tw = _twin()
    tw.reset()
    n = 0
    while tw.time < 2.6 - 1e-9:
        out = tw.step()
        n += 1
    last = tw.advance_to(2.6)
    got = tw.result()
    assert n == 2600 and out["time"] == pytest.approx(2.599, abs=1e-12) and last["time"] == pytest.approx(2.6)
    assert got.signals.keys() == ref.signals.keys()
    for name in ref.signals:
        assert np.array_equal(got.signals[name], ref.signals[name]), name
    assert got.events == ref.events and "touchdown" in got.events
    with pytest.raises(RuntimeError, match="has ended"):
        tw.step()


def test_steps_off_the_tick_mix_both_inner_loops_and_keep_runs_bits():
    """advance_to between ticks runs Python steps to the next tick, then the compiled loop takes over; a
    stepped run of such pieces through touchdown equals run() bit for bit, with the same step count."""
    ref = _twin().run(progress=False)
    tw = _twin()
    tw.reset()
    for t in (0.00037, 0.0004, 0.5, 1.23456, 2.0811, 2.0812):
        tw.advance_to(t)
    tw.step(3)
    assert tw.last_inner_loop == "compiled"
    tw.advance_to(2.6)
    got = tw.result()
    assert got.steps == ref.steps and got.events == ref.events
    for name in ref.signals:
        assert np.array_equal(got.signals[name], ref.signals[name]), name


def test_step_and_advance_to_agree_and_reset_starts_over():
    tw = _twin(0.5)
    tw.reset()
    a = tw.step(250)
    b = tw.advance_to(0.4)
    tw.reset()
    assert tw.outputs() == {} and tw.time == 0.0
    assert tw.step(250) == a and tw.advance_to(0.4) == b


def test_inputs_replace_the_scenarios_commands():
    """On the locked fixture at 0 kN: force_cmd = 10 kN makes the load cell follow within 1 % after 0.5 s
    (it reads what the force loop regulates); given back (None), the scenario's set returns; valve_cmd
    puts the HLA in open loop with that valve command (the paper's rig: no compensation adds to it)."""
    rig = load_rig("e-lisa-paper", {"platform.fixture": "locked"})
    tw = Twin(rig, sine_scenario(rig, 0.0, 1.0, 1.0, 2.0))
    tw.reset()
    tw.step(100)
    tw.set_input("force_cmd", 10e3)
    out = tw.step(500)
    assert out["force_cmd"] == 10e3 and abs(out["load_cell_force"] - 10e3) < 100.0
    tw.set_input("force_cmd", None)
    out = tw.step(500)
    assert abs(out["force_cmd"]) < 1.0 and abs(out["load_cell_force"]) < 300.0
    tw.set_input("valve_cmd", 0.05)
    out = tw.step(5)
    assert out["valve_cmd"] == pytest.approx(0.05, abs=1e-12)
    tw.set_input("valve_cmd", None)
    assert tw.hla.open_loop is False and tw.hla.injection is None


def test_stepping_errors_are_clear():
    tw = _twin(0.1)
    with pytest.raises(RuntimeError, match="reset"):
        tw.step()
    tw.reset()
    with pytest.raises(ValueError, match="unknown input 'thrust'"):
        tw.set_input("thrust", 1.0)
    with pytest.raises(ValueError, match="finite"):
        tw.set_input("force_cmd", float("nan"))
    with pytest.raises(ValueError, match="ticks"):
        tw.step(0)
    ideal = load_rig("ideal-hla")
    with pytest.raises(ValueError, match="electro-hydraulic"):
        Twin(ideal, sine_scenario(ideal, 30e3, 1.0, 1.0, 0.1)).set_input("valve_cmd", 0.1)


def test_the_inputs_are_declared_with_their_units():
    """Each stepping input has an SI unit (the spelling of units.py) and a meaning; one that is also a
    recorded signal carries the registry's unit."""
    from elisa_twin.model.units import to_si
    from elisa_twin.sim.loop import TWIN_INPUTS
    from elisa_twin.sim.signals import REGISTRY
    assert set(TWIN_INPUTS) == {"force_cmd", "brake_cmd", "drum_speed_set", "valve_cmd"}
    for name, (unit, meaning) in TWIN_INPUTS.items():
        assert meaning and (unit == "-" or to_si(f"1 {unit}", unit) == 1.0), name
        if name in REGISTRY:
            assert REGISTRY[name].unit == unit, name
