"""Ideal brake: the torque on the wheel equals the command, opposing rotation.

    T_brk = -min(T_cmd, T_max) * tanh(omega_w / omega_s)

The tanh is a regularised sign: at speed it is the command, near standstill it turns into a stiff
viscous hold (slope T_cmd / omega_s) that an explicit force at the 0.1 ms base step can carry
without chattering (T_max dt / (omega_s I_w) < 2 is checked at start-up). The stick/slip brake of
eq. 14 is the E-brake's (electromechanical_brake.py). Returned torque acts on the wheel hinge (negative brakes
a wheel rolling forward).
"""

from __future__ import annotations

import math

import numpy as np
from numba import cfunc, njit

from elisa_twin.sim import kernels as K
from elisa_twin.sim import plant as P
from ..control.clip import clip
from elisa_twin.model.params import Brake

S_CMD, S_TORQUE, S_OMEGA_S, S_N = range(4)     # the block's array: held T_cmd [N m], torque [N m], omega_s [rad/s]


@njit(cache=True)
def ideal_brake_law(table, dt, plant_out):
    """T_brk = -T_cmd tanh(omega_w / omega_s) (T_cmd already clipped to [0, T_max] at the tick)."""
    s = K.f1(table, 0)
    s[S_TORQUE] = -s[S_CMD] * math.tanh(plant_out[P.O_WHEEL_SPEED] / s[S_OMEGA_S])
    return s[S_TORQUE]


@cfunc(K.ENTRY_SIGNATURE, cache=True)
def ideal_brake_kernel(table_addr, n_rows, dt, out_addr, n_out):
    return ideal_brake_law(K.table_at(table_addr, n_rows), dt, K.vector_at(out_addr, n_out))


class IdealBrake(K.KernelBlock):
    ARRAYS = ("s",)
    law = staticmethod(ideal_brake_law)
    KERNEL = ideal_brake_kernel

    def __init__(self, brake: Brake):
        self.p = brake
        self.s = np.zeros(S_N)
        self.s[S_OMEGA_S] = brake.speed_regularization
        self.bind()
        self.reset()

    SIGNALS: dict[str, str] = {}

    @property
    def cmd(self) -> float:
        return float(self.s[S_CMD])

    @property
    def torque(self) -> float:
        return float(self.s[S_TORQUE])

    def reset(self) -> None:
        self.s[S_CMD] = 0.0
        self.s[S_TORQUE] = 0.0

    def control(self, t: float, brake_cmd: float, meas) -> None:
        self.s[S_CMD] = clip(brake_cmd, 0.0, self.p.max_torque)

    def limit_summary(self) -> None:
        """The ideal brake has no actuator rating to report (its max_torque is the characterization's clip)."""
        return None
