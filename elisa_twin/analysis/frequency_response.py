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
