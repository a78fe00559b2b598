"""The test procedure of §3.2 as a discrete state machine at the RT controller's period.

    spin_up -> descent -> touchdown -> loading -> braking -> standstill -> ascent -> done

- spin_up: the drum motor runs its speed loop up to the target tip speed; the platform hovers on
  the position loop (set = start position). Skipped when the scenario has no [spin_up].
- descent: the motor is disconnected (§2.4: "disconnected as a non-zero position command is
  issued"); the ramp generator lowers the position set at the descent velocity (Fig. 4).
- touchdown: tire force above the threshold; the position set is then moved quickly far below
  the drum so the position loop no longer limits the force loop (§2.2, §3.2).
- loading: the force loop applies the commanded load: the schedule (anchored to touchdown/loaded),
  or, with an [aircraft_model], the real-time aircraft model started at touchdown (§2.3, §3.2:
  "once the descent command is provided, the real-time aircraft model ... provide[s] the force set").
- braking: the brake command schedule (anchored to `braking`) is applied.
- standstill: the drum tip speed is below the threshold; the brake holds for `hold`.
- ascent: brake released, force command faded to zero, then the position set is brought back up
  to the platform and ramped to the start height ("an opposite process", §2.2).
- done: the run ends there when `end_when_done`.

Off that path, the emergency phase (code 8, `EMERGENCY`), entered from any phase when a protection trips
(`trip`, called by the loop; protections.py): force command 0 (the HLA has left force control), brake
command 0, drum drive off (the drum coasts); the position set starts where the LVDT reads the platform
and rises at the protections' `lift_velocity` to the start height (`initial.gap`; a platform already
above it is held where it is). It stays there: once held for `settle_time`, `halted` is set and an
`end_when_done` run ends.

`step(t, meas)` returns the held commands for the next controller period. Phase codes are the
integers of `PHASES` (recorded as the `phase` signal).
"""

from __future__ import annotations

from dataclasses import dataclass

from elisa_twin.command.schedule import Schedule
from elisa_twin.model.scenario import Scenario

PHASES = ("spin_up", "descent", "touchdown", "loading", "braking", "standstill", "ascent", "done")
SPIN_UP, DESCENT, TOUCHDOWN, LOADING, BRAKING, STANDSTILL, ASCENT, DONE = range(len(PHASES))
#: every phase code's name: the test procedure, then the emergency phase off it
PHASE_NAMES = PHASES + ("emergency",)
EMERGENCY = len(PHASES)


@dataclass(slots=True)
class SequencerOutput:
    phase: int = SPIN_UP
    force_cmd: float = 0.0        # N, positive compresses the leg
    brake_cmd: float = 0.0        # N m, brake torque demand (>= 0)
    z_ref: float = 0.0            # m, position set of the platform (reference-pose coordinates)
    z_ref_rate: float = 0.0       # m/s
    drum_target: float = 0.0      # rad/s, drum speed set of the spin-up motor
    drum_engaged: bool = False
    force_set_switched: bool = False  # this period the set's source changed (descent set -> aircraft model)


