"""How well the load-cell force follows the force command in a drum-speed window (R6 of docs/design.md §7).

The paper's Fig. 16-17 (§3.3): on the 5 mm / 10 m runway at 60 m/s the HLA force follows the aircraft
model's command, with "minimal delay" near 22 m/s, where the 10 m pitch excites the leg resonance
(f = v / L0 = 2.2 Hz). The twin's figure for it is a complex gain of the measured force over the
command, taken where the drum tip speed is in [lo_speed, hi_speed]:

1. both signals are band-passed over the whole record (zero-phase Butterworth, `sosfiltfilt`,
   order 4, default 0.8-6 Hz: the runway's band at 8-60 m/s on the 10 m pitch; the static load and
   the touchdown transient drop out), so edge effects stay out of a window inside the record;
2. their analytic signals c(t), m(t) (`scipy.signal.hilbert`) carry the instantaneous amplitude and
   phase of the irregularity's force, whatever its frequency as the drum slows down;
3. in the window (drum tip speed within [lo, hi], and by default only while the aircraft model loads
   the leg: phases loading, braking, standstill, as the summary's `force_tracking_rms_n`),

       H = sum(conj(c) m) / sum(|c|^2)       (least-squares complex gain of m on c)

   gain = 20 log10 |H| dB, phase lag = -angle(H) in degrees (positive: the measured force lags).

A measured force k c(t - tau) gives |H| = k and a lag of 360 f tau at frequency f (tests/analysis).
The signals: `force_cmd` (the command the force loop regulates to: the aircraft model's F_MLG, weight
-compensated) against `load_cell_force` (the physical force between rod and platform, the signal of
the closed-loop analysis; `measured="load_cell_meas"` takes the RT computer's A/D reading instead),
the window on `drum_tip_speed` (m/s).

    force_tracking_gain(signals, lo_speed, hi_speed, band=(0.8, 6.0)) -> (gain_db, phase_lag_deg, samples)

`signals`: a mapping of name -> array, a pyarrow Table (a run's signals.parquet) or a `Run`. A window
the run never reaches gives (nan, nan, 0). `elisa-twin analyze tracking RUN_DIR --speeds LO,HI` prints it.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

#: the phases in which the aircraft model commands the load (sequencer: loading, braking, standstill)
LOADED_PHASES = (3, 4, 5)
DEFAULT_BAND = (0.8, 6.0)     # Hz
ORDER = 4


class TrackingGain(NamedTuple):
    gain_db: float            # 20 log10 |H|
    phase_lag_deg: float      # -angle(H) in degrees, in (-180, 180]; > 0: the measured force lags
    samples: int              # samples in the window


def _column(signals, name: str) -> np.ndarray:
    if hasattr(signals, "column_names") and hasattr(signals, "column"):       # pyarrow Table
        if name not in signals.column_names:
            raise KeyError(f"no signal {name!r} in the run")
        return np.asarray(signals.column(name).to_numpy(), float)
    if hasattr(signals, "signals") and not isinstance(signals, dict):          # a Run
        return _column(signals.signals, name)
    if name not in signals:
        raise KeyError(f"no signal {name!r} in the run")
    return np.asarray(signals[name], float)


def _has(signals, name: str) -> bool:
    try:
        _column(signals, name)
        return True
    except KeyError:
        return False


def force_tracking_gain(signals, lo_speed: float, hi_speed: float, band: tuple[float, float] = DEFAULT_BAND, *,
                        command: str = "force_cmd", measured: str = "load_cell_force",
                        speed: str = "drum_tip_speed", phases=LOADED_PHASES, order: int = ORDER) -> TrackingGain:
    """(gain_db, phase_lag_deg, samples) of `measured` over `command` where `speed` is in [lo, hi]
    (module docstring); `phases=None` takes every phase (also when the signals have no `phase`)."""
    from scipy import signal as sps
    lo, hi = float(lo_speed), float(hi_speed)
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
        raise ValueError(f"speed window must be finite with lo <= hi, got ({lo_speed!r}, {hi_speed!r})")
    t = _column(signals, "time")
    if t.size < 2:
        raise ValueError("needs at least two samples")
    dt = np.diff(t)
    T = float(np.median(dt))
    if not (T > 0 and np.all(np.abs(dt - T) <= 1e-6 * T + 1e-12)):
        raise ValueError("the signals must be sampled uniformly in time")
    f_lo, f_hi = (float(x) for x in band)
    if not (0 < f_lo < f_hi < 0.5 / T):
        raise ValueError(f"band must satisfy 0 < lo < hi < Nyquist ({0.5 / T:g} Hz), got {band!r}")
    sos = sps.butter(order, [f_lo, f_hi], btype="bandpass", fs=1.0 / T, output="sos")
    c = sps.hilbert(sps.sosfiltfilt(sos, _column(signals, command)))
    m = sps.hilbert(sps.sosfiltfilt(sos, _column(signals, measured)))
    v = _column(signals, speed)
    win = (v >= lo) & (v <= hi)
    if phases is not None and _has(signals, "phase"):
        win &= np.isin(np.rint(_column(signals, "phase")).astype(int), np.asarray(phases, int))
    n = int(np.count_nonzero(win))
    den = float(np.sum(np.abs(c[win]) ** 2))
    if n == 0 or den == 0.0:
        return TrackingGain(math.nan, math.nan, n)
    H = complex(np.sum(np.conj(c[win]) * m[win]) / den)
    if H == 0:
        return TrackingGain(-math.inf, math.nan, n)
    lag = -math.degrees(math.atan2(H.imag, H.real))
    if lag <= -180.0:
        lag += 360.0
    return TrackingGain(20.0 * math.log10(abs(H)), lag, n)
