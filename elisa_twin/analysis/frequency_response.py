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


# ---------------------------------------------------------------------------------------------------
# periodic multisine: the FRD used by the margin analyses

class Multisine:
    """A periodic multisine u(t) = sum_k a sin(2 pi k t / P + phi_k) with Schroeder phases.

    The tones are harmonics k of 1/P, log-spaced between f_lo and f_hi (every harmonic where the log
    grid is denser than 1/P), all with the same amplitude a = rms * sqrt(2 / K). Schroeder phases
    phi_k = -pi i (i - 1) / K keep the crest factor near 2 (Pintelon & Schoukens, ch. 5). Measured
    over whole periods in periodic steady state the DFT at the tone bins has no leakage, so the FRD
    is exact for a linear system and the best linear approximation of a nonlinear one (friction,
    flow limits) at this excitation level.

    `table(T)` is one period sampled at the controller period T (P must be a multiple of T); the
    value at a controller tick t is `table[round(t / T) % N]`, so the signal is bit-reproducible.
    """

    def __init__(self, f_lo: float, f_hi: float, period: float = 4.0, n_tones: int = 40, rms: float = 0.005):
        if not (0 < f_lo < f_hi) or period <= 0 or n_tones < 1 or rms <= 0:
            raise ValueError("multisine needs 0 < f_lo < f_hi, period > 0, n_tones >= 1, rms > 0")
        k = np.unique(np.round(np.geomspace(f_lo * period, f_hi * period, n_tones)).astype(int))
        self.harmonics = k[k >= 1]
        self.period = float(period)
        self.freqs = self.harmonics / self.period
        n = self.harmonics.size
        i = np.arange(1, n + 1)
        self.phases = -np.pi * i * (i - 1) / n
        self.amplitude = rms * np.sqrt(2.0 / n)

    def __call__(self, t) -> np.ndarray:
        t = np.asarray(t, float)
        w = 2 * np.pi * self.freqs
        return self.amplitude * np.sin(np.multiply.outer(t, w) + self.phases).sum(axis=-1)

    def table(self, T: float) -> np.ndarray:
        n = int(round(self.period / T))
        if n < 2 or abs(n * T - self.period) > 1e-9 * self.period:
            raise ValueError(f"multisine period {self.period} s is not a multiple of {T} s")
        return self(np.arange(n) * T)


def periodic_spectra(x: np.ndarray, samples_per_period: int, periods: int, harmonics: np.ndarray) -> np.ndarray:
    """DFT coefficients at the harmonic bins of the last `periods` whole periods of x, averaged.

    Returns an array (periods, K): one complex spectrum per period (for averaging and scatter)."""
    x = np.asarray(x, float)
    n = samples_per_period
    if x.size < n * periods:
        raise ValueError("record shorter than the periods to analyse")
    blocks = x[x.size - n * periods:].reshape(periods, n)
    return np.fft.rfft(blocks, axis=1)[:, harmonics]


def multisine_frf(d: np.ndarray, y: np.ndarray, samples_per_period: int, periods: int,
                  harmonics: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(H, scatter) from the reference d and the response y over the last whole periods:
    H = mean_p Y_p / mean_p D_p; scatter = std over the periods of Y_p / D_p divided by |H| (0 with one period)."""
    D = periodic_spectra(d, samples_per_period, periods, harmonics)
    Y = periodic_spectra(y, samples_per_period, periods, harmonics)
    H = Y.mean(axis=0) / D.mean(axis=0)
    scatter = (np.std(Y / D, axis=0) / np.abs(H)) if periods > 1 else np.zeros(H.size)
    return H, scatter
