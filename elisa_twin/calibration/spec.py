"""The calibration spec: which rig keys are free (with physical bounds), what the twin must match, how to search.

    rig = "baseline"                       # rig name or path; its values are the start unless `start` says
    description = "platform mass and tire stiffness from a measured FRF"
    [free."platform.mass"]
    bounds = ["250 kg", "450 kg"]          # physical bounds (the rig's units: strings or SI numbers)
    start = "300 kg"                       # optional, default the rig's value
    scale = "linear"                       # or "log" (the search runs on log(x) within the bounds)
    reason = "welded platform, no drawing" # optional, written beside the calibrated value
    also = { "platform.guide_friction" = 0.5 }   # optional: keys of the same unit tied to it (value x factor)
    [[targets]]
    name = "frf-5kN"                       # frequency-response points (closed loop, load cell / command)
    kind = "frf"
    file = "measured_frf.csv"              # columns freq_hz, gain_db, phase_deg, amplitude_n, mean_n
    gain_tolerance_db = 0.2                # the residual is (twin - measured) / tolerance
    phase_tolerance_deg = 2.0
    [[targets]]
    name = "landing-tracking"              # one summary figure of a scenario run
    kind = "summary"
    scenario = "landing-dry-55"
    figure = "force_tracking_rms_n"
    value = 240.0
    tolerance = 10.0
    [[targets]]                            # the paper's rows: R1 margins, R2 bandwidth
    name = "R1-locked"
    kind = "margins"
    fixture = "locked"                     # force default: 30 kN on the leg ("free"), 0 kN locked
    gain_margin_db = 25.6                  # with gain_margin_tolerance_db (1 dB), phase_margin_deg / _tolerance_deg (5)
    [[targets]]
    name = "R2-50kN"
    kind = "bandwidth"
    fixture = "locked"
    amplitude = 50e3                       # N (mean: default 30 kN free, 0 locked)
    freqs = [0.3, 0.5, 0.8, 1.2, 2.0]      # Hz, the sine tests (the -3 dB crossing interpolated between them)
    bandwidth_hz = 1.0
    tolerance_hz = 0.2
    side = "below"                         # an upper limit; optional peak_max_db with peak_tolerance_db
    [[targets]]
    name = "R3"                            # the virtual gear's first resonance (linearised, lift on)
    kind = "resonance"
    frequency_hz = 2.25
    tolerance_hz = 0.05                    # speed (22 m/s), x0 (6 mm), mass_factor (1) optional
    [[targets]]
    name = "rig-run-12"                    # a measured run: command (and drum speed) in, load cell out
    kind = "timeseries"
    file = "run12.csv"                     # columns time_s, force_cmd_n, load_cell_n [, drum_speed_mps]
    scenario = "sine-5kN-2Hz"              # the set-up (descent, loading); its command replaced by the file's
    tolerance_n = 200.0                    # start (s) optional: rows before it are not compared
    [method]
    name = "least_squares"                 # least_squares | differential_evolution | nsga2 | morris (screening only)
    max_evaluations = 60
    seed = 1
    warm_start = ["earlier-run"]           # nsga2: the first population from these folders' best points
    [screening]                            # optional: a Morris screening (SALib) before the search
    trajectories = 6

File paths are relative to the spec. Loading is strict: an unknown key, a bound outside the schema's
range, a rig key that does not exist or has no unit-bearing number is a UserError naming the spec and the key.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import numpy as np
from pydantic import Field, ValidationError

from ..errors import UserError
from elisa_twin.model.params import Rig, load_rig, read_toml, unit_of
from elisa_twin.model.schema import Model, first_error
from elisa_twin.model.units import to_si

FRF_COLUMNS = ("freq_hz", "gain_db", "phase_deg", "amplitude_n", "mean_n")
TIMESERIES_COLUMNS = ("time_s", "force_cmd_n", "load_cell_n")
TIMESERIES_OPTIONAL = ("drum_speed_mps",)


class FreeKey(Model):
    bounds: tuple[Any, Any]
    start: Any = None
    scale: Literal["linear", "log"] = "linear"
    reason: str = ""
    also: dict[str, float] = {}      # keys of the same unit tied to this one: value x factor (a round orifice's d_h)


class FrfTarget(Model):
    name: str
    kind: Literal["frf"]
    file: str
    gain_tolerance_db: float = Field(gt=0)
    phase_tolerance_deg: float = Field(gt=0)
    fixture: Literal["free", "locked", "spring"] | None = None    # default: the rig's platform.fixture


class SummaryTarget(Model):
    name: str
    kind: Literal["summary"]
    scenario: str
    figure: str
    value: float
    tolerance: float = Field(gt=0)
    side: Literal["equal", "below"] = "equal"           # below: the figure is an upper limit
    duration: float | None = Field(default=None, gt=0)  # s, default the scenario's
    sets: dict[str, Any] = {}                           # scenario keys (`scenario.` prefix) or rig keys


class MarginsTarget(Model):
    """Open-loop margins of the force loop (analysis/margins.py: stepped sine at the valve, 1 % amplitude)."""
    name: str
    kind: Literal["margins"]
    fixture: Literal["free", "locked", "spring"] | None = None
    force: float | None = None                              # N at the load cell: default 30 kN free, 0 locked
    gain_margin_db: float | None = None
    gain_margin_tolerance_db: float = Field(default=1.0, gt=0)
    phase_margin_deg: float | None = None
    phase_margin_tolerance_deg: float = Field(default=5.0, gt=0)


class BandwidthTarget(Model):
    """The closed loop's -3 dB bandwidth at one amplitude from sine tests at `freqs` (log interpolation), and
    optionally its largest gain: `side` "below" makes the bandwidth an upper limit (the paper's "< 1 Hz")."""
    name: str
    kind: Literal["bandwidth"]
    fixture: Literal["free", "locked", "spring"] | None = None
    mean: float | None = None                               # N: default 30 kN free, 0 locked
    amplitude: float = Field(gt=0)                          # N
    freqs: list[float] = Field(min_length=2)                # Hz, increasing
    bandwidth_hz: float = Field(gt=0)
    tolerance_hz: float = Field(gt=0)
    side: Literal["equal", "below"] = "equal"
    peak_max_db: float | None = None
    peak_tolerance_db: float = Field(default=0.5, gt=0)


class TrackingTarget(Model):
    """R6: the load cell's gain and lag over the command in a drum-speed window of a scenario run
    (analysis/tracking.force_tracking_gain, band-passed 0.8-6 Hz)."""
    name: str
    kind: Literal["tracking"]
    scenario: str
    speeds: tuple[float, float]                             # m/s, the drum tip speed window
    gain_db: float = 0.0
    gain_tolerance_db: float = Field(default=1.0, gt=0)
    lag_max_deg: float | None = None                        # an upper limit on the lag (the paper's "minimal delay")
    lag_tolerance_deg: float = Field(default=5.0, gt=0)
    duration: float | None = Field(default=None, gt=0)
    sets: dict[str, Any] = {}


class ResonanceTarget(Model):
    """R3: the leg's first resonance of the linearised aircraft-on-gears model (command/gear_response.py,
    the mode that dominates the main-leg force, c_eq at amplitude x0), at `speed` with the lift on."""
    name: str
    kind: Literal["resonance"]
    frequency_hz: float = Field(gt=0)
    tolerance_hz: float = Field(gt=0)
    speed: float = Field(default=22.0, gt=0)                # m/s
    x0: float = Field(default=0.006, gt=0)                  # m, the irregularity's amplitude (equivalent damping)
    mass_factor: float = Field(default=1.0, gt=0)           # the aircraft's mass x this (R7's +15 %)


class TimeSeriesTarget(Model):
    """A measured run: the force command (and optionally the drum tip speed) in, the load cell out. The twin
    runs `scenario`'s set-up (descent, touchdown, its protections) stepped tick by tick (Twin.step) with
    the scenario's force command, and its drum speed set where the file has one, replaced by the file's
    (linear interpolation at each tick; the first value before the first row). One residual per row from
    `start` on: (load cell twin - measured) / tolerance_n."""
    name: str
    kind: Literal["timeseries"]
    file: str                                               # columns time_s, force_cmd_n, load_cell_n [, drum_speed_mps]
    scenario: str
    tolerance_n: float = Field(gt=0)
    start: float | None = Field(default=None, ge=0)         # s, default the file's first time
    sets: dict[str, Any] = {}


Target = Annotated[Union[FrfTarget, SummaryTarget, MarginsTarget, BandwidthTarget, TrackingTarget, ResonanceTarget,
                         TimeSeriesTarget],
                   Field(discriminator="kind")]


class Method(Model):
    name: Literal["least_squares", "differential_evolution", "nsga2", "morris"]
    max_evaluations: int = Field(default=100, ge=1)
    seed: int = 1
    diff_step: float = Field(default=0.01, gt=0, lt=0.5)   # least_squares: forward step, fraction of the range
    population: int = Field(default=12, ge=4)               # differential_evolution / nsga2 population
    warm_start: list[str] = []                              # nsga2: earlier calibration folders (spec-relative)


class Screening(Model):
    trajectories: int = Field(default=6, ge=2)
    levels: int = Field(default=4, ge=2)


class SpecDoc(Model):
    rig: str
    description: str = ""
    free: dict[str, FreeKey] = Field(min_length=1)
    targets: list[Target] = Field(min_length=1)
    method: Method
    screening: Screening | None = None


class Parameter:
    """One free key: SI bounds, start, scale; `to_unit(z)` / `from_unit(x)` map to the search's [0, 1]."""

    def __init__(self, key: str, lo: float, hi: float, start: float, scale: str, unit: str, reason: str,
                 also: dict[str, float] | None = None):
        self.key, self.lo, self.hi, self.start, self.scale, self.unit, self.reason = key, lo, hi, start, scale, unit, reason
        self.also = dict(also or {})

    def from_unit(self, z: float) -> float:
        z = float(z)
        if z <= 0.0 or z >= 1.0:                    # the bounds exactly (the schema checked them)
            return self.lo if z <= 0.0 else self.hi
        if self.scale == "log":
            return math.exp(math.log(self.lo) + z * (math.log(self.hi) - math.log(self.lo)))
        return self.lo + z * (self.hi - self.lo)

    def to_unit(self, x: float) -> float:
        if self.scale == "log":
            return (math.log(x) - math.log(self.lo)) / (math.log(self.hi) - math.log(self.lo))
        return (x - self.lo) / (self.hi - self.lo)


class Spec:
    """A loaded, checked spec: `parameters` (free keys in order), `targets`, `data` (their files), `method`."""

    def __init__(self, path: Path, doc: SpecDoc, rig_ref: str, rig: Rig, parameters: list[Parameter],
                 data: dict[str, np.ndarray]):
        self.path, self.doc, self.rig_ref, self.rig, self.parameters = path, doc, rig_ref, rig, parameters
        self.data = data                       # the frf and timeseries targets' files, by target name
        self.name = path.stem
        self.targets = doc.targets
        self.method = doc.method

    def sets(self, x) -> dict[str, float]:
        """The rig overrides of a parameter vector (SI floats), tied keys (`also`: value x factor) included."""
        out = {}
        for p, v in zip(self.parameters, x):
            out[p.key] = float(v)
            out.update({k: float(v) * f for k, f in p.also.items()})
        return out


def _quantity(value, unit: str, file: str, key: str) -> float:
    try:
        x = to_si(value, unit)
    except ValueError as exc:
        raise UserError(str(exc), file=file, key=key) from None
    if not math.isfinite(x):
        raise UserError("must be finite", file=file, key=key)
    return x


def _read_csv(path: Path, spec_file: str, key: str, columns: tuple, optional: tuple = ()) -> tuple[np.ndarray, list]:
    """The rows of a CSV file as floats (columns, then the optional ones present), and those present."""
    if not path.is_file():
        raise UserError(f"no such file: {path}", file=spec_file, key=key)
    with path.open(newline="") as fh:
        reader = csv.DictReader(fh)
        fields = reader.fieldnames or []
        missing = [c for c in columns if c not in fields]
        if missing:
            raise UserError(f"missing column(s) {', '.join(missing)} (needs {', '.join(columns)})", file=str(path))
        present = [c for c in optional if c in fields]
        rows = []
        for line, row in enumerate(reader, start=2):
            try:
                vals = [float(row[c]) for c in (*columns, *present)]
            except (TypeError, ValueError):
                raise UserError(f"line {line}: not a number in {', '.join((*columns, *present))}", file=str(path)) from None
            if not all(math.isfinite(v) for v in vals):
                raise UserError(f"line {line}: all values must be finite", file=str(path))
            rows.append(vals)
    if not rows:
        raise UserError("no data rows", file=str(path))
    return np.asarray(rows, dtype=np.float64), present


def read_frf_csv(path: Path, spec_file: str, key: str) -> np.ndarray:
    """The measured points as a float array (rows, FRF_COLUMNS)."""
    data, _ = _read_csv(path, spec_file, key, FRF_COLUMNS)
    bad = np.flatnonzero((data[:, 0] <= 0) | (data[:, 3] <= 0))
    if bad.size:
        raise UserError(f"line {bad[0] + 2}: freq_hz and amplitude_n must be > 0", file=str(path))
    return data


def read_timeseries_csv(path: Path, spec_file: str, key: str) -> np.ndarray:
    """A measured run as a float array (rows; time_s, force_cmd_n, load_cell_n and drum_speed_mps, NaN
    where the file has no drum speed column)."""
    data, present = _read_csv(path, spec_file, key, TIMESERIES_COLUMNS, TIMESERIES_OPTIONAL)
    if not present:
        data = np.column_stack([data, np.full(len(data), np.nan)])
    t = data[:, 0]
    if len(t) < 2 or t[0] < 0 or not np.all(np.diff(t) > 0):
        raise UserError("time_s must start at >= 0 and increase, with two rows or more", file=str(path))
    return data


def load_spec(path: str | Path) -> Spec:
    """A calibration spec file, checked: its rig, free parameters (bounds the rig's schema accepts at both
    ends), targets with their data files, warm-start folders. Every refusal is a UserError naming the key."""
    path = Path(path)
    raw = read_toml(path)
    file = str(path)
    try:
        doc = SpecDoc.model_validate(raw)
    except ValidationError as exc:
        key, reason = first_error(exc)
        raise UserError(reason, file=file, key=key or None) from None
    rig_ref = str(path.parent / doc.rig) if doc.rig.endswith(".toml") else doc.rig    # a file: beside the spec
    rig = load_rig(rig_ref)
    names = [t.name for t in doc.targets]
    if len(set(names)) != len(names):
        raise UserError("target names must be unique", file=file, key="targets")
    params = [_free_parameter(key, fk, rig, rig_ref, file) for key, fk in doc.free.items()]
    data = _target_data(doc, path, file)
    for j, folder in enumerate(doc.method.warm_start):
        if not (path.parent / folder / "evaluations.jsonl").is_file():
            raise UserError(f"no evaluations.jsonl in {path.parent / folder}", file=file, key=f"method.warm_start.{j}")
        if doc.method.name != "nsga2":
            raise UserError("only nsga2 takes a warm start", file=file, key="method.warm_start")
    spec = Spec(path, doc, rig_ref, rig, params, data)
    spec.sha256 = fingerprint(doc, rig, data)
    return spec


def _free_parameter(key: str, fk, rig: Rig, rig_ref: str, file: str) -> Parameter:
    """One `[free.<key>]` entry: a rig key with a unit, increasing bounds (> 0 on a log scale) that the rig's
    schema accepts, a start inside them (default: the rig's value), ties to keys of the same unit."""
    where = f"free.{key}"
    unit = unit_of(Rig, key)
    if unit is None:
        raise UserError("not a rig key with a number and a unit (see `elisa-twin diff` for the keys)",
                        file=file, key=where)
    lo, hi = (_quantity(v, unit, file, f"{where}.bounds") for v in fk.bounds)
    if not lo < hi:
        raise UserError(f"bounds must be increasing, got {lo!r}, {hi!r} {unit}", file=file, key=f"{where}.bounds")
    if fk.scale == "log" and lo <= 0:
        raise UserError("log scale needs bounds > 0", file=file, key=f"{where}.bounds")
    start = _rig_value(rig, key) if fk.start is None else _quantity(fk.start, unit, file, f"{where}.start")
    if not lo <= start <= hi:
        raise UserError(f"start {start!r} {unit} outside the bounds [{lo!r}, {hi!r}]", file=file, key=f"{where}.start")
    for v, what in ((lo, "lower"), (hi, "upper")):         # the schema's own range must hold at both ends
        try:
            load_rig(rig_ref, {key: v, **{k: v * f for k, f in fk.also.items()}})
        except UserError as exc:
            raise UserError(f"the {what} bound is refused by the rig schema ({exc.reason})", file=file,
                            key=f"{where}.bounds") from None
    for other, factor in fk.also.items():
        if unit_of(Rig, other) != unit:
            raise UserError(f"must be a rig key in {unit or 'dimensionless'} like {key}", file=file,
                            key=f"{where}.also.{other}")
        if not (math.isfinite(factor) and factor > 0):
            raise UserError(f"the factor must be > 0, got {factor!r}", file=file, key=f"{where}.also.{other}")
    return Parameter(key, lo, hi, start, fk.scale, unit, fk.reason, fk.also)


def _target_data(doc: SpecDoc, path: Path, file: str) -> dict[str, np.ndarray]:
    """The targets' checks beyond the schema, and the measured data of the frf and timeseries targets."""
    data = {}
    for i, t in enumerate(doc.targets):
        if t.kind == "margins" and t.gain_margin_db is None and t.phase_margin_deg is None:
            raise UserError("give gain_margin_db, phase_margin_deg or both", file=file, key=f"targets.{i}")
        if t.kind == "tracking" and not 0 <= t.speeds[0] < t.speeds[1]:
            raise UserError("must be two drum tip speeds in m/s, 0 <= lo < hi", file=file, key=f"targets.{i}.speeds")
        if t.kind == "bandwidth" and not all(b > a > 0 for a, b in zip(t.freqs, t.freqs[1:])):
            raise UserError("must be positive and increasing", file=file, key=f"targets.{i}.freqs")
        if t.kind == "frf":
            data[t.name] = read_frf_csv(path.parent / t.file, file, f"targets.{i}.file")
        if t.kind == "timeseries":
            data[t.name] = read_timeseries_csv(path.parent / t.file, file, f"targets.{i}.file")
            if t.start is not None and t.start > data[t.name][-1, 0]:
                raise UserError("after the file's last time", file=file, key=f"targets.{i}.start")
    return data


def fingerprint(doc: SpecDoc, rig: Rig, data: dict[str, np.ndarray]) -> str:
    """What an evaluation depends on: the rig's resolved parameters, the free keys (bounds, scales, ties)
    and the targets with their data; not the search method, seed or budget (a resumed run may change them)."""
    import hashlib
    import json
    payload = {"rig": rig.model_dump(mode="json"), "free": {k: v.model_dump(mode="json") for k, v in doc.free.items()},
               "targets": [t.model_dump(mode="json") for t in doc.targets],
               "frf": {k: v.tolist() for k, v in sorted(data.items())}}    # "frf": the name older folders hash
    return hashlib.sha256(json.dumps(payload, sort_keys=True, default=str).encode()).hexdigest()


def _rig_value(rig: Rig, key: str) -> float:
    node: Any = rig
    for part in key.split("."):
        node = getattr(node, part)
    return float(node)
