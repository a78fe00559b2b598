"""Every recorded signal, declared once: name, SI unit, group, the block that produces it, its rate, what it is.

The record's columns are `REGISTRY` in its order, less the blocks a rig does not have (the ideal HLA and
brake record none of their own, the aircraft model's signals only with an aircraft model). Derived from it:
the loop's columns and the plant outputs it copies (loop.py), each block's `SIGNALS`, the Parquet field
units (outputs.py), the recording's entity paths `/signals/<group>/<name>` (recording.py), the default
views of the recording and of `Run.plot` (`VIEWS`, handed to `viz` as data) and docs/signals.md
(`markdown()`, kept current by tests/recording/test_signal_registry.py).

Rates: "step" is written every recorded base step; "tick" is set at the controller tick and held until
the next one (the compiled loop holds these columns between ticks).
"""

from __future__ import annotations

from dataclasses import dataclass

LOOP, PLANT, JOINTS = "loop", "plant", "joints"
HLA, BRAKE, AIRCRAFT = "electro-hydraulic HLA", "electromechanical brake", "aircraft model"


@dataclass(frozen=True)
class Signal:
    name: str
    unit: str                     # SI (units.py spelling)
    group: str                    # recording group: /signals/<group>/<name>
    block: str                    # LOOP, PLANT, JOINTS, HLA, BRAKE, AIRCRAFT
    rate: str                     # "step" | "tick"
    doc: str
    plant_output: str = ""        # PLANT: the plant kernel's output (plant.py O_*)


def _s(name, unit, group, block, rate, doc, plant_output=""):
    return Signal(name, unit, group, block, rate, doc, plant_output)


