"""The electro-hydraulic load actuator with the rig's hybrid position/force control (§2.1-2.2, §2.4).

RT computer, every controller period T:

    F_z  = A/D(load cell),  x = A/D(LVDT),  p1, p2 = A/D(pressure transducers)
    u_p  = PositionLoop(x_set = -z_ref, x)                     Fig. 4, first order + saturation
    u_c  = ActuatorCompensation(x, p1, p2)                     Fig. 5: velocity / acceleration
                                                               compensation, dp feedback (0 when off)
    u_f  = ForceLoop(F_cmd, F_z, bounds [-1 - u_c, u_p - u_c]) eq. (1); u_f + u_c within [-1, u_p]
    u_v  = TransportDelay(u_f + u_c)                            computation delay (§2.4)

After a protection trip (protections.py) the force loop is left: u_f + u_c = u_p, the position loop
alone (restarted at 0) drives the valve and the sequencer's emergency phase raises its set.

Actuator, every base step: the servovalve, chamber pressures, by-pass and seal friction of eq. (5)
integrated in compiled substeps (`actuators.hydraulics.hla_substeps`) with the rod-to-cylinder
extension and its rate from MuJoCo; the net force acts on the `hla_stroke` tendon (> 0 extends the
rod, pushing the platform down). The cylinder body's own dynamics (eq. 6) and the attachments are
MuJoCo bodies and joints, so x is the relative extension the kernel needs.

`injection` (analyses only) adds a test signal d to the valve command after the delay. It enters where
eq. (1)'s delayed output enters the plant (the compensations are part of the plant eq. (1) sees), so
the force loop's open-loop response is L = -z^-n u_f / (z^-n u_f + d) (Fig. 10); `open_loop` replaces
u_f by the hold command (the compensations stay on) for the plant measurement F_z / d.
"""

from __future__ import annotations

import math

import numpy as np
from numba import cfunc, njit

from actuators.hydraulics import (
    OUT_FORCE,
    OUT_P1,
    OUT_P2,
    OUT_QBP,
    OUT_SPOOL,
    S_P1,
    S_P2,
    S_SPOOL,
    N_STATE,
    hla_substeps,
    initial_state,
    new_output,
    rest_state_for_force,
)
from actuators.hydraulics.actuator import H_PR, H_PS, OFF_BP, HlaParams
from actuators.hydraulics.orifice import AREA as BP_AREA
from actuators.hydraulics.cylinder import Cylinder
from actuators.hydraulics.fluid import Fluid
from actuators.hydraulics.orifice import Orifice
from actuators.hydraulics.seal_friction import SealFriction
from actuators.hydraulics.servovalve import Servovalve

from elisa_twin.sim import kernels as K
from elisa_twin.sim import plant as P
from elisa_twin.sim import signals as SIG
from ..control.clip import clip
from ..control.compensation import ActuatorCompensation, CompensationParams
from ..control.force_loop import ForceLoop, ForceLoopGains
from ..control.position_loop import PositionLoop, PositionLoopGains
from ..control.sensors import Sensor, SensorParams, advance_sensor
from ..control.transport_delay import TransportDelay
from elisa_twin.model.params import Rig


def hla_params(rig: Rig) -> HlaParams:
    """The rig's [hydraulics] and [hla] sections as the kernel's parameter record."""
    h = rig.hydraulics
    fluid = Fluid(**h.fluid.model_dump())
    valve = Servovalve(**h.servovalve.model_dump())
    cyl = Cylinder.from_bore(bore=rig.hla.bore_diameter, rod=h.cylinder.rod_diameter, stroke=rig.hla.stroke,
                             dead_volume_1=h.cylinder.dead_volume_1, dead_volume_2=h.cylinder.dead_volume_2,
                             leakage_coefficient=h.cylinder.leakage_coefficient, through_rod=h.cylinder.through_rod)
    d = h.bypass.diameter
    d_h = h.bypass.hydraulic_diameter if h.bypass.hydraulic_diameter > 0 else max(d, 1e-6)
    bypass = Orifice(area=math.pi / 4 * d ** 2, hydraulic_diameter=d_h,
                     discharge_coefficient=h.bypass.discharge_coefficient,
                     critical_flow_number=h.bypass.critical_flow_number)
    friction = SealFriction(**h.seal_friction.model_dump())
    return HlaParams(fluid=fluid, servovalve=valve, cylinder=cyl, bypass=bypass, friction=friction,
                     supply_pressure=h.supply_pressure, return_pressure=h.return_pressure,
                     oil_temperature=h.oil_temperature)


def force_loop_gains(rig: Rig) -> ForceLoopGains:
    return ForceLoopGains(**rig.force_loop.model_dump())


def compensation_params(rig: Rig, params) -> CompensationParams:
    """The rig's [compensation] with what the RT computer knows of the actuator (areas, valve rating)."""
    sv, cyl = params.servovalve, params.cylinder
    return CompensationParams(**rig.compensation.model_dump(), piston_area=cyl.piston_area,
                              annulus_area=cyl.annulus_area, cylinder=cyl.as_array(), rated_flow=sv.rated_flow,
                              land_pressure_drop=sv.rated_pressure_drop / 2.0,
                              supply_pressure=params.supply_pressure, return_pressure=params.return_pressure,
                              position_lsb=2.0 * rig.sensors.lvdt.full_scale / 2 ** rig.sensors.lvdt.bits)


