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


class Sensor:
    def __init__(self, p: SensorParams, dt: float):
        self.p = p
        w = 2 * math.pi * p.bandwidth
        a = np.array([[0.0, 1.0], [-w * w, -2 * p.damping * w]])
        b = np.array([0.0, w * w])
        m = expm(np.block([[a, b[:, None]], [np.zeros((1, 3))]]) * dt)
        self._phi = m[:2, :2].copy()
        self._gam = m[:2, 2].copy()
        self.lsb = 2 * p.full_scale / 2 ** p.bits
        self.reset()

    def reset(self, value: float = 0.0) -> None:
        self.y = value
        self.ydot = 0.0

    def coefficients(self) -> tuple[float, float, float, float, float, float]:
        """phi00, phi01, phi10, phi11, gam0, gam1 of `advance`'s exact discretisation (the compiled loop's copy)."""
        phi, gam = self._phi, self._gam
        return (float(phi[0, 0]), float(phi[0, 1]), float(phi[1, 0]), float(phi[1, 1]), float(gam[0]), float(gam[1]))

    def advance(self, x: float) -> None:
        """One base step with the physical quantity x held."""
        phi, gam = self._phi, self._gam
        y, yd = self.y, self.ydot
        self.y = phi[0, 0] * y + phi[0, 1] * yd + gam[0] * x
        self.ydot = phi[1, 0] * y + phi[1, 1] * yd + gam[1] * x

    def sample(self) -> float:
        """A/D reading of the current sensor output."""
        fs = self.p.full_scale
        return clip(round(self.y / self.lsb) * self.lsb, -fs, fs)
