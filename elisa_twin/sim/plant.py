"""Test-article forces on the MuJoCo state, one compiled call per base step.

Reads the rig's joint coordinates and rates, evaluates the tire-drum contact (eq. 8-10) and the
shock absorber, and writes the forces into the named actuators' controls:

    delta     = -(q_platform + q_leg_mount + s) + x_rw        tire deflection (reference pose: touching)
    delta_dot = -(v_platform + v_leg_mount + s_dot) + x_rw_dot
    F_n, f_t, ...  = transient_tire_forces(..., u, h)         normal force, tread deflection u -> traction
    F_sa = shock_absorber_force(s, s_dot, f_t, ...)           drag f_t loads the strut bearings

Traction (tire.py): with the tread-deflection model (default) the tread state u advances over the
base step h with the speeds at the step's start, after MuJoCo's velocity update (symplectic
order), and the force is explicit; the tread spring on the wheel, ~65 Hz at the rated load, is far below
the step's limit. With `tire.transient = false` (eq. 10's steady law) the traction is linearly
implicit instead: MuJoCo's tendon `tire_slip` (length rate v_rel = r_eff w_w - R w_d, its wheel
coefficient set to r_eff every step) receives the damping c = max(-df_t/dv_rel, 0), which
`implicitfast` integrates implicitly in MuJoCo < 4.2 (docs/dependencies.md), and the actuator adds
f_t + c v_rel.

Strut friction is linearly implicit the same way on the stroke DoF (dof_damping, implicit in every
MuJoCo version): damping c_f, actuator F_sa - c_f s_dot, c_f = dF_fric/ds_dot at the step's stroke
rate. Where the rate flips (its step-to-step change reverses sign and stays within STEEP_SPAN v_f),
c_f is instead the law's steepest slope between the last rate and this one (at the rate of
[s_dot_prev, s_dot] nearest 0: tanh' peaks at 0), which ends the period-2 oscillation a shallower
tangent allows. Measurements and the rejected variants: docs/strut.md.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from elisa_twin.test_article.shock_absorber import SA_FRICTION_VELOCITY, friction_damping, shock_absorber_force
from elisa_twin.test_article.tire import (
    TIRE_OMEGA_REF,
    TIRE_TRANSIENT,
    TIRE_U_ROLL,
    rolling_resistance_torque,
    tire_forces,
    transient_tire_forces,
)

# slots of the joint index arrays (order of mujoco_rig.JOINTS)
J_CYL, J_ROD, J_PLATFORM, J_LEG, J_STROKE, J_WHEEL, J_DRUM = range(7)
# slots of the actuator index array (order of mujoco_rig.ACTUATORS)
A_HLA, A_SHOCK, A_TIRE_N, A_TRACTION, A_WHEEL_RR, A_BRAKE, A_DRUM_RR, A_MOTOR = range(8)
# slots of the output array
(O_DELTA, O_FN, O_FT, O_MU, O_SLIP, O_REFF, O_FSA, O_FGAS, O_FHYD, O_FFRIC, O_VDRUM, O_VWHEEL,
 O_STROKE, O_STROKE_RATE, O_PLATFORM_Z, O_PLATFORM_V, O_HLA_STROKE, O_HLA_STROKE_RATE,
 O_WHEEL_SPEED, O_DRUM_SPEED, O_WHEEL_RR, O_DRUM_RR, O_LOAD_CELL, O_TREAD, O_KAPPA, N_OUT) = range(26)
# slots of the plant's state array (what persists between base steps)
S_TREAD, S_STROKE_RATE_PREV, S_STROKE_DV_PREV, N_STATE = range(4)
#: the steepest-slope rule applies while |s_dot - s_dot_prev| < STEEP_SPAN v_f (module docstring)
STEEP_SPAN = 4.0
# slots of the rig-constant array
R_DRUM_RADIUS, R_ATTACH_K, R_ATTACH_C, N_RIG = range(4)


@njit(cache=True)
def _stroke_friction_damping(s, s_dot, f_gas, f_t, sa_p, state, h):
    """The strut friction's implicit damping c_f = dF_fric/ds_dot at the stroke rate, or, where the rate
    flips (module docstring), the law's steepest slope between the last rate and this one; a step (h > 0)
    keeps this rate and its change for the next."""
    v_prev = state[S_STROKE_RATE_PREV]
    dv = s_dot - v_prev
    v_steep = s_dot
    if dv * state[S_STROKE_DV_PREV] < 0.0 and abs(dv) < STEEP_SPAN * sa_p[SA_FRICTION_VELOCITY]:   # a flip
        lo, hi = min(v_prev, s_dot), max(v_prev, s_dot)
        v_steep = 0.0 if lo <= 0.0 <= hi else (lo if lo > 0.0 else hi)  # the rate in [lo, hi] nearest 0
    if h > 0.0:
        state[S_STROKE_RATE_PREV] = s_dot
        state[S_STROKE_DV_PREV] = dv
    return friction_damping(s, v_steep, f_gas, f_t, sa_p)


@njit(cache=True)
def plant_step(qpos, qvel, ctrl, qadr, vadr, cadr, tendon_damping, dof_damping, wrap_prm, slip_tendon, slip_wrap,
               rig_p, sa_p, tire_p, state, h, x_rw, x_rw_dot, out):
    """Advance the plant's own states (`state`: the tread deflection, the last stroke rate) over the base step h [s]
    (0: evaluate only), evaluate the test-article forces at the current state and write them into
    `ctrl` (and the implicit dampings into `tendon_damping`, `dof_damping`).

    The load cell sits in the rod-platform attachment: its force (> 0 pushing the platform down) is
    -(k (q_rod - q_platform) + c (v_rod - v_platform)) with the attachment's stiffness and damping.
    """
    drum_radius = rig_p[R_DRUM_RADIUS]
    q_pl = qpos[qadr[J_PLATFORM]]
    q_leg = qpos[qadr[J_LEG]]
    s = qpos[qadr[J_STROKE]]
    v_pl = qvel[vadr[J_PLATFORM]]
    v_leg = qvel[vadr[J_LEG]]
    s_dot = qvel[vadr[J_STROKE]]
    w_w = qvel[vadr[J_WHEEL]]
    w_d = qvel[vadr[J_DRUM]]

    delta = -(q_pl + q_leg + s) + x_rw
    delta_dot = -(v_pl + v_leg + s_dot) + x_rw_dot
    if tire_p[TIRE_TRANSIENT] != 0.0:
        f_n, f_t, mu, lam, r_eff, tread, kappa = transient_tire_forces(delta, delta_dot, w_w, w_d, state[S_TREAD],
                                                                        h, tire_p)
        state[S_TREAD] = tread
        dft = 0.0
    else:
        f_n, f_t, mu, lam, r_eff, dft = tire_forces(delta, delta_dot, w_w, w_d, tire_p)
        tread = kappa = 0.0
    f_sa, f_gas, f_hyd, f_fric = shock_absorber_force(s, s_dot, f_t, sa_p)
    c_f = _stroke_friction_damping(s, s_dot, f_gas, f_t, sa_p, state, h)
    dof_damping[vadr[J_STROKE]] = c_f
    u, w_ref = tire_p[TIRE_U_ROLL], tire_p[TIRE_OMEGA_REF]
    t_wrr = -rolling_resistance_torque(f_n, w_w, u, w_ref)
    t_drr = -rolling_resistance_torque(f_n, w_d, u, w_ref)

    c = -dft if dft < 0.0 else 0.0
    wrap_prm[slip_wrap] = r_eff
    tendon_damping[slip_tendon] = c
    v_rel = r_eff * w_w - drum_radius * w_d

    ctrl[cadr[A_SHOCK]] = f_sa - c_f * s_dot
    ctrl[cadr[A_TIRE_N]] = f_n
    ctrl[cadr[A_TRACTION]] = f_t + c * v_rel
    ctrl[cadr[A_WHEEL_RR]] = t_wrr
    ctrl[cadr[A_DRUM_RR]] = t_drr

    out[O_DELTA] = delta
    out[O_FN] = f_n
    out[O_FT] = f_t
    out[O_MU] = mu
    out[O_SLIP] = lam
    out[O_REFF] = r_eff
    out[O_FSA] = f_sa
    out[O_FGAS] = f_gas
    out[O_FHYD] = f_hyd
    out[O_FFRIC] = f_fric
    out[O_VDRUM] = drum_radius * w_d
    out[O_VWHEEL] = r_eff * w_w
    out[O_STROKE] = s
    out[O_STROKE_RATE] = s_dot
    out[O_PLATFORM_Z] = q_pl
    out[O_PLATFORM_V] = v_pl
    out[O_HLA_STROKE] = qpos[qadr[J_CYL]] - qpos[qadr[J_ROD]]
    out[O_HLA_STROKE_RATE] = qvel[vadr[J_CYL]] - qvel[vadr[J_ROD]]
    out[O_WHEEL_SPEED] = w_w
    out[O_DRUM_SPEED] = w_d
    out[O_WHEEL_RR] = t_wrr
    out[O_DRUM_RR] = t_drr
    out[O_TREAD] = tread
    out[O_KAPPA] = kappa
    out[O_LOAD_CELL] = -(rig_p[R_ATTACH_K] * (qpos[qadr[J_ROD]] - q_pl) + rig_p[R_ATTACH_C] * (qvel[vadr[J_ROD]] - v_pl))


@njit(cache=True)
def wheel_other_torque(out, bearing_damping):
    """The torque on the wheel from all but the brake [N m] (eq. 14's T_other): tire traction times the
    effective radius, rolling resistance, bearing drag."""
    return out[O_FT] * out[O_REFF] + out[O_WHEEL_RR] - bearing_damping * out[O_WHEEL_SPEED]


def new_output() -> np.ndarray:
    return np.zeros(N_OUT, dtype=np.float64)


def new_state() -> np.ndarray:
    return np.zeros(N_STATE, dtype=np.float64)
