"""The E-brake: four EMAs in parallel on one disk brake (§2.5, Fig. 9, eq. 11-14), behind the brake
interface of the loop.

Brake control unit, every controller period: the torque demand (already modulated by the anti-skid)
becomes a clamp-force command F_cmd = min(T_cmd / (f_eb r_eff N_faces), F_max), shared equally by the
four EMAs, F_max the four EMAs' rating (`brake.max_clamp_force`; the time the demand exceeds it is
reported, `limit_summary`); each EMA closes its own force loop on its load cell around its current loop
(actuators/ema/ema.py).

Every base step (skipped, exactly, while the brake has never been commanded): the four EMAs and the translating disks advance in compiled RK4 substeps
(`actuators.ema.brake_step`); the clamp force F_n gives the braking torque of eq. 14 with sliding
and adhering friction (`brake_torque_hold`: the stopped wheel is held exactly while the rest of the
wheel's torque T_other — tire traction, rolling resistance, bearing drag — stays below the adhering
capacity). The returned torque acts on the wheel hinge (< 0 brakes a wheel rolling forward).

How the paper's eq. 14 and 13 are read is in actuators/ema/brake_stack.py and gearbox.py; the
parameters not exposed in the rig file are the actuators/ema baselines (their sources are there).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from actuators.ema import BRK_N_OUT, BRK_O_FN, BRK_O_FORCE, BRK_O_IQ, BRK_O_SPEED, BrakeParams, EBrake
from actuators.ema.bldc_motor import MOT_OPEN_PHASE
from actuators.ema.brake_stack import brake_torque_hold
from actuators.ema.ema import EMA_OFF_MOT, EMA_S_IA, EMA_S_TH_M, EMA_S_TICK, EMA_S_V_RS

from .. import signals as SIG
from ..params import Rig

N_EMA = 4


def brake_params(rig: Rig) -> BrakeParams:
    b = rig.brake
    base = BrakeParams.baseline(switching=b.inverter == "switching", gap=b.pad_gap)
    stack = replace(base.stack, f_eb=b.sliding_friction, f_eb_star=b.adhering_friction, r_eff=b.friction_radius,
                    n_faces=float(b.friction_faces))
    return replace(base, stack=stack)


class ElectromechanicalBrake:
    #: extra signals this component records (signals.py): name -> unit, in signal_values() order
    SIGNALS = SIG.of(SIG.BRAKE)

    def __init__(self, rig: Rig):
        self.brake = EBrake(brake_params(rig))
        self.n_sub = rig.brake.substeps
        self.brake.check_rates(rig.simulation.timestep, self.n_sub)
        self.torque_per_clamp = rig.brake.torque_per_clamp_force
        self.max_clamp = rig.brake.max_clamp_force
        self.period = rig.simulation.controller_period
        self.inertia_over_dt = rig.wheel.inertia / rig.simulation.timestep
        self.p_stack = self.brake.p_stack
        self.out = np.zeros(BRK_N_OUT)
        self.reset()

    def reset(self) -> None:
        self.brake.p_ema[:, EMA_OFF_MOT + MOT_OPEN_PHASE] = -1.0      # healthy windings (faults.py: ema_phase_open)
        self.ema_states, self.stack_state = self.brake.initial_state()
        self.f_cmds = self.brake.force_commands(0.0)
        self.clamp_cmd = 0.0
        self.limited_ticks, self.first_limited, self.peak_demand = 0, None, 0.0
        self.torque = 0.0
        self.out[:] = 0.0
        self.idle = True     # never commanded since reset: the rest state is an exact fixed point
        self.jammed: dict[int, np.ndarray] = {}   # EMA index -> its frozen drive-train states (faults.py)

    def jam(self, i: int) -> None:
        """EMA i's drive train seizes now (faults.py ema_jammed): motor, gear and screw angles and the ram
        position held, their speeds 0 (states EMA_S_TH_M..EMA_S_V_RS, angle/speed pairs)."""
        if i not in self.jammed:
            frozen = self.ema_states[i, EMA_S_TH_M:EMA_S_V_RS + 1].copy()
            frozen[1::2] = 0.0
            self.jammed[i] = frozen

    def open_phase(self, i: int, phase: int) -> None:
        """Phase `phase` (0, 1, 2 = a, b, c) of EMA i's motor opens now (faults.py ema_phase_open; the
        two-phase circuit is in actuators/ema/bldc_motor.py). Its current is interrupted at once (the
        opening arc's energy, L_eq i^2 / 2 ~ 0.1 J at 8 A, is not modelled); the two remaining currents
        keep their difference, i_k' = -i_l' = (i_k - i_l) / 2, the sum-zero pair closest to their values."""
        p = self.brake.p_ema[i]
        if p[EMA_OFF_MOT + MOT_OPEN_PHASE] >= 0.0:
            return
        p[EMA_OFF_MOT + MOT_OPEN_PHASE] = float(phase)
        cur = self.ema_states[i, EMA_S_IA:EMA_S_IA + 3]
        k, l_ = [c for c in range(3) if c != phase]
        half = 0.5 * (cur[k] - cur[l_])
        cur[phase], cur[k], cur[l_] = 0.0, half, -half

    def _hold_jammed(self) -> None:
        for i, frozen in self.jammed.items():
            self.ema_states[i, EMA_S_TH_M:EMA_S_V_RS + 1] = frozen

    def control(self, t: float, brake_cmd: float, meas) -> None:
        demand = max(brake_cmd, 0.0) / self.torque_per_clamp
        if demand > self.max_clamp:
            self.limited_ticks += 1
            self.first_limited = t if self.first_limited is None else self.first_limited
            self.peak_demand = max(self.peak_demand, demand)
        self.clamp_cmd = min(demand, self.max_clamp)
        self.f_cmds = self.brake.force_commands(self.clamp_cmd, out=self.f_cmds)   # in place: once per period

    def step(self, dt: float, meas) -> float:
        if self.idle:
            if self.clamp_cmd == 0.0:
                # EMAs at rest with no command stay exactly at rest; only the controllers' substep
                # counter moves, so skipping the integration is exact (and saves ~0.1 ms per step)
                self.ema_states[:, EMA_S_TICK] += self.n_sub
                return 0.0
            self.idle = False
        if self.jammed:
            self._hold_jammed()
        out = self.brake.step(self.ema_states, self.stack_state, self.f_cmds, dt, self.n_sub, self.out)
        if self.jammed:
            self._hold_jammed()
            for i in self.jammed:
                out[BRK_O_SPEED + i] = 0.0          # the seized motor: the step's trial motion is undone
        self.torque = brake_torque_hold(out[BRK_O_FN], meas.wheel_speed, meas.wheel_other_torque,
                                        self.inertia_over_dt, self.p_stack)
        return self.torque

    def limit_summary(self) -> dict | None:
        """Where the torque demand asked for more clamp force than the EMAs' rating (None if never): the
        time limited, the first instant, the largest demanded clamp force and the limit [s, s, N, N]."""
        if not self.limited_ticks:
            return None
        return {"total_s": self.limited_ticks * self.period, "first_s": self.first_limited,
                "max_demand_n": self.peak_demand, "limit_n": self.max_clamp}

    def signal_values(self) -> tuple[float, ...]:
        o = self.out
        return (*o[BRK_O_IQ:BRK_O_IQ + 4], *o[BRK_O_FORCE:BRK_O_FORCE + 4], *o[BRK_O_SPEED:BRK_O_SPEED + 4],
                o[BRK_O_FN], self.clamp_cmd)
