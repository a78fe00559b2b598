"""Actuator velocity, acceleration and differential-pressure compensations of the force loop (paper
Fig. 5, §2.2: "present in the scheme", provisionally not proposed in the paper: a design-variant option, off on `e-lisa-paper`).

eq. (1) alone sees, on the loaded leg, a plant that integrates: to raise the force on the ~5e5 N/m of
gas spring and tire the actuator must move, i.e. the valve must pass the flow A1 x_dot, and an integral
loop on an integrating plant is slow. The compensations give the valve that flow directly and leave
eq. (1) the plant of a blocked load (the oil column and the by-pass: type 0, flat to ~10 Hz):

velocity compensation (flow feed-forward of the measured actuator motion; Merritt, Hydraulic Control
Systems, 1967, §6). The hydraulic force F_p = p1 A1 - p2 A2 of the single-rod cylinder changes as

    dF_p/dt = A1 beta/V1 (K_q1 u - A1 v) - A2 beta/V2 (-K_q2 u + A2 v)      (chambers, eq. 2 of the kernel)

so the opening that cancels the motion's term, with the valve's flow gains at the measured pressures, is

    u_v = c_v v_c (A1^2/V1 + A2^2/V2) / (A1 K_q1/V1 + A2 K_q2/V2),     v_c = v + tau_a a
    K_q1 = Q_N sqrt((p_s - p1)/dp_N,land),  K_q2 = Q_N sqrt((p2 - p_r)/dp_N,land)   (u_last >= 0: P->A, B->T)
    K_q1 = Q_N sqrt((p1 - p_r)/dp_N,land),  K_q2 = Q_N sqrt((p_s - p2)/dp_N,land)   (u_last < 0: A->T, P->B)

  the lands that a change of opening modulates are those open at the last valve command u_last (at
  the hold opening of the loaded leg, u_last is the by-pass flow's opening, -0.12..+0.28).

  V1, V2 the chamber volumes at the measured extension (cylinder.chamber_volumes, the RT computer's
  model of its own actuator), v, a the extension rate and acceleration from the LVDT (each through a
  first-order filter `velocity_filter`; a is the backward difference of v), p1, p2 from the chamber
  transducers, every drop floored at
  `min_pressure_drop` (a land with no drop passes no flow), c_v the compensated fraction
  (`velocity_gain`, 0 = off, 1 = all of it). Compensating the cap side alone (u = A1 v / K_q1) leaves
  the annulus a net flow of (A2 - A1 K_q2/K_q1) v, as large as A2 v itself with A1/A2 = 1.64.

  The LVDT's rate (`velocity_estimator`):
    difference        v_k = (x_k - x_{k-1}) / T: each A/D count step (q = 2 range / 2^bits) is a pulse
                      q / T, which the compensation passes to the valve;
    adaptive_window   end-fit first-order adaptive windowing (Janabi-Sharifi, Hayward & Chen, "Discrete-time
                      adaptive windowing for velocity estimation", IEEE Trans. Control Syst. Technol. 8(6),
                      2000): v_k = (x_k - x_{k-n}) / (n T) with the longest n <= n_max (`velocity_window_max`
                      / T) spanning at most `velocity_window_counts` A/D counts, |x_k - x_{k-n}| <= N_c q
                      (as the M/T method of encoder speed measurement times a fixed number of pulses: Ohmae
                      et al., IEEE Trans. Ind. Electron. IE-29(3), 1982), whose line passes within d = q of
                      every sample in the window,
                          |x_{k-j} - (x_k - v_k j T)| <= d,  j = 1 .. n-1
                      (each reading is within q/2 of the truth, so on a straight motion an interior sample
                      lies within q/2 + q/2 of the line through two end readings);
                      a fast motion keeps the window short (the lag of a difference), a creep lengthens it
                      until the count steps are averaged out (without the count limit the window grows in
                      every smooth motion and its lag, (n-1) T / 2, costs the touchdown's tracking).

acceleration compensation: the lead `tau_a` [s] (`acceleration_lead`, 0 = off) above: the valve's
flow follows its command with the spool's lag (~1/K = 3.3 ms for the baseline's 300 1/s spool loop)
and the RT computer's delay, so the flow the motion needs at t is commanded at t - tau_a as
v(t) + tau_a a(t).

differential-pressure feedback (damping of the oil-column resonance, Merritt §6; Jelali & Kroll,
Hydraulic Servo-systems, 2003, §7.4 "pressure feedback"):

    u_p = -K_p,dp HP(F_p),    F_p = p1 A1 - p2 A2,    HP(s) = s / (s + w_hp)

  the hydraulic force from the two chamber transducers, high-passed so that it damps the oil column
  (tens of hertz) without fighting eq. (1) at the loading frequencies (`pressure_feedback_gain` [1/N],
  0 = off; `pressure_feedback_highpass` [Hz]).

The sum u_c = u_v + u_p is added to eq. (1)'s output before the dynamic saturation and the RT
computer's delay. Every filter is discretised at the controller period T (backward differences,
first-order filters a = T / (tau + T), the high-pass by the bilinear map). Units: gains as stated,
u in valve fraction, pressures Pa gauge, areas m^2, flows m^3/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from actuators.hydraulics.cylinder import chamber_volumes

#: cylinder.chamber_volumes' own Python body, called on floats (the cylinder record as a tuple): the same
#: float64 operations in the same order as the compiled kernel (no fastmath), without a numba call from
#: Python once per period (its array argument unboxed, its tuple boxed: ~1 us)
_chamber_volumes = chamber_volumes.py_func


@dataclass(frozen=True)
class CompensationParams:
    velocity_gain: float              # -, c_v
    velocity_estimator: str           # "difference" | "adaptive_window"
    velocity_window_max: float        # s, the adaptive window's longest span
    velocity_window_counts: float     # -, N_c: the most A/D counts one window spans
    velocity_filter: float            # s
    acceleration_lead: float          # s, tau_a
    pressure_feedback_gain: float     # 1/N
    pressure_feedback_highpass: float  # Hz
    min_pressure_drop: float          # Pa
    piston_area: float                # m^2, A1
    annulus_area: float               # m^2, A2
    cylinder: np.ndarray              # actuators.hydraulics Cylinder.as_array(): the chamber volumes
    rated_flow: float                 # m^3/s, Q_N
    land_pressure_drop: float         # Pa, dp_N,land = rated drop / 2
    supply_pressure: float            # Pa gauge
    return_pressure: float            # Pa gauge
    position_lsb: float               # m, q: the LVDT's A/D step (its reading is within q/2 of the truth)

    @property
    def active(self) -> bool:
        return self.velocity_gain > 0 or self.pressure_feedback_gain > 0


class ActuatorCompensation:
    """State and law of the compensations (module docstring); `step` once per controller period."""

    def __init__(self, p: CompensationParams, period: float):
        self.p = p
        self.period = period
        self._a = period / (p.velocity_filter + period) if p.velocity_filter > 0 else 1.0
        w = 2 * math.pi * p.pressure_feedback_highpass
        self._hp = (2.0 - w * period) / (2.0 + w * period)   # bilinear first-order high-pass pole
        self.active = p.active
        self._cylinder = tuple(p.cylinder.tolist())
        self._adaptive = p.velocity_estimator == "adaptive_window"
        self._n_max = max(1, int(round(p.velocity_window_max / period)))
        self._d = p.position_lsb
        self._span = (p.velocity_window_counts + 0.5) * p.position_lsb      # at most N_c whole counts
        self.reset(0.0, 0.0)

    def reset(self, x: float, force_p: float) -> None:
        self._x_prev = x
        self._history = [x] * (self._n_max + 1)        # newest first: x_k, x_{k-1}, ..., x_{k-n_max}
        self.window = 1                                 # samples spanned by the last rate estimate
        self.velocity = 0.0
        self.acceleration = 0.0
        self._f_prev = force_p
        self._f_hp = 0.0
        self.u_velocity = 0.0
        self.u_pressure = 0.0
        self.u = 0.0

    def _end_fit_rate(self, x: float) -> float:
        """The adaptive window's rate (module docstring): the longest end-fit line within d of the samples."""
        h, T, d = self._history, self.period, self._d
        h.pop()
        h.insert(0, x)
        best, n_best = (x - h[1]) / T, 1
        for n in range(2, self._n_max + 1):
            b = (x - h[n]) / (n * T)
            if abs(x - h[n]) > self._span or any(abs(h[j] - (x - b * j * T)) > d for j in range(1, n)):
                break
            best, n_best = b, n
        self.window = n_best
        return best

    def step(self, x: float, p1: float, p2: float, u_last: float = 0.0) -> float:
        p, T, a = self.p, self.period, self._a
        v_raw = self._end_fit_rate(x) if self._adaptive else (x - self._x_prev) / T
        self._x_prev = x
        v_old = self.velocity
        self.velocity += a * (v_raw - self.velocity)
        self.acceleration += a * ((self.velocity - v_old) / T - self.acceleration)
        self.u_velocity = 0.0
        if p.velocity_gain > 0:
            v_c = self.velocity + p.acceleration_lead * self.acceleration
            v1, v2 = _chamber_volumes(x, self._cylinder)
            if u_last >= 0:
                dp1, dp2 = p.supply_pressure - p1, p2 - p.return_pressure
            else:
                dp1, dp2 = p1 - p.return_pressure, p.supply_pressure - p2
            k1 = p.rated_flow * math.sqrt(max(dp1, p.min_pressure_drop) / p.land_pressure_drop)
            k2 = p.rated_flow * math.sqrt(max(dp2, p.min_pressure_drop) / p.land_pressure_drop)
            a1, a2 = p.piston_area, p.annulus_area
            self.u_velocity = p.velocity_gain * v_c * (a1 * a1 / v1 + a2 * a2 / v2) / (a1 * k1 / v1 + a2 * k2 / v2)
        f = p1 * p.piston_area - p2 * p.annulus_area
        self._f_hp = self._hp * self._f_hp + 0.5 * (1.0 + self._hp) * (f - self._f_prev)
        self._f_prev = f
        self.u_pressure = -p.pressure_feedback_gain * self._f_hp
        self.u = self.u_velocity + self.u_pressure
        return self.u


__all__ = ["ActuatorCompensation", "CompensationParams"]
