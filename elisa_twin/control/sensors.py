"""Rig sensors: second-order dynamics and A/D conversion (§2.4: load cell, LVDT).

    y'' + 2 zeta omega_n y' + omega_n^2 y = omega_n^2 x          (sensor dynamics, base rate)
    y_k = clip(round(y / q) q, -range, range),  q = 2 range / 2^bits     (A/D at the controller rate)

The continuous part is integrated every base step with the exact discretisation of the
second-order system for an input held over the step (matrix exponential, computed once).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.linalg import expm

from .clip import clip


@dataclass(frozen=True)
class SensorParams:
    bandwidth: float      # Hz, natural frequency of the second-order dynamics
    damping: float        # -, zeta
    full_scale: float     # sensor units, +- range of the A/D
    bits: int             # A/D resolution

    def __post_init__(self):
        if not (self.bandwidth > 0 and math.isfinite(self.bandwidth)):
            raise ValueError(f"sensor bandwidth must be > 0, got {self.bandwidth!r}")
        if not (self.damping > 0 and self.full_scale > 0 and 2 <= self.bits <= 32):
            raise ValueError("sensor damping and full_scale must be > 0 and bits in 2..32")


@njit(cache=True)
def advance_sensor(y, c, x):
    """One base step of the sensor state y = (y, y') with the physical quantity x held; c = (phi00, phi01,
    phi10, phi11, gam0, gam1) of the exact discretisation."""
    y0 = y[0]
    yd = y[1]
    y[0] = c[0] * y0 + c[1] * yd + c[4] * x
    y[1] = c[2] * y0 + c[3] * yd + c[5] * x


class Sensor:
    """One sensor. Its state (y, y') and discretisation live in two arrays, `state` (2,) and `coef` (6,),
    given by the block that owns the sensor (rows of its arrays, which its kernel advances) or its own."""

    def __init__(self, p: SensorParams, dt: float, state: np.ndarray | None = None, coef: np.ndarray | None = None):
        self.p = p
        w = 2 * math.pi * p.bandwidth
        a = np.array([[0.0, 1.0], [-w * w, -2 * p.damping * w]])
        b = np.array([0.0, w * w])
        m = expm(np.block([[a, b[:, None]], [np.zeros((1, 3))]]) * dt)
        self.state = np.zeros(2) if state is None else state
        self.coef = np.zeros(6) if coef is None else coef
        self.coef[:] = (m[0, 0], m[0, 1], m[1, 0], m[1, 1], m[0, 2], m[1, 2])
        self.lsb = 2 * p.full_scale / 2 ** p.bits
        self.reset()

    @property
    def y(self) -> float:
        return float(self.state[0])

    @property
    def ydot(self) -> float:
        return float(self.state[1])

    def reset(self, value: float = 0.0) -> None:
        self.state[0] = value
        self.state[1] = 0.0

    def advance(self, x: float) -> None:
        """One base step with the physical quantity x held."""
        advance_sensor(self.state, self.coef, x)

    def sample(self) -> float:
        """A/D reading of the current sensor output."""
        fs = self.p.full_scale
        return clip(round(self.y / self.lsb) * self.lsb, -fs, fs)
