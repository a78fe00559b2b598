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
from numba import cfunc, njit

from actuators.ema import BRK_N_OUT, BRK_O_FN, BRK_O_FORCE, BRK_O_IQ, BRK_O_SPEED, BrakeParams, EBrake, brake_step
from actuators.ema.bldc_motor import MOT_OPEN_PHASE
from actuators.ema.brake_stack import brake_torque_hold
from actuators.ema.ema import EMA_OFF_MOT, EMA_S_IA, EMA_S_TH_M, EMA_S_TICK, EMA_S_V_RS

from elisa_twin.sim import kernels as K
from elisa_twin.sim import plant as P
from elisa_twin.sim import signals as SIG
from elisa_twin.model.params import Rig

N_EMA = 4
N_HELD = EMA_S_V_RS + 1 - EMA_S_TH_M      # a jammed EMA's frozen states: the drive train's angles and speeds
#: the block's scalars `s`: held clamp command [N], idle (1: never commanded since reset), jammed (1: an
#: EMA is), last eq. 14 torque [N m], RK4 substeps, wheel inertia / dt [kg m^2/s], bearing damping [N m s/rad]
S_CLAMP_CMD, S_IDLE, S_JAMMED, S_TORQUE, S_NSUB, S_I_OVER_DT, S_C_W, S_N = range(8)
#: the law's table: the arrays in this order (ElectromechanicalBrake.ARRAYS)
T_EMA, T_STACK, T_F_CMDS, T_P_EMA, T_P_STACK, T_OUT, T_JAM, T_FROZEN, T_S = range(9)


@njit(cache=True)
def _hold_jammed(ema_states, jam, frozen):
    for e in range(jam.shape[0]):
        if jam[e] != 0:
            for j in range(N_HELD):
                ema_states[e, EMA_S_TH_M + j] = frozen[e, j]


@njit(cache=True)
def ebrake_law(table, dt, plant_out):
    """One base step of the E-brake: skipped exactly while never commanded (only the EMA controllers'
    substep counters move), else the jammed EMAs held, the four EMAs and the disks integrated
    (`brake_step`), the jammed held again (their trial motion undone, speed 0), eq. 14's torque."""
    ema_states = K.f2(table, T_EMA)
    s = K.f1(table, T_S)
    if s[S_IDLE] != 0.0:
        if s[S_CLAMP_CMD] == 0.0:
            n_sub = s[S_NSUB]
            for e in range(ema_states.shape[0]):
                ema_states[e, EMA_S_TICK] += n_sub
            return 0.0
        s[S_IDLE] = 0.0
    jam = K.i1(table, T_JAM)
    frozen = K.f2(table, T_FROZEN)
    out = K.f1(table, T_OUT)
    p_stack = K.f1(table, T_P_STACK)
    jammed = s[S_JAMMED] != 0.0
    if jammed:
        _hold_jammed(ema_states, jam, frozen)
    brake_step(ema_states, K.f1(table, T_STACK), K.f1(table, T_F_CMDS), K.f2(table, T_P_EMA), p_stack, dt,
               int(s[S_NSUB]), out)
    if jammed:
        _hold_jammed(ema_states, jam, frozen)
        for e in range(jam.shape[0]):
            if jam[e] != 0:
                out[BRK_O_SPEED + e] = 0.0
    wheel_speed = plant_out[P.O_WHEEL_SPEED]
    s[S_TORQUE] = brake_torque_hold(out[BRK_O_FN], wheel_speed, P.wheel_other_torque(plant_out, s[S_C_W]),
                                    s[S_I_OVER_DT], p_stack)
    return s[S_TORQUE]


@cfunc(K.ENTRY_SIGNATURE, cache=True)
def ebrake_kernel(table_addr, n_rows, dt, out_addr, n_out):
    return ebrake_law(K.table_at(table_addr, n_rows), dt, K.vector_at(out_addr, n_out))


def brake_params(rig: Rig) -> BrakeParams:
    b = rig.brake
    base = BrakeParams.baseline(switching=b.inverter == "switching", gap=b.pad_gap)
    stack = replace(base.stack, f_eb=b.sliding_friction, f_eb_star=b.adhering_friction, r_eff=b.friction_radius,
                    n_faces=float(b.friction_faces))
    return replace(base, stack=stack)


