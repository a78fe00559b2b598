"""Ideal hydraulic load actuator: the HLA force equals the (bounded) command, optionally lagged.

Force target, computed at the controller period (the rig's control structure of Fig. 3 with an
ideal force loop):

    F_pos    = -W + K (z - z_ref) + C (z_dot - z_ref_dot)        ideal modulating loop (Fig. 4)
    F_target = clip(min(F_cmd - W_rod, F_pos), -F_max, F_max)    dynamic saturation (§2.2)

W is the weight of the moving assembly (rod, platform, leg, wheel), so the loop hovers the platform
at its set. While the wheel is off the drum, F_pos < F_cmd and the platform follows the position
ramp; at touchdown the platform stops, the position error grows, F_pos exceeds F_cmd and the
force loop takes over — the behaviour §2.2 describes for the real valve-command bounds.
F_cmd is a load-cell force, as for the real force loop: the load cell sits between rod and platform
and carries the rod's weight W_rod, so an ideal loop holds the rod force at F_cmd - W_rod.

After a protection trip the force loop is left: F_target = clip(F_pos, -F_max, F_max).

Actuator, every base step: F = F_target (no lag) or the exact discretisation of the first-order
lag tau dF/dt = F_target - F:  F <- F_target + (F - F_target) exp(-dt / tau).

Force > 0 pushes the rod and the platform down (compresses the leg).
"""

from __future__ import annotations

import math

import numpy as np
from numba import cfunc, njit

from elisa_twin.sim import kernels as K
from elisa_twin.model.params import Hla

S_FORCE, S_TARGET, S_DECAY, S_N = range(4)     # the block's array: force [N], held target [N], exp(-dt/tau) or -1


@njit(cache=True)
def ideal_hla_law(table, dt, plant_out):
    """F <- F_target (no lag, decay < 0) or F_target + (F - F_target) exp(-dt / tau)."""
    s = K.f1(table, 0)
    if s[S_DECAY] < 0.0:
        s[S_FORCE] = s[S_TARGET]
    else:
        s[S_FORCE] = s[S_TARGET] + (s[S_FORCE] - s[S_TARGET]) * s[S_DECAY]
    return s[S_FORCE]


@cfunc(K.ENTRY_SIGNATURE, cache=True)
def ideal_hla_kernel(table_addr, n_rows, dt, out_addr, n_out):
    return ideal_hla_law(K.table_at(table_addr, n_rows), dt, K.vector_at(out_addr, n_out))


class IdealHla(K.KernelBlock):
    ARRAYS = ("s",)
    law = staticmethod(ideal_hla_law)
    KERNEL = ideal_hla_kernel

    def __init__(self, hla: Hla, moving_weight: float, gravity: float, dt: float):
        self.max_force = hla.ideal_max_force
        self.tau = hla.ideal_lag_time_constant
        self.k = hla.ideal_position_stiffness
        self.c = hla.ideal_position_damping
        self.weight = moving_weight
        self.rod_weight = hla.rod_mass * gravity      # N, on the load cell
        self.s = np.zeros(S_N)
        self.s[S_DECAY] = -1.0 if self.tau <= 0 else math.exp(-dt / self.tau)
        self.bind()
        self.reset()

    SIGNALS: dict[str, str] = {}

    @property
    def force(self) -> float:
        return float(self.s[S_FORCE])

    @property
    def target(self) -> float:
        return float(self.s[S_TARGET])

    def reset(self, meas=None, hold_force: float | None = None) -> None:
        f = -self.weight if hold_force is None else hold_force     # hovering at the set, or loaded
        self.s[S_FORCE] = f
        self.s[S_TARGET] = f
        self.position_only = False       # the emergency sequence (protections.py): F_target = F_pos alone

    def switch_force_set(self, force_cmd: float) -> None:
        """An ideal source has no loop state to carry over: nothing to switch."""

    def control(self, t: float, force_cmd: float, z_ref: float, z_ref_rate: float, meas) -> None:
        f_pos = -self.weight + self.k * (meas.platform_z - z_ref) + self.c * (meas.platform_v - z_ref_rate)
        f = f_pos if self.position_only else min(force_cmd - self.rod_weight, f_pos)
        self.s[S_TARGET] = max(-self.max_force, min(self.max_force, f))

    def rt_readings(self, meas) -> tuple[float, float, float, float, float]:
        """The protections' readings: the true load-cell force and rod extension (an ideal source has no
        sensor models) and no pressures (NaN: its pressure monitors are not built)."""
        nan = float("nan")
        return meas.load_cell_force, meas.hla_stroke, nan, nan, nan

    def leave_force_control(self) -> None:
        self.position_only = True
