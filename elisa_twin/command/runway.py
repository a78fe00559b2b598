"""Runway profiles: elevation x_rw(s) [m] and slope dx_rw/ds [-] against distance s [m] along the runway.

The paper's runway module (§2.3) moves the pavement vertically as a function of the aircraft position
along the runway; eq. 4 is the periodic case

    x_rw = X0 sin(2 pi v t / L0)      (paper, eq. 4)  ==  X0 sin(2 pi s / L0)  with s = v t,

written here against distance, so the same profile holds when the speed v(t) varies during braking
(the generator integrates s = integral of v dt). At a gear rolling at speed v the vertical input rate is
dx_rw/dt = slope(s) * v.

Kinds (each a small frozen class with ``elevation(s)`` and ``slope(s)``; ``s`` a float takes a scalar
fast path with ``math``, an array is evaluated with numpy):

    Flat()                                   x = 0
    Sinusoid(amplitude X0, wavelength L0)    x = X0 sin(2 pi (s - start) / L0)                  (eq. 4)
    Bump(height H, length L)                 x = H/2 (1 - cos(2 pi (s - start) / L)),  start <= s <= start + L
                                             (discrete 1-cosine bump, Agostinacchio et al. 2014,
                                             physics-notes §4.3)
    Step(height H, ramp_length l)            half-cosine ramp x = H/2 (1 - cos(pi (s - start) / l)) over
                                             [start, start + l], then H: a finite slope (max pi H / 2 l)
                                             that a tire can roll over; C1 at both ends
    Crack(depth d, width w, ramp_length l)   a narrow depression: down by d with a half-cosine edge of
                                             length l, flat bottom, up again; w is the width at the
                                             surface (w >= 2 l)
    Measured(distance, elevation)            a measured profile, linear interpolation, held at its end
                                             values outside the table; from a CSV with the header
                                             ``distance_m,elevation_m`` (``Measured.from_csv``)
    Iso8608(road_class, seed)                seeded random roughness of ISO 8608 class A..H
    Sum(elements)                            the sum of several profiles

Every kind starts at ``start`` [m] (zero before it). A kind may instead carry ``start_time`` [s]
(§3.3: "irregularities added at a pre-defined time instant"): it is *pending* (contributes zero) until
the force-command generator resolves it with ``resolve(t, s_front)`` at that time, placing its start
right under the leading (nose) gear, ``start = s_front(start_time)``.

ISO 8608 random roughness (ISO 8608:2016, Mechanical vibration - Road surface profiles; Agostinacchio,
Ciampa, Olita, Eur. Transp. Res. Rev. 6 (2014) 267-275, for the harmonic-superposition method): the
one-sided displacement PSD

    G_d(n) = G_d(n0) (n / n0)^-w,   n0 = 0.1 cycles/m,  w = 2,
    G_d(n0) = 16, 64, 256, 1024, 4096, 16384, 65536, 262144 x 1e-6 m^3 for classes A..H
              (geometric means of the class ranges),

is realised on [n_min, n_max] = [0.01, 10] cycles/m as a sum of harmonics

    x(s) = sum_k sqrt(2 G_d(n_k) dn) cos(2 pi n_k s + phi_k),   n_k = k dn,  dn = 1 / length,

with phases phi_k uniform in [0, 2 pi) from ``numpy.random.default_rng(seed)`` (same seed, same
profile). The sum is evaluated once on a grid of spacing ``dx`` by an inverse real FFT (it is exactly
the harmonic sum at the grid points), with its exact derivative; both are interpolated linearly. The
profile is periodic with period ``length`` and is shifted so that x(start) = 0.

Units: s, start, lengths, heights [m]; start_time [s]; G_d [m^3] (m^2 per cycle/m).

``runway_from_config(list of dicts)`` builds a profile from data (scenario or runway file), strictly
validated; ``load_runway(name or path)`` reads a runway TOML file (``[[elements]]`` tables) from
``elisa_twin/data/runways``.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import numpy as np
from pydantic import Field, model_validator

from ..errors import UserError
from elisa_twin.model.paths import read_text
from elisa_twin.model.schema import Model, Q

__all__ = [
    "ISO8608_CLASSES",
    "ISO8608_N0",
    "RUNWAYS_DIR",
    "Flat",
    "Sinusoid",
    "Bump",
    "Step",
    "Crack",
    "Measured",
    "Iso8608",
    "Sum",
    "read_profile_csv",
    "write_profile_csv",
    "runway_from_config",
    "load_runway",
]

RUNWAYS_DIR = Path(__file__).resolve().parent.parent / "data" / "runways"

#: ISO 8608:2016 class -> G_d(n0) [m^3], the geometric mean of the class range (lower limit x 2)
ISO8608_CLASSES: dict[str, float] = {c: 16e-6 * 4.0**i for i, c in enumerate("ABCDEFGH")}
ISO8608_N0 = 0.1  # cycles/m


def _is_scalar(s) -> bool:
    return isinstance(s, (float, int)) and not isinstance(s, bool)


class _Profile:
    """Common behaviour: start handling, scalar/array dispatch, pending start times."""

    start: float
    start_time: float | None

    # subclasses implement _f(u) / _fs(u) (array / scalar, u = s - start >= 0) and _d / _ds (slope)
    def elevation(self, s):
        """Elevation x_rw(s) [m] at distance s [m] (float or array)."""
        if self.start_time is not None:
            return 0.0 if _is_scalar(s) else np.zeros(np.shape(s))
        if _is_scalar(s):
            u = float(s) - self.start
            return self._fs(u) if u >= 0.0 else 0.0
        u = np.asarray(s, dtype=np.float64) - self.start
        return np.where(u >= 0.0, self._f(np.maximum(u, 0.0)), 0.0)

    def slope(self, s):
        """Slope dx_rw/ds [-] at distance s [m] (float or array)."""
        if self.start_time is not None:
            return 0.0 if _is_scalar(s) else np.zeros(np.shape(s))
        if _is_scalar(s):
            u = float(s) - self.start
            return self._ds(u) if u >= 0.0 else 0.0
        u = np.asarray(s, dtype=np.float64) - self.start
        return np.where(u >= 0.0, self._d(np.maximum(u, 0.0)), 0.0)

    def pending_start_times(self) -> tuple[float, ...]:
        return () if self.start_time is None else (self.start_time,)

    def resolve(self, t: float, s_front: float):
        """This profile with its start time (if due, start_time <= t) turned into start = s_front."""
        if self.start_time is not None and self.start_time <= t:
            return replace(self, start=float(s_front), start_time=None)
        return self


def _check_start(obj) -> None:
    for name in ("start",):
        v = float(getattr(obj, name))
        if not math.isfinite(v):
            raise ValueError(f"{name} must be finite, got {v!r}")
        object.__setattr__(obj, name, v)
    if obj.start_time is not None:
        v = float(obj.start_time)
        if not (math.isfinite(v) and v >= 0.0):
            raise ValueError(f"start_time must be finite and >= 0, got {v!r}")
        object.__setattr__(obj, "start_time", v)


def _positive(obj, *names) -> None:
    for name in names:
        v = float(getattr(obj, name))
        if not (math.isfinite(v) and v > 0.0):
            raise ValueError(f"{name} must be finite and > 0, got {v!r}")
        object.__setattr__(obj, name, v)


def _finite(obj, *names) -> None:
    for name in names:
        v = float(getattr(obj, name))
        if not math.isfinite(v):
            raise ValueError(f"{name} must be finite, got {v!r}")
        object.__setattr__(obj, name, v)


@dataclass(frozen=True)
class Flat(_Profile):
    """A perfectly flat runway, x_rw = 0."""

    start: float = 0.0
    start_time: float | None = None

    def elevation(self, s):
        """0 [m] (float or array): `_Profile.elevation`'s values without its array work (the aircraft
        model samples the runway at every substep)."""
        return 0.0 if _is_scalar(s) else np.zeros(np.shape(s))

    def slope(self, s):
        """0 [-] (float or array), as `elevation`."""
        return 0.0 if _is_scalar(s) else np.zeros(np.shape(s))

    def _fs(self, u):
        return 0.0

    def _f(self, u):
        return np.zeros_like(u)

    _ds = _fs
    _d = _f


@dataclass(frozen=True)
class Sinusoid(_Profile):
    """Periodic irregularities, eq. 4: x = X0 sin(2 pi (s - start) / L0) for start <= s (< start + length).

    amplitude X0 [m] (any sign), wavelength (pitch) L0 [m] > 0, length [m] > 0 or None (endless).
    """

    amplitude: float
    wavelength: float
    start: float = 0.0
    start_time: float | None = None
    length: float | None = None

    def __post_init__(self):
        _finite(self, "amplitude")
        _positive(self, "wavelength")
        if self.length is not None:
            _positive(self, "length")
        _check_start(self)

    def _fs(self, u):
        if self.length is not None and u > self.length:
            return 0.0
        return self.amplitude * math.sin(2.0 * math.pi * u / self.wavelength)

    def _f(self, u):
        x = self.amplitude * np.sin(2.0 * np.pi * u / self.wavelength)
        return x if self.length is None else np.where(u <= self.length, x, 0.0)

    def _ds(self, u):
        if self.length is not None and u > self.length:
            return 0.0
        k = 2.0 * math.pi / self.wavelength
        return self.amplitude * k * math.cos(k * u)

    def _d(self, u):
        k = 2.0 * np.pi / self.wavelength
        d = self.amplitude * k * np.cos(k * u)
        return d if self.length is None else np.where(u <= self.length, d, 0.0)


@dataclass(frozen=True)
class Bump(_Profile):
    """Discrete 1-cosine bump: x = H/2 (1 - cos(2 pi (s - start)/L)) on [start, start + L], else 0.

    height H [m] (negative: a dip), length L [m] > 0. Source: physics-notes §4.3 (bumproad.m after
    Agostinacchio et al., Eur. Transp. Res. Rev. 6(3) 2014).
    """

    height: float
    length: float
    start: float = 0.0
    start_time: float | None = None

    def __post_init__(self):
        _finite(self, "height")
        _positive(self, "length")
        _check_start(self)

    def _fs(self, u):
        if u > self.length:
            return 0.0
        return 0.5 * self.height * (1.0 - math.cos(2.0 * math.pi * u / self.length))

    def _f(self, u):
        return np.where(u <= self.length, 0.5 * self.height * (1.0 - np.cos(2.0 * np.pi * u / self.length)), 0.0)

    def _ds(self, u):
        if u > self.length:
            return 0.0
        k = 2.0 * math.pi / self.length
        return 0.5 * self.height * k * math.sin(k * u)

    def _d(self, u):
        k = 2.0 * np.pi / self.length
        return np.where(u <= self.length, 0.5 * self.height * k * np.sin(k * u), 0.0)


def _ramp(u, length):
    """Half-cosine ramp 0 -> 1 over [0, length] (scalar) and its derivative."""
    if u <= 0.0:
        return 0.0, 0.0
    if u >= length:
        return 1.0, 0.0
    a = math.pi * u / length
    return 0.5 * (1.0 - math.cos(a)), 0.5 * math.pi / length * math.sin(a)


def _ramp_arr(u, length):
    uc = np.clip(u, 0.0, length)
    a = np.pi * uc / length
    r = 0.5 * (1.0 - np.cos(a))
    d = np.where((u > 0.0) & (u < length), 0.5 * np.pi / length * np.sin(a), 0.0)
    return r, d


@dataclass(frozen=True)
class Step(_Profile):
    """A step of ``height`` [m] (up > 0, down < 0) reached over a half-cosine ramp of ``ramp_length`` [m].

    x = H/2 (1 - cos(pi (s - start)/l)) on [start, start + l], H beyond. The ramp keeps the slope finite
    (at most pi H / (2 l)) so the tire deflection rate stays bounded; a real tire envelops a sharp
    edge over roughly its footprint length, so l of a few centimetres (default 50 mm) is a fair model.
    """

    height: float
    ramp_length: float = 0.05
    start: float = 0.0
    start_time: float | None = None

    def __post_init__(self):
        _finite(self, "height")
        _positive(self, "ramp_length")
        _check_start(self)

    def _fs(self, u):
        r, _ = _ramp(u, self.ramp_length)
        return self.height * r

    def _f(self, u):
        return self.height * _ramp_arr(u, self.ramp_length)[0]

    def _ds(self, u):
        return self.height * _ramp(u, self.ramp_length)[1]

    def _d(self, u):
        return self.height * _ramp_arr(u, self.ramp_length)[1]


@dataclass(frozen=True)
class Crack(_Profile):
    """A crack or gap: a narrow depression of ``depth`` [m] > 0 and surface ``width`` [m].

    x = -d r(s - start) for the falling edge, -d for the flat bottom, -d r(start + w - s) for the rising
    edge, with r the half-cosine ramp of length ``ramp_length`` l (w >= 2 l; default l = min(10 mm, w/2)).
    The profile is what the tire's contact patch sees; a crack much narrower than the footprint is
    partly bridged by the tire, which the user can represent by a smaller depth.
    """

    depth: float
    width: float
    ramp_length: float | None = None
    start: float = 0.0
    start_time: float | None = None

    def __post_init__(self):
        _positive(self, "depth", "width")
        if self.ramp_length is None:
            object.__setattr__(self, "ramp_length", min(0.01, 0.5 * self.width))
        _positive(self, "ramp_length")
        if 2.0 * self.ramp_length > self.width * (1.0 + 1e-12):
            raise ValueError(f"ramp_length ({self.ramp_length!r} m) must not exceed width/2 ({self.width / 2!r} m)")
        _check_start(self)

    def _fs(self, u):
        if u >= self.width:
            return 0.0
        a, _ = _ramp(u, self.ramp_length)
        b, _ = _ramp(self.width - u, self.ramp_length)
        return -self.depth * min(a, b)

    def _f(self, u):
        a, _ = _ramp_arr(u, self.ramp_length)
        b, _ = _ramp_arr(self.width - u, self.ramp_length)
        return np.where(u < self.width, -self.depth * np.minimum(a, b), 0.0)

    def _ds(self, u):
        if u >= self.width:
            return 0.0
        if u <= 0.5 * self.width:
            return -self.depth * _ramp(u, self.ramp_length)[1]
        return self.depth * _ramp(self.width - u, self.ramp_length)[1]

    def _d(self, u):
        da = _ramp_arr(u, self.ramp_length)[1]
        db = _ramp_arr(self.width - u, self.ramp_length)[1]
        return np.where(u < self.width, np.where(u <= 0.5 * self.width, -self.depth * da, self.depth * db), 0.0)


# ---------------------------------------------------------------------------------------------------
# measured profiles

HEADER = ("distance_m", "elevation_m")


def read_profile_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a profile CSV: header ``distance_m,elevation_m``, then one sample a line, distances strictly
    increasing, at least two rows, finite numbers. Returns (distance [m], elevation [m]) arrays.

    Raises UserError naming the file and the line for a bad file.
    """
    path = Path(path)
    text = read_text(path, "a CSV profile", encoding="utf-8-sig")
    try:
        rows = list(csv.reader(text.splitlines()))
    except csv.Error as exc:                    # a field longer than csv's limit (128 KiB)
        raise UserError(f"not a CSV profile: {exc}", file=str(path)) from None
    # skip blank lines but keep line numbers
    numbered = [(i + 1, r) for i, r in enumerate(rows) if r and any(c.strip() for c in r)]
    if not numbered:
        raise UserError("empty file, expected the header 'distance_m,elevation_m'", file=str(path))
    line, header = numbered[0]
    if tuple(c.strip() for c in header) != HEADER:
        raise UserError(f"line {line}: header must be 'distance_m,elevation_m', got {','.join(header)!r}",
                        file=str(path))
    xs, zs = [], []
    for line, row in numbered[1:]:
        if len(row) != 2:
            raise UserError(f"line {line}: expected 2 columns (distance_m,elevation_m), got {len(row)}",
                            file=str(path))
        try:
            x, z = float(row[0]), float(row[1])
        except ValueError:
            raise UserError(f"line {line}: not a number: {','.join(row)!r}", file=str(path)) from None
        if not (math.isfinite(x) and math.isfinite(z)):
            raise UserError(f"line {line}: values must be finite, got {','.join(row)!r}", file=str(path))
        if xs and x <= xs[-1]:
            raise UserError(f"line {line}: distance {x!r} m does not increase (previous {xs[-1]!r} m)",
                            file=str(path))
        xs.append(x)
        zs.append(z)
    if len(xs) < 2:
        raise UserError("need at least two samples after the header", file=str(path))
    return np.asarray(xs), np.asarray(zs)


