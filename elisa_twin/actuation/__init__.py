"""Actuator components behind the loop's small interfaces (docs/design.md §2 rule 3).

A load actuator (the HLA with its rig controls) and a brake each offer:

    reset()                                  -> None
    control(t, ..., meas)                    at the controller period, result held
    step(dt, meas) -> float                  every base step: force [N] or torque [N m]
    SIGNALS: dict[name, unit]                extra signals it records, and
    signal_values() -> tuple                 their values now, in that order

`LoadActuator.control(t, force_cmd, z_ref, z_ref_rate, meas)` takes the force command and the
position set of the modulating loop; `Brake.control(t, brake_cmd, meas)` the torque demand. The
ideal components here are the characterization options; the electro-hydraulic HLA
and the E-brake plug in behind the same calls.
"""

from __future__ import annotations

from ..params import Rig
from .electrohydraulic_hla import ElectroHydraulicHla
from .electromechanical_brake import ElectromechanicalBrake
from .ideal_brake import IdealBrake
from .ideal_hla import IdealHla


def make_load_actuator(rig: Rig, moving_weight: float):
    if rig.hla.model == "ideal":
        return IdealHla(rig.hla, moving_weight, rig.simulation.gravity)
    if rig.hla.model == "electrohydraulic":
        return ElectroHydraulicHla(rig, moving_weight)
    raise ValueError(f"unknown hla.model {rig.hla.model!r}")


def make_brake(rig: Rig):
    if rig.brake.model == "ideal":
        return IdealBrake(rig.brake)
    if rig.brake.model == "electromechanical":
        return ElectromechanicalBrake(rig)
    raise ValueError(f"unknown brake.model {rig.brake.model!r}")


__all__ = ["ElectroHydraulicHla", "ElectromechanicalBrake", "IdealBrake", "IdealHla", "make_brake", "make_load_actuator"]