_SIGNALS = (
    # the loop's own: the first block is stable API (tests, regression, plots)
    _s("time", "s", "", LOOP, "step", "simulated time of the row"),
    _s("phase", "-", "command", LOOP, "tick", "test phase (sequencer.PHASES index)"),
    _s("force_cmd", "N", "command", LOOP, "tick", "force command to the HLA (scenario schedule or aircraft model)"),
    _s("force_hla", "N", "hla", LOOP, "step", "force the HLA applies between cylinder and rod"),
    _s("platform_z", "m", "mechanics", PLANT, "step", "platform height on its guides", "O_PLATFORM_Z"),
    _s("shock_stroke", "m", "mechanics", PLANT, "step", "shock-absorber stroke (0 extended)", "O_STROKE"),
    _s("tire_force", "N", "tire", PLANT, "step", "tire normal force on the drum", "O_FN"),
    _s("drum_speed", "rad/s", "mechanics", PLANT, "step", "drum angular speed", "O_DRUM_SPEED"),
    _s("drum_tip_speed", "m/s", "mechanics", PLANT, "step", "drum surface speed", "O_VDRUM"),
    _s("wheel_speed", "rad/s", "mechanics", PLANT, "step", "wheel angular speed", "O_WHEEL_SPEED"),
    _s("slip", "-", "tire", PLANT, "step", "longitudinal slip (drum - wheel) / drum", "O_SLIP"),
    _s("mu", "-", "tire", PLANT, "step", "friction coefficient used (Burckhardt)", "O_MU"),
    _s("brake_torque", "N*m", "brake", LOOP, "step", "brake torque on the wheel"),
    _s("brake_cmd", "N*m", "command", LOOP, "tick", "brake torque demand (after the anti-skid)"),
    # more detail
    _s("z_ref", "m", "command", LOOP, "tick", "platform position set of the position loop"),
    _s("platform_v", "m/s", "mechanics", PLANT, "step", "platform velocity", "O_PLATFORM_V"),
    _s("hla_stroke", "m", "hla", PLANT, "step", "HLA stroke (cylinder - rod)", "O_HLA_STROKE"),
    _s("tire_deflection", "m", "tire", PLANT, "step", "tire radial deflection", "O_DELTA"),
    _s("traction_force", "N", "tire", PLANT, "step", "tire longitudinal force", "O_FT"),
    _s("wheel_tip_speed", "m/s", "mechanics", PLANT, "step", "wheel surface speed at the effective radius", "O_VWHEEL"),
    _s("effective_radius", "m", "tire", PLANT, "step", "tire effective rolling radius", "O_REFF"),
    _s("shock_force", "N", "mechanics", PLANT, "step", "shock-absorber force (gas + hydraulic + friction)", "O_FSA"),
    _s("shock_gas_force", "N", "mechanics", PLANT, "step", "gas-spring force (polytropic)", "O_FGAS"),
    _s("shock_hydraulic_force", "N", "mechanics", PLANT, "step", "orifice damping force", "O_FHYD"),
    _s("shock_friction_force", "N", "mechanics", PLANT, "step", "strut bearing friction force", "O_FFRIC"),
    _s("shock_stroke_rate", "m/s", "mechanics", PLANT, "step", "shock-absorber stroke rate", "O_STROKE_RATE"),
    _s("drum_motor_torque", "N*m", "mechanics", LOOP, "tick", "drum drive motor torque"),
    _s("wheel_rolling_resistance", "N*m", "tire", PLANT, "step", "rolling-resistance torque on the wheel", "O_WHEEL_RR"),
    _s("drum_rolling_resistance", "N*m", "tire", PLANT, "step", "rolling-resistance torque on the drum", "O_DRUM_RR"),
    _s("load_cell_force", "N", "hla", PLANT, "step", "force in the load cell (rod attachment)", "O_LOAD_CELL"),
    _s("antiskid_cmd", "-", "command", LOOP, "tick", "anti-skid factor on the brake demand (1: none)"),
    _s("fault_active", "-", "safety", LOOP, "tick", "number of active injected faults"),
    _s("protection_trip", "-", "safety", LOOP, "tick", "tripped protection monitor (0: none)"),
    _s("tread_deflection", "m", "tire", PLANT, "step", "longitudinal tread deflection (relaxation state)", "O_TREAD"),
    _s("transient_slip", "-", "tire", PLANT, "step", "transient slip of the tread state", "O_KAPPA"),
    # joint coordinates (m for slides, rad for hinges): the recording can be rebuilt from them
    _s("q_cylinder_mount", "m", "joints", JOINTS, "step", "cylinder mount slide"),
    _s("q_rod_slide", "m", "joints", JOINTS, "step", "rod slide"),
    _s("q_platform_slide", "m", "joints", JOINTS, "step", "platform slide"),
    _s("q_leg_mount", "m", "joints", JOINTS, "step", "leg mount slide"),
    _s("q_shock_stroke", "m", "joints", JOINTS, "step", "shock stroke slide"),
    _s("q_wheel_spin", "rad", "joints", JOINTS, "step", "wheel hinge"),
    _s("q_drum_spin", "rad", "joints", JOINTS, "step", "drum hinge"),
    _s("q_flywheel_spin", "rad", "joints", JOINTS, "step", "inertia-disk hinge (0 without disks)"),
    # the electro-hydraulic HLA (actuation/electrohydraulic_hla.py)
    _s("p1", "Pa", "hydraulics", HLA, "step", "cap-side chamber pressure"),
    _s("p2", "Pa", "hydraulics", HLA, "step", "rod-side chamber pressure"),
    _s("bypass_flow", "m^3/s", "hydraulics", HLA, "step", "by-pass flow from chamber 1 to 2"),
    _s("spool", "m", "hydraulics", HLA, "step", "servovalve spool position"),
    _s("valve_cmd", "-", "hla", HLA, "tick", "servovalve command (-1..1)"),
    _s("position_bound", "-", "hla", HLA, "tick", "position loop's bound on the valve command"),
    _s("load_cell_meas", "N", "hla", HLA, "tick", "load cell as the RT computer reads it"),
    _s("force_loop_cmd", "-", "hla", HLA, "tick", "eq. (1)'s output"),
    _s("velocity_comp_cmd", "-", "hla", HLA, "tick", "Fig. 5's velocity compensation"),
    _s("pressure_comp_cmd", "-", "hla", HLA, "tick", "Fig. 5's pressure compensation"),
    _s("actuator_velocity_meas", "m/s", "hla", HLA, "tick", "actuator velocity estimated from the LVDT"),
    # the electromechanical brake (actuation/electromechanical_brake.py)
    *(_s(f"ema{i}_iq", "A", "brake", BRAKE, "step", f"EMA {i} quadrature current") for i in range(1, 5)),
    *(_s(f"ema{i}_force", "N", "brake", BRAKE, "step", f"EMA {i} clamp force") for i in range(1, 5)),
    *(_s(f"ema{i}_speed", "rad/s", "brake", BRAKE, "step", f"EMA {i} motor speed") for i in range(1, 5)),
    _s("clamp_force", "N", "brake", BRAKE, "step", "total clamp force on the disk stack"),
    _s("clamp_cmd", "N", "brake", BRAKE, "tick", "clamp force demand of the brake control unit"),
    # the aircraft model (command/generator.py), in its signal_values() order
    _s("force_cmd_aircraft", "N", "aircraft", AIRCRAFT, "tick", "main-leg force the aircraft model demands"),
    _s("aircraft_speed", "m/s", "aircraft", AIRCRAFT, "tick", "aircraft ground speed"),
    _s("aircraft_z", "m", "aircraft", AIRCRAFT, "tick", "centre-of-gravity height"),
    _s("aircraft_vertical_speed", "m/s", "aircraft", AIRCRAFT, "tick", "centre-of-gravity vertical speed"),
    _s("aircraft_pitch", "rad", "aircraft", AIRCRAFT, "tick", "pitch angle"),
    _s("longitudinal_acceleration", "m/s^2", "aircraft", AIRCRAFT, "tick", "longitudinal acceleration"),
    _s("lift", "N", "aircraft", AIRCRAFT, "tick", "wing lift"),
    _s("tail_lift", "N", "aircraft", AIRCRAFT, "tick", "tail lift"),
    _s("drag", "N", "aircraft", AIRCRAFT, "tick", "aerodynamic drag"),
    _s("thrust", "N", "aircraft", AIRCRAFT, "tick", "thrust (idle / reverse)"),
    _s("x_rw", "m", "aircraft", AIRCRAFT, "tick", "runway elevation under the main gear (eq. 4)"),
    _s("x_rw_nlg", "m", "aircraft", AIRCRAFT, "tick", "runway elevation under the nose gear"),
    _s("runway_position", "m", "aircraft", AIRCRAFT, "tick", "distance run on the runway"),
    _s("f_mlg", "N", "aircraft", AIRCRAFT, "tick", "virtual main-leg force"),
    _s("f_nlg", "N", "aircraft", AIRCRAFT, "tick", "virtual nose-leg force"),
    _s("mlg_stroke", "m", "aircraft", AIRCRAFT, "tick", "virtual main-leg stroke"),
    _s("nlg_stroke", "m", "aircraft", AIRCRAFT, "tick", "virtual nose-leg stroke"),
    _s("mlg_tire_force", "N", "aircraft", AIRCRAFT, "tick", "virtual main-gear tire force"),
    _s("nlg_tire_force", "N", "aircraft", AIRCRAFT, "tick", "virtual nose-gear tire force"),
)

