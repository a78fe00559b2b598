"""E-brake: four EMAs in parallel on one disk stack (the test article's brake, paper Fig. 9).

Paper: De Martin, Jacazio, Sorli, Aerospace 2022, 9, 114, §2.5 and eq. 11-14: "four
electro-mechanical actuators (EMAs) controlled in force and acting in parallel on a disk brake".

    each EMA i = 1..4: eq. 11-13 and its controls (ema.py), pad force F_i on the disks
    disks:  m_eb dv_eb/dt = F_n - F_ret(x_eb, v_eb),   F_n = F_1 + F_2 + F_3 + F_4   (brake_stack.py)
    torque: T_brk = brake_stack.brake_torque(F_n, omega_wheel, T_other, p_stack)      (eq. 14)

The four EMAs and the disks are integrated together (one RK4 over all continuous states per
substep), so the stiff pad contacts (k_pad on the 4 kg disks, ~2 kHz) are resolved inside the
base step; every EMA runs its own controllers on the shared substep clock.

Kernel:
    brake_step(ema_states, stack_state, force_cmd, p_ema, p_stack, dt, n_sub, out)
        ema_states (4, EMA_N_STATE) float64, updated in place (ema.EMA_S_* columns)
        stack_state (2,) float64 [x_eb m, v_eb m/s], updated in place (BRK_S_*)
        force_cmd (4,) per-EMA force commands [N] (held over the step)
        p_ema (4, EMA_N_PARAMS) rows of EmaParams.as_array(); p_stack BrakeStackParams.as_array()
        dt base step [s] (e.g. 1e-4), n_sub substeps (e.g. 10, rates checked by EBrake.check_rates)
        out (BRK_N_OUT,): clamp force at the end of the step and its step mean [N], x_eb, v_eb,
            per-EMA pad force [N], true i_q [A], motor speed [rad/s], measured force [N]

What the caller provides each base step: the four force commands (e.g. clamp_for_torque(T)/4 from
the brake/anti-skid command), dt and n_sub; then it calls brake_torque (or brake_torque_hold) with
the returned clamp force, the wheel speed and the wheel's other torques, and applies the torque
to the wheel.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from numba import njit

from . import brake_stack as st
from .ema import (EMA_N_CONT, EMA_N_OUT, EMA_S_TICK, EMA_O_FORCE, EMA_O_IQ, EMA_O_SPEED,
                  EMA_O_F_MEAS, MODE_FORCE, EmaParams,
                  _ema_controls, _ema_outputs, _ema_rhs, check_rates, ema_initial_state)
from ._validation import check_type

__all__ = [
    "N_EMA", "BRK_S_X_EB", "BRK_S_V_EB", "BRK_N_STACK_STATE",
    "BRK_O_FN", "BRK_O_FN_MEAN", "BRK_O_X_EB", "BRK_O_V_EB", "BRK_O_FORCE", "BRK_O_IQ",
    "BRK_O_SPEED", "BRK_O_F_MEAS", "BRK_N_OUT", "BrakeParams", "brake_step", "brake_step_each", "emas_identical",
    "EBrake",
]

N_EMA = 4

BRK_S_X_EB = 0
BRK_S_V_EB = 1
BRK_N_STACK_STATE = 2

BRK_O_FN = 0            # clamp force at the end of the step [N]
BRK_O_FN_MEAN = 1       # clamp force averaged over the step [N]
BRK_O_X_EB = 2          # disk position [m]
BRK_O_V_EB = 3          # disk speed [m/s]
BRK_O_FORCE = 4         # 4 pad forces [N]: out[BRK_O_FORCE + i]
BRK_O_IQ = 8            # 4 true i_q [A]
BRK_O_SPEED = 12        # 4 motor speeds [rad/s]
BRK_O_F_MEAS = 16       # 4 load-cell A/D samples [N]
BRK_N_OUT = 20


def _four_baseline():
    return (EmaParams.baseline(),) * N_EMA


@dataclass(frozen=True)
class BrakeParams:
    """emas: four EmaParams (may differ, e.g. per-actuator gaps or faults); stack: BrakeStackParams."""

    emas: tuple = field(default_factory=_four_baseline)
    stack: st.BrakeStackParams = field(default_factory=st.BrakeStackParams.baseline)

    def __post_init__(self) -> None:
        emas = tuple(self.emas)
        if len(emas) != N_EMA:
            raise ValueError(f"BrakeParams.emas must hold {N_EMA} EmaParams, got {len(emas)}")
        for i, e in enumerate(emas):
            check_type("BrakeParams", f"emas[{i}]", e, EmaParams)
        check_type("BrakeParams", "stack", self.stack, st.BrakeStackParams)
        object.__setattr__(self, "emas", emas)

    @classmethod
    def baseline(cls, switching: bool = False, gap: float | None = None) -> "BrakeParams":
        e = EmaParams.baseline(switching=switching)
        if gap is not None:
            e = replace(e, pad=replace(e.pad, gap=gap))
        return cls(emas=(e,) * N_EMA, stack=st.BrakeStackParams.baseline())

    def ema_array(self) -> np.ndarray:
        """(4, EMA_N_PARAMS) float64, one EmaParams.as_array() per row."""
        return np.ascontiguousarray(np.stack([e.as_array() for e in self.emas]))

    def stack_array(self) -> np.ndarray:
        return self.stack.as_array()


@njit(cache=True)
def emas_identical(ema_states, force_cmd, p_ema):
    """True when the four EMAs have equal parameters, states and commands (bit for bit): their
    trajectories are then equal too, and one integration serves all four (`brake_step`)."""
    ne = ema_states.shape[0]
    for e in range(1, ne):
        if force_cmd[e] != force_cmd[0]:
            return False
        for k in range(p_ema.shape[1]):
            if p_ema[e, k] != p_ema[0, k]:
                return False
        for k in range(ema_states.shape[1]):
            if ema_states[e, k] != ema_states[0, k]:
                return False
    return True


@njit(cache=True)
def brake_step(ema_states, stack_state, force_cmd, p_ema, p_stack, dt, n_sub, out):
    """Advance the four EMAs and the disks over one base step dt [s] (n_sub RK4 substeps).

    While the EMAs are identical (`emas_identical`: the baseline before any per-EMA difference such as
    a gap or a fault) only EMA 0 is integrated and its state copied to the others at the end; the
    clamp force is still the sum of the four pad forces in the same order, so the result is bit for bit
    that of integrating all four (`brake_step_each`, tests/ema). Any difference falls back to four
    integrations. The four identical EMAs cost 45 us per base step, one 9 us (elisa-twin bench)."""
    _brake_step(ema_states, stack_state, force_cmd, p_ema, p_stack, dt, n_sub, out, True)


@njit(cache=True)
def brake_step_each(ema_states, stack_state, force_cmd, p_ema, p_stack, dt, n_sub, out):
    """`brake_step` integrating every EMA, identical or not (the reference of the shared path)."""
    _brake_step(ema_states, stack_state, force_cmd, p_ema, p_stack, dt, n_sub, out, False)


@njit(cache=True)
def _brake_step(ema_states, stack_state, force_cmd, p_ema, p_stack, dt, n_sub, out, share):
    """RK4 over the EMAs' continuous states and the stack (x_eb, v_eb) together, n_sub substeps of dt."""
    ne = ema_states.shape[0]
    ni = 1 if share and emas_identical(ema_states, force_cmd, p_ema) else ne    # EMAs integrated
    nc = EMA_N_CONT
    h = dt / n_sub
    y0 = np.empty((ne, nc))
    yt = np.empty((ne, nc))
    k1 = np.empty((ne, nc))
    k2 = np.empty((ne, nc))
    k3 = np.empty((ne, nc))
    k4 = np.empty((ne, nc))
    vp = np.empty((ne, 3))
    fi = np.empty(ne)
    f_acc = 0.0
    for j in range(n_sub):
        for e in range(ni):
            _ema_controls(ema_states[e], force_cmd[e], MODE_FORCE, p_ema[e], h, vp[e])
            for k in range(nc):
                y0[e, k] = ema_states[e, k]
        x0 = stack_state[BRK_S_X_EB]
        v0 = stack_state[BRK_S_V_EB]
        for e in range(ni):                                  # stage 1, at the substep's start
            fi[e], _ = _ema_rhs(y0[e], vp[e], x0, v0, p_ema[e], False, k1[e])
        fn1 = _pad_sum(fi, ni, ne)
        kx1 = v0
        kv1 = st.stack_acceleration(fn1, x0, v0, p_stack)
        fn2, kx2, kv2 = _rk4_stage(0.5 * h, y0, k1, x0, v0, kx1, kv1, vp, p_ema, p_stack, ni, ne, yt, fi, k2)
        fn3, kx3, kv3 = _rk4_stage(0.5 * h, y0, k2, x0, v0, kx2, kv2, vp, p_ema, p_stack, ni, ne, yt, fi, k3)
        fn4, kx4, kv4 = _rk4_stage(h, y0, k3, x0, v0, kx3, kv3, vp, p_ema, p_stack, ni, ne, yt, fi, k4)
        c = h / 6.0
        for e in range(ni):
            for k in range(nc):
                ema_states[e, k] = y0[e, k] + c * (k1[e, k] + 2.0 * k2[e, k] + 2.0 * k3[e, k] + k4[e, k])
            ema_states[e, EMA_S_TICK] += 1.0                # substep counter
        stack_state[BRK_S_X_EB] = x0 + c * (kx1 + 2.0 * kx2 + 2.0 * kx3 + kx4)
        stack_state[BRK_S_V_EB] = v0 + c * (kv1 + 2.0 * kv2 + 2.0 * kv3 + kv4)
        f_acc += (fn1 + 2.0 * fn2 + 2.0 * fn3 + fn4) / 6.0
    for e in range(ni, ne):                                  # identical: the others follow EMA 0
        for k in range(ema_states.shape[1]):
            ema_states[e, k] = ema_states[0, k]
    _brake_outputs(ema_states, stack_state, p_ema, ni, f_acc / n_sub, out)


