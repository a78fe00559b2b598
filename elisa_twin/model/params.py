"""The rig's parameter set: schema, strict loading, variants, dotted-key overrides (docs/design.md §5).

A rig file is either complete (`baseline.toml`) or a variant: `base = "<rig name or path>"` plus
partial tables that override keys of the base, merged recursively. Values are SI numbers or pint
strings (`"207 bar"`); inside, every field is an SI float. Loading is strict: an unknown key, a
missing key, a wrong dimension, a non-finite or out-of-range value raises `UserError` naming the
file and the dotted key.

The physics and sources of the values live in the TOML files beside each value; the schema here
only fixes names, units and physical ranges.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import tomllib
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ValidationError, model_validator

from elisa_twin.errors import UserError
from elisa_twin.model.paths import RIGS_DIR, read_text, resolve_data_file
from elisa_twin.control.protections import ProtectionsConfig, check_rig as check_protections
from elisa_twin.model.schema import Model, Q, field_unit, first_error


class Simulation(Model):
    timestep: Q("s", gt=0, le=1e-3)                 # MuJoCo base step
    integrator: Literal["implicitfast", "implicit", "Euler"]
    controller_period: Q("s", gt=0)                 # RT computer rate (controllers, sequencer)
    gravity: Q("m/s^2", gt=0)


#: the characterization set-ups (Figs. 10-11: mean 0 kN): the leg is off the load path, the wheel clear
BENCH_FIXTURES = ("locked", "spring")


class Platform(Model):
    mass: Q("kg", gt=0)
    guide_friction: Q("N", ge=0)                    # Coulomb force of the vertical guides
    guide_damping: Q("N*s/m", ge=0)
    travel_up: Q("m", gt=0)                         # slide range above the initial position
    travel_down: Q("m", gt=0)                       # slide range below the initial position
    size_x: Q("m", gt=0)
    size_y: Q("m", gt=0)
    thickness: Q("m", gt=0)
    fixture: Literal["free", "locked", "spring"]    # locked: blocked against the frame; spring: on a spring
    lock_stiffness: Q("N/m", gt=0)                  # the lock's spring (locked fixture)
    lock_gap: Q("m", ge=0)                          # the fixture platform's rest height above the touching pose
    spring_stiffness: Q("N/m", gt=0)                # spring fixture: the bilateral spring under the platform
    spring_mass: Q("kg", gt=0)                      # spring fixture: the moving mass on it (replaces mass)
    spring_damping: Q("N*s/m", ge=0)                # spring fixture: its damping


class Hla(Model):
    model: Literal["electrohydraulic", "ideal"]     # the EHSA of eq. 5-6, or the ideal force source
    cylinder_mass: Q("kg", gt=0)
    rod_mass: Q("kg", gt=0)
    stroke: Q("m", gt=0)
    cylinder_attachment_stiffness: Q("N/m", gt=0)
    cylinder_attachment_damping: Q("N*s/m", ge=0)
    rod_attachment_stiffness: Q("N/m", gt=0)
    rod_attachment_damping: Q("N*s/m", ge=0)
    bore_diameter: Q("m", gt=0)
    cylinder_length: Q("m", gt=0)
    # ideal force source (characterization option): force = bounded command, optional lag
    ideal_max_force: Q("N", gt=0)
    ideal_lag_time_constant: Q("s", ge=0)
    ideal_position_stiffness: Q("N/m", gt=0)        # its modulating bound: a PD law in force units
    ideal_position_damping: Q("N*s/m", ge=0)


class Fluid(Model):
    density_ref: Q("kg/m^3", gt=0)
    temperature_density_ref: Q("K", gt=0)
    thermal_expansion: Q("1/K", ge=0)
    bulk_modulus_ref: Q("Pa", gt=0)
    temperature_bulk_ref: Q("K", gt=0)
    bulk_modulus_temp_coeff: Q("1/K", ge=0)
    bulk_modulus_pressure_gain: Q("", ge=0)
    temperature_visc_1: Q("K", gt=0)
    viscosity_1: Q("m^2/s", gt=0)
    temperature_visc_2: Q("K", gt=0)
    viscosity_2: Q("m^2/s", gt=0)
    air_fraction: Q("", ge=0, lt=1)
    polytropic_index: Q("", ge=1.0, le=1.4)
    atmospheric_pressure: Q("Pa", gt=0)
    cavitation_pressure: Q("Pa", gt=0)


class Servovalve(Model):
    rated_flow: Q("m^3/s", gt=0)
    rated_pressure_drop: Q("Pa", gt=0)
    spool_stroke: Q("m", gt=0)
    max_spool_velocity: Q("m/s", gt=0)
    position_loop_gain: Q("", gt=0)
    pilot_frequency: Q("rad/s", gt=0)
    pilot_damping: Q("", gt=0)
    land_leakage: Q("m^3/(s*Pa)", ge=0)
    critical_flow_number: Q("", gt=0)


class HydraulicCylinder(Model):
    rod_diameter: Q("m", gt=0)                      # bore and stroke are hla.bore_diameter, hla.stroke
    dead_volume_1: Q("m^3", gt=0)
    dead_volume_2: Q("m^3", gt=0)
    leakage_coefficient: Q("m^3/(s*Pa)", ge=0)
    through_rod: bool = False                       # true: double-rod cylinder, both chambers the annulus


class Bypass(Model):
    diameter: Q("m", ge=0)                          # 0 closes the by-pass; else the metering area pi d^2 / 4
    hydraulic_diameter: Q("m", ge=0) = 0.0          # of the passages (a capillary's); 0: the diameter
    discharge_coefficient: Q("", gt=0, le=1)
    critical_flow_number: Q("", gt=0)


class SealFriction(Model):
    coulomb_force: Q("N", ge=0)
    static_force: Q("N", ge=0)
    stribeck_velocity: Q("m/s", gt=0)
    bristle_stiffness: Q("N/m", gt=0)
    bristle_damping: Q("N*s/m", ge=0)
    viscous_coefficient: Q("N*s/m", ge=0)


class Hydraulics(Model):
    supply_pressure: Q("Pa", gt=0)                  # gauge
    return_pressure: Q("Pa", ge=0)                  # gauge
    oil_temperature: Q("K", gt=0)
    substeps: int                                   # stiff-state substeps per base step
    fluid: Fluid
    servovalve: Servovalve
    cylinder: HydraulicCylinder
    bypass: Bypass
    seal_friction: SealFriction

    @model_validator(mode="after")
    def _substeps(self):
        if not 1 <= self.substeps <= 64:
            raise ValueError("substeps must be between 1 and 64")
        return self


class ForceLoop(Model):
    """Gains of eq. (1); the output is the servovalve command as a fraction of rated current."""
    k_i: Q("1/(N*s)", ge=0)
    k_p: Q("1/N", ge=0)
    k_d: Q("s/N", ge=0)
    k_f: Q("1/N", ge=0)
    k_x: Q("s/N", ge=0)
    k_0: Q("", gt=0)
    rate_ff_max: Q("", ge=0)
    derivative_filter: Q("s", ge=0)
    k_f_lead: Q("s", ge=0) = 0.0                     # lead of the K_F feed-forward (0 = eq. 1 as printed)


class Compensation(Model):
    """Fig. 5's actuator velocity / acceleration compensations and the differential-pressure feedback
    (elisa_twin/control/compensation.py); all gains 0 = eq. (1) alone."""
    velocity_gain: Q("", ge=0, le=1.5)              # fraction of the flow the measured motion needs
    velocity_estimator: Literal["difference", "adaptive_window"]   # the LVDT's rate: backward difference, or the
                                                    # end-fit adaptive window (compensation.py)
    velocity_window_max: Q("s", gt=0)               # adaptive_window: longest window
    velocity_window_counts: Q("", ge=1)             # adaptive_window: the most LVDT counts one window spans
    velocity_filter: Q("s", ge=0)                   # first-order filter of the rate estimate
    acceleration_lead: Q("s", ge=0)                 # lead tau_a of the velocity compensation
    pressure_feedback_gain: Q("1/N", ge=0)          # valve fraction per N of high-passed p1 A1 - p2 A2
    pressure_feedback_highpass: Q("Hz", ge=0)       # corner of the high-pass (0: not high-passed)
    min_pressure_drop: Q("Pa", gt=0)                # floor of the valve drop in the flow law


class PositionLoop(Model):
    """Modulating loop of Fig. 4: first order with saturation, on the LVDT extension."""
    gain: Q("1/m", gt=0)
    time_constant: Q("s", ge=0)


class Sensor(Model):
    bandwidth: Q("Hz", gt=0)
    damping: Q("", gt=0)
    full_scale: float
    bits: int

    @model_validator(mode="after")
    def _range(self):
        if not self.full_scale > 0 or not 2 <= self.bits <= 32:
            raise ValueError("full_scale must be > 0 and bits 2..32")
        return self


class Sensors(Model):
    load_cell: Sensor                               # full_scale in N
    lvdt: Sensor                                    # full_scale in m
    pressure: Sensor                                # the two chamber transducers, full_scale in Pa


class RtComputer(Model):
    transport_delay: Q("s", ge=0)                   # computation delay, a whole number of controller periods


class Leg(Model):
    mass: Q("kg", gt=0)                             # upper leg: strut cylinder, trunnion, fittings
    mount_stiffness: Q("N/m", gt=0)
    mount_damping: Q("N*s/m", ge=0)
    strut_length: Q("m", gt=0)                      # leg mount to axle at full extension
    strut_diameter: Q("m", gt=0)


class ShockAbsorber(Model):
    p0: Q("Pa", gt=0)                               # absolute gas precharge pressure at full extension
    area_gas: Q("m^2", gt=0)
    volume_gas_extended: Q("m^3", gt=0)
    polytropic_index: Q("", ge=1.0, le=1.4)
    p_atm: Q("Pa", gt=0)
    area_hydraulic: Q("m^2", gt=0)
    orifice_area_compression: Q("m^2", gt=0)
    orifice_area_rebound: Q("m^2", gt=0)
    cd_compression: Q("", gt=0, le=1)
    cd_rebound: Q("", gt=0, le=1)
    oil_density: Q("kg/m^3", gt=0)
    seal_friction_coefficient: Q("", ge=0)
    bearing_friction_coefficient: Q("", ge=0)
    bearing_overlap_extended: Q("m", gt=0)
    axle_to_lower_bearing_extended: Q("m", gt=0)
    friction_velocity: Q("m/s", gt=0)
    stroke_max: Q("m", gt=0)
    axle_mass: Q("kg", gt=0)                        # sliding piston, axle, brake housing

    @model_validator(mode="after")
    def _gas_volume_covers_stroke(self):
        if self.volume_gas_extended - self.area_gas * self.stroke_max <= 0:
            raise ValueError("volume_gas_extended must exceed area_gas * stroke_max (gas would vanish)")
        if self.axle_to_lower_bearing_extended <= self.stroke_max:
            raise ValueError("axle_to_lower_bearing_extended must exceed stroke_max")
        return self


class Wheel(Model):
    mass: Q("kg", gt=0)                             # rotating: wheel, tire, brake rotors
    inertia: Q("kg*m^2", gt=0)                      # about the axle
    diameter: Q("m", gt=0)
    width: Q("m", gt=0)
    bearing_damping: Q("N*m*s/rad", ge=0)           # c_w of eq. 9


class Tire(Model):
    stiffness: Q("N/m", gt=0)                       # k_t of eq. 8
    damping: Q("N*s/m", ge=0)                       # c_t of eq. 8
    rolling_resistance_arm: Q("m", ge=0)            # u of eq. 9-10
    rolling_resistance_speed: Q("rad/s", gt=0)      # omega_ref in tanh(omega/omega_ref)
    slip_speed_floor: Q("m/s", gt=0)                # v_eps in the kinematic slip's denominator
    transient: bool                                 # tread-deflection model (false: eq. 10's steady law)
    relaxation_length: Q("m", gt=0)                 # sigma of the tread deflection
    tread_damping: Q("N*s/m", ge=0)                 # k_Vlow0, low-speed damping of the tread deflection
    low_speed: Q("m/s", gt=0)                       # V_low, below which the tread damping acts


class Drum(Model):
    diameter: Q("m", gt=0)                          # D_rw of eq. 10
    width: Q("m", gt=0)
    mass: Q("kg", gt=0)
    inertia: Q("kg*m^2", gt=0)
    bearing_damping: Q("N*m*s/rad", ge=0)           # c_rw of eq. 10
    axis_height: Q("m", gt=0)


class InertiaDisks(Model):
    count: int
    mass_each: Q("kg", gt=0)
    inertia_each: Q("kg*m^2", gt=0)
    diameter: Q("m", gt=0)
    thickness: Q("m", gt=0)
    gear_ratio: Q("", gt=0)                         # disk speed / drum speed
    bearing_damping: Q("N*m*s/rad", ge=0)
    gearbox_time_constant: Q("s", gt=0)             # MuJoCo solref of the gear equality

    @model_validator(mode="after")
    def _count(self):
        if not 0 <= self.count <= 12:
            raise ValueError("count must be between 0 and 12")
        return self


class DrumMotor(Model):
    max_torque: Q("N*m", gt=0)
    max_power: Q("W", gt=0)
    speed_gain: Q("N*m*s/rad", gt=0)                # proportional gain on drum speed
    integral_gain: Q("N*m/rad", ge=0)


class Brake(Model):
    model: Literal["electromechanical", "ideal"]   # the four-EMA E-brake of §2.5, or torque = command
    # ideal brake (characterization option)
    max_torque: Q("N*m", gt=0)
    speed_regularization: Q("rad/s", gt=0)          # omega_s in T = T_cmd tanh(omega/omega_s)
    # E-brake (actuators/ema): the keys a test engineer changes; the rest is actuators/ema baseline()
    pad_gap: Q("m", gt=0)                           # running clearance of each EMA's pad
    sliding_friction: Q("", gt=0)                   # f_eb of eq. 14
    adhering_friction: Q("", gt=0)                  # f_eb* of eq. 14
    friction_radius: Q("m", gt=0)
    friction_faces: int
    max_clamp_force: Q("N", gt=0)                   # the brake control unit's limit on the clamp command
    inverter: Literal["average", "switching"]       # PWM inverter model (switching: 10 kHz carrier)
    substeps: int                                   # RK4 substeps of the EMA electrics per base step

    @model_validator(mode="after")
    def _brake(self):
        if self.adhering_friction < self.sliding_friction:
            raise ValueError("adhering_friction must be >= sliding_friction (eq. 14)")
        if not 1 <= self.friction_faces <= 16 or not 1 <= self.substeps <= 200:
            raise ValueError("friction_faces must be 1..16 and substeps 1..200")
        if self.inverter == "switching" and self.substeps < 50:
            raise ValueError("inverter = switching resolves the 10 kHz carrier: substeps must be >= 50 (2 us)")
        return self

    @property
    def torque_per_clamp_force(self) -> float:
        """f_eb r_eff N_faces [m]: sliding brake torque per newton of clamp force."""
        return self.sliding_friction * self.friction_radius * self.friction_faces


class Antiskid(Model):
    enabled: bool
    target_fraction: Q("", gt=0, le=1)              # target slip / Burckhardt peak slip of the surface
    gain_p: Q("", ge=0)                             # per unit slip error
    gain_i: Q("1/s", ge=0)
    release_slip: Q("", gt=0, le=1)                 # slip above which the brake is released at once
    min_speed: Q("m/s", ge=0)                       # inactive below this drum tip speed


class Rig(Model):
    name: str
    description: str
    simulation: Simulation
    platform: Platform
    hla: Hla
    hydraulics: Hydraulics
    force_loop: ForceLoop
    compensation: Compensation
    position_loop: PositionLoop
    sensors: Sensors
    rt_computer: RtComputer
    leg: Leg
    shock_absorber: ShockAbsorber
    wheel: Wheel
    tire: Tire
    drum: Drum
    inertia_disks: InertiaDisks
    drum_motor: DrumMotor
    brake: Brake
    antiskid: Antiskid
    protections: ProtectionsConfig | None = None    # protections.py; none: a rig (or a run's resolved
                                                    # parameters) from before the monitors were modelled

    @model_validator(mode="after")
    def _geometry(self):
        if self.drum.diameter <= self.wheel.diameter:
            raise ValueError("drum.diameter must be larger than wheel.diameter (paper §2.1)")
        ratio = self.simulation.controller_period / self.simulation.timestep
        if not math.isfinite(ratio) or abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
            raise ValueError("simulation.controller_period must be an integer multiple of simulation.timestep")
        delay = self.rt_computer.transport_delay / self.simulation.controller_period
        if not math.isfinite(delay) or abs(delay - round(delay)) > 1e-9 * max(delay, 1.0):
            raise ValueError("rt_computer.transport_delay must be a whole number of controller periods")
        if self.hydraulics.cylinder.rod_diameter >= self.hla.bore_diameter:
            raise ValueError("hydraulics.cylinder.rod_diameter must be smaller than hla.bore_diameter")
        check_protections(self)
        return self

    def diff(self, other: "Rig") -> list[tuple[str, Any, Any, str]]:
        """(dotted key, value here, value in `other`, SI unit) for every parameter that differs."""
        return diff_rigs(self, other)

    @property
    def equivalent_inertia(self) -> float:
        """Drum inertia plus the geared disks, I_drum + r^2 N I_disk [kg m^2]."""
        d = self.inertia_disks
        return self.drum.inertia + d.gear_ratio ** 2 * d.count * d.inertia_each


# ---------------------------------------------------------------------------------------------------
# loading

def read_toml(path: Path) -> dict[str, Any]:
    """The one place a TOML file (rig, scenario, sweep, tolerances, runway, aircraft) is read: a file that is
    missing, a folder, not UTF-8 or not TOML is a UserError naming it."""
    text = read_text(path, "a TOML file")
    try:
        return tomllib.loads(text)
    except ValueError as exc:                 # TOMLDecodeError, or an integer of more than 4300 digits
        raise UserError(f"not valid TOML: {exc}", file=str(path)) from None
    except RecursionError:
        raise UserError("not valid TOML: arrays or tables nested too deeply", file=str(path)) from None


def deep_merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _check_override_keys(over: dict, base: dict, prefix: str, file: str) -> None:
    """A variant may only override keys that exist in its base (a typo must not pass silently)."""
    for key, value in over.items():
        dotted = f"{prefix}{key}"
        if key not in base:
            raise UserError("unknown key (not in the base rig)", file=file, key=dotted)
        if isinstance(value, dict) != isinstance(base[key], dict):
            raise UserError("table/value mismatch with the base rig", file=file, key=dotted)
        if isinstance(value, dict):
            _check_override_keys(value, base[key], dotted + ".", file)


def variant_document(ref: str | Path, folder: Path, kind: str, check_keys: bool,
                     _seen: tuple[str, ...] = ()) -> tuple[dict, Path]:
    """The raw document of a rig or scenario file with its variant chain resolved, and its path. A file
    that names a `base` (a shipped name, or a path relative to the file) is its base's document with the
    file's tables merged in (lists replace); the name is the file's own (its stem unless it gives one).
    With `check_keys` a variant may only override keys its base has (rigs: a typo must not pass
    silently; a scenario variant may add optional sections such as [[faults]])."""
    path = resolve_data_file(ref, folder, kind)
    key = str(path.resolve())
    if key in _seen:
        raise UserError("variant chain loops back on itself", file=str(path), key="base")
    doc = read_toml(path)
    if "base" in doc:
        base_ref = doc.pop("base")
        if not isinstance(base_ref, str):
            raise UserError(f"must be a {kind} name or a path", file=str(path), key="base")
        if base_ref.endswith(".toml") or "/" in base_ref:
            base_ref = (path.parent / base_ref) if not Path(base_ref).is_absolute() else Path(base_ref)
        base_doc, _ = variant_document(base_ref, folder, kind, check_keys, _seen + (key,))
        base_doc.pop("name", None)
        if check_keys:
            _check_override_keys(doc, base_doc, "", str(path))
        doc = deep_merge(base_doc, doc)
    doc.setdefault("name", path.stem)
    return doc, path


def rig_document(ref: str | Path) -> tuple[dict, str]:
    """The raw merged document of a rig (variants resolved) and the file it came from."""
    doc, path = variant_document(ref, RIGS_DIR, "rig", check_keys=True)
    return doc, str(path)


def set_dotted(doc: dict, dotted: str, value: Any, *, source: str, allow_new: bool = False) -> None:
    """Override a key of `doc` by its dotted name (for `--set`). The key must exist, unless `allow_new`
    (a leaf with a schema default; the strict schema still refuses an unknown name)."""
    parts = dotted.split(".")
    node = doc
    for i, part in enumerate(parts[:-1]):
        if not isinstance(node.get(part), dict):
            raise UserError("unknown key", file=source, key=".".join(parts[: i + 1]))
        node = node[part]
    if (parts[-1] not in node and not allow_new) or isinstance(node.get(parts[-1]), dict):
        raise UserError("unknown key", file=source, key=dotted)
    node[parts[-1]] = value


def validate(model: type[BaseModel], doc: dict, source: str):
    try:
        return model.model_validate(doc)
    except ValidationError as exc:
        key, reason = first_error(exc)
        raise UserError(reason, file=source, key=key or None) from None


def load_rig(ref: str | Path, overrides: dict[str, Any] | None = None) -> Rig:
    """Load a rig by shipped name or path, resolve its variant chain, apply dotted overrides."""
    doc, source = rig_document(ref)
    for dotted, value in (overrides or {}).items():
        set_dotted(doc, dotted, value, source="--set")
    return validate(Rig, doc, source)


# ---------------------------------------------------------------------------------------------------
# writing back

def resolved_document(model: BaseModel) -> dict[str, Any]:
    """Every field as used: SI floats written as '<repr> <unit>' strings, so a reload is exact."""
    out: dict[str, Any] = {}
    for name in type(model).model_fields:
        value = getattr(model, name)
        if isinstance(value, BaseModel):
            out[name] = resolved_document(value)
        elif isinstance(value, tuple | list):
            out[name] = [resolved_document(v) if isinstance(v, BaseModel) else v for v in value]
        else:
            unit = field_unit(type(model), name)
            if isinstance(value, float) and unit:
                out[name] = f"{value!r} {unit}"
            else:
                out[name] = value
    return out


def flatten(doc: dict, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in doc.items():
        if isinstance(value, dict):
            out.update(flatten(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def diff_rigs(a: Rig, b: Rig) -> list[tuple[str, Any, Any, str]]:
    """(dotted key, value in a, value in b, SI unit) for every parameter that differs."""
    fa, fb = flatten(a.model_dump()), flatten(b.model_dump())
    rows = []
    for key in sorted(set(fa) | set(fb)):
        if key in ("name", "description"):
            continue
        if fa.get(key) != fb.get(key):
            rows.append((key, fa.get(key), fb.get(key), unit_of(Rig, key) or ""))
    return rows


def unit_of(model: type[BaseModel], dotted: str) -> str | None:
    """SI unit of a dotted key of a schema (`drum.diameter` -> 'm'), None when it has none."""
    parts = dotted.split(".")
    for part in parts[:-1]:
        info = model.model_fields.get(part)
        ann = getattr(info, "annotation", None)
        ann = next((a for a in getattr(ann, "__args__", ()) if isinstance(a, type) and issubclass(a, BaseModel)), ann)
        if not (isinstance(ann, type) and issubclass(ann, BaseModel)):
            return None
        model = ann
    return field_unit(model, parts[-1]) if parts[-1] in model.model_fields else None


def params_sha256(doc: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()
