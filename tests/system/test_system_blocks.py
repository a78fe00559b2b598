"""Every actuator block the loop can be given satisfies its declared interface (actuation/blocks.py)."""

from __future__ import annotations

import pytest

from elisa_twin.sim import signals as SIG
from elisa_twin.actuation import Brake, LoadActuator, make_brake, make_load_actuator
from elisa_twin.sim.kernels import kernel_of
from elisa_twin.model.params import load_rig


@pytest.mark.parametrize("sets", [{}, {"hla.model": "ideal"}, {"brake.model": "ideal"}],
                         ids=["electro-hydraulic HLA, E-brake", "ideal HLA", "ideal brake"])
def test_the_blocks_satisfy_their_interfaces(sets):
    rig = load_rig("baseline", sets)
    hla, brake = make_load_actuator(rig, 3.5e3), make_brake(rig)
    assert isinstance(hla, LoadActuator), type(hla).__name__
    assert isinstance(brake, Brake), type(brake).__name__
    for block in (hla, brake):
        assert kernel_of(block) is not None, type(block).__name__
        n_step, n_tick = len(block.step_signal_values()), len(block.tick_signal_values())
        # SIGNALS: the step-rate ones (RECORD) first, then the tick-rate ones, as the registry declares them
        assert [SIG.REGISTRY[n].rate for n in block.SIGNALS] == ["step"] * n_step + ["tick"] * n_tick


def test_an_object_missing_a_call_is_not_a_block():
    class NoStep:
        SIGNALS: dict = {}
        torque = 0.0

        def reset(self): ...

        def control(self, t, brake_cmd, meas): ...

        def limit_summary(self): ...

        def step_signal_values(self): return []

        def tick_signal_values(self): return ()

    assert not isinstance(NoStep(), Brake)
