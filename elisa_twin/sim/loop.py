"""The co-simulation loop: every block of the rig wired in one place, in a fixed order.

    scenario ──► sequencer ──► force / brake schedules (aircraft model: later issue) ──┐
                    │  position set, drum set            ▲ drum tip speed               │ F_cmd
                    ▼                                    │                              ▼
       drum drive (spin-up PI, off at descent)     load actuator: modulating bound + force source
                    │ T_motor                               │ F_hla
                    ▼                                       ▼
      MuJoCo rig: cylinder/rod/attachments, platform on guides, leg, shock stroke, wheel, drum+disks
                    ▲                                       │ q, q_dot
                    └── plant kernel: tire F_n + Burckhardt traction, shock absorber, rolling ◄──┘
                        brake: T_brk ◄── brake command

Rates (docs/design.md §2 rule 5): MuJoCo's step is the base; the controller period (sequencer, load
actuator control, brake control, drum drive), the record period and the pose period are integer
multiples of it, checked when the twin is built. Each base step:

    1. mj_step1                 kinematics at time t
    2. plant kernel             tire, shock absorber, rolling resistance -> actuator controls
    3. controller tick          (every n_ctrl steps) the RT computer's readings (measurements.py),
                                sequencer, actuator control, protections (a trip starts the emergency
                                sequence), brake control, drum drive
    4. blocks                   each block's kernel (kernels.py): load actuator force, brake torque;
                                the motor torque -> controls
    6. record                   (every n_rec steps) one row of signals, poses every n_pose steps
    7. mj_step2                 integrate to t + dt

Two implementations of that loop give the same signals bit for bit (tests/system/test_system_inner_loop.py):
`Twin.run`'s Python loop below, the reference (`Twin(..., inner_loop="python")`), and the compiled inner
loop (compiled_loop.py, the default): steps 1-2 and 4-7 of every base step in one numba call around
MuJoCo's C mj_step1 / mj_step2, back in Python only for step 3, once per controller period
(`Twin._compiled_steps`). Both call the same block kernels and record functions; a block without a kernel
runs in the Python loop only (`Twin.compiled_loop_unsupported`).

A run is prepared (`_prepare`: initial state, blocks reset, buffers), advanced (`_python_steps` or the
compiled loop) and collected (`_collect`). `Twin.reset` / `step` / `advance_to` / `set_input` /
`outputs` / `result` drive the same Python steps tick by tick, with named inputs over the scenario's
commands (TWIN_INPUTS); stepping to the end gives `run`'s bits.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field

import mujoco
import numpy as np

from elisa_twin.sim import plant as P
from elisa_twin.actuation import make_brake, make_load_actuator
from elisa_twin.control.antiskid import Antiskid
from elisa_twin.control.drum_drive import DrumDrive
from elisa_twin.errors import UserError
from elisa_twin.sim.kernels import kernel_of
from elisa_twin.sim.measurements import Measurements
from elisa_twin.model.mujoco_rig import MOVING_BODIES, RigAdapter, build_model
from elisa_twin.model.params import BENCH_FIXTURES, Rig
from elisa_twin.model.scenario import Scenario
from elisa_twin.sim import signals as SIG
from elisa_twin.command.generator import SIGNALS as GENERATOR_SIGNALS
from elisa_twin.control.protections import Protections
from elisa_twin.control.sequencer import DONE, PHASE_NAMES, PHASES, Sequencer
from elisa_twin.test_article.shock_absorber import ShockAbsorberParams
from elisa_twin.test_article.surfaces import surface as surface_by_name
from elisa_twin.test_article.tire import TireParams

#: the loop's columns (signals.py: the loop's own, the plant kernel's outputs, the joints): name -> SI unit
SIGNALS: dict[str, str] = SIG.of(SIG.LOOP, SIG.PLANT, SIG.JOINTS)
JOINT_SIGNALS = SIG.of(SIG.JOINTS)
_COL = {name: i for i, name in enumerate(SIGNALS)}
#: recorded signals that are plant-kernel outputs, copied every recorded step by both loops: name -> plant.O_*
PLANT_SIGNALS = {s.name: getattr(P, s.plant_output) for s in SIG.REGISTRY.values() if s.block == SIG.PLANT}
#: (record column, plant output) of PLANT_SIGNALS
_PLANT_COLS = np.array([(_COL[name], o) for name, o in PLANT_SIGNALS.items()], dtype=np.int64)
#: the loop's own signals set at the controller tick and held between ticks, in the order of the tick's values
_TICK_HELD = tuple(n for n in SIGNALS if SIG.REGISTRY[n].block == SIG.LOOP and SIG.REGISTRY[n].rate == "tick")


def shock_absorber_params(rig: Rig) -> ShockAbsorberParams:
    sa = rig.shock_absorber
    return ShockAbsorberParams(**{f: getattr(sa, f) for f in ShockAbsorberParams.__dataclass_fields__})


def tire_params(rig: Rig, surface_name: str) -> TireParams:
    t = rig.tire
    return TireParams(k_t=t.stiffness, c_t=t.damping, wheel_diameter=rig.wheel.diameter,
                      drum_diameter=rig.drum.diameter, u_roll=t.rolling_resistance_arm,
                      omega_ref=t.rolling_resistance_speed, v_eps=t.slip_speed_floor, transient=t.transient,
                      relaxation_length=t.relaxation_length, tread_damping=t.tread_damping,
                      low_speed=t.low_speed).with_surface(
        surface_by_name(surface_name))


def steps_per(period: float, dt: float, key: str) -> int:
    if not math.isfinite(period / dt):
        raise UserError(f"{period!r} s is not an integer multiple of the base step {dt!r} s", key=key)
    n = round(period / dt)
    if n < 1 or abs(n * dt - period) > 1e-9 * period:
        raise UserError(f"{period!r} s is not an integer multiple of the base step {dt!r} s", key=key)
    return n


@dataclass
class RunResult:
    signals: dict[str, np.ndarray]
    units: dict[str, str]
    pose_times: np.ndarray
    poses: dict[str, tuple[np.ndarray, np.ndarray]]
    events: dict[str, float]
    sim_time: float
    wall_time: float
    steps: int
    extra: dict = field(default_factory=dict)


class Progress:
    """A progress line on stderr for runs longer than a few seconds of wall time: simulated time, the
    phase (k of the sequence), the real-time factor. A scenario that ends when its test is done has no
    known end: its line says "of at most" the scenario's duration instead of a percentage that would
    stop short; every shown progress ends with a line saying where the run stopped."""

    def __init__(self, total: float, enabled: bool, open_end: bool = False):
        self.total, self.enabled, self.open_end = total, enabled, open_end
        self.t0 = time.perf_counter()
        self.last = self.t0
        self.shown = False

    def _line(self, sim_t: float, phase: str, now: float) -> str:
        rtf = sim_t / max(now - self.t0, 1e-9)
        where = f"phase {phase} ({PHASES.index(phase) + 1}/{len(PHASES)})" if phase in PHASES else f"phase {phase}"
        if self.open_end:
            return f"sim {sim_t:7.2f} s of at most {self.total:.2f} s  {rtf:5.2f}x real time  {where}"
        frac = min(sim_t / self.total, 1.0)
        return (f"[{'#' * int(30 * frac):<30}] {100 * frac:5.1f}%  sim {sim_t:7.2f}/{self.total:.2f} s  "
                f"{rtf:5.2f}x real time  {where}")

    def update(self, sim_t: float, phase: str) -> None:
        now = time.perf_counter()
        if not self.enabled or now - self.last < 1.0 or now - self.t0 < 2.0:
            return
        self.last = now
        line = self._line(sim_t, phase, now)
        sys.stderr.write(f"{line:<100}\r" if sys.stderr.isatty() else f"{line}\n")   # a tty line is rewritten
        sys.stderr.flush()
        self.shown = True

    def close(self, sim_t: float, phase: str) -> None:
        if self.shown:
            wall = time.perf_counter() - self.t0
            line = f"done: {sim_t:.2f} s simulated in {wall:.1f} s ({sim_t / max(wall, 1e-9):.2f}x real time), phase {phase}"
            sys.stderr.write(f"{line:<100}\n" if sys.stderr.isatty() else f"{line}\n")
            sys.stderr.flush()


#: `Twin(inner_loop=...)`: "auto" the compiled loop where it can run (else Python), "compiled" the same
#: but an error where it cannot, "python" the reference loop of this module
INNER_LOOPS = ("auto", "compiled", "python")


class Twin:
    """One rig and one scenario, built and checked; `run()` simulates and returns the signals.

    `inner_loop` chooses how the base steps between two controller ticks run: in compiled code
    (compiled_loop.py: plant kernel, the blocks' kernels, recording around MuJoCo's C step, Python once
    per controller period) or in the Python loop below (the reference: both give the same signals bit
    for bit). "auto" takes the compiled loop unless a load actuator or brake has no kernel
    (`compiled_loop_unsupported`), then the Python loop."""

    def __init__(self, rig: Rig, scenario: Scenario, inner_loop: str = "auto"):
        if inner_loop not in INNER_LOOPS:
            raise ValueError(f"inner_loop must be one of {', '.join(INNER_LOOPS)}, got {inner_loop!r}")
        self.rig, self.scenario = rig, scenario
        self.inner_loop = inner_loop
        self.last_inner_loop: str | None = None     # which loop the last run used
        self.last_compiled_steps_wall: float | None = None  # s of the last run inside compiled_loop.run_block
        self.model = build_model(rig)
        self.data = mujoco.MjData(self.model)
        self.adapter = RigAdapter.resolve(self.model)
        dt = rig.simulation.timestep
        self.dt = dt
        self.n_ctrl = steps_per(rig.simulation.controller_period, dt, "simulation.controller_period")
        self.n_rec = steps_per(scenario.record_period, dt, "scenario.record_period")
        pose_period = scenario.recording_pose_period or scenario.record_period
        self.n_pose = steps_per(pose_period, dt, "scenario.recording_pose_period")
        if self.n_pose % self.n_rec:
            raise UserError("must be an integer multiple of record_period", key="scenario.recording_pose_period")
        self._check_explicit_stability()

        self.sa = shock_absorber_params(rig)
        self.sa_p = self.sa.as_array()
        self.tire_p = tire_params(rig, scenario.surface).as_array()
        self.drum_radius = rig.drum.diameter / 2
        self.moving_weight = self.adapter.moving_mass() * rig.simulation.gravity
        self.hla = make_load_actuator(rig, self.moving_weight)
        self.brake = make_brake(rig)
        self.antiskid = Antiskid(rig.antiskid, surface_by_name(scenario.surface), rig.simulation.controller_period)
        self.drive = DrumDrive(rig.drum_motor)
        self.drive.period = rig.simulation.controller_period
        self.generator = self._aircraft_model(rig, scenario)
        offset = 0.0
        if self.generator is not None and scenario.aircraft_model.weight_compensation:
            offset = rig.platform.mass * rig.simulation.gravity
        self.sequencer = Sequencer(scenario, self.drum_radius, self.generator, offset, protections=rig.protections)
        self.protections = Protections.for_rig(rig, self.hla)     # protections.py; None: the rig has none
        from elisa_twin.sim.faults import FaultSet, check_models
        check_models(scenario.faults, rig.hla.model, rig.brake.model)
        self.faults = FaultSet(scenario.faults)
        self.sequencer.period = rig.simulation.controller_period
        gen_signals = {} if self.generator is None else {k: v for k, v in GENERATOR_SIGNALS.items() if k not in SIGNALS}
        self.signal_units = {**SIGNALS, **self.hla.SIGNALS, **self.brake.SIGNALS, **gen_signals}
        self.inputs: dict[str, float] = {}             # stepping: commands that replace the scenario's
        self._session: _Session | None = None          # the stepped run (reset)

    def compiled_loop_unsupported(self) -> str | None:
        """Why the compiled inner loop cannot run this twin (None: it can): a block without a kernel
        (kernels.kernel_of: not a KernelBlock, or one whose base step is overridden in Python)."""
        for what, block in (("load actuator", self.hla), ("brake", self.brake)):
            if kernel_of(block) is None:
                return f"{what} {type(block).__name__} has no kernel the compiled loop can run (kernels.py)"
        return None

    def uses_compiled_loop(self) -> bool:
        if self.inner_loop == "python":
            return False
        why = self.compiled_loop_unsupported()
        if why is not None and self.inner_loop == "compiled":
            raise ValueError(f"inner_loop='compiled': {why}")
        return why is None

    @staticmethod
    def _aircraft_model(rig: Rig, scenario: Scenario):
        am = scenario.aircraft_model
        if am is None:
            return None
        from elisa_twin.command.aircraft import load_aircraft
        from elisa_twin.command.generator import ForceCommandGenerator
        from elisa_twin.command.runway import load_runway, runway_from_config
        runway = load_runway(am.runway) if am.runway else runway_from_config(
            am.runway_elements, source="scenario.aircraft_model.runway_elements")
        aircraft = load_aircraft(am.aircraft)
        if am.mass_factor != 1.0:
            mass = aircraft.mass.model_copy(update={"total": aircraft.mass.total * am.mass_factor,
                                                    "pitch_inertia": aircraft.mass.pitch_inertia * am.mass_factor})
            aircraft = aircraft.model_copy(update={"mass": mass})
        return ForceCommandGenerator(aircraft, rig, runway, braking_drag_on_strut=am.braking_drag_on_strut)

    def _check_explicit_stability(self) -> None:
        """Forces computed in Python are explicit for MuJoCo: refuse steps that would make them unstable."""
        rig, dt = self.rig, self.dt
        slope = rig.brake.max_torque / rig.brake.speed_regularization          # N m s/rad
        if rig.brake.model == "ideal" and slope * dt / rig.wheel.inertia >= 1.0:
            raise UserError(f"ideal brake slope {slope:.3g} N m s/rad is unstable at dt = {dt:g} s "
                            f"(needs max_torque*dt/(omega_s*I_w) < 1)", key="brake.speed_regularization")
        unsprung = rig.wheel.mass + rig.shock_absorber.axle_mass
        if math.sqrt(rig.tire.stiffness / unsprung) * dt >= 0.5:
            raise UserError(f"tire stiffness too high for dt = {dt:g} s on the {unsprung:g} kg unsprung mass",
                            key="tire.stiffness")

    def loaded_positions(self, force: float) -> dict[str, float]:
        """Joint positions of the static equilibrium with the HLA pushing `force` [N] on the loaded leg.

        Every element carries what is above it: the cylinder its weight against the HLA reaction, the
        rod-platform attachment F + m_rod g, the leg mount the strut load, the gas spring (friction
        ignored) the strut load F + (m_rod + m_platform + m_leg) g, the tire that plus the unsprung weight.
        """
        rig, g = self.rig, self.rig.simulation.gravity
        if rig.platform.fixture in BENCH_FIXTURES:
            return self._fixture_positions(force)
        from elisa_twin.test_article.shock_absorber import stroke_at_static_load
        strut = force + (rig.hla.rod_mass + rig.platform.mass + rig.leg.mass) * g
        tire = strut + (rig.shock_absorber.axle_mass + rig.wheel.mass) * g
        if tire <= 0:
            raise UserError(f"{force:g} N does not load the leg (the tire would carry {tire:g} N)",
                            key="scenario.initial.loaded_force")
        s = stroke_at_static_load(self.sa, max(strut, 0.0))
        delta = tire / rig.tire.stiffness
        q_leg = (strut - rig.leg.mass * g) / rig.leg.mount_stiffness
        q_pl = -(delta + s + q_leg)
        q_rod = q_pl - (force + rig.hla.rod_mass * g) / rig.hla.rod_attachment_stiffness
        q_cyl = (force - rig.hla.cylinder_mass * g) / rig.hla.cylinder_attachment_stiffness
        return {"platform_slide": q_pl, "leg_mount": q_leg, "shock_stroke": s, "rod_slide": q_rod,
                "cylinder_mount": q_cyl}

    def _fixture_positions(self, force: float) -> dict[str, float]:
        """The static equilibrium on a characterization fixture, the HLA pushing `force` [N] (pulls if < 0)
        on the platform. Locked: the lock spring holds the platform with the leg hanging from it (the wheel
        clear). Spring: the spring carries the force and the plate's and rod's weight; the leg is parked on
        the frame (the weld holds it at the plate's rest height, so its mount joint is the plate's offset)."""
        rig, g, pl = self.rig, self.rig.simulation.gravity, self.rig.platform
        if pl.fixture == "locked":
            hanging = (rig.leg.mass + rig.shock_absorber.axle_mass + rig.wheel.mass) * g
            lock_load = force + (rig.hla.rod_mass + pl.mass) * g + hanging
            q_pl = pl.lock_gap - lock_load / pl.lock_stiffness
            q_leg = -hanging / rig.leg.mount_stiffness
        else:
            q_pl = pl.lock_gap - (force + (rig.hla.rod_mass + pl.spring_mass) * g) / pl.spring_stiffness
            q_leg = pl.lock_gap - q_pl
        q_rod = q_pl - (force + rig.hla.rod_mass * g) / rig.hla.rod_attachment_stiffness
        q_cyl = (force - rig.hla.cylinder_mass * g) / rig.hla.cylinder_attachment_stiffness
        return {"platform_slide": q_pl, "leg_mount": q_leg, "shock_stroke": 0.0,
                "rod_slide": q_rod, "cylinder_mount": q_cyl}

    def _controller_tick(self, t: float, meas) -> float:
        """Step 3 of the module docstring, the same in both inner loops: sequencer, fault onsets, actuator
        control, protections (a trip starts the emergency sequence), brake control behind the anti-skid,
        drum drive, the faults that act on the commands. Returns the drum motor torque [N m]."""
        seq, faults, prot, hla, brake, cmd = self.sequencer, self.faults, self.protections, self.hla, self.brake, self.sequencer.out
        seq.step(t, meas)
        if self.inputs:
            self._apply_inputs()
        if faults.faults:
            faults.update(t, seq.events)
        if cmd.force_set_switched:
            hla.switch_force_set(cmd.force_cmd)
        hla.control(t, cmd.force_cmd, cmd.z_ref, cmd.z_ref_rate, meas)
        if prot is not None:                     # the monitors on this period's readings
            f_z, x, p1, p2, p_s = hla.rt_readings(meas)
            if prot.check(t, f_z, x, p1, p2, p_s, meas.drum_tip_speed):
                seq.trip(t, -x)                  # brake and drum drive now, the HLA from the next period
                hla.leave_force_control()
        brake.control(t, self.antiskid.step(cmd.brake_cmd, meas.slip, meas.drum_tip_speed), meas)
        motor_torque = self.drive.step(t, cmd.drum_target, cmd.drum_engaged, meas)
        if faults.count:
            if faults.active("ema_unpowered"):     # check_models: only with the E-brake
                faults.ema_commands(brake.f_cmds)        # in place: the unpowered EMAs get 0
            if faults.active("ema_jammed"):
                for i in faults.jammed_emas():
                    brake.jam(i)
            if faults.active("ema_phase_open"):
                for i, phase in faults.open_phases():
                    brake.open_phase(i, phase)
            if faults.active("drum_motor_trip"):
                motor_torque = 0.0
        return motor_torque

    def _extra_summaries(self) -> dict:
        """The blocks' own end-of-run reports, which summarize() adds to summary.json."""
        extra = {}
        if self.protections is not None:
            extra["protections"] = self.protections.summary()
        limited = self.brake.limit_summary()
        if limited is not None:
            extra["brake_clamp_limited"] = limited
        return extra

    def _held_values(self, s: _Session, motor_torque: float) -> list:
        """The record's tick-rate columns (s.held_cols, signals.py rate "tick"), in column order: the loop's,
        the load actuator's, the brake's, the aircraft model's; set at the tick, held until the next."""
        cmd, prot = self.sequencer.out, self.protections
        loop = dict(phase=cmd.phase, force_cmd=cmd.force_cmd, brake_cmd=cmd.brake_cmd, z_ref=cmd.z_ref,
                    drum_motor_torque=motor_torque, antiskid_cmd=self.antiskid.factor, fault_active=self.faults.count,
                    protection_trip=prot.code if prot is not None else 0)
        vals = [loop[name] for name in _TICK_HELD]
        vals += self.hla.tick_signal_values()
        vals += self.brake.tick_signal_values()
        if s.gen_index:
            gen_vals = self.generator.signal_values()
            vals += gen_vals if s.gen_all else [gen_vals[i] for i in s.gen_index]
        return vals

    def _compiled_arrays(self, s: _Session) -> None:
        """The compiled loop's arrays for the run of session s and their table (compiled_loop.ARRAYS; s
        keeps them alive for the run)."""
        from elisa_twin.sim import compiled_loop as C
        m, d, a = self.model, self.data, self.adapter
        ints = np.zeros(C.IN_N, dtype=np.int64)
        ints[C.IN_N_STEPS], ints[C.IN_N_CTRL], ints[C.IN_N_REC], ints[C.IN_N_POSE] = s.n_steps, self.n_ctrl, self.n_rec, self.n_pose
        ints[C.IN_SLIP_TENDON], ints[C.IN_SLIP_WRAP] = a.tire_slip_tendon, a.tire_slip_wrap
        ints[C.IN_C_JOINT], ints[C.IN_FLY_QADR] = _COL["q_cylinder_mount"], a.flywheel_qpos
        ints[C.IN_C_TIME], ints[C.IN_C_FORCE_HLA], ints[C.IN_C_BRAKE_TORQUE] = (_COL["time"], _COL["force_hla"],
                                                                               _COL["brake_torque"])
        blocks = C.block_table((self.hla, self.brake), (a.ctrl_adr[P.A_HLA], a.ctrl_adr[P.A_BRAKE]),
                               (s.c_hla, s.c_brake))
        s.io, s.counters = np.zeros(C.IO_N), np.zeros(C.CN_N, dtype=np.int64)
        s.arrays = dict(step_fns=np.array(C.mj_step_addresses(), dtype=np.int64),
                        mj_addr=np.array([m._address, d._address], dtype=np.int64), ints=ints, io=s.io,
                        qpos=d.qpos, qvel=d.qvel, ctrl=d.ctrl, qadr=a.qpos_adr, vadr=a.dof_adr, cadr=a.ctrl_adr,
                        tendon_damping=m.tendon_damping, dof_damping=m.dof_damping, wrap_prm=m.wrap_prm,
                        rig_p=s.rig_p, sa_p=self.sa_p, tire_p=self.tire_p, plant_state=s.plant_state, out=s.out,
                        plant_cols=_PLANT_COLS, blocks=blocks, rows=s.rows, held_cols=s.held_cols,
                        held_vals=s.held_vals, xpos=d.xpos, xquat=d.xquat, body_ids=s.body_ids, pos=s.pos,
                        quat=s.quat, pose_t=s.pose_t, counters=s.counters)
        s.table = C.array_table(s.arrays)

    def _compiled_steps(self, s: _Session, k_last: int) -> None:
        """Base steps s.k .. k_last in compiled_loop.run_block, s.k a controller tick; Python only for the
        tick (the same calls as the Python loop's, in its order). Leaves the session where the Python loop
        would (the next step's mj_step1 not begun), so the two can take turns on one run."""
        from elisa_twin.sim import compiled_loop as C
        if s.table is None:
            self._compiled_arrays(s)
        dt, io, counters, rows, meas, out = self.dt, s.io, s.counters, s.rows, s.meas, s.out
        seq, cmd, hla = self.sequencer, self.sequencer.out, self.hla
        end_when_done = self.scenario.end_when_done
        pose_every = self.n_pose // self.n_rec
        s.arrays["ints"][C.IN_N_STEPS] = k_last           # run_block finishes after step k_last's mj_step2
        counters[C.CN_ROW], counters[C.CN_PROW] = s.row, s.prow
        clock = time.perf_counter
        t_block = clock()
        k = C.run_block(True, s.k, dt, s.table)
        in_blocks = clock() - t_block                   # wall time of the compiled steps (bench.py)
        while True:
            row, prow, status = counters.tolist()
            if s.on_block is not None:
                while row - s.sent >= s.block_rows:
                    upto = s.sent + s.block_rows
                    self._emit(s, upto, -(-upto // pose_every))
            if row and s.bar.enabled:
                s.bar.update(float(rows[row - 1, 0]), PHASE_NAMES[cmd.phase])
            if status != C.TICK:
                break
            t = k * dt                                   # the controller tick, as in the Python loop
            meas.read_tick(t, out.tolist(), hla.force)   # the plant's outputs at step k (floats)
            motor_torque = self._controller_tick(t, meas)
            io[C.IO_MOTOR] = motor_torque                # the loop's held commands and record values
            s.held_vals[:] = self._held_values(s, motor_torque)
            io[C.IO_STOP] = 1.0 if end_when_done and (cmd.phase == DONE or seq.halted) else 0.0
            t_block = clock()
            k = C.run_block(False, k, dt, s.table)
            in_blocks += clock() - t_block
        self.last_compiled_steps_wall = (self.last_compiled_steps_wall or 0.0) + in_blocks
        s.k, s.row, s.prow, s.motor_torque = k, row, prow, float(io[C.IO_MOTOR])
        s.ended = status == C.STOPPED

    def _advance(self, s: _Session, k_last: int) -> None:
        """Base steps s.k .. k_last (no further than the run's last, n_steps) in the twin's inner loop: the
        compiled one from the next controller tick on where it can run the blocks, else the Python one."""
        k_last = min(k_last, s.n_steps)
        if self.uses_compiled_loop():
            self.last_inner_loop = "compiled"
            to_tick = -(-s.k // self.n_ctrl) * self.n_ctrl - 1      # Python steps up to the next tick
            if s.k <= to_tick:
                self._python_steps(s, min(to_tick, k_last))
            if s.k <= k_last and not s.ended:
                self._compiled_steps(s, k_last)
        else:
            self.last_inner_loop = "python"
            self._python_steps(s, k_last)
        s.steps_done = s.k + 1 if s.ended else s.k

    # ------------------------------------------------------------------------------------------
    # ---- a run: prepared once, advanced by base steps, collected -------------------------------------

    def _prepare(self, duration: float, progress: bool, on_block, block_rows: int) -> _Session:
        """Everything a run sets up before its first base step: the initial state (hovering or loaded),
        every block reset, the record's buffers for `duration`."""
        sc = self.scenario
        m, d, a = self.model, self.data, self.adapter
        dt = self.dt
        drum_speed = sc.initial.drum_tip_speed / self.drum_radius
        mujoco.mj_resetData(m, d)
        if sc.initial.loaded_force is None:
            a.set_initial_state(d, gap=sc.initial.gap, drum_speed=drum_speed, gear_ratio=self.rig.inertia_disks.gear_ratio)
            hold = -self.moving_weight
        else:
            hold = sc.initial.loaded_force
            a.set_state(d, self.loaded_positions(hold), drum_speed=drum_speed, gear_ratio=self.rig.inertia_disks.gear_ratio)
        s = _Session()
        s.meas, s.out = Measurements(), P.new_output()
        s.rig_p = np.zeros(P.N_RIG)
        s.rig_p[P.R_DRUM_RADIUS] = self.drum_radius
        s.rig_p[P.R_ATTACH_K] = self.rig.hla.rod_attachment_stiffness
        s.rig_p[P.R_ATTACH_C] = self.rig.hla.rod_attachment_damping
        s.plant_state = P.new_state()
        P.plant_step(d.qpos, d.qvel, d.ctrl, a.qpos_adr, a.dof_adr, a.ctrl_adr, m.tendon_damping, m.dof_damping,
                     m.wrap_prm, a.tire_slip_tendon, a.tire_slip_wrap, s.rig_p, self.sa_p, self.tire_p, s.plant_state,
                     0.0, 0.0, 0.0, s.out)
        s.meas.hla_stroke = s.out[P.O_HLA_STROKE]
        s.meas.platform_z = s.out[P.O_PLATFORM_Z]
        self.hla.reset(s.meas, None if sc.initial.loaded_force is None else hold)   # None: hovering
        self.brake.reset()
        self.antiskid.reset()
        self.drive.reset()
        self.sequencer.reset()
        self.faults.reset()
        self.hla.faults = self.faults
        if self.protections is not None:
            self.protections.reset()
        if self.generator is not None:
            self.generator.reset()          # its touchdown state is set by the sequencer; until then: as built

        s.duration = duration
        s.n_steps = int(round(duration / dt))
        units = self.signal_units
        s.rows = np.zeros((s.n_steps // self.n_rec + 1, len(units)))
        s.c_hla = len(SIGNALS)
        s.c_brake = s.c_hla + len(self.hla.SIGNALS)
        s.c_gen = s.c_brake + len(self.brake.SIGNALS)
        s.gen_index = [list(GENERATOR_SIGNALS).index(n) for n in list(units)[s.c_gen:]]   # in gen.signal_values()
        s.gen_all = s.gen_index == list(range(len(GENERATOR_SIGNALS)))    # every generator signal, in order
        # the record columns held between ticks (the rest are written every recorded step)
        s.held_cols = np.array([i for i, name in enumerate(units) if SIG.REGISTRY[name].rate == "tick"], dtype=np.int64)
        s.held_vals = np.zeros(len(s.held_cols))
        n_pose_rows = s.n_steps // self.n_pose + 1
        s.body_ids = np.array([a.body_ids[b] for b in MOVING_BODIES if b in a.body_ids], dtype=np.int64)
        s.pose_names = [b for b in MOVING_BODIES if b in a.body_ids]
        s.pos = np.zeros((n_pose_rows, len(s.body_ids), 3))
        s.quat = np.zeros((n_pose_rows, len(s.body_ids), 4))
        s.pose_t = np.zeros(n_pose_rows)
        s.bar = Progress(duration, progress, open_end=sc.end_when_done)
        s.on_block, s.block_rows = on_block, block_rows
        s.wall0 = time.perf_counter()
        self.last_compiled_steps_wall = None
        return s

    def _emit(self, s: _Session, upto: int, upto_pose: int) -> None:
        """Hand the rows recorded since the last call to the run's `on_block` (live streaming)."""
        if s.on_block is None or upto <= s.sent:
            return
        block = {n: s.rows[s.sent:upto, i] for i, n in enumerate(self.signal_units)}
        poses_block = {b: (s.pos[s.sent_pose:upto_pose, j], s.quat[s.sent_pose:upto_pose, j])
                       for j, b in enumerate(s.pose_names)}
        s.on_block(block, s.pose_t[s.sent_pose:upto_pose], poses_block)
        s.sent, s.sent_pose = upto, upto_pose

    def _python_steps(self, s: _Session, k_last: int) -> None:
        """The Python inner loop (the module docstring's steps 1-7) over base steps s.k .. k_last (and no
        further than the run's last, n_steps), recording as it goes; stops early when the scenario ends
        at `done`. The blocks' steps and the record are the compiled loop's functions."""
        from elisa_twin.sim.compiled_loop import record_pose, record_row
        m, d, a, dt = self.model, self.data, self.adapter, self.dt
        n_ctrl, n_rec, n_pose = self.n_ctrl, self.n_rec, self.n_pose
        qpos, qvel, ctrl = d.qpos, d.qvel, d.ctrl
        qadr, vadr, cadr = a.qpos_adr, a.dof_adr, a.ctrl_adr
        tendon_damping, dof_damping, wrap_prm = m.tendon_damping, m.dof_damping, m.wrap_prm
        slip_tendon, slip_wrap, fly_qadr = a.tire_slip_tendon, a.tire_slip_wrap, a.flywheel_qpos
        i_hla, i_brake, i_motor = int(cadr[P.A_HLA]), int(cadr[P.A_BRAKE]), int(cadr[P.A_MOTOR])
        sa_p, tire_p, rig_p, plant_state, out, meas = self.sa_p, self.tire_p, s.rig_p, s.plant_state, s.out, s.meas
        c_joint, c_time, c_force, c_torque = _COL["q_cylinder_mount"], _COL["time"], _COL["force_hla"], _COL["brake_torque"]
        c_hla, c_brake = s.c_hla, s.c_brake
        hla, brake, seq = self.hla, self.brake, self.sequencer
        cmd = seq.out
        end_when_done = self.scenario.end_when_done
        x_rw = x_rw_dot = 0.0           # the drum's surface is round: eq. 8's x_rw is 0 on the rig
        k, row, prow, motor_torque = s.k, s.row, s.prow, s.motor_torque
        while k <= k_last and not s.ended:
            t = k * dt
            mujoco.mj_step1(m, d)
            P.plant_step(qpos, qvel, ctrl, qadr, vadr, cadr, tendon_damping, dof_damping, wrap_prm, slip_tendon,
                         slip_wrap, rig_p, sa_p, tire_p, plant_state, dt, x_rw, x_rw_dot, out)
            if k % n_ctrl == 0:                          # the RT computer samples and acts
                meas.read_tick(t, out, hla.force)
                motor_torque = self._controller_tick(t, meas)
                s.held_vals[:] = self._held_values(s, motor_torque)
            ctrl[i_hla] = hla.step(dt, out)
            ctrl[i_brake] = brake.step(dt, out)
            ctrl[i_motor] = motor_torque

            if k % n_rec == 0:
                r = s.rows[row]
                record_row(r, t, s.held_cols, s.held_vals, ctrl, cadr, out, _PLANT_COLS, qpos, qadr, fly_qadr,
                           c_joint, c_time, c_force, c_torque)
                step_hla, step_brake = hla.step_signal_values(), brake.step_signal_values()
                r[c_hla:c_hla + len(step_hla)] = step_hla
                r[c_brake:c_brake + len(step_brake)] = step_brake
                row += 1
                if k % n_pose == 0:
                    s.pose_t[prow] = t
                    record_pose(s.pos[prow], s.quat[prow], d.xpos, d.xquat, s.body_ids)
                    prow += 1
                s.bar.update(t, PHASE_NAMES[cmd.phase])
                if row - s.sent >= s.block_rows:
                    self._emit(s, row, prow)
                if end_when_done and (cmd.phase == DONE or seq.halted):
                    s.ended = True                   # this row is the run's last: no integration after it
                    break
            mujoco.mj_step2(m, d)
            k += 1
        s.k, s.row, s.prow, s.motor_torque = k, row, prow, motor_torque

    def _collect(self, s: _Session) -> RunResult:
        """The run's signals, poses, events and summaries so far (the rows recorded up to now)."""
        units, row, prow = self.signal_units, s.row, s.prow
        if not np.all(np.isfinite(s.rows[:row])):
            bad = [n for i, n in enumerate(units) if not np.all(np.isfinite(s.rows[:row, i]))]
            raise UserError(f"the simulation diverged (non-finite {', '.join(bad)}); try a smaller timestep",
                            key="simulation.timestep")
        seq, faults, prot = self.sequencer, self.faults, self.protections
        signals = {name: s.rows[:row, i].copy() for i, name in enumerate(units)}
        poses = {name: (s.pos[:prow, j].copy(), s.quat[:prow, j].copy()) for j, name in enumerate(s.pose_names)}
        return RunResult(signals=signals, units=dict(units), pose_times=s.pose_t[:prow].copy(), poses=poses,
                         events={**seq.events, **faults.events, **(prot.events if prot is not None else {})},
                         sim_time=float(signals["time"][-1]) if row else 0.0, wall_time=time.perf_counter() - s.wall0,
                         steps=s.steps_done, extra=self._extra_summaries())

    def run(self, duration: float | None = None, progress: bool = True, on_block=None,
            block_rows: int = 500) -> RunResult:
        """Simulate; `on_block(signals, pose_times, poses)` receives each new block of `block_rows`
        recorded rows while the run goes on (live streaming), and the rest at the end."""
        sc = self.scenario
        duration = sc.duration if duration is None else duration
        for name in list(self.inputs):                 # the stepping inputs are the stepped run's only
            self.set_input(name, None)
        s = self._prepare(duration, progress, on_block, block_rows)
        self._session = None                           # a run() is not steppable afterwards
        self._advance(s, s.n_steps)
        self._emit(s, s.row, s.prow)
        result = self._collect(s)
        s.bar.close(float(s.rows[s.row - 1, 0]) if s.row else 0.0, PHASE_NAMES[self.sequencer.out.phase])
        return result

    # ---- stepping: the twin driven tick by tick (a notebook, an FMU, a real-time link, an optimiser) ---

    def reset(self, duration: float | None = None) -> None:
        """Start a stepped run of at most `duration` [s] (default the scenario's): the state and every
        block as `run` starts them, the inputs given back to the scenario. Stepping uses `run`'s inner
        loop (the compiled one from tick to tick, where it can run the blocks); its signals are `run`'s
        bit for bit."""
        for name in list(self.inputs):
            self.set_input(name, None)
        self._session = self._prepare(self.scenario.duration if duration is None else duration, False, None, 1 << 62)

    def _stepping(self) -> _Session:
        if self._session is None:
            raise RuntimeError("call reset() before stepping the twin")
        return self._session

    @property
    def time(self) -> float:
        """The simulated time [s] the stepped twin has reached (its next base step's)."""
        return self._stepping().k * self.dt

    def step(self, ticks: int = 1) -> dict[str, float]:
        """Advance `ticks` controller periods (each from its tick to the next) and return `outputs()`.
        Raises past the reset's duration."""
        s = self._stepping()
        if not isinstance(ticks, int) or ticks < 1:
            raise ValueError(f"ticks must be an integer >= 1, got {ticks!r}")
        if s.k > s.n_steps or s.ended:
            raise RuntimeError(f"the stepped run has ended at {self.time:g} s (reset(duration) for a longer one)")
        self._advance(s, s.k + ticks * self.n_ctrl - 1)
        return self.outputs()

    def advance_to(self, t: float) -> dict[str, float]:
        """Advance through the base step at time `t` [s] (no further than the reset's duration) and return
        `outputs()`; `advance_to(duration)` records the last row, as `run` does."""
        s = self._stepping()
        self._advance(s, int(round(t / self.dt)))
        return self.outputs()

    def outputs(self) -> dict[str, float]:
        """The last recorded row by signal name (every tick when record_period is the controller period,
        the default), with `time`; empty before the first base step."""
        s = self._stepping()
        if s.row == 0:
            return {}
        r = s.rows[s.row - 1]
        return {name: float(r[i]) for i, name in enumerate(self.signal_units)}

    def result(self) -> RunResult:
        """What the stepped run has recorded so far, as `run` returns it."""
        return self._collect(self._stepping())

    def set_input(self, name: str, value: float | None) -> None:
        """Replace a scenario command from the next tick on (None gives it back); the inputs, their units
        and meanings: TWIN_INPUTS (force_cmd, brake_cmd, drum_speed_set, valve_cmd)."""
        if name not in TWIN_INPUTS:
            raise ValueError(f"unknown input {name!r}: one of {', '.join(TWIN_INPUTS)}")
        if value is not None and not math.isfinite(value):
            raise ValueError(f"input {name} must be finite, got {value!r}")
        if name == "valve_cmd" and not hasattr(self.hla, "open_loop"):
            raise ValueError(f"valve_cmd needs the electro-hydraulic HLA, this rig's is {type(self.hla).__name__}")
        if value is None:
            if self.inputs.pop(name, None) is not None and name == "valve_cmd":
                self.hla.open_loop, self.hla.injection = False, None      # the loops have the valve again
        else:
            self.inputs[name] = float(value)

    def _apply_inputs(self) -> None:
        """The stepping inputs over this tick's scenario commands (called after the sequencer)."""
        cmd, inp = self.sequencer.out, self.inputs
        if "force_cmd" in inp:
            cmd.force_cmd = inp["force_cmd"]
        if "brake_cmd" in inp:
            cmd.brake_cmd = max(inp["brake_cmd"], 0.0)
        if "drum_speed_set" in inp:
            cmd.drum_target, cmd.drum_engaged = inp["drum_speed_set"] / self.drum_radius, True
        if "valve_cmd" in inp:                          # open loop: the valve gets u_hold + injection
            self.hla.open_loop = True
            self.hla.injection = lambda t, v=inp["valve_cmd"], h=self.hla: v - h.u_hold


#: the inputs a stepped twin takes over the scenario's commands (Twin.set_input): name -> (SI unit, meaning);
#: what an FMU or a real-time link declares as its inputs
TWIN_INPUTS = {
    "force_cmd": ("N", "force command to the HLA's force loop (replaces the schedule or the aircraft model)"),
    "brake_cmd": ("N*m", "brake torque demand, before the anti-skid (negative: 0)"),
    "drum_speed_set": ("m/s", "drum tip speed set, the drive engaged"),
    "valve_cmd": ("-", "servovalve command -1..1, the electro-hydraulic HLA in open loop (force and position "
                       "loops bypassed, Fig. 5's compensations still added where the rig has them)"),
}


class _Session:
    """The state of one run between base steps (Twin._prepare): buffers, counters, the kernels' arrays."""

    def __init__(self):
        self.k = self.row = self.prow = 0              # next base step, rows and pose rows recorded
        self.sent = self.sent_pose = 0                 # rows handed to on_block
        self.motor_torque = 0.0
        self.ended = False                             # the scenario reached `done` (end_when_done)
        self.steps_done = 0                            # base steps taken (RunResult.steps)
        self.table = None                              # the compiled loop's array table, made at its first use