class Sequencer:
    def __init__(self, scenario: Scenario, drum_radius: float, generator=None, weight_offset: float = 0.0,
                 protections=None):
        self.sc = scenario
        self.protections = protections     # the rig's ProtectionsConfig (lift velocity, settle time) or None
        self.drum_radius = drum_radius
        self.generator = generator          # ForceCommandGenerator or None
        self.weight_offset = weight_offset  # N subtracted from the aircraft model's F_MLG
        self.period = 0.0                   # set by the loop: the controller period
        self.force_schedule = Schedule(scenario.force_command, "N", "force_command")
        self.brake_schedule = Schedule(scenario.brake_command, "N*m", "brake_command")
        self.reset()

    def reset(self) -> None:
        self.events: dict[str, float] = {"start": 0.0}
        self.out = SequencerOutput(z_ref=self.sc.initial.gap)
        self._settled_since: float | None = None
        self._lift_from_platform = False
        # the spin-up motor's drum speed set [rad/s], held every period
        self._drum_target = self.sc.spin_up.target_tip_speed / self.drum_radius if self.sc.spin_up is not None else 0.0
        self.halted = False                 # the emergency lift is done: an end_when_done run ends
        self.out.phase = SPIN_UP if self.sc.spin_up is not None else DESCENT
        if self.out.phase == DESCENT:
            self.events["descent"] = 0.0
        if self.sc.initial.loaded_force is not None:      # starts on the drum, loaded, position set released
            self.out.phase = LOADING
            self.events.update(descent=0.0, touchdown=0.0, loaded=0.0)
            self.out.z_ref = -self.sc.descent.release_depth

    # ------------------------------------------------------------------------------------------
    def _enter(self, phase: int, t: float, event: str | None = None) -> None:
        self.out.phase = phase
        if event is not None:
            self.events[event] = t

    def trip(self, t: float, platform_z: float) -> None:
        """A protection tripped at t (protections.py): enter the emergency phase, the position set at
        `platform_z` (the LVDT's platform position), every command to its safe value now."""
        out = self.out
        if out.phase == EMERGENCY:
            return
        self._enter(EMERGENCY, t, "emergency")
        out.force_cmd = out.brake_cmd = 0.0
        out.drum_engaged = False
        out.z_ref, out.z_ref_rate = platform_z, 0.0
        self._lift_to = max(self.sc.initial.gap, platform_z)
        self._settled_since = t

    def _emergency(self, t: float) -> SequencerOutput:
        out, v = self.out, self.protections.lift_velocity
        if out.z_ref < self._lift_to:
            out.z_ref = min(out.z_ref + v * self.period, self._lift_to)
            out.z_ref_rate = v if out.z_ref < self._lift_to else 0.0
            self._settled_since = t
        else:
            out.z_ref_rate = 0.0
            if t - self._settled_since >= self.protections.settle_time:
                self.halted = True
        return out

    def step(self, t: float, meas) -> SequencerOutput:
        sc, out = self.sc, self.out
        phase = out.phase
        out.force_set_switched = False
        if phase == EMERGENCY:
            return self._emergency(t)

        if phase == SPIN_UP:
            target = sc.spin_up.target_tip_speed
            if abs(meas.drum_tip_speed - target) < sc.spin_up.tolerance:
                if self._settled_since is None:
                    self._settled_since = t
                if t - self._settled_since >= sc.spin_up.settle_time:
                    self._enter(DESCENT, t, "descent")
            else:
                self._settled_since = None
        if out.phase == DESCENT:
            out.z_ref = sc.initial.gap - sc.descent.velocity * (t - self.events["descent"])
            out.z_ref_rate = -sc.descent.velocity
            if meas.tire_force > sc.descent.touchdown_force:
                self._enter(TOUCHDOWN, t, "touchdown")
                if self.generator is not None:
                    out.force_set_switched = True
                    am = sc.aircraft_model
                    self.generator.reset(am.sink_speed, pitch=am.pitch, speed=meas.drum_tip_speed, t0=t)
        if out.phase == TOUCHDOWN:
            out.z_ref_rate = -sc.descent.release_rate
            out.z_ref = max(out.z_ref + out.z_ref_rate * self.period, -sc.descent.release_depth)
            if out.z_ref <= -sc.descent.release_depth:
                out.z_ref_rate = 0.0
                self._enter(LOADING, t, "loaded")
        if out.phase == LOADING:
            if sc.braking is not None and t - self.events["touchdown"] >= sc.braking.start_after_touchdown:
                self._enter(BRAKING, t, "braking")
            elif sc.ascent is not None and sc.ascent.start_at is not None and t >= sc.ascent.start_at:
                self._enter(ASCENT, t, "ascent")
        if out.phase == BRAKING and meas.drum_tip_speed < sc.standstill.tip_speed:
            self._enter(STANDSTILL, t, "standstill")
        if out.phase == STANDSTILL and sc.ascent is not None and t - self.events["standstill"] >= sc.standstill.hold:
            self._enter(ASCENT, t, "ascent")
        if out.phase == ASCENT:
            self._ascend(t, meas)

        # commands held for the next period
        if self.generator is not None and "touchdown" in self.events:
            force = self.generator.step(t, meas.drum_tip_speed) - self.weight_offset
        else:
            force = self.force_schedule.value(t, self.events)
        if out.phase >= ASCENT:
            fade = 1.0 - min((t - self.events["ascent"]) / sc.ascent.unload_time, 1.0)
            force *= fade
        out.force_cmd = force
        out.brake_cmd = max(self.brake_schedule.value(t, self.events), 0.0) if out.phase in (BRAKING, STANDSTILL) else 0.0
        out.drum_engaged = out.phase == SPIN_UP
        out.drum_target = self._drum_target
        return out

    def _ascend(self, t: float, meas) -> None:
        sc, out = self.sc, self.out
        asc = sc.ascent
        if t - self.events["ascent"] < asc.unload_time:
            out.z_ref_rate = 0.0
            return
        if not self._lift_from_platform:
            out.z_ref_rate = asc.release_rate
            out.z_ref += asc.release_rate * self.period
            if out.z_ref >= meas.platform_z:
                self._lift_from_platform = True
            return
        if out.z_ref < sc.initial.gap:
            out.z_ref_rate = asc.velocity
            out.z_ref = min(out.z_ref + asc.velocity * self.period, sc.initial.gap)
            self._settled_since = t
        else:
            out.z_ref_rate = 0.0
            if t - self._settled_since >= asc.settle_time:
                self._enter(DONE, t)
