"""International Roughness Index (IRI) of a sampled profile: the standard quarter car ("golden car").

Sources: Sayers, Gillespie, Queiroz, World Bank Technical Paper 45/46 (1986); Sayers, TRR 1501 (1995);
ASTM E1926-08; physics-notes.md §3.1. The paper (§3.1) uses the IRI to state which runways the rig can
reproduce (IRI > 2 mm/m; 3.5 mm/m "failed pavement").

Quarter car per unit sprung mass, driven by the profile *slope* yp at V = 80 km/h:

    state z = [z1, z2, z3, z4] = [sprung slope, its rate, unsprung slope, its rate]   (slopes [m/m])
    dz/dt = A z + B yp,
    A = [[0, 1, 0, 0], [-k2, -c, k2, c], [0, 0, 0, 1], [k2/mu, c/mu, -(k1 + k2)/mu, -c/mu]],
    B = [0, 0, 0, k1/mu],
    k1 = 653 s^-2 (tire), k2 = 63.3 s^-2 (suspension), c = 6 s^-1, mu = 0.15 (unsprung/sprung).

Exact zero-order-hold discretisation over one sample dx (time dx / V), with scipy.linalg.expm:

    ST = expm(A dx / V),   PR = A^-1 (ST - I) B,   z_i = ST z_{i-1} + PR yp_i.

Input: the tire-enveloping moving average over the 250 mm base length, applied as a slope,
yp_i = (y_{i+k} - y_i) / (k dx) with k = max(1, round(0.25 / dx)) intervals (the Sayers code; the
average of k + 1 points differenced). Initialisation: z1 = z3 = (y(11 m) - y(0)) / 11 m, z2 = z4 = 0
(11 m = 0.5 s at 80 km/h). Output:

    IRI = mean_i |z1_i - z3_i|   [m/m]  -> reported x 1000 in m/km = mm/m.

A constant grade gives exactly 0 and the IRI is linear in the profile amplitude. Segment IRIs (e.g.
per 100 m) run the filter continuously over the whole profile and average |z1 - z3| over the steps
whose midpoint falls in each segment. Non-uniformly sampled profiles are first linearly resampled at
``dx`` (default: their median spacing, at most 0.25 m).

Functions:
    golden_car_matrices(dx, speed=80/3.6) -> (ST, PR)
    iri(distance, elevation, *, segment_length=None, dx=None) -> IriResult   (IRI in mm/m)
    iri_from_csv(path, *, segment_length=None) -> IriResult
    plot_profile_iri(profile_x, profile_z, segment_iri, path_png)
    iri_command(profile, json_out, segment, plot) -> exit code: ``elisa-twin runway iri PROFILE.csv ...``
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numba import njit

from ..errors import UserError
from .runway import read_profile_csv

__all__ = [
    "GOLDEN_CAR",
    "IRI_SPEED",
    "IRI_BASE_LENGTH",
    "IRI_LEAD_IN",
    "golden_car_state_space",
    "golden_car_matrices",
    "IriResult",
    "iri",
    "iri_from_csv",
    "plot_profile_iri",
    "iri_command",
]

#: golden-car parameters per unit sprung mass: k1 [1/s^2] tire, k2 [1/s^2] suspension, c [1/s], mu [-]
GOLDEN_CAR = {"k1": 653.0, "k2": 63.3, "c": 6.0, "mu": 0.15}
IRI_SPEED = 80.0 / 3.6        # m/s
IRI_BASE_LENGTH = 0.25        # m, tire-enveloping moving average
IRI_LEAD_IN = 11.0            # m, initialisation length (0.5 s at 80 km/h)


def golden_car_state_space(k1=GOLDEN_CAR["k1"], k2=GOLDEN_CAR["k2"], c=GOLDEN_CAR["c"], mu=GOLDEN_CAR["mu"]):
    """(A, B) of the golden car with the profile slope as input (see the module docstring)."""
    a = np.array([[0.0, 1.0, 0.0, 0.0],
                  [-k2, -c, k2, c],
                  [0.0, 0.0, 0.0, 1.0],
                  [k2 / mu, c / mu, -(k1 + k2) / mu, -c / mu]])
    b = np.array([0.0, 0.0, 0.0, k1 / mu])
    return a, b


def golden_car_matrices(dx: float, speed: float = IRI_SPEED) -> tuple[np.ndarray, np.ndarray]:
    """Exact ZOH transition ST = expm(A dx/V) and input vector PR = A^-1 (ST - I) B for sample dx [m]."""
    from scipy.linalg import expm

    a, b = golden_car_state_space()
    st = expm(a * (dx / speed))
    pr = np.linalg.solve(a, (st - np.eye(4)) @ b)
    return st, pr


@njit(cache=True)
def _rectified_slope(yp, st, pr, z0, out):
    """Run z_i = ST z_{i-1} + PR yp_i from z0; out[i] = |z1_i - z3_i|."""
    z1, z2, z3, z4 = z0[0], z0[1], z0[2], z0[3]
    for i in range(yp.size):
        u = yp[i]
        n1 = st[0, 0] * z1 + st[0, 1] * z2 + st[0, 2] * z3 + st[0, 3] * z4 + pr[0] * u
        n2 = st[1, 0] * z1 + st[1, 1] * z2 + st[1, 2] * z3 + st[1, 3] * z4 + pr[1] * u
        n3 = st[2, 0] * z1 + st[2, 1] * z2 + st[2, 2] * z3 + st[2, 3] * z4 + pr[2] * u
        n4 = st[3, 0] * z1 + st[3, 1] * z2 + st[3, 2] * z3 + st[3, 3] * z4 + pr[3] * u
        z1, z2, z3, z4 = n1, n2, n3, n4
        out[i] = abs(z1 - z3)


@dataclass(frozen=True)
class IriResult:
    """IRI of a profile: ``iri`` [mm/m] over the whole profile, ``segments`` as (start_m, end_m, iri_mm_per_m),
    the sample spacing ``dx`` [m] used, the profile ``length`` [m], the moving-average intervals ``k``."""

    iri: float
    dx: float
    length: float
    k: int
    segment_length: float | None = None
    segments: tuple = field(default=())

    def as_dict(self) -> dict:
        return {
            "iri_mm_per_m": self.iri,
            "length_m": self.length,
            "dx_m": self.dx,
            "moving_average_intervals": self.k,
            "segment_length_m": self.segment_length,
            "segments": [{"start_m": a, "end_m": b, "iri_mm_per_m": v} for a, b, v in self.segments],
        }


#: resampling and segment bounds: 1e8 samples is 10,000 km at the 0.1 m step (0.8 GB), 1e5 segments far more
#: than any runway report lists
MAX_SAMPLES = 1e8
MAX_SEGMENTS = 100_000


def _uniform(distance: np.ndarray, elevation: np.ndarray, dx: float | None):
    steps = np.diff(distance)
    med = float(np.median(steps))
    uniform = np.max(np.abs(steps - med)) <= 1e-6 * med
    if dx is None:
        if uniform:
            return distance, elevation, med
        dx = min(med, IRI_BASE_LENGTH)
    elif uniform and abs(dx - med) <= 1e-9 * med:
        return distance, elevation, med
    steps_f = (distance[-1] - distance[0]) / dx
    if not steps_f <= MAX_SAMPLES:
        raise ValueError(f"profile too long to resample: {distance[-1] - distance[0]:.4g} m at dx {dx:g} m is more "
                         f"than {MAX_SAMPLES:.0e} samples")
    n = int(math.floor(steps_f + 1e-9)) + 1
    x = distance[0] + dx * np.arange(n)
    return x, np.interp(x, distance, elevation), float(dx)


def iri(distance, elevation, *, segment_length: float | None = None, dx: float | None = None) -> IriResult:
    """IRI [mm/m] of the profile (distance [m] strictly increasing, elevation [m]); optional segments.

    The profile must be longer than the 11 m lead-in plus the base length.
    """
    x = np.asarray(distance, dtype=np.float64)
    y = np.asarray(elevation, dtype=np.float64)
    if x.ndim != 1 or x.shape != y.shape or x.size < 2:
        raise ValueError("distance and elevation must be 1-D arrays of the same length >= 2")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ValueError("distance and elevation must be finite")
    if np.any(np.diff(x) <= 0):
        raise ValueError("distance must be strictly increasing")
    if dx is not None and not (dx > 0 and math.isfinite(dx)):
        raise ValueError(f"dx must be > 0, got {dx!r}")
    if segment_length is not None and not (segment_length > 0 and math.isfinite(segment_length)):
        raise ValueError(f"segment_length must be > 0, got {segment_length!r}")
    x, y, dx = _uniform(x, y, dx)
    length = float(x[-1] - x[0])
    k = max(1, int(round(IRI_BASE_LENGTH / dx)))
    i11 = int(round(IRI_LEAD_IN / dx))
    if x.size <= max(i11, k) + 1:
        raise ValueError(f"profile too short for the IRI: {length:.3f} m, need more than {IRI_LEAD_IN + k * dx:.3f} m")
    yp = (y[k:] - y[:-k]) / (k * dx)
    z0 = np.zeros(4)
    z0[0] = z0[2] = (y[i11] - y[0]) / (i11 * dx)
    st, pr = golden_car_matrices(dx)
    rs = np.empty(yp.size)
    _rectified_slope(yp, st, pr, z0, rs)
    total = 1000.0 * float(np.mean(rs))
    segments: list[tuple[float, float, float]] = []
    if segment_length is not None:
        if length / segment_length > MAX_SEGMENTS:
            raise ValueError(f"segment_length {segment_length:g} m cuts the {length:.4g} m profile into more than "
                             f"{MAX_SEGMENTS} segments")
        mid = x[: yp.size] + 0.5 * dx          # midpoint of each step of the quarter car
        idx = np.floor((mid - x[0]) / segment_length + 1e-12).astype(np.int64)
        for j in np.unique(idx):
            sel = idx == j
            if np.any(sel):
                a = float(x[0] + j * segment_length)
                b = float(min(x[0] + (j + 1) * segment_length, x[0] + (yp.size) * dx))
                segments.append((a, b, 1000.0 * float(np.mean(rs[sel]))))
    return IriResult(total, dx, length, k, segment_length, tuple(segments))


def iri_from_csv(path: str | Path, *, segment_length: float | None = None, dx: float | None = None) -> IriResult:
    """IRI of a profile CSV (header ``distance_m,elevation_m``). Bad files raise UserError naming the file."""
    d, z = read_profile_csv(path)
    try:
        return iri(d, z, segment_length=segment_length, dx=dx)
    except ValueError as exc:
        raise UserError(str(exc), file=str(path)) from None


def plot_profile_iri(profile_x, profile_z, segment_iri, path_png, *, title: str | None = None) -> Path:
    """Two panels: the profile [mm] against distance [m], and the segment IRI [mm/m] as bars with the
    paper's 2 mm/m (good) and 3.5 mm/m (failed pavement) thresholds. ``segment_iri``: an IriResult, or a
    sequence of (start_m, end_m, iri_mm_per_m). Writes a PNG (matplotlib, Agg) and returns its path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if isinstance(segment_iri, IriResult):
        segs = segment_iri.segments or ((float(np.min(profile_x)), float(np.max(profile_x)), segment_iri.iri),)
    else:
        segs = tuple(tuple(map(float, s)) for s in segment_iri)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True, constrained_layout=True)
    ax1.plot(np.asarray(profile_x), 1000.0 * np.asarray(profile_z), lw=0.7)
    ax1.set_ylabel("elevation [mm]")
    ax1.grid(True, alpha=0.3)
    if title:
        ax1.set_title(title)
    for a, b, v in segs:
        ax2.bar(a, v, width=b - a, align="edge", color="tab:orange", edgecolor="k", lw=0.4)
    ax2.axhline(2.0, color="g", ls="--", lw=1, label="2 mm/m (good)")
    ax2.axhline(3.5, color="r", ls="--", lw=1, label="3.5 mm/m (failed)")
    ax2.set_ylabel("IRI [mm/m]")
    ax2.set_xlabel("distance [m]")
    ax2.legend(loc="upper right", fontsize=8)
    ax2.grid(True, alpha=0.3)
    path = Path(path_png)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def iri_command(profile, json_out: bool = False, segment: float | None = None, plot=None, *, out=None) -> int:
    """``elisa-twin runway iri PROFILE.csv [--json] [--segment 100] [--plot FILE.png]`` (options declared in
    the command registry). Prints the IRI in mm/m (and the segment IRIs when ``segment`` is given), or one
    JSON object with ``json_out``. Returns 0; bad input raises UserError (the CLI prints it and exits 2)."""
    out = out or sys.stdout
    if segment is not None and not (segment > 0 and math.isfinite(segment)):
        raise UserError(f"must be a positive length in metres, got {segment!r}", file="--segment")
    res = iri_from_csv(profile, segment_length=segment)
    if plot:
        d, z = read_profile_csv(profile)
        plot_profile_iri(d, z, res, plot, title=f"{Path(profile).name}: IRI {res.iri:.3f} mm/m")
    if json_out:
        doc = {"file": str(profile), **res.as_dict()}
        if plot:
            doc["plot"] = str(plot)
        print(json.dumps(doc, indent=2), file=out)
    else:
        print(f"{profile}: IRI {res.iri:.3f} mm/m over {res.length:.2f} m (dx {res.dx:g} m)", file=out)
        for lo, hi, v in res.segments:
            print(f"  {lo:10.2f} - {hi:10.2f} m  IRI {v:7.3f} mm/m", file=out)
        if plot:
            print(f"wrote {plot}", file=out)
    return 0
