"""A test scenario as data: which rig, the procedure of §3.2, the command schedules, the outputs.

Strict like the rig files (docs/design.md §5). A scenario names its rig and may override rig keys in its
`[set]` table; `elisa-twin run --set` overrides either (rig keys by their dotted name, scenario
keys with the `scenario.` prefix).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal, Union

from pydantic import Field, model_validator

from elisa_twin.errors import UserError
from pydantic import ValidationError

from elisa_twin.model.params import set_dotted, variant_document
from elisa_twin.sim.faults import Fault
from elisa_twin.model.schema import first_error
from elisa_twin.model.paths import SCENARIOS_DIR, resolve_data_file
from elisa_twin.model.schema import Model, Q

#: events a schedule term can be anchored to, in the order the sequencer raises them
EVENTS = ("start", "descent", "touchdown", "loaded", "braking", "standstill", "ascent")


class _Term(Model):
    anchor: Literal[EVENTS] = "start"        # type: ignore[valid-type]
    start: Q("s", ge=0) = 0.0                 # delay after the anchor event


class Constant(_Term):
    kind: Literal["constant"]
    value: float | str                        # in the schedule's unit


class Ramp(_Term):
    kind: Literal["ramp"]
    value: float | str                        # reached after `duration`, then held
    duration: Q("s", ge=0)


class Sine(_Term):
    kind: Literal["sine"]
    amplitude: float | str
    frequency: Q("Hz", gt=0)
    phase: Q("rad") = 0.0
    duration: Q("s", ge=0) = 0.0              # 0: forever


Term = Annotated[Union[Constant, Ramp, Sine], Field(discriminator="kind")]


class Initial(Model):
    gap: Q("m", gt=0)                         # wheel above the drum at the start (and after the ascent)
    drum_tip_speed: Q("m/s", ge=0) = 0.0      # pre-spun drum ("artificially accelerated", §3.2)
    loaded_force: Q("N") | None = None        # start loaded at this HLA force, in static equilibrium
                                              # (characterization runs: the procedure starts at `loading`)


class SpinUp(Model):
    target_tip_speed: Q("m/s", gt=0)
    tolerance: Q("m/s", gt=0)
    settle_time: Q("s", ge=0)


class Descent(Model):
    velocity: Q("m/s", gt=0)                  # ramp generator of the position loop (Fig. 4)
    touchdown_force: Q("N", gt=0)             # tire force that counts as touchdown
    release_rate: Q("m/s", gt=0)              # position set moved away after touchdown (§3.2)
    release_depth: Q("m", gt=0)               # how far below the reference pose the set goes


class Braking(Model):
    start_after_touchdown: Q("s", ge=0)


class Standstill(Model):
    tip_speed: Q("m/s", gt=0)                 # drum tip speed below which the drum is at standstill
    hold: Q("s", ge=0)


class Ascent(Model):
    start_at: Q("s", gt=0) | None = None      # absolute start time; otherwise after the standstill hold
    unload_time: Q("s", gt=0)                 # force command faded to zero first
    release_rate: Q("m/s", gt=0)              # position set brought back up to the platform
    velocity: Q("m/s", gt=0)                  # then the platform lifted at this speed
    settle_time: Q("s", ge=0)


class AircraftModel(Model):
    """The real-time aircraft model (§2.3) that gives the force command from touchdown on."""
    aircraft: str                             # shipped aircraft (data/aircraft) or a path
    sink_speed: Q("m/s", ge=0)                # vertical speed of the virtual aircraft at touchdown
    pitch: Q("rad") = 0.0                     # attitude at touchdown
    runway: str | None = None                 # shipped runway (data/runways) or a path; default flat
    runway_elements: list[dict[str, Any]] = []  # or the runway's elements inline (runway.py kinds)
    weight_compensation: bool = True          # command = F_MLG - platform weight (the platform sits
                                              # between the load cell and the leg)
    mass_factor: Q("", gt=0) = 1.0            # landing mass and pitch inertia scaled (§3.4: +15 %, +30 %)
    braking_drag_on_strut: bool = False       # the virtual MLG strut's bearings take the braking drag, as
                                              # the rig leg's do (the paper is silent; off until the
                                              # anti-skid is tuned for it: docs/strut.md)


class Scenario(Model):
    name: str
    description: str
    rig: str
    duration: Q("s", gt=0)
    surface: str
    record_period: Q("s", gt=0)
    recording_pose_period: Q("s", gt=0) | None = None   # rig poses in the .rrd; default record_period
    end_when_done: bool = True
    set: dict[str, Any] = {}
    initial: Initial
    spin_up: SpinUp | None = None
    descent: Descent
    braking: Braking | None = None
    standstill: Standstill | None = None
    ascent: Ascent | None = None
    force_command: list[Term]
    brake_command: list[Term] = []
    aircraft_model: AircraftModel | None = None   # replaces force_command after touchdown
    faults: list[Fault] = []                       # faults.py: kinds, onsets, parameters

    @model_validator(mode="after")
    def _consistent(self):
        from elisa_twin.test_article.surfaces import SURFACES
        if self.surface not in SURFACES:
            raise ValueError(f"unknown surface '{self.surface}' (known: {', '.join(sorted(SURFACES))})")
        if self.braking is not None and self.standstill is None:
            raise ValueError("a scenario with [braking] needs [standstill]")
        if self.brake_command and self.braking is None:
            raise ValueError("brake_command given but no [braking] section")
        if self.ascent is not None and self.ascent.start_at is None and self.braking is None:
            raise ValueError("ascent.start_at is needed when the scenario does not brake to standstill")
        if self.initial.loaded_force is not None and self.spin_up is not None:
            raise ValueError("a scenario that starts loaded (initial.loaded_force) cannot have [spin_up]")
        if self.aircraft_model is not None and self.aircraft_model.runway and self.aircraft_model.runway_elements:
            raise ValueError("aircraft_model: give runway or runway_elements, not both")
        if self.descent.release_depth <= 0:
            raise ValueError("descent.release_depth must be positive")
        from elisa_twin.command.schedule import Schedule
        Schedule(self.force_command, "N", "force_command")        # a value in another unit: refused here
        Schedule(self.brake_command, "N*m", "brake_command")
        return self


def scenario_document(path: Path) -> dict:
    """A scenario file's document, its variant chain (`base = "<scenario name or path>"`) resolved."""
    return variant_document(path, SCENARIOS_DIR, "scenario", check_keys=False)[0]


def load_scenario(ref: str | Path, overrides: dict[str, Any] | None = None) -> tuple[Scenario, str]:
    """A scenario by shipped name or path; `overrides` holds dotted scenario keys (without prefix)."""
    path = resolve_data_file(ref, SCENARIOS_DIR, "scenario")
    doc = scenario_document(path)
    for dotted, value in (overrides or {}).items():
        try:
            set_dotted(doc, dotted, value, source="--set", allow_new=True)
        except UserError as exc:
            raise UserError(exc.reason, file="--set", key=f"scenario.{exc.key}") from None
    try:
        return Scenario.model_validate(doc), str(path)
    except ValidationError as exc:
        key, reason = first_error(exc)
        file = f"{path} with --set" if key and f"{key}" in (overrides or {}) else str(path)
        raise UserError(reason, file=file, key=key or None) from None