#: every signal by name, in record order
REGISTRY: dict[str, Signal] = {s.name: s for s in _SIGNALS}
if len(REGISTRY) != len(_SIGNALS):
    raise RuntimeError("signals.py: a signal declared twice")

#: the default views (the recording's overview stack and `Run.plot`): (view name, signals in plot order)
VIEWS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("force", ("force_cmd", "force_hla", "tire_force")),
    ("hydraulic pressures", ("p1", "p2")),
    ("speeds", ("drum_tip_speed", "wheel_tip_speed")),
    ("slip and mu", ("slip", "mu")),
    ("brake", ("brake_cmd", "brake_torque")),
    ("EMA currents", ("ema1_iq", "ema2_iq", "ema3_iq", "ema4_iq")),
)


def of(*blocks: str) -> dict[str, str]:
    """name -> unit of the signals of these blocks, in record order."""
    return {s.name: s.unit for s in _SIGNALS if s.block in blocks}


def group(name: str) -> str:
    """The recording group of a signal; one the registry does not know (an older run's column) is "other"."""
    s = REGISTRY.get(name)
    return s.group if s is not None else ("joints" if name.startswith("q_") else "other")


def groups(names) -> dict[str, str]:
    """name -> group of the names given, without `time` (the timeline)."""
    return {n: group(n) for n in names if n != "time"}


def markdown() -> str:
    """docs/signals.md: every signal with its unit, group, block, rate and meaning."""
    lines = ["# Recorded signals", "",
             "Generated from `elisa_twin/sim/signals.py` (`python -m elisa_twin.sim.signals > docs/signals.md`); the record's",
             "columns in this order, less the blocks a rig does not have. Rate *tick*: set at the controller tick and",
             "held until the next; *step*: every recorded base step. In a recording: `/signals/<group>/<name>`.", "",
             "| signal | unit | group | block | rate | meaning |", "|---|---|---|---|---|---|"]
    lines += [f"| `{s.name}` | {s.unit} | {s.group or '(timeline)'} | {s.block} | {s.rate} | {s.doc} |" for s in _SIGNALS]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(markdown(), end="")
