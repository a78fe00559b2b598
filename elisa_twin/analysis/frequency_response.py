"""Frequency-response estimation from sampled signals, and the force controller's discrete transfer.

`estimate_frf(u, y, T, freqs)`: H1 estimate H(f) = sum Y U* / sum |U|^2 over log-spaced bands of one
long FFT of a swept-sine record (Pintelon & Schoukens, *System Identification*, ch. 2).

`force_controller_frf(gains, T, f)`: the feedback part of eq. (1) as implemented in
`control/force_loop.py`, discretised at the controller period T, at constant set (the K_x term is
then zero and the gain is K_0):

    C(z) = K_0 [ K_I T / (1 - z^-1) + K_P + K_D a (1 - z^-1) / (T (1 - (1 - a) z^-1)) ],
    a = T / (tau_d + T),   z = exp(j 2 pi f T)
"""

from __future__ import annotations

import math

import numpy as np


def log_sweep(t, f0: float, f1: float, duration: float, amplitude: float) -> np.ndarray:
    """A logarithmic swept sine from f0 to f1 [Hz] over `duration` [s] (zero after)."""
    t = np.asarray(t, dtype=float)
    k = np.log(f1 / f0) / duration
    phase = 2 * np.pi * f0 * (np.expm1(k * np.minimum(t, duration)) / k)
    return np.where(t <= duration, amplitude * np.sin(phase), 0.0)


def estimate_frf(u: np.ndarray, y: np.ndarray, T: float, freqs: np.ndarray) -> np.ndarray:
    u = np.asarray(u, float) - np.mean(u)
    y = np.asarray(y, float) - np.mean(y)
    U = np.fft.rfft(u)
    Y = np.fft.rfft(y)
    f = np.fft.rfftfreq(u.size, T)
    edges = np.sqrt(freqs[:-1] * freqs[1:])
    edges = np.concatenate([[freqs[0] ** 2 / edges[0]], edges, [freqs[-1] ** 2 / edges[-1]]])
    out = np.empty(freqs.size, dtype=complex)
    for i in range(freqs.size):
        sel = (f >= edges[i]) & (f < edges[i + 1])
        if not sel.any():
            sel = np.argmin(np.abs(f - freqs[i]))
        den = np.sum(np.abs(U[sel]) ** 2)
        out[i] = np.sum(Y[sel] * np.conj(U[sel])) / den if den > 0 else np.nan
    return out


def force_controller_frf(gains, T: float, f: np.ndarray) -> np.ndarray:
    z1 = np.exp(-2j * np.pi * np.asarray(f) * T)            # z^-1
    a = T / (gains.derivative_filter + T) if gains.derivative_filter > 0 else 1.0
    c = gains.k_i * T / (1 - z1) + gains.k_p + gains.k_d * a * (1 - z1) / (T * (1 - (1 - a) * z1))
    return gains.k_0 * c



# ---------------------------------------------------------------------------------------------------
# stepped sines: one tone at a time, first harmonic by least squares

def tone_periods(f: float, settle_periods: int = 1, settle_min: float = 0.25, periods: int = 2,
                 measure_min: float = 0.2) -> tuple[int, int]:
    """(settle, measured) whole periods of a tone at f [Hz]: at least the given counts and durations."""
    p = 1.0 / f
    return max(settle_periods, math.ceil(settle_min / p - 1e-9)), max(periods, math.ceil(measure_min / p - 1e-9))


def ramped_sine(t: float, f: float, amplitude: float, ramp: float, phase: float = 0.0) -> float:
    """amplitude * w(t) * sin(2 pi f t + phase), w a raised-cosine fade-in over `ramp` seconds (fewer transients)."""
    if t < 0:
        return 0.0
    w = 0.5 * (1.0 - math.cos(math.pi * t / ramp)) if t < ramp else 1.0
    return amplitude * w * math.sin(2 * math.pi * f * t + phase)


def first_harmonic(t: np.ndarray, x: np.ndarray, f: float, t0: float, t1: float, harmonics: int = 5) -> complex:
    """Complex amplitude X of the first harmonic of x over [t0, t1] (x ~ Re(X e^{j 2 pi f t}) + ...).

    Least squares on cos and sin of the fundamental and of its harmonics 2..`harmonics` (below the
    Nyquist frequency), a constant and a linear drift. The harmonics are in the model because the
    twin distorts (a 20-30 % second harmonic is common): over a whole number of periods they are
    orthogonal to the fundamental, but not to the drift regressor, through which they would bias it."""
    sel = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    tt = t[sel]
    dt = float(np.median(np.diff(tt))) if tt.size > 1 else 0.0
    cols = []
    for k in range(1, max(1, harmonics) + 1):
        if k > 1 and dt > 0 and k * f >= 0.45 / dt:
            break
        w = 2 * np.pi * k * f * tt
        cols += [np.cos(w), np.sin(w)]
    A = np.column_stack(cols + [np.ones_like(tt), tt - tt.mean()])
    c, *_ = np.linalg.lstsq(A, np.asarray(x, float)[sel], rcond=None)
    return complex(c[0], -c[1])      # a cos + b sin = Re((a - j b) e^{j w t})
