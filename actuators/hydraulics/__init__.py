"""Electro-hydraulic load actuator (HLA) of the E-LISA rig: fluid, orifice, servovalve, cylinder,
seal friction and the compiled substep kernel (paper eq. 5-6). numpy/numba only; see README.md.
"""

from .actuator import (
    DT_BASE,
    N_OUT,
    N_PARAMS,
    N_STATE,
    N_SUB_DEFAULT,
    OUT_F_FRICTION,
    OUT_F_HYD,
    OUT_FORCE,
    OUT_P1,
    OUT_P2,
    OUT_Q1,
    OUT_Q2,
    OUT_QBP,
    OUT_QLI,
    OUT_SPOOL,
    S_P1,
    S_P2,
    S_PILOT,
    S_PILOT_RATE,
    S_SPOOL,
    S_Z,
    HlaParams,
    hla_substeps,
    hydraulic_force,
    initial_state,
    new_output,
    rest_state_for_force,
    static_force,
    steady_pressures,
)
from .actuator import baseline as baseline_hla
from .cylinder import Cylinder
from .fluid import Fluid
from .orifice import Orifice
from .seal_friction import SealFriction
from .servovalve import Servovalve

__all__ = [
    "Cylinder", "Fluid", "HlaParams", "Orifice", "SealFriction", "Servovalve",
    "baseline_hla", "hla_substeps", "hydraulic_force", "initial_state", "new_output",
    "rest_state_for_force", "static_force", "steady_pressures",
    "DT_BASE", "N_SUB_DEFAULT", "N_OUT", "N_PARAMS", "N_STATE",
    "OUT_FORCE", "OUT_P1", "OUT_P2", "OUT_Q1", "OUT_Q2", "OUT_QBP", "OUT_SPOOL", "OUT_F_HYD",
    "OUT_F_FRICTION", "OUT_QLI",
    "S_PILOT", "S_PILOT_RATE", "S_SPOOL", "S_P1", "S_P2", "S_Z",
]
