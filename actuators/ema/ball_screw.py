"""Ball screw of one EMA: rotating screw and translating nut/ram joined along the lead (2 DOF).

Paper: De Martin, Jacazio, Sorli, Aerospace 2022, 9, 114, §2.5 after eq. 13 ("the power-screw is
modeled as two-degrees of freedom elements, where the rotating part is connected to the
translating element through a viscoelastic element"); efficiency after Budynas & Nisbett,
*Shigley's Mechanical Engineering Design*, §8-2, and ball-screw catalogues (eta 0.85-0.95).

    F_s = k_s (theta_rs l/(2 pi) - x_rs) + c_s (omega_rs l/(2 pi) - v_rs)           [N]
    I_rs domega_rs/dt = T_mesh - F_s l/(2 pi) - T_fr,s
    T_fr,s = (1/eta_s - 1) |F_s| l/(2 pi) tanh(omega_rs/omega_s) + c_vr omega_rs        [N m]
    m_rs dv_rs/dt = F_s - F_pad - c_vx v_rs

l lead [m/rev]; k_s, c_s axial stiffness/damping of nut, balls, screw and thrust bearing in
series; T_mesh from gearbox.mesh_torque; F_pad the contact force of the ram on the brake stack
(brake_stack.pad_force), positive compressive. The load-dependent friction makes the forward
efficiency eta_s exactly (input torque F l/(2 pi eta_s) at steady speed); the same friction opposes
back-driving (reverse efficiency 2 - 1/eta_s), and vanishes at standstill through the regularised
sign. x_rs > 0 is the ram advancing towards the disks.

Inputs/outputs: angles [rad], speeds [rad/s], x [m], v [m/s], forces [N], torques [N m].

Kernels (p = BallScrewParams.as_array(), BS_* indices):
    screw_force(theta_rs, omega_rs, x_rs, v_rs, p) -> F_s
    friction_torque(f_s, omega_rs, p) -> T_fr,s
    screw_accelerations(t_mesh, f_s, f_pad, omega_rs, v_rs, p) -> (domega_rs/dt, dv_rs/dt)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..layout import Layout
from ._validation import check_fields

__all__ = [
    "BS_LEAD", "BS_I_RS", "BS_M_RS", "BS_K_S", "BS_C_S", "BS_ETA", "BS_C_VR", "BS_C_VX", "BS_OMEGA_S",
    "BS_N_PARAMS", "BallScrewParams", "screw_force", "friction_torque", "screw_accelerations",
]

_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class BallScrewParams:
    """lead [m/rev]; i_rs rotating inertia (screw + gear output) [kg m^2]; m_rs translating mass
    (nut, ram, puck) [kg]; k_s axial stiffness [N/m]; c_s axial damping [N s/m] (>= 0); eta_s
    forward efficiency (0, 1]; c_vr rotational viscous friction [N m s/rad] (>= 0); c_vx ram seal
    viscous friction [N s/m] (>= 0); omega_s sign-regularisation speed of the screw [rad/s]."""

    lead: float
    i_rs: float
    m_rs: float
    k_s: float
    c_s: float
    eta_s: float
    c_vr: float
    c_vx: float
    omega_s: float

    def __post_init__(self) -> None:
        check_fields(self, nonneg=("c_s", "c_vr", "c_vx"), unit=("eta_s",))

    @classmethod
    def baseline(cls) -> "BallScrewParams":
        return cls(
            lead=2.0e-3,       # 16x2 ball screw (static rating C0a ~ 15-20 kN > 13 kN peak); 10 kN -> 3.5 N m at the screw
            i_rs=1.5e-5,       # screw d16 x 60 mm (3e-6) + planet carrier/output gear (1.2e-5) [kg m^2]
            m_rs=0.4,          # ball nut + ram + insulating puck [kg]
            k_s=1.5e8,         # preloaded nut ~250 N/um in series with the thrust bearing ~400 N/um
            c_s=800.0,         # ~5 % damping of the ram mode (k_s + k_pad on 0.4 kg)
            eta_s=0.90,        # ground ball screw, forward efficiency 0.85-0.95 (catalogues)
            c_vr=1.0e-5,       # grease/ball recirculation drag on the screw [N m s/rad]
            c_vx=50.0,         # ram wiper seal, 1 N at 20 mm/s
            omega_s=10.0 / 6.0,  # = the gearbox's 10 rad/s at the motor through tau = 6 (same ram speed)
        )

    def as_array(self) -> np.ndarray:
        return BS.pack(self)


# BallScrewParams.as_array() layout and its index constants
BS = Layout.of(BallScrewParams)
BS_LEAD = BS["lead"]          # m/rev
BS_I_RS = BS["i_rs"]          # kg m^2, rotating inertia
BS_M_RS = BS["m_rs"]          # kg, translating mass
BS_K_S = BS["k_s"]            # N/m, axial stiffness
BS_C_S = BS["c_s"]            # N s/m, axial damping
BS_ETA = BS["eta_s"]          # -, forward efficiency
BS_C_VR = BS["c_vr"]          # N m s/rad, rotational viscous friction
BS_C_VX = BS["c_vx"]          # N s/m, ram seal viscous friction
BS_OMEGA_S = BS["omega_s"]    # rad/s, sign-regularisation speed of the screw
BS_N_PARAMS = BS.n


@njit(cache=True)
def screw_force(theta_rs, omega_rs, x_rs, v_rs, p):
    """F_s = k_s (theta l/2pi - x) + c_s (omega l/2pi - v) [N], pushing the ram forward."""
    a = p[BS_LEAD] / _TWO_PI
    return p[BS_K_S] * (theta_rs * a - x_rs) + p[BS_C_S] * (omega_rs * a - v_rs)


@njit(cache=True)
def friction_torque(f_s, omega_rs, p):
    """T_fr,s [N m] on the screw: (1/eta_s - 1) |F_s| l/2pi sign_reg(omega) + c_vr omega."""
    a = p[BS_LEAD] / _TWO_PI
    return (1.0 / p[BS_ETA] - 1.0) * abs(f_s) * a * math.tanh(omega_rs / p[BS_OMEGA_S]) + p[BS_C_VR] * omega_rs


@njit(cache=True)
def screw_accelerations(t_mesh, f_s, f_pad, omega_rs, v_rs, p):
    """(domega_rs/dt [rad/s^2], dv_rs/dt [m/s^2]) of the two screw DOF."""
    a = p[BS_LEAD] / _TWO_PI
    dw = (t_mesh - f_s * a - friction_torque(f_s, omega_rs, p)) / p[BS_I_RS]
    dv = (f_s - f_pad - p[BS_C_VX] * v_rs) / p[BS_M_RS]
    return dw, dv