#: the block's scalars `s`: held valve command [-], hydraulic substeps, the force of the last step [N]
S_U_VALVE, S_NSUB, S_FORCE, S_N = range(4)
#: the law's table: the arrays in this order (ElectroHydraulicHla.ARRAYS); the sensors' rows
T_STATE, T_P, T_OUT, T_SENS, T_SENS_C, T_S = range(6)
SENS_LOAD_CELL, SENS_LVDT, SENS_P1, SENS_P2 = range(4)


@njit(cache=True)
def ehla_law(table, dt, plant_out):
    """One base step: the load cell, LVDT, p1 and p2 sensors advance (the chamber pressures of the step's
    start), then the hydraulics' substeps with the held valve command; returns the cylinder force."""
    state = K.f1(table, T_STATE)
    out = K.f1(table, T_OUT)
    sens = K.f2(table, T_SENS)
    sens_c = K.f2(table, T_SENS_C)
    s = K.f1(table, T_S)
    stroke = plant_out[P.O_HLA_STROKE]
    advance_sensor(sens[SENS_LOAD_CELL], sens_c[SENS_LOAD_CELL], plant_out[P.O_LOAD_CELL])
    advance_sensor(sens[SENS_LVDT], sens_c[SENS_LVDT], stroke)
    advance_sensor(sens[SENS_P1], sens_c[SENS_P1], state[S_P1])
    advance_sensor(sens[SENS_P2], sens_c[SENS_P2], state[S_P2])
    hla_substeps(state, s[S_U_VALVE], stroke, plant_out[P.O_HLA_STROKE_RATE], K.f1(table, T_P), dt,
                 int(s[S_NSUB]), out)
    s[S_FORCE] = out[OUT_FORCE]
    return s[S_FORCE]


@cfunc(K.ENTRY_SIGNATURE, cache=True)
def ehla_kernel(table_addr, n_rows, dt, out_addr, n_out):
    return ehla_law(K.table_at(table_addr, n_rows), dt, K.vector_at(out_addr, n_out))


