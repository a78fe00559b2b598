"""Brake disk stack: the actuators' pad contacts, the translating disks on their return spring, and the
stick/slip friction torque on the wheel (eq. 14).

Paper: De Martin, Jacazio, Sorli, Aerospace 2022, 9, 114, §2.5 and eq. 14.

Pad contact of actuator i (viscoelastic backlash, compressive only; PadContactParams):

    delta_i = x_rs,i - x_eb - g0          (g0 initial pad gap, running clearance)       [m]
    F_i = max(0, k_pad delta_i + c_pad (v_rs,i - v_eb))   if delta_i > 0, else 0          [N]

Translating disks (pressure plate and the moving part of the heat sink, mass m_eb, position
x_eb >= 0 from their retracted stop; BrakeStackParams):

    m_eb dv_eb/dt = F_n - F_ret(x_eb, v_eb),   F_n = sum_i F_i  (clamp force)
    F_ret = F* + k_eb x_eb + c_eb v_eb                 x_eb >= 0  (return spring, preload F*)
          = F* + k_stop x_eb + c_stop v_eb             x_eb <  0  (retracted stop, penalty)

At rest the disks sit on the stop at x_eb = -F*/k_stop (stack_rest_position, ~0.4 um). How the
paper is read: eq. 14 gives no separate law for the disk pack, so k_eb lumps the return spring and
the axial compliance of the heat sink and torque tube against the backing plate; F* is the
return-spring preload to overcome before the disks move. The clamp force on the friction faces is
F_n = sum of the four actuator forces, the paper's "F_n" in the first line of eq. 14.

Friction torque on the wheel, eq. 14 (returned with the sign of a torque on the wheel, positive
in the sense of positive omega_wheel):

    C_slide = f_eb  F_n r_eff N_faces,   C_stick = f_eb* F_n r_eff N_faces              [N m]
    |omega| >  omega_stick (turning):  T_brk = -C_slide sign(omega)      (sliding, opposes rotation)
    |omega| <= omega_stick (stopped):  T_brk = -sign(T_other) min(C_stick, |T_other|)

How eq. 14's mixed notation is read: in "f_eb F_n" F_n is the clamp force and the lever
r_eff N_faces (mean friction radius times number of friction faces) is implied; in the second
argument of min(), F_n is the *tire* normal force of eq. 8-9 and
F_n mu [D_w/2 - (x_leg - x_rw)] sign(lambda) - F_n u tanh(theta_dot_w) is the tire traction torque
minus the rolling resistance, i.e. the net torque T_other that the rest of the wheel sees. So when
the wheel is stopped the brake supplies exactly the torque that keeps it stopped, up to its
adhering capacity; above it the wheel breaks away (net torque T_other - C_stick sign(T_other)).

Caller with an explicit integrator (wheel inertia I_w, step dt), every step:
    1. T_other = tire torque - rolling resistance - bearing drag (everything but the brake);
    2. T_brk = brake_torque_hold(F_n, omega, T_other, I_w/dt, p)   (or brake_torque for eq. 14
       verbatim); 3. omega += dt (T_other + T_brk)/I_w.
brake_torque_hold adds the residual speed I_w omega/dt to the torque to cancel in stick, and, when
sliding at a speed the kinetic brake can cancel within this step, lands omega exactly on 0 instead
of reversing it. Then stick holds the wheel exactly (omega stays 0.0) whenever
|T_other| <= C_stick, and slips otherwise. With brake_torque (no inertia term) the wheel is held
with its residual speed |omega| <= omega_stick; choose omega_stick >= C_stick dt / I_w so a sliding
step cannot jump across the stick band.

Inputs/outputs: positions [m], speeds [m/s], forces [N], omega [rad/s], torques [N m].

Kernels (pad p = PadContactParams.as_array(), PAD_*; stack p = BrakeStackParams.as_array(), STK_*):
    pad_force(x_rs, v_rs, x_eb, v_eb, p_pad) -> F_i
    stack_restraint(x_eb, v_eb, p) -> F_ret;  stack_acceleration(f_n, x_eb, v_eb, p) -> dv_eb/dt
    sliding_capacity(f_n, p), adhering_capacity(f_n, p) -> [N m]
    brake_torque(f_n, omega_wheel, t_other, p) -> T_brk;  brake_torque_hold(..., inertia_over_dt, p)
    brake_mode(f_n, omega_wheel, t_other, p) -> 0 sliding, 1 stick, 2 breakaway from standstill
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from ..layout import Layout
from ._validation import check_fields

__all__ = [
    "PAD_GAP", "PAD_K", "PAD_C", "PAD_N_PARAMS", "PadContactParams",
    "STK_M_EB", "STK_K_EB", "STK_F_PRELOAD", "STK_C_EB", "STK_K_STOP", "STK_C_STOP", "STK_F_EB",
    "STK_F_EB_STAR", "STK_R_EFF", "STK_N_FACES", "STK_OMEGA_STICK", "STK_N_PARAMS",
    "BrakeStackParams", "pad_force", "stack_restraint", "stack_acceleration", "stack_rest_position",
    "sliding_capacity", "adhering_capacity", "brake_torque", "brake_torque_hold", "brake_mode",
    "MODE_SLIDING", "MODE_STICK", "MODE_BREAKAWAY",
]

MODE_SLIDING = 0
MODE_STICK = 1
MODE_BREAKAWAY = 2


@dataclass(frozen=True)
class PadContactParams:
    """One actuator's contact with the disks: gap initial pad gap [m] (>= 0); k_pad contact
    stiffness (puck, insulator, local plate) [N/m]; c_pad contact damping [N s/m] (>= 0)."""

    gap: float
    k_pad: float
    c_pad: float

    def __post_init__(self) -> None:
        check_fields(self, nonneg=("gap", "c_pad"))

    @classmethod
    def baseline(cls) -> "PadContactParams":
        return cls(
            gap=0.5e-3,        # running clearance per actuator, 0.5-1 mm class for multi-disk aircraft brakes
            k_pad=1.0e8,       # puck + insulator + pressure-plate bending: 0.1 mm at 10 kN
            c_pad=600.0,       # ~5 % damping of the ram on its contact (0.4 kg)
        )

    def as_array(self) -> np.ndarray:
        return PAD.pack(self)


# PadContactParams.as_array() layout and its index constants
PAD = Layout.of(PadContactParams)
PAD_GAP = PAD["gap"]          # m, initial pad gap
PAD_K = PAD["k_pad"]          # N/m, contact stiffness
PAD_C = PAD["c_pad"]          # N s/m, contact damping
PAD_N_PARAMS = PAD.n


@dataclass(frozen=True)
class BrakeStackParams:
    """m_eb translating disk mass [kg]; k_eb return spring + stack axial stiffness [N/m]; f_preload
    return-spring preload F* [N] (>= 0); c_eb stack damping [N s/m] (>= 0); k_stop, c_stop
    retracted-stop penalty [N/m], [N s/m] (c_stop >= 0); f_eb sliding and f_eb_star adhering friction
    coefficients [-] (f_eb_star >= f_eb); r_eff mean friction radius [m]; n_faces number of friction
    faces [-] (whole); omega_stick standstill threshold of the wheel speed [rad/s]."""

    m_eb: float
    k_eb: float
    f_preload: float
    c_eb: float
    k_stop: float
    c_stop: float
    f_eb: float
    f_eb_star: float
    r_eff: float
    n_faces: float
    omega_stick: float

    def __post_init__(self) -> None:
        check_fields(self, nonneg=("f_preload", "c_eb", "c_stop"), integer=("n_faces",))
        if self.f_eb_star < self.f_eb:
            raise ValueError(f"BrakeStackParams.f_eb_star must be >= f_eb = {self.f_eb!r}, got {self.f_eb_star!r}")

    @classmethod
    def baseline(cls) -> "BrakeStackParams":
        return cls(
            m_eb=4.0,          # pressure plate + moving rotors/stators of a 2-rotor brake of a ~6 t aircraft [kg]
            k_eb=8.0e7,        # heat sink + torque tube axial compliance: 0.5 mm at the 40 kN full clamp
            f_preload=400.0,   # four return springs of ~100 N preload
            c_eb=3000.0,       # ~10 % damping of the disks on k_eb (4 kg)
            k_stop=1.0e9,      # stiff retracted stop (penalty; rest 0.4 um inside it)
            c_stop=5000.0,     # well damped stop
            f_eb=0.35,         # sliding friction, steel/sintered or carbon-carbon 0.25-0.45 (brake class)
            f_eb_star=0.40,    # adhering (static) friction, ~15 % above sliding
            r_eff=0.10,        # mean friction radius, disks ~0.25 m OD / 0.15 m ID, a 6 t-class main-wheel brake
            n_faces=4.0,       # 2 rotors -> 4 friction faces; full clamp 40 kN: 0.35*40e3*0.1*4 = 5.6 kN m
            omega_stick=0.05,  # "stopped" below 0.05 rad/s (12 mm/s at the 0.25 m tire radius)
        )

    def as_array(self) -> np.ndarray:
        return STK.pack(self)

    @property
    def torque_per_newton(self) -> float:
        """Sliding torque per newton of clamp force, f_eb r_eff N_faces [N m/N]."""
        return self.f_eb * self.r_eff * self.n_faces

    def clamp_for_torque(self, torque: float) -> float:
        """Clamp force F_n [N] that gives the sliding torque `torque` [N m]."""
        return max(torque, 0.0) / self.torque_per_newton


# BrakeStackParams.as_array() layout and its index constants
STK = Layout.of(BrakeStackParams)
STK_M_EB = STK["m_eb"]                # kg, translating disk mass
STK_K_EB = STK["k_eb"]                # N/m, return spring + stack axial stiffness
STK_F_PRELOAD = STK["f_preload"]      # N, return-spring preload F*
STK_C_EB = STK["c_eb"]                # N s/m, stack damping
STK_K_STOP = STK["k_stop"]            # N/m, retracted-stop penalty stiffness
STK_C_STOP = STK["c_stop"]            # N s/m, retracted-stop penalty damping
STK_F_EB = STK["f_eb"]                # -, sliding friction coefficient
STK_F_EB_STAR = STK["f_eb_star"]      # -, adhering friction coefficient
STK_R_EFF = STK["r_eff"]              # m, mean friction radius
STK_N_FACES = STK["n_faces"]          # -, number of friction faces
STK_OMEGA_STICK = STK["omega_stick"]  # rad/s, standstill threshold of the wheel speed
STK_N_PARAMS = STK.n


@njit(cache=True)
def pad_force(x_rs, v_rs, x_eb, v_eb, p_pad):
    """Viscoelastic backlash force of one actuator on the disks [N] (>= 0)."""
    delta = x_rs - x_eb - p_pad[PAD_GAP]
    if delta > 0.0:
        f = p_pad[PAD_K] * delta + p_pad[PAD_C] * (v_rs - v_eb)
        if f > 0.0:
            return f
    return 0.0


@njit(cache=True)
def stack_restraint(x_eb, v_eb, p):
    """Return spring (preload F*) or retracted stop force on the disks [N], opposing x_eb > 0."""
    if x_eb >= 0.0:
        return p[STK_F_PRELOAD] + p[STK_K_EB] * x_eb + p[STK_C_EB] * v_eb
    return p[STK_F_PRELOAD] + p[STK_K_STOP] * x_eb + p[STK_C_STOP] * v_eb


@njit(cache=True)
def stack_acceleration(f_n, x_eb, v_eb, p):
    """dv_eb/dt = (F_n - F_ret) / m_eb [m/s^2]."""
    return (f_n - stack_restraint(x_eb, v_eb, p)) / p[STK_M_EB]


@njit(cache=True)
def stack_rest_position(p):
    """Rest position of the disks on their stop, -F*/k_stop [m]."""
    return -p[STK_F_PRELOAD] / p[STK_K_STOP]


@njit(cache=True)
def sliding_capacity(f_n, p):
    """f_eb F_n r_eff N_faces [N m] (F_n clamp force, >= 0)."""
    return p[STK_F_EB] * max(f_n, 0.0) * p[STK_R_EFF] * p[STK_N_FACES]


@njit(cache=True)
def adhering_capacity(f_n, p):
    """f_eb* F_n r_eff N_faces [N m]."""
    return p[STK_F_EB_STAR] * max(f_n, 0.0) * p[STK_R_EFF] * p[STK_N_FACES]


@njit(cache=True)
def brake_torque(f_n, omega_wheel, t_other, p):
    """Eq. 14: brake torque on the wheel [N m] (sign of a torque in the sense of omega_wheel).

    f_n clamp force [N]; omega_wheel [rad/s]; t_other net torque on the wheel from everything
    else (tire traction minus rolling resistance) [N m].
    """
    if abs(omega_wheel) > p[STK_OMEGA_STICK]:
        c = sliding_capacity(f_n, p)
        return -c if omega_wheel > 0.0 else c
    c = adhering_capacity(f_n, p)
    return -min(max(t_other, -c), c)


@njit(cache=True)
def brake_torque_hold(f_n, omega_wheel, t_other, inertia_over_dt, p):
    """Eq. 14 for an explicit integrator of step dt: as brake_torque, plus the residual speed
    I_w omega/dt in the torque cancelled at standstill, and an exact landing on omega = 0 when the
    sliding capacity can stop the wheel within the step. inertia_over_dt = I_w/dt [N m s/rad]."""
    t_stop = -(t_other + inertia_over_dt * omega_wheel)     # torque that gives omega_new = 0
    if abs(omega_wheel) > p[STK_OMEGA_STICK]:
        c = sliding_capacity(f_n, p)
        if inertia_over_dt > 0.0 and abs(t_stop) <= c and t_stop * omega_wheel < 0.0:
            return t_stop
        return -c if omega_wheel > 0.0 else c
    c = adhering_capacity(f_n, p)
    return min(max(t_stop, -c), c)


@njit(cache=True)
def brake_mode(f_n, omega_wheel, t_other, p):
    """0 sliding (wheel turning), 1 stick (stopped and held), 2 breakaway (stopped, |T_other| > C_stick)."""
    if abs(omega_wheel) > p[STK_OMEGA_STICK]:
        return MODE_SLIDING
    if abs(t_other) <= adhering_capacity(f_n, p):
        return MODE_STICK
    return MODE_BREAKAWAY
