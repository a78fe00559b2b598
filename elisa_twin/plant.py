"""Test-article forces on the MuJoCo state, one compiled call per base step (DESIGN §2 rules 5-6).

Reads the rig's joint coordinates and rates, evaluates the tire-drum contact (eq. 8-10) and the
shock absorber, and writes the forces into the named actuators' controls:

    delta     = -(q_platform + q_leg_mount + s) + x_rw        tire deflection (reference pose: touching)
    delta_dot = -(v_platform + v_leg_mount + s_dot) + x_rw_dot
    F_n, f_t, mu, lambda, r_eff  = tire_forces(...)           compressive-only normal force, Burckhardt
    F_sa = shock_absorber_force(s, s_dot, f_t, ...)           drag f_t loads the strut bearings

Traction is linearly implicit: MuJoCo's tendon `tire_slip` has length rate v_rel = r_eff w_w - R w_d
(its wheel coefficient is set to r_eff every step) and receives the damping c = max(-df_t/dv_rel, 0),
which `implicitfast` integrates implicitly; the actuator adds f_t(v_rel) + c v_rel so the total is
f_t(v0) + f_t'(v0) (v_new - v0), the first-order expansion of the Burckhardt force about the state
at the start of the step. This keeps the stiff slip-force slope near standstill (F_n c1 c2 / v_eps,
~1e7 N s/m) stable at the 0.1 ms step without changing the force law.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .test_article.shock_absorber import shock_absorber_force
from .test_article.tire import TIRE_OMEGA_REF, TIRE_U_ROLL, rolling_resistance_torque, tire_forces

# slots of the joint index arrays (order of mujoco_rig.JOINTS)
J_CYL, J_ROD, J_PLATFORM, J_LEG, J_STROKE, J_WHEEL, J_DRUM = range(7)
# slots of the actuator index array (order of mujoco_rig.ACTUATORS)
A_HLA, A_SHOCK, A_TIRE_N, A_TRACTION, A_WHEEL_RR, A_BRAKE, A_DRUM_RR, A_MOTOR = range(8)
# slots of the output array
(O_DELTA, O_FN, O_FT, O_MU, O_SLIP, O_REFF, O_FSA, O_FGAS, O_FHYD, O_FFRIC, O_VDRUM, O_VWHEEL,
 O_STROKE, O_STROKE_RATE, O_PLATFORM_Z, O_PLATFORM_V, O_HLA_STROKE, O_HLA_STROKE_RATE,
 O_WHEEL_SPEED, O_DRUM_SPEED, O_WHEEL_RR, O_DRUM_RR, O_LOAD_CELL, N_OUT) = range(24)
# slots of the rig-constant array
R_DRUM_RADIUS, R_ATTACH_K, R_ATTACH_C, N_RIG = range(4)


@njit(cache=True)
def plant_step(qpos, qvel, ctrl, qadr, vadr, cadr, tendon_damping, wrap_prm, slip_tendon, slip_wrap,
               rig_p, sa_p, tire_p, x_rw, x_rw_dot, out):
    """Evaluate the test-article forces at the current state and write them into `ctrl`.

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
    f_n, f_t, mu, lam, r_eff, dft = tire_forces(delta, delta_dot, w_w, w_d, tire_p)
    f_sa, f_gas, f_hyd, f_fric = shock_absorber_force(s, s_dot, f_t, sa_p)
    u, w_ref = tire_p[TIRE_U_ROLL], tire_p[TIRE_OMEGA_REF]
    t_wrr = -rolling_resistance_torque(f_n, w_w, u, w_ref)
    t_drr = -rolling_resistance_torque(f_n, w_d, u, w_ref)

    c = -dft if dft < 0.0 else 0.0
    wrap_prm[slip_wrap] = r_eff
    tendon_damping[slip_tendon] = c
    v_rel = r_eff * w_w - drum_radius * w_d

    ctrl[cadr[A_SHOCK]] = f_sa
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
    out[O_LOAD_CELL] = -(rig_p[R_ATTACH_K] * (qpos[qadr[J_ROD]] - q_pl) + rig_p[R_ATTACH_C] * (qvel[vadr[J_ROD]] - v_pl))


def new_output() -> np.ndarray:
    return np.zeros(N_OUT, dtype=np.float64)