def write_profile_csv(path: str | Path, distance, elevation) -> None:
    """Write a profile CSV with the header ``distance_m,elevation_m`` (repr precision: exact round trip)."""
    distance = np.asarray(distance, dtype=float)
    elevation = np.asarray(elevation, dtype=float)
    with open(path, "w", encoding="utf-8", newline="") as fh:
        fh.write(",".join(HEADER) + "\n")
        for x, z in zip(distance, elevation):
            fh.write(f"{float(x)!r},{float(z)!r}\n")


@dataclass(frozen=True)
class Measured(_Profile):
    """A measured profile: linear interpolation of (distance, elevation) samples [m].

    The table's first distance is placed at ``start``: x(s) = z(d0 + s - start) (- z0 when
    ``zero_at_start``, default, so the profile joins the flat runway before it without a step);
    beyond the last sample the end value is held. ``source`` is kept for messages only.
    """

    distance: tuple = field(repr=False)
    elevation_table: tuple = field(repr=False)
    start: float = 0.0
    start_time: float | None = None
    zero_at_start: bool = True
    source: str = ""

    def __post_init__(self):
        d = np.asarray(self.distance, dtype=np.float64)
        z = np.asarray(self.elevation_table, dtype=np.float64)
        if d.ndim != 1 or d.shape != z.shape or d.size < 2:
            raise ValueError("distance and elevation must be 1-D of the same length >= 2")
        if not (np.all(np.isfinite(d)) and np.all(np.isfinite(z))):
            raise ValueError("distance and elevation must be finite")
        if np.any(np.diff(d) <= 0.0):
            raise ValueError("distance must be strictly increasing")
        object.__setattr__(self, "distance", tuple(d.tolist()))
        object.__setattr__(self, "elevation_table", tuple(z.tolist()))
        object.__setattr__(self, "_d_arr", d - d[0])
        object.__setattr__(self, "_z_arr", z - (z[0] if self.zero_at_start else 0.0))
        object.__setattr__(self, "_slopes", np.diff(self._z_arr) / np.diff(self._d_arr))
        _check_start(self)

    @classmethod
    def from_csv(cls, path: str | Path, *, start: float = 0.0, start_time: float | None = None,
                 zero_at_start: bool = True) -> "Measured":
        d, z = read_profile_csv(path)
        return cls(tuple(d), tuple(z), start=start, start_time=start_time, zero_at_start=zero_at_start,
                   source=str(path))

    def _f(self, u):
        return np.interp(u, self._d_arr, self._z_arr)

    def _fs(self, u):
        return float(np.interp(u, self._d_arr, self._z_arr))

    def _d(self, u):
        i = np.searchsorted(self._d_arr, u, side="right") - 1
        inside = (i >= 0) & (i < self._slopes.size)
        return np.where(inside, self._slopes[np.clip(i, 0, self._slopes.size - 1)], 0.0)

    def _ds(self, u):
        return float(self._d(np.asarray([u]))[0])


