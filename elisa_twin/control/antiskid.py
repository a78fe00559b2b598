"""Anti-skid: the brake demand modulated to hold the wheel slip near a target chosen from the runway
condition (§2.5: "an anti-skid logic that modulates the braking force command depending on the
required slip factor, chosen as a function of the runway conditions").

Slip regulator on the command fraction a in [0, 1], discrete at the controller period T:

    e   = lambda* - lambda,      lambda* = target_fraction * lambda_peak(surface)
    I  += K_i e T                (held while a saturates and e pushes further: anti-windup)
    a   = clip(1 + K_p e + I, 0, 1)
    a   = 0 while lambda > release_slip  (fast release before the wheel locks)

Below ~5 m/s the slip reacts faster (~1/v) than the EMAs can release, and the regulator turns
into the usual anti-skid cycling with short lock-ups (what was tried against it: docs/tire.md).

lambda_peak = ln(c1 c2 / c3) / c2 is the Burckhardt optimum of the runway surface (1 for ice). The
regulator starts at a = 1 (the pilot's full demand) and is inactive (a = 1) below `min_speed` of the
drum tip speed, where the slip is ill-defined and the brake must hold the stopped wheel. The brake
receives a * brake_cmd.
"""

from __future__ import annotations

from elisa_twin.model.params import Antiskid as AntiskidParams
from .clip import clip
from ..test_article.surfaces import Surface, peak_slip


class Antiskid:
    def __init__(self, p: AntiskidParams, surface: Surface, period: float):
        self.p = p
        self.period = period
        self.target = p.target_fraction * peak_slip(surface)
        self.reset()

    def reset(self) -> None:
        self.integral = 0.0
        self.factor = 1.0

    def step(self, brake_cmd: float, slip: float, tip_speed: float) -> float:
        """The modulated brake demand (same unit as brake_cmd)."""
        p = self.p
        if not p.enabled or brake_cmd <= 0.0 or tip_speed < p.min_speed:
            self.integral = 0.0
            self.factor = 1.0
            return brake_cmd
        err = self.target - slip
        trial = self.integral + p.gain_i * err * self.period
        a = 1.0 + p.gain_p * err + trial
        if (a >= 1.0 and err > 0) or (a <= 0.0 and err < 0):
            a = 1.0 + p.gain_p * err + self.integral
        else:
            self.integral = trial
        if slip > p.release_slip:
            a = 0.0
        self.factor = clip(a, 0.0, 1.0)
        return self.factor * brake_cmd