class ElectromechanicalBrake(K.KernelBlock):
    #: extra signals this component records (signals.py): name -> unit: the step-rate ones (RECORD), then the tick-rate ones (tick_signal_values)
    SIGNALS = SIG.of(SIG.BRAKE)
    ARRAYS = ("ema_states", "stack_state", "f_cmds", "p_ema", "p_stack", "out", "jam_mask", "jam_frozen", "s")
    RECORD = ("out", (*range(BRK_O_IQ, BRK_O_IQ + 4), *range(BRK_O_FORCE, BRK_O_FORCE + 4),
                      *range(BRK_O_SPEED, BRK_O_SPEED + 4), BRK_O_FN))
    law = staticmethod(ebrake_law)
    KERNEL = ebrake_kernel

    def __init__(self, rig: Rig):
        self.brake = EBrake(brake_params(rig))
        self.n_sub = rig.brake.substeps
        self.brake.check_rates(rig.simulation.timestep, self.n_sub)
        self.torque_per_clamp = rig.brake.torque_per_clamp_force
        self.max_clamp = rig.brake.max_clamp_force
        self.period = rig.simulation.controller_period
        self.inertia_over_dt = rig.wheel.inertia / rig.simulation.timestep
        self.p_ema, self.p_stack = self.brake.p_ema, self.brake.p_stack
        self.ema_states, self.stack_state = self.brake.initial_state()
        self.f_cmds = np.zeros(N_EMA)
        self.out = np.zeros(BRK_N_OUT)
        self.jam_mask = np.zeros(N_EMA, dtype=np.int64)      # 1: EMA e's drive train is seized (faults.py)
        self.jam_frozen = np.zeros((N_EMA, N_HELD))          # its frozen angles and speeds
        self.s = np.zeros(S_N)
        self.s[S_NSUB] = self.n_sub
        self.s[S_I_OVER_DT] = self.inertia_over_dt
        self.s[S_C_W] = rig.wheel.bearing_damping
        self.bind()
        self.reset()

    @property
    def clamp_cmd(self) -> float:
        return float(self.s[S_CLAMP_CMD])

    @property
    def idle(self) -> bool:
        """Never commanded since reset: the rest state is an exact fixed point (the law skips it)."""
        return bool(self.s[S_IDLE] != 0.0)

    @property
    def torque(self) -> float:
        return float(self.s[S_TORQUE])

    @property
    def jammed(self) -> dict[int, np.ndarray]:
        """EMA index -> its frozen drive-train states (faults.py ema_jammed)."""
        return {int(e): self.jam_frozen[e] for e in np.flatnonzero(self.jam_mask)}

    def reset(self) -> None:
        self.p_ema[:, EMA_OFF_MOT + MOT_OPEN_PHASE] = -1.0      # healthy windings (faults.py: ema_phase_open)
        ema_states, stack_state = self.brake.initial_state()
        self.ema_states[:], self.stack_state[:] = ema_states, stack_state
        self.brake.force_commands(0.0, out=self.f_cmds)
        self.limited_ticks, self.first_limited, self.peak_demand = 0, None, 0.0
        self.out[:] = 0.0
        self.jam_mask[:] = 0
        self.jam_frozen[:] = 0.0
        self.s[[S_CLAMP_CMD, S_TORQUE, S_JAMMED]] = 0.0
        self.s[S_IDLE] = 1.0

    def jam(self, i: int) -> None:
        """EMA i's drive train seizes now (faults.py ema_jammed): motor, gear and screw angles and the ram
        position held, their speeds 0 (states EMA_S_TH_M..EMA_S_V_RS, angle/speed pairs)."""
        if not self.jam_mask[i]:
            frozen = self.ema_states[i, EMA_S_TH_M:EMA_S_V_RS + 1].copy()
            frozen[1::2] = 0.0
            self.jam_frozen[i] = frozen
            self.jam_mask[i] = 1
            self.s[S_JAMMED] = 1.0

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

    def control(self, t: float, brake_cmd: float, meas) -> None:
        demand = max(brake_cmd, 0.0) / self.torque_per_clamp
        if demand > self.max_clamp:
            self.limited_ticks += 1
            self.first_limited = t if self.first_limited is None else self.first_limited
            self.peak_demand = max(self.peak_demand, demand)
        self.s[S_CLAMP_CMD] = min(demand, self.max_clamp)
        self.brake.force_commands(self.s[S_CLAMP_CMD], out=self.f_cmds)   # in place: once per period

    def limit_summary(self) -> dict | None:
        """Where the torque demand asked for more clamp force than the EMAs' rating (None if never): the
        time limited, the first instant, the largest demanded clamp force and the limit [s, s, N, N]."""
        if not self.limited_ticks:
            return None
        return {"total_s": self.limited_ticks * self.period, "first_s": self.first_limited,
                "max_demand_n": self.peak_demand, "limit_n": self.max_clamp}

    def tick_signal_values(self) -> tuple[float, ...]:
        return (self.clamp_cmd,)