class ElectroHydraulicHla(K.KernelBlock):
    #: extra signals this component records (signals.py): name -> unit: the step-rate ones (RECORD), then the tick-rate ones (tick_signal_values)
    SIGNALS = SIG.of(SIG.HLA)
    ARRAYS = ("state", "p", "out", "sens", "sens_c", "s")
    RECORD = ("out", (OUT_P1, OUT_P2, OUT_QBP, OUT_SPOOL))
    law = staticmethod(ehla_law)
    KERNEL = ehla_kernel

    def __init__(self, rig: Rig, moving_weight: float):
        self.params = hla_params(rig)
        self.p = self.params.as_array()
        self.n_sub = rig.hydraulics.substeps
        T = rig.simulation.controller_period
        dt = rig.simulation.timestep
        self.force_loop = ForceLoop(force_loop_gains(rig), T)
        self.position_loop = PositionLoop(PositionLoopGains(rig.position_loop.gain, rig.position_loop.time_constant), T)
        self.delay = TransportDelay(int(round(rig.rt_computer.transport_delay / T)))
        s = rig.sensors
        self.sens, self.sens_c = np.zeros((4, 2)), np.zeros((4, 6))     # the sensors' states and coefficients
        sensor = lambda p, i: Sensor(SensorParams(p.bandwidth, p.damping, p.full_scale, p.bits), dt,  # noqa: E731
                                     self.sens[i], self.sens_c[i])
        self.load_cell = sensor(s.load_cell, SENS_LOAD_CELL)
        self.lvdt = sensor(s.lvdt, SENS_LVDT)
        self.p1_sensor, self.p2_sensor = sensor(s.pressure, SENS_P1), sensor(s.pressure, SENS_P2)
        self.comp = ActuatorCompensation(compensation_params(rig, self.params), T)
        self.weight = moving_weight
        self.rod_weight = rig.hla.rod_mass * rig.simulation.gravity   # N, carried by the load cell at rest
        self.out = new_output()
        self.state = np.zeros(N_STATE)
        self.s = np.zeros(S_N)
        self.s[S_NSUB] = self.n_sub
        self.bind()
        self.injection = None            # callable t -> valve-command offset (analyses)
        self.faults = None               # the run's FaultSet (faults.py), set by the loop
        self.p0 = self.p.copy()          # the healthy parameters: a fault changes self.p during a run
        self.open_loop = False           # analyses: the valve gets u_hold + injection, the loops are bypassed
        self.reset()

    def reset(self, meas=None, hold_force: float | None = None) -> None:
        """At rest holding `hold_force` (None: hovering with the wheel in the air, holding the moving
        assembly's weight -W, the position loop in charge): chambers at the pressures that
        carry it, valve at the command that keeps them, sensors reading the initial state. The load cell
        sits between rod and platform, so at rest it reads the HLA force plus the rod's weight."""
        x0 = meas.hla_stroke if meas is not None else 0.0
        f0 = -self.weight if hold_force is None else hold_force
        p1, p2, u_hold = rest_state_for_force(self.params, f0)
        self.state[:] = initial_state(self.params, p1, p2, spool=u_hold * self.params.servovalve.spool_stroke)
        self.u_valve = u_hold
        self.u_force = u_hold
        self.u_hold = u_hold
        self.s[S_FORCE] = f0
        f_lc = f0 + self.rod_weight
        self.force_loop.start_at(u_hold, f_cmd=f_lc, f_meas=f_lc)
        # In the air (hover) the position loop holds the platform from the first tick: it starts at the
        # hold command (bumpless); loaded, the force loop has the valve and the bound is open (+1).
        self.position_loop.reset(u0=u_hold if hold_force is None else 1.0)
        self.delay.reset(u_hold)
        self.load_cell.reset(f_lc)
        self.lvdt.reset(x0)
        self.p1_sensor.reset(p1)
        self.p2_sensor.reset(p2)
        self.comp.reset(self.lvdt.sample(), p1 * self.comp.p.piston_area - p2 * self.comp.p.annulus_area)
        self.p[:] = self.p0
        self._u_late = u_hold
        self._t = 0.0
        self._f_z = 0.0                  # the RT computer's readings of the last period (none yet)
        self._x = x0
        self.position_only = False       # the emergency sequence: force control left (`leave_force_control`)

    @property
    def u_valve(self) -> float:
        """The valve command held from this tick to the next [-1..1]."""
        return float(self.s[S_U_VALVE])

    @u_valve.setter
    def u_valve(self, u: float) -> None:
        self.s[S_U_VALVE] = u

    @property
    def force(self) -> float:
        return float(self.s[S_FORCE])

    def switch_force_set(self, force_cmd: float) -> None:
        """The set's source changes this period (touchdown): the force loop switches bumplessly."""
        self.force_loop.switch_set(force_cmd)

    def control(self, t: float, force_cmd: float, z_ref: float, z_ref_rate: float, meas) -> None:
        f_z = self.load_cell.sample()
        x = self.lvdt.sample()
        faults = self.faults if self.faults is not None and self.faults.count else None
        if faults is not None:                       # faults.py: what the RT computer reads, the plant
            f_z = faults.load_cell(t, f_z)
            x = faults.lvdt(x)
            self.p[H_PS] = faults.supply_pressure(t, self.p0[H_PS], self.p0[H_PR])
            if faults.active("bypass_clogged"):
                self.p[OFF_BP + BP_AREA] = 0.0
        p1 = self.p1_sensor.sample()                 # read every period: the compensation, the protections
        p2 = self.p2_sensor.sample()
        u_pos = self.position_loop.step(-z_ref, x)
        u_c = self.comp.step(x, p1, p2, self.u_valve) if self.comp.active else 0.0
        if self.position_only:                       # emergency: the position loop alone has the valve
            self.u_force = u_pos - u_c
        else:
            self.u_force = self.force_loop.step(force_cmd, f_z, -1.0 - u_c, u_pos - u_c)
        u = self.delay.push((self.u_force if not self.open_loop else self.u_hold) + u_c)
        late, self._u_late = self._u_late, u
        if faults is not None:
            if faults.active("rt_overrun"):
                u = late                              # one more controller period of delay
            u = faults.valve(u, self.state[S_SPOOL] / self.params.servovalve.spool_stroke)
        if self.injection is not None:
            u += self.injection(t)
        self.u_valve = clip(u, -1.0, 1.0)
        self._f_z = f_z
        self._x = x
        self._p1 = p1
        self._p2 = p2

    def rt_readings(self, meas) -> tuple[float, float, float, float, float]:
        """What the RT computer read this period (after `control`), for the protections: load cell [N],
        LVDT [m], chamber pressures p1, p2 and the supply pressure [Pa gauge], each through its A/D (the
        supply transducer is of the chamber transducers' class; it reads the supply the faults leave)."""
        s = self.p1_sensor
        fs = s.p.full_scale
        p_s = clip(round(float(self.p[H_PS]) / s.lsb) * s.lsb, -fs, fs)    # float: round() of a numpy scalar is slow
        return self._f_z, self._x, self._p1, self._p2, p_s

    def leave_force_control(self) -> None:
        """Emergency (protections.py): from the next period the valve gets the position loop's output
        alone, u = u_pos, the loop restarted from 0 (valve at null: the cylinder holds, then follows the
        position set the sequencer raises)."""
        self.position_only = True
        self.position_loop.reset(0.0)


    def tick_signal_values(self) -> tuple[float, ...]:
        """The values of SIGNALS from valve_cmd on: set by `control` at the tick, held until the next."""
        c = self.comp
        return (self.u_valve, self.position_loop.u, self._f_z, self.u_force, c.u_velocity, c.u_pressure, c.velocity)


__all__ = ["ElectroHydraulicHla", "hla_params", "force_loop_gains", "compensation_params"]