@njit(cache=True)
def _rk4_stage(ah, y0, k_prev, x0, v0, kx_prev, kv_prev, vp, p_ema, p_stack, ni, ne, yt, fi, k_out):
    """One later RK4 stage at y0 + ah k_prev, (x0, v0) + ah (kx_prev, kv_prev): the EMAs' rates into k_out,
    the pad force F_n, and the stack's rates (kx, kv)."""
    xs = x0 + ah * kx_prev
    vs = v0 + ah * kv_prev
    for e in range(ni):
        for k in range(EMA_N_CONT):
            yt[e, k] = y0[e, k] + ah * k_prev[e, k]
        fi[e], _ = _ema_rhs(yt[e], vp[e], xs, vs, p_ema[e], False, k_out[e])
    fn = _pad_sum(fi, ni, ne)
    return fn, vs, st.stack_acceleration(fn, xs, vs, p_stack)


@njit(cache=True)
def _brake_outputs(ema_states, stack_state, p_ema, ni, fn_mean, out):
    """The brake's outputs at the step's end: each EMA's force, current, speed and measured force, F_n."""
    x_eb = stack_state[BRK_S_X_EB]
    v_eb = stack_state[BRK_S_V_EB]
    eo = np.zeros(EMA_N_OUT)
    fn = 0.0
    for e in range(ema_states.shape[0]):
        if e < ni:
            _ema_outputs(ema_states[e], p_ema[e], x_eb, v_eb, 0.0, 0.0, eo)
        fn += eo[EMA_O_FORCE]
        out[BRK_O_FORCE + e] = eo[EMA_O_FORCE]
        out[BRK_O_IQ + e] = eo[EMA_O_IQ]
        out[BRK_O_SPEED + e] = eo[EMA_O_SPEED]
        out[BRK_O_F_MEAS + e] = eo[EMA_O_F_MEAS]
    out[BRK_O_FN] = fn
    out[BRK_O_FN_MEAN] = fn_mean
    out[BRK_O_X_EB] = x_eb
    out[BRK_O_V_EB] = v_eb