# ---------------------------------------------------------------------------------------------------
# ISO 8608 random roughness

@dataclass(frozen=True)
class Iso8608(_Profile):
    """Seeded random roughness of ISO 8608 class ``road_class`` (A..H), see the module docstring.

    seed: int for numpy.random.default_rng; length [m]: period of the realisation (>= 1 / n_min);
    dx [m]: grid of the FFT evaluation (n_max < 1 / (2 dx)); n_min, n_max [cycles/m]: band;
    gd_n0 [m^3]: overrides the class value G_d(n0) when given; waviness w [-] (ISO 8608: 2).
    """

    road_class: str
    seed: int
    start: float = 0.0
    start_time: float | None = None
    length: float = 2000.0
    dx: float = 0.01
    n_min: float = 0.01
    n_max: float = 10.0
    gd_n0: float | None = None
    waviness: float = 2.0

    def __post_init__(self):
        if self.road_class not in ISO8608_CLASSES:
            raise ValueError(f"road_class must be one of {', '.join(ISO8608_CLASSES)}, got {self.road_class!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {self.seed!r}")
        _positive(self, "length", "dx", "n_min", "n_max", "waviness")
        if self.gd_n0 is not None:
            _positive(self, "gd_n0")
        if self.n_max <= self.n_min:
            raise ValueError(f"n_max ({self.n_max!r}) must exceed n_min ({self.n_min!r}) cycles/m")
        if self.n_max >= 0.5 / self.dx:
            raise ValueError(f"n_max ({self.n_max!r} cycles/m) must be below the grid Nyquist 1/(2 dx) = "
                             f"{0.5 / self.dx!r} cycles/m")
        if self.length * self.n_min < 1.0 - 1e-9:
            raise ValueError(f"length ({self.length!r} m) must be >= 1/n_min ({1.0 / self.n_min!r} m)")
        _check_start(self)
        n = int(round(self.length / self.dx))
        n += n % 2
        length = n * self.dx                      # the realised period (length rounded to the grid)
        dn = 1.0 / length
        k = np.arange(n // 2 + 1)
        nk = k * dn
        band = (nk >= self.n_min * (1 - 1e-12)) & (nk <= self.n_max * (1 + 1e-12))
        rng = np.random.default_rng(int(self.seed))
        phases = rng.uniform(0.0, 2.0 * np.pi, size=int(band.sum()))
        amp = np.zeros(k.size)
        amp[band] = np.sqrt(2.0 * self.psd(nk[band]) * dn)
        spec = np.zeros(k.size, dtype=complex)
        spec[band] = 0.5 * n * amp[band] * np.exp(1j * phases)
        z = np.fft.irfft(spec, n=n)
        dz = np.fft.irfft(spec * (2j * np.pi * nk), n=n)
        z = z - z[0]
        # closed grid (one period, last point = first) for interpolation
        object.__setattr__(self, "_period", length)
        object.__setattr__(self, "_grid", np.arange(n + 1) * self.dx)
        object.__setattr__(self, "_z", np.append(z, z[0]))
        object.__setattr__(self, "_dz", np.append(dz, dz[0]))
        object.__setattr__(self, "_n_harmonics", int(band.sum()))

    @property
    def g_n0(self) -> float:
        """G_d(n0) [m^3] of this profile."""
        return self.gd_n0 if self.gd_n0 is not None else ISO8608_CLASSES[self.road_class]

    def psd(self, n):
        """Target one-sided displacement PSD G_d(n) [m^3] at spatial frequency n [cycles/m]."""
        return self.g_n0 * (np.asarray(n, dtype=float) / ISO8608_N0) ** (-self.waviness)

    def _f(self, u):
        return np.interp(np.mod(u, self._period), self._grid, self._z)

    def _fs(self, u):
        return float(np.interp(u % self._period, self._grid, self._z))

    def _d(self, u):
        return np.interp(np.mod(u, self._period), self._grid, self._dz)

    def _ds(self, u):
        return float(np.interp(u % self._period, self._grid, self._dz))


# ---------------------------------------------------------------------------------------------------
# sums

@dataclass(frozen=True)
class Sum:
    """The sum of several profiles (each with its own start / start_time)."""

    elements: tuple

    def __post_init__(self):
        object.__setattr__(self, "elements", tuple(self.elements))

    def elevation(self, s):
        if _is_scalar(s):
            return float(sum(e.elevation(s) for e in self.elements))
        out = np.zeros(np.shape(s))
        for e in self.elements:
            out = out + e.elevation(s)
        return out

    def slope(self, s):
        if _is_scalar(s):
            return float(sum(e.slope(s) for e in self.elements))
        out = np.zeros(np.shape(s))
        for e in self.elements:
            out = out + e.slope(s)
        return out

    def pending_start_times(self) -> tuple[float, ...]:
        return tuple(sorted(t for e in self.elements for t in e.pending_start_times()))

    def resolve(self, t: float, s_front: float) -> "Sum":
        return Sum(tuple(e.resolve(t, s_front) for e in self.elements))


# ---------------------------------------------------------------------------------------------------
# from data

class _Elem(Model):
    start: Q("m") = 0.0
    start_time: Q("s", ge=0) | None = None

    @model_validator(mode="after")
    def _one_start(self):
        if self.start_time is not None and self.start != 0.0:
            raise ValueError("give either start (a distance) or start_time, not both")
        return self


class _FlatCfg(_Elem):
    kind: Literal["flat"]


class _SinusoidCfg(_Elem):
    kind: Literal["sinusoid"]
    amplitude: Q("m")
    wavelength: Q("m", gt=0)
    length: Q("m", gt=0) | None = None


class _BumpCfg(_Elem):
    kind: Literal["bump"]
    height: Q("m")
    length: Q("m", gt=0)


class _StepCfg(_Elem):
    kind: Literal["step"]
    height: Q("m")
    ramp_length: Q("m", gt=0) = 0.05


class _CrackCfg(_Elem):
    kind: Literal["crack"]
    depth: Q("m", gt=0)
    width: Q("m", gt=0)
    ramp_length: Q("m", gt=0) | None = None

    @model_validator(mode="after")
    def _ramp_fits(self):
        if self.ramp_length is not None and 2 * self.ramp_length > self.width:
            raise ValueError("ramp_length must not exceed width/2")
        return self


class _MeasuredCfg(_Elem):
    kind: Literal["measured"]
    file: str
    zero_at_start: bool = True


class _IsoCfg(_Elem):
    kind: Literal["iso8608"]
    road_class: Literal["A", "B", "C", "D", "E", "F", "G", "H"]
    seed: Annotated[int, Field(ge=0, strict=True)]
    length: Q("m", gt=0) = 2000.0
    dx: Q("m", gt=0) = 0.01
    n_min: Q("1/m", gt=0) = 0.01
    n_max: Q("1/m", gt=0) = 10.0


_ElemCfg = Annotated[Union[_FlatCfg, _SinusoidCfg, _BumpCfg, _StepCfg, _CrackCfg, _MeasuredCfg, _IsoCfg],
                     Field(discriminator="kind")]


class RunwayConfig(Model):
    elements: list[_ElemCfg]


def _build(cfg, base_dir: Path | None, source: str, index: int):
    common = dict(start=cfg.start, start_time=cfg.start_time)
    try:
        if cfg.kind == "flat":
            return Flat(**common)
        if cfg.kind == "sinusoid":
            return Sinusoid(cfg.amplitude, cfg.wavelength, length=cfg.length, **common)
        if cfg.kind == "bump":
            return Bump(cfg.height, cfg.length, **common)
        if cfg.kind == "step":
            return Step(cfg.height, cfg.ramp_length, **common)
        if cfg.kind == "crack":
            return Crack(cfg.depth, cfg.width, cfg.ramp_length, **common)
        if cfg.kind == "measured":
            path = Path(cfg.file)
            if not path.is_absolute():
                candidates = [p / path for p in ((base_dir,) if base_dir else ()) + (RUNWAYS_DIR,)]
                path = next((c for c in candidates if c.is_file()), candidates[0])
            return Measured.from_csv(path, zero_at_start=cfg.zero_at_start, **common)
        if cfg.kind == "iso8608":
            return Iso8608(cfg.road_class, cfg.seed, length=cfg.length, dx=cfg.dx, n_min=cfg.n_min,
                           n_max=cfg.n_max, **common)
    except ValueError as exc:
        raise UserError(str(exc), file=source, key=f"elements.{index}") from None
    raise UserError(f"unknown kind {cfg.kind!r}", file=source, key=f"elements.{index}.kind")  # pragma: no cover


def runway_from_config(items: list[dict[str, Any]] | None, *, source: str = "runway",
                       base_dir: str | Path | None = None):
    """A runway profile from a list of element tables, e.g.

        [{"kind": "sinusoid", "amplitude": "5 mm", "wavelength": "10 m", "start_time": "3 s"}]

    kinds: flat, sinusoid (amplitude, wavelength[, length]), bump (height, length), step (height
    [, ramp_length]), crack (depth, width[, ramp_length]), measured (file[, zero_at_start]; relative
    paths against ``base_dir`` then elisa_twin/data/runways), iso8608 (road_class, seed[, length, dx,
    n_min, n_max]); each with start (distance) or start_time. Values are SI numbers or pint strings.
    An empty list or None is a flat runway. Bad input raises UserError naming ``source`` and the key
    ``elements.<i>.<field>``.
    """
    from elisa_twin.model.params import validate

    if items is None:
        items = []
    if not isinstance(items, list):
        raise UserError("expected a list of runway element tables", file=source, key="elements")
    cfg = validate(RunwayConfig, {"elements": items}, source)
    base = Path(base_dir) if base_dir is not None else None
    elements = tuple(_build(c, base, source, i) for i, c in enumerate(cfg.elements))
    if not elements:
        return Flat()
    return elements[0] if len(elements) == 1 else Sum(elements)


def load_runway(ref: str | Path):
    """A runway file (TOML with ``[[elements]]`` tables and an optional ``description``) by shipped name
    (``elisa_twin/data/runways/<name>.toml``) or path."""
    from elisa_twin.model.params import read_toml
    from elisa_twin.model.paths import resolve_data_file

    path = resolve_data_file(ref, RUNWAYS_DIR, "runway")
    doc = read_toml(path)
    unknown = set(doc) - {"elements", "description", "name"}
    if unknown:
        raise UserError("unknown key", file=str(path), key=sorted(unknown)[0])
    if "elements" not in doc:
        raise UserError("missing key", file=str(path), key="elements")
    return runway_from_config(doc["elements"], source=str(path), base_dir=path.parent)
