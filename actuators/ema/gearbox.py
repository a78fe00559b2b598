"""Gear pair (reduction gearbox) of one EMA between the motor shaft and the ball-screw shaft, eq. 13.

Paper: De Martin, Jacazio, Sorli, Aerospace 2022, 9, 114, eq. 13 and the sentence after it
("the friction torque is computed as the sum of three components: one dependent on the acting
load, one related to the viscous friction, and a drag torque component").

    I_gb domega_gb/dt = k_m (theta_m - theta_gb) + c_m (omega_m - omega_gb) - T_mesh / tau - T_fr,gb
    T_mesh = k_gb (theta_gb/tau - theta_rs) + c_gb (omega_gb/tau - omega_rs)        [N m]
    T_fr,gb = (1/eta_gb - 1) |T_mesh / tau| tanh(omega_gb/omega_s)                    (load)
            + c_v omega_gb                                                            (viscous)
            + T_drag tanh(omega_gb/omega_s)                                           (drag)

How eq. 13 is read: the paper writes k_gb (theta_gb - theta_rs) with theta_gb on the motor side and
theta_rs on the screw side, which only balances dimensionally once the input angle is reduced to
the output, theta_gb/tau. k_gb, c_gb are the mesh plus output-shaft torsional stiffness and
damping on the screw side; the mesh torque T_mesh drives the screw and reacts on the input as
T_mesh/tau (the paper's 1/tau factor). The load-dependent term makes the forward efficiency
eta_gb exactly: at steady forward speed the input torque is T_mesh/(tau eta_gb). tanh(omega/omega_s)
is the regularised sign (friction vanishes at standstill, no stick-slip state).

Inputs: angles [rad], speeds [rad/s], T_shaft [N m] from the motor (bldc_motor.rotor_acceleration).
Outputs: T_mesh [N m] (screw side), T_fr,gb [N m] (input side), domega_gb/dt [rad/s^2].

Kernels (p = GearboxParams.as_array(), GB_* indices):
    mesh_torque(theta_gb, omega_gb, theta_rs, omega_rs, p) -> T_mesh
    friction_torque(t_mesh, omega_gb, p) -> T_fr,gb
    gear_acceleration(t_shaft, t_mesh, omega_gb, p) -> domega_gb/dt
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..layout import Layout
from ._validation import check_fields

__all__ = [
    "GB_RATIO", "GB_I_GB", "GB_K_GB", "GB_C_GB", "GB_ETA", "GB_C_V", "GB_T_DRAG", "GB_OMEGA_S",
    "GB_N_PARAMS", "GearboxParams", "mesh_torque", "friction_torque", "gear_acceleration",
]


@dataclass(frozen=True)
class GearboxParams:
    """ratio tau = omega_gb/omega_rs [-] (> 0); i_gb input-side inertia [kg m^2]; k_gb mesh
    stiffness on the output side [N m/rad]; c_gb its damping [N m s/rad] (>= 0); eta_gb forward
    efficiency (0, 1]; c_v viscous friction on the input [N m s/rad] (>= 0); t_drag no-load drag
    torque [N m] (>= 0); omega_s sign-regularisation speed on the input [rad/s]."""

    ratio: float
    i_gb: float
    k_gb: float
    c_gb: float
    eta_gb: float
    c_v: float
    t_drag: float
    omega_s: float

    def __post_init__(self) -> None:
        check_fields(self, nonneg=("c_gb", "c_v", "t_drag"), unit=("eta_gb",))

    @classmethod
    def baseline(cls) -> "GearboxParams":
        return cls(
            ratio=6.0,         # one planetary stage; with the 2 mm lead, 10 kN needs 0.62 N m (3 A) at the motor
            i_gb=4.0e-6,       # sun gear + input shaft + coupling half [kg m^2]
            k_gb=5000.0,       # small planetary stage torsional stiffness at the output [N m/rad]
            c_gb=0.03,         # ~5 % damping of the mesh mode (reduced inertia ~1.4e-5 kg m^2)
            eta_gb=0.95,       # single planetary stage with bearings (97-98 % mesh)
            c_v=1.0e-5,        # grease churning on the input: 9 mN m at 900 rad/s
            t_drag=5.0e-3,     # no-load running torque of a small greased stage + seal [N m]
            omega_s=10.0,      # regularised sign: friction fully on above ~2 rpm at the motor (1 mm/s at the ram)
        )

    def as_array(self) -> np.ndarray:
        return GB.pack(self)


# GearboxParams.as_array() layout and its index constants
GB = Layout.of(GearboxParams)
GB_RATIO = GB["ratio"]        # -, tau = omega_gb/omega_rs
GB_I_GB = GB["i_gb"]          # kg m^2, input-side inertia
GB_K_GB = GB["k_gb"]          # N m/rad, mesh stiffness on the output side
GB_C_GB = GB["c_gb"]          # N m s/rad, mesh damping
GB_ETA = GB["eta_gb"]         # -, forward efficiency
GB_C_V = GB["c_v"]            # N m s/rad, viscous friction on the input
GB_T_DRAG = GB["t_drag"]      # N m, no-load drag torque
GB_OMEGA_S = GB["omega_s"]    # rad/s, sign-regularisation speed on the input
GB_N_PARAMS = GB.n


@njit(cache=True)
def mesh_torque(theta_gb, omega_gb, theta_rs, omega_rs, p):
    """T_mesh = k_gb (theta_gb/tau - theta_rs) + c_gb (omega_gb/tau - omega_rs) [N m], screw side."""
    tau = p[GB_RATIO]
    return p[GB_K_GB] * (theta_gb / tau - theta_rs) + p[GB_C_GB] * (omega_gb / tau - omega_rs)


@njit(cache=True)
def friction_torque(t_mesh, omega_gb, p):
    """T_fr,gb [N m] on the input shaft: load-dependent + viscous + drag, opposing omega_gb."""
    sgn = math.tanh(omega_gb / p[GB_OMEGA_S])
    load = (1.0 / p[GB_ETA] - 1.0) * abs(t_mesh / p[GB_RATIO])
    return (load + p[GB_T_DRAG]) * sgn + p[GB_C_V] * omega_gb


@njit(cache=True)
def gear_acceleration(t_shaft, t_mesh, omega_gb, p):
    """Eq. 13: domega_gb/dt = (T_shaft - T_mesh/tau - T_fr,gb) / I_gb [rad/s^2]."""
    t_fr = friction_torque(t_mesh, omega_gb, p)
    return (t_shaft - t_mesh / p[GB_RATIO] - t_fr) / p[GB_I_GB]