@njit(cache=True)
def _pad_sum(fi, ni, ne):
    """F_n = F_1 + ... + F_ne in EMA order; with one EMA integrated (ni = 1) its force stands for all."""
    fn = 0.0
    for e in range(ne):
        fn += fi[e if e < ni else 0]
    return fn


class EBrake:
    """Stateless E-brake object holding its frozen parameters; the state arrays are the caller's.

        brake = EBrake(BrakeParams.baseline()); brake.check_rates(1e-4, 10)
        ema_states, stack_state = brake.initial_state()
        out = brake.step(ema_states, stack_state, brake.force_commands(F_clamp_cmd), 1e-4, 10)
        T_brk = brake.torque(out[BRK_O_FN], omega_wheel, T_other)
    """

    def __init__(self, params: BrakeParams | None = None):
        self.params = params if params is not None else BrakeParams.baseline()
        self.p_ema = self.params.ema_array()
        self.p_stack = self.params.stack_array()

    def initial_state(self, t_w0: float | None = None):
        ema_states = np.ascontiguousarray(np.stack([ema_initial_state(self.p_ema[i], t_w0) for i in range(N_EMA)]))
        stack_state = np.array([st.stack_rest_position(self.p_stack), 0.0], dtype=np.float64)
        return ema_states, stack_state

    def check_rates(self, dt: float, n_sub: int):
        return [check_rates(self.p_ema[i], dt, n_sub) for i in range(N_EMA)]

    def force_commands(self, clamp_cmd: float, out: np.ndarray | None = None) -> np.ndarray:
        """Equal share of a clamp-force command [N] for the four EMAs (written into `out` when given)."""
        share = max(float(clamp_cmd), 0.0) / N_EMA
        if out is None:
            return np.full(N_EMA, share)
        out.fill(share)
        return out

    def step(self, ema_states, stack_state, force_cmd, dt, n_sub, out=None) -> np.ndarray:
        if out is None:
            out = np.zeros(BRK_N_OUT)
        brake_step(ema_states, stack_state, np.asarray(force_cmd, dtype=np.float64), self.p_ema,
                   self.p_stack, float(dt), int(n_sub), out)
        return out

    def torque(self, f_n: float, omega_wheel: float, t_other: float) -> float:
        """Eq. 14 brake torque on the wheel [N m] (brake_stack.brake_torque)."""
        return st.brake_torque(float(f_n), float(omega_wheel), float(t_other), self.p_stack)
