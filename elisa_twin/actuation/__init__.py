"""Actuator components behind the loop's two block interfaces (blocks.py: `LoadActuator`, `Brake`; docs/design.md
§2 rule 3). The ideal components here are the characterization options; the electro-hydraulic HLA and the
E-brake plug in behind the same calls; `make_load_actuator` / `make_brake` pick one by the rig's model key.
"""

from __future__ import annotations

from elisa_twin.model.params import Rig
from .blocks import Brake, LoadActuator
from .electrohydraulic_hla import ElectroHydraulicHla
from .electromechanical_brake import ElectromechanicalBrake
from .ideal_brake import IdealBrake
from .ideal_hla import IdealHla


def make_load_actuator(rig: Rig, moving_weight: float):
    if rig.hla.model == "ideal":
        return IdealHla(rig.hla, moving_weight, rig.simulation.gravity, rig.simulation.timestep)
    if rig.hla.model == "electrohydraulic":
        return ElectroHydraulicHla(rig, moving_weight)
    raise ValueError(f"unknown hla.model {rig.hla.model!r}")


def make_brake(rig: Rig):
    if rig.brake.model == "ideal":
        return IdealBrake(rig.brake)
    if rig.brake.model == "electromechanical":
        return ElectromechanicalBrake(rig)
    raise ValueError(f"unknown brake.model {rig.brake.model!r}")


__all__ = ["Brake", "LoadActuator", "ElectroHydraulicHla", "ElectromechanicalBrake", "IdealBrake", "IdealHla", "make_brake", "make_load_actuator"]
