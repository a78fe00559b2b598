"""Modulating position loop, paper Fig. 4 and §2.2: a first-order law with saturation whose output is
the upper bound of the dynamic saturation of the servovalve command.

    u_pos = sat( K_pos / (1 + tau s) * (x_set - x_lvdt),  -1, 1 )
    u     = clip(u_force, -1, u_pos)                         (dynamic saturation)

x is the actuator extension measured by the LVDT (rod down = positive); the set comes from the ramp
generator of the sequencer (descent/ascent velocity). While the wheel is in the air the force loop
asks for the full valve opening and u_pos limits it, so the actuator follows the ramp; at
touchdown the actuator stops, the position error grows, u_pos saturates at +1 and the force loop
has the valve (§2.2). The first-order filter is discretised exactly (ZOH) at the controller period.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .clip import clip


@dataclass(frozen=True)
class PositionLoopGains:
    gain: float            # 1/m, valve fraction per metre of position error
    time_constant: float   # s

    def __post_init__(self):
        if not (math.isfinite(self.gain) and self.gain > 0):
            raise ValueError(f"position loop gain must be > 0, got {self.gain!r}")
        if not (math.isfinite(self.time_constant) and self.time_constant >= 0):
            raise ValueError(f"position loop time_constant must be >= 0, got {self.time_constant!r}")


class PositionLoop:
    def __init__(self, gains: PositionLoopGains, period: float):
        self.g = gains
        self.period = period
        self._decay = math.exp(-period / gains.time_constant) if gains.time_constant > 0 else 0.0
        self.reset()

    def reset(self, u0: float = 0.0) -> None:
        self.state = u0
        self.u = clip(u0, -1.0, 1.0)

    def step(self, x_set: float, x_meas: float) -> float:
        target = self.g.gain * (x_set - x_meas)
        self.state = target + (self.state - target) * self._decay
        self.u = clip(self.state, -1.0, 1.0)
        return self.u
