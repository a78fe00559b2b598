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

from ..control.clip import clip
from ..params import Brake


class IdealBrake:
    def __init__(self, brake: Brake):
        self.p = brake
        self.reset()

    SIGNALS: dict[str, str] = {}

    def signal_values(self) -> tuple:
        return ()

    def reset(self) -> None:
        self.cmd = 0.0
        self.torque = 0.0

    def control(self, t: float, brake_cmd: float, meas) -> None:
        self.cmd = clip(brake_cmd, 0.0, self.p.max_torque)

    def limit_summary(self) -> None:
        """The ideal brake has no actuator rating to report (its max_torque is the characterization's clip)."""
        return None

    def step(self, dt: float, meas) -> float:
        self.torque = -self.cmd * math.tanh(meas.wheel_speed / self.p.speed_regularization)
        return self.torque
