"""Force-command generator: the real-time aircraft model that computes the HLA force set (paper §2.3, Fig. 2, 6).

    drum tip speed v ──► aircraft position s = s0 + integral v dt ──► runway x_rw(s), x_rw(s + H_NLG)
                                                                            │
        aircraft 2-D (aircraft.py, eq. 2-3) ◄── F_MLG (x2), F_NLG ◄── virtual gears (landing_gear.py)
                     z_G, theta, L, L_T, D, T ──────────────────────────►  │
                                                                               ▼
                                             F_cmd = F_MLG: the force the airframe puts on ONE main leg

On the rig the horizontal speed is the drum tip speed (§2.3: "derived from the angular frequency of the
runway simulator"); the generator integrates the aircraft and its virtual gears on the runway profile and
returns the virtual MLG strut force, which the HLA's force loop must reproduce on the real leg.

State (8 floats, SI): [z_G, z_G', theta, theta', u_MLG, u_MLG', u_NLG, u_NLG']
    z_G    CG vertical displacement from the reference (struts extended, tyres touching a flat runway at
           theta = 0) [m], up > 0;  theta pitch [rad], nose up > 0
    u_j    axle vertical displacement of gear j from the same reference [m]
Equations: aircraft.py (airframe, eq. 2 about the CG) and landing_gear.py (strut, tire, unsprung mass).

Integration: classical RK4 at a fixed substep h (default 0.1 ms; the stiffest modes are the top-out stop
and the tire on the unsprung masses, omega h <= 0.12, and the friction regularisation slope
F_c/(v_f m_u) h ~ 0.4, inside RK4's stability region) in one numba kernel per block period. The speed v
is held over a period, so the gear positions and the runway input at every RK4 stage are known in
advance and are evaluated by the (numpy) runway profile before the kernel runs (a flat runway, zero
everywhere, is not sampled).

Discrete block (docs/design.md §2 rule 3): ``period`` (default the rig's controller period, 1 ms), ``reset(...)``,
``step(t, drum_tip_speed) -> F_cmd`` [N] advances the model to time t (whole periods, the speed held
over them) and returns the held command. Runway elements with a ``start_time`` are placed when it comes:
their start is the position of the leading (nose) gear at that time.

Braking load transfer: the speed is imposed, so the runway reacts the horizontal forces at the MLG
(aircraft.py, R_x); with ``braking_load_transfer`` (default) R_x includes m dv/dt from the speed input,
which moves load from the main legs to the nose leg when the drum decelerates (eq. 2 as printed has
a_x = 0).

Initial conditions (``reset``):
- touchdown (default): airframe descending at ``sink_speed`` [m/s] with pitch ``pitch`` [rad], struts
  extended on their top-out stops (holding the unsprung weight), at the height where the lowest tyre
  just touches the runway; gears moving with the airframe (no spin-up: the rig's real wheel spins up on
  the drum);
- ``static=True``: the static equilibrium at speed ``speed`` (rolling on the runway).
Until the tyres touch, F_cmd = -m_u g: the extended strut holds the wheel up (tension); the tyre contact
force is ``mlg_tire_force``.

``static_leg_loads(v)`` / ``static_equilibrium(...)``: eq. 2 at rest, i.e. the loads that balance weight,
lift, tail lift, drag, thrust and the pitching moments at speed v, with the strokes, tyre deflections
and attitude that go with them (solved by a fixed point on the attitude, exact inner solutions).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from elisa_twin.sim import signals as SIG
from .aircraft import (
    AC_G,
    AC_MASS,
    AC_N_MLG,
    AC_XG,
    AC_YG,
    Aircraft,
    aero_kernel,
    aero_table,
    aircraft_array,
    airframe_accelerations,
    attachment_motion,
    horizontal_reaction,
    pitching_moment,
)
from .landing_gear import GR_BRAKE_SHARE, GR_MASS, GR_X, GearParams, gear_force, main_gear, nose_gear, static_stroke
from .runway import Flat

__all__ = [
    "N_STATE",
    "O_F_MLG", "O_F_NLG", "O_FT_MLG", "O_FT_NLG", "O_LIFT", "O_TAIL_LIFT", "O_DRAG", "O_THRUST",
    "O_S_MLG", "O_S_NLG", "O_SD_MLG", "O_SD_NLG", "O_FGAS_MLG", "O_FHYD_MLG", "O_FFRIC_MLG", "O_FSTOP_MLG",
    "N_OUT",
    "model_derivatives",
    "integrate",
    "StaticPoint",
    "static_equilibrium",
    "ForceCommandGenerator",
    "SIGNALS",
]

N_STATE = 8
(O_F_MLG, O_F_NLG, O_FT_MLG, O_FT_NLG, O_LIFT, O_TAIL_LIFT, O_DRAG, O_THRUST, O_S_MLG, O_S_NLG, O_SD_MLG,
 O_SD_NLG, O_FGAS_MLG, O_FHYD_MLG, O_FFRIC_MLG, O_FSTOP_MLG, N_OUT) = range(17)


@njit(cache=True)
def model_derivatives(y, v, a_x, xm, xmd, xn, xnd, ac, tab, sa_m, gp_m, sa_n, gp_n, dy, out):
    """dy = f(y) of the aircraft + virtual gears; out[O_*] = forces and strokes at y.

    v speed [m/s], a_x = dv/dt [m/s^2]; xm, xmd runway elevation [m] and its time rate [m/s] under the MLG;
    xn, xnd under the NLG.
    """
    z, zd, th, thd = y[0], y[1], y[2], y[3]
    lift, tail_lift, drag, thrust = aero_kernel(v, th, ac, tab)
    dzm, dzmd, rm = attachment_motion(z, zd, th, thd, gp_m[GR_X], ac)
    dzn, dznd, rn = attachment_motion(z, zd, th, thd, gp_n[GR_X], ac)
    sm = y[4] - dzm
    smd = y[5] - dzmd
    sn = y[6] - dzn
    snd = y[7] - dznd
    # the braked MLG's share of the horizontal runway reaction the imposed deceleration needs (>= 0: drag);
    # gear_force applies it as far as the gear's brake_share says
    f_brake = 0.0
    if gp_m[GR_BRAKE_SHARE] > 0.0:
        f_brake = max(-horizontal_reaction(th, lift, tail_lift, drag, thrust, a_x, ac), 0.0) / ac[AC_N_MLG]
    fm, ftm, fgm, fhm, ffm, fsm = gear_force(sm, smd, xm - y[4], xmd - y[5], f_brake, sa_m, gp_m)
    fn, ftn, fgn, fhn, ffn, fsn = gear_force(sn, snd, xn - y[6], xnd - y[7], 0.0, sa_n, gp_n)
    zdd, thdd = airframe_accelerations(th, lift, tail_lift, drag, thrust, fm, rm, fn, rn, a_x, ac)
    g = ac[AC_G]
    dy[0] = zd
    dy[1] = zdd
    dy[2] = thd
    dy[3] = thdd
    dy[4] = y[5]
    dy[5] = (ftm - fm) / gp_m[GR_MASS] - g
    dy[6] = y[7]
    dy[7] = (ftn - fn) / gp_n[GR_MASS] - g
    out[O_F_MLG] = fm
    out[O_F_NLG] = fn
    out[O_FT_MLG] = ftm
    out[O_FT_NLG] = ftn
    out[O_LIFT] = lift
    out[O_TAIL_LIFT] = tail_lift
    out[O_DRAG] = drag
    out[O_THRUST] = thrust
    out[O_S_MLG] = sm
    out[O_S_NLG] = sn
    out[O_SD_MLG] = smd
    out[O_SD_NLG] = snd
    out[O_FGAS_MLG] = fgm
    out[O_FHYD_MLG] = fhm
    out[O_FFRIC_MLG] = ffm
    out[O_FSTOP_MLG] = fsm


@njit(cache=True)
def integrate(y, n, h, v, a_x, x, d, ac, tab, sa_m, gp_m, sa_n, gp_n, out):
    """Advance y in place by n RK4 substeps of h [s] at speed v, acceleration a_x; x, d (2 m, m = 2n+1): the
    runway elevation [m] and slope [-] at the RK4 stage positions, [MLG stages, NLG stages], each stage at
    a substep start, midpoint and end (index 2i, 2i+1, 2i+2); the runway input rate under a gear is
    slope * v. out = outputs at the final state."""
    k1 = np.empty(N_STATE)
    k2 = np.empty(N_STATE)
    k3 = np.empty(N_STATE)
    k4 = np.empty(N_STATE)
    yt = np.empty(N_STATE)
    m = 2 * n + 1
    for i in range(n):
        j = 2 * i
        model_derivatives(y, v, a_x, x[j], d[j] * v, x[m + j], d[m + j] * v, ac, tab, sa_m, gp_m, sa_n, gp_n, k1,
                          out)
        for q in range(N_STATE):
            yt[q] = y[q] + 0.5 * h * k1[q]
        model_derivatives(yt, v, a_x, x[j + 1], d[j + 1] * v, x[m + j + 1], d[m + j + 1] * v, ac, tab, sa_m, gp_m,
                          sa_n, gp_n, k2, out)
        for q in range(N_STATE):
            yt[q] = y[q] + 0.5 * h * k2[q]
        model_derivatives(yt, v, a_x, x[j + 1], d[j + 1] * v, x[m + j + 1], d[m + j + 1] * v, ac, tab, sa_m, gp_m,
                          sa_n, gp_n, k3, out)
        for q in range(N_STATE):
            yt[q] = y[q] + h * k3[q]
        model_derivatives(yt, v, a_x, x[j + 2], d[j + 2] * v, x[m + j + 2], d[m + j + 2] * v, ac, tab, sa_m, gp_m,
                          sa_n, gp_n, k4, out)
        for q in range(N_STATE):
            y[q] += h / 6.0 * (k1[q] + 2.0 * k2[q] + 2.0 * k3[q] + k4[q])
    j = 2 * n
    model_derivatives(y, v, a_x, x[j], d[j] * v, x[m + j], d[m + j] * v, ac, tab, sa_m, gp_m, sa_n, gp_n, k1, out)


# ---------------------------------------------------------------------------------------------------
# statics

@dataclass(frozen=True)
class StaticPoint:
    """Static equilibrium at speed ``speed`` [m/s] (eq. 2 at rest) with everything that goes with it."""

    speed: float
    f_mlg: float            # strut force of ONE main leg [N]
    f_nlg: float            # nose-leg strut force [N]
    f_tire_mlg: float       # tire force of one main leg [N] (strut + unsprung weight)
    f_tire_nlg: float
    stroke_mlg: float       # [m]
    stroke_nlg: float
    pitch: float            # [rad]
    lift: float             # [N]
    tail_lift: float
    drag: float
    thrust: float
    weight: float           # sprung weight m g [N]
    state: tuple            # the 8 model states


def static_equilibrium(ac_arr: np.ndarray, tab: np.ndarray, mlg: GearParams, nlg: GearParams, speed: float,
                       x_rw_mlg: float = 0.0, x_rw_nlg: float = 0.0, a_x: float = 0.0) -> StaticPoint:
    """Static equilibrium of the aircraft on its gears at speed v (and steady longitudinal acceleration
    a_x [m/s^2], 0 = eq. 2 at rest), runway elevations under the gears given.

    Raises ValueError when a gear would be unloaded (nose lift-off, or lift above the weight).
    """
    g = ac_arr[AC_G]
    w = ac_arr[AC_MASS] * g
    n = ac_arr[AC_N_MLG]
    xg, yg = ac_arr[AC_XG], ac_arr[AC_YG]
    th = 0.0
    for _ in range(200):
        lift, tail_lift, drag, thrust = aero_kernel(speed, th, ac_arr, tab)
        c, s = math.cos(th), math.sin(th)
        rm = (mlg.attach_x - xg) * c + yg * s
        rn = (nlg.attach_x - xg) * c + yg * s
        fz = w - (lift + tail_lift) * c - (thrust - drag) * s        # n F_m + F_n
        my = -pitching_moment(th, lift, tail_lift, drag, thrust, a_x, ac_arr)  # = n F_m r_m + F_n r_n
        f_n = (my - rm * fz) / (rn - rm)
        f_m = (fz - f_n) / n
        if f_n <= 0.0 or f_m <= 0.0:
            raise ValueError(f"no static equilibrium on all gears at {speed!r} m/s: F_MLG = {f_m:.1f} N, "
                             f"F_NLG = {f_n:.1f} N (a gear is unloaded)")
        s_m = static_stroke(mlg, f_m)
        s_n = static_stroke(nlg, f_n)
        ft_m = f_m + mlg.unsprung_mass * g
        ft_n = f_n + nlg.unsprung_mass * g
        u_m = x_rw_mlg - ft_m / mlg.tire_stiffness
        u_n = x_rw_nlg - ft_n / nlg.tire_stiffness
        dz_m = u_m - s_m
        dz_n = u_n - s_n
        th_new = math.asin((dz_n - dz_m) / (nlg.attach_x - mlg.attach_x))
        if abs(th_new - th) <= 1e-15:
            th = th_new
            break
        th = th_new
    else:  # pragma: no cover - the fixed point contracts strongly
        raise RuntimeError("static equilibrium did not converge")
    z = dz_m - (mlg.attach_x - xg) * math.sin(th) - yg * (1.0 - math.cos(th))
    lift, tail_lift, drag, thrust = aero_kernel(speed, th, ac_arr, tab)
    # final loads at the converged attitude (consistent with the returned pitch to round-off)
    c, s = math.cos(th), math.sin(th)
    rm = (mlg.attach_x - xg) * c + yg * s
    rn = (nlg.attach_x - xg) * c + yg * s
    fz = w - (lift + tail_lift) * c - (thrust - drag) * s
    my = -pitching_moment(th, lift, tail_lift, drag, thrust, a_x, ac_arr)
    f_n = (my - rm * fz) / (rn - rm)
    f_m = (fz - f_n) / n
    state = (z, 0.0, th, 0.0, u_m, 0.0, u_n, 0.0)
    return StaticPoint(speed, f_m, f_n, f_m + mlg.unsprung_mass * g, f_n + nlg.unsprung_mass * g, s_m, s_n, th,
                       lift, tail_lift, drag, thrust, w, state)


# ---------------------------------------------------------------------------------------------------
# the block

#: signals offered for recording (signals.py): name -> SI unit, in signal_values() order
SIGNALS: dict[str, str] = SIG.of(SIG.AIRCRAFT)


class ForceCommandGenerator:
    """Real-time aircraft model: ``step(t, drum_tip_speed) -> F_cmd`` [N] on one main leg.

    aircraft  Aircraft parameters (aircraft.load_aircraft)
    rig       Rig parameters (params.load_rig): the MLG legs are the rig's leg (strut, tire, masses)
    runway    a runway profile (runway.py), default flat
    period    block period [s], default rig.simulation.controller_period (1 ms)
    substep   internal RK4 step [s] (period must be an integer multiple), default 0.1 ms
    braking_load_transfer  include the imposed deceleration m dv/dt in the runway reaction R_x
              (aircraft.py): the nose-down load transfer when braking. dv/dt is the backward difference of
              the speed input over one period, smoothed by a first-order lag of ``accel_time_constant``
              [s] (default 50 ms). False: eq. 2 as printed (a_x = 0).
    braking_drag_on_strut  the virtual MLG strut's bearing friction takes the braking drag (the MLG's share
              of -R_x, landing_gear.gear_force), as the rig leg's takes the real tire's traction; default
              False: rolling drag only, the virtual gear does not brake (docs/strut.md: why)
    """

    def __init__(self, aircraft: Aircraft, rig, runway=None, period: float | None = None, substep: float = 1e-4,
                 braking_load_transfer: bool = True, accel_time_constant: float = 0.05,
                 braking_drag_on_strut: bool = False):
        self.aircraft = aircraft
        self.rig = rig
        self.period = float(rig.simulation.controller_period if period is None else period)
        if not (self.period > 0 and math.isfinite(self.period)):
            raise ValueError(f"period must be > 0, got {period!r}")
        n_sub = round(self.period / substep)
        if n_sub < 1 or abs(n_sub * substep - self.period) > 1e-9 * self.period:
            raise ValueError(f"period ({self.period!r} s) must be an integer multiple of substep ({substep!r} s)")
        self.n_sub = int(n_sub)
        self.substep = self.period / self.n_sub
        self.mlg = main_gear(rig, aircraft, brake_share=1.0 if braking_drag_on_strut else 0.0)
        self.nlg = nose_gear(rig, aircraft)
        self.gravity = float(rig.simulation.gravity)
        sprung = aircraft.mass.total - self.mlg.count * self.mlg.unsprung_mass - self.nlg.unsprung_mass
        if sprung <= 0:
            raise ValueError("aircraft mass.total must exceed the unsprung gear masses")
        self.sprung_mass = sprung
        self._ac = aircraft_array(aircraft, sprung, self.gravity)
        self._tab = aero_table(aircraft)
        self._sa_m = self.mlg.strut.as_array()
        self._gp_m = self.mlg.as_array()
        self._sa_n = self.nlg.strut.as_array()
        self._gp_n = self.nlg.as_array()
        self.wheelbase = aircraft.geometry.wheelbase
        self.braking_load_transfer = bool(braking_load_transfer)
        if not accel_time_constant >= 0:
            raise ValueError(f"accel_time_constant must be >= 0, got {accel_time_constant!r}")
        self._alpha = 1.0 if accel_time_constant == 0 else -math.expm1(-self.period / accel_time_constant)
        self.runway_profile = runway if runway is not None else Flat()
        self._tau = 0.5 * self.substep * np.arange(2 * self.n_sub + 1)
        self._tau2 = np.empty(2 * self._tau.size)           # offsets of the RK4 stage positions (MLG, NLG)
        self._pos = np.empty(2 * self._tau.size)
        self._flat_samples = np.zeros(2 * self._tau.size)   # a flat runway's elevations and slopes there
        self._tau_v = math.nan
        self._y = np.zeros(N_STATE)
        self._out = np.zeros(N_OUT)
        self.reset()

    # ------------------------------------------------------------------------------------------
    def static_leg_loads(self, v: float, position: float | None = None) -> StaticPoint:
        """Static loads at speed v [m/s] (eq. 2 at rest) on a flat runway, or on the runway profile under
        the gears when ``position`` (MLG distance along the runway [m]) is given."""
        xm = xn = 0.0
        if position is not None:
            xm = float(self.runway.elevation(float(position)))
            xn = float(self.runway.elevation(float(position) + self.wheelbase))
        return static_equilibrium(self._ac, self._tab, self.mlg, self.nlg, float(v), xm, xn)

    def reset(self, sink_speed: float = 0.0, *, pitch: float = 0.0, speed: float = 0.0, position: float = 0.0,
              t0: float = 0.0, static: bool = False) -> None:
        """Initial state at time t0 [s]: touchdown at ``sink_speed`` [m/s] (> 0 descending) and ``pitch`` [rad]
        with the MLG at ``position`` [m] along the runway, or the static equilibrium at ``speed`` when
        ``static``. ``speed`` [m/s] also sets the aerodynamic outputs until the first step."""
        for name, val in (("sink_speed", sink_speed), ("pitch", pitch), ("speed", speed), ("position", position),
                          ("t0", t0)):
            if not math.isfinite(float(val)):
                raise ValueError(f"{name} must be finite, got {val!r}")
        self.runway = self.runway_profile
        self._t0 = float(t0)
        self._ticks = 0
        self._s = float(position)
        self._v = float(speed)
        self._a = 0.0
        self._fresh = True                     # no acceleration from the jump to the first speed input
        self.runway = self.runway.resolve(self._t0, self._s + self.wheelbase)
        g = self.gravity
        if static:
            if sink_speed != 0.0 or pitch != 0.0:
                raise ValueError("static=True starts at the static equilibrium: give neither sink_speed nor pitch")
            sp = self.static_leg_loads(self._v, self._s)
            self._y[:] = sp.state
        else:
            th = float(pitch)
            s_top_m = static_stroke(self.mlg, -self.mlg.unsprung_mass * g)
            s_top_n = static_stroke(self.nlg, -self.nlg.unsprung_mass * g)
            xm = float(self.runway.elevation(self._s))
            xn = float(self.runway.elevation(self._s + self.wheelbase))
            xg, yg = self._ac[AC_XG], self._ac[AC_YG]
            geo_m = (self.mlg.attach_x - xg) * math.sin(th) + yg * (1.0 - math.cos(th))
            geo_n = (self.nlg.attach_x - xg) * math.sin(th) + yg * (1.0 - math.cos(th))
            # highest tyre touching: every axle at or above the runway, the lowest one exactly on it
            z_m, z_n = xm - s_top_m - geo_m, xn - s_top_n - geo_n
            z = max(z_m, z_n)
            u_m = xm if z_m >= z_n else z + geo_m + s_top_m
            u_n = xn if z_n > z_m else z + geo_n + s_top_n
            w = -float(sink_speed)
            self._y[:] = (z, w, th, 0.0, u_m, w, u_n, w)
        self._refresh_outputs()

    def _refresh_outputs(self) -> None:
        s = self._s
        x = np.array([self.runway.elevation(s), self.runway.elevation(s + self.wheelbase)], dtype=np.float64)
        d = np.array([self.runway.slope(s), self.runway.slope(s + self.wheelbase)], dtype=np.float64)
        integrate(self._y, 0, self.substep, self._v, self._a, x, d, self._ac, self._tab, self._sa_m, self._gp_m,
                  self._sa_n, self._gp_n, self._out)

    def _advance(self, v: float) -> None:
        if self._fresh:
            self._fresh = False
        elif self.braking_load_transfer:
            self._a += self._alpha * ((v - self._v) / self.period - self._a)
        t_start = self.time
        s0 = self._s
        pending = self.runway.pending_start_times()
        if pending and pending[0] <= t_start + self.period:
            front0 = s0 + self.wheelbase
            for ts in pending:
                if ts <= t_start + self.period:
                    self.runway = self.runway.resolve(ts, front0 + v * max(ts - t_start, 0.0))
        if isinstance(self.runway, Flat):                  # zero everywhere: no positions, no samples
            x = d = self._flat_samples
        else:
            m = self._tau.size
            if v != self._tau_v:
                np.multiply(self._tau, v, out=self._tau2[:m])
                np.add(self._tau2[:m], self.wheelbase, out=self._tau2[m:])
                self._tau_v = v
            pos = self._pos
            np.add(self._tau2, s0, out=pos)                # [MLG stages, NLG stages]
            x = self.runway.elevation(pos)
            d = self.runway.slope(pos)
        integrate(self._y, self.n_sub, self.substep, v, self._a, x, d, self._ac, self._tab, self._sa_m, self._gp_m,
                  self._sa_n, self._gp_n, self._out)
        self._s = s0 + v * self.period
        self._v = v
        self._ticks += 1

    def step(self, t: float, drum_tip_speed: float) -> float:
        """Advance the model to time t [s] (whole periods since reset, the speed held over them) with the
        aircraft speed = drum tip speed [m/s]; return F_cmd [N], the virtual MLG strut force on one leg."""
        v = float(drum_tip_speed)
        if not math.isfinite(v):
            raise ValueError(f"drum_tip_speed must be finite, got {drum_tip_speed!r}")
        n = round((float(t) - self.time) / self.period)
        if n < 0:
            raise ValueError(f"step(t={t!r}) goes back in time (model at {self.time!r} s)")
        for _ in range(n):
            self._advance(v)
        return self.f_cmd

    def run(self, duration: float, speed) -> dict[str, np.ndarray]:
        """Convenience for analyses and tests: step for ``duration`` [s] from the current time with a
        constant speed (float) or speed(t) callable; returns the recorded signals per period."""
        n = int(round(duration / self.period))
        rec = {name: np.empty(n) for name in ("time",) + tuple(SIGNALS)}
        for i in range(n):
            t = self.time + self.period
            v = speed(t) if callable(speed) else speed
            self.step(t, v)
            rec["time"][i] = self.time
            for name, value in self.signals().items():
                rec[name][i] = value
        return rec

    # ------------------------------------------------------------------------------------------
    # accessors (values at the current model time)
    @property
    def time(self) -> float:
        return self._t0 + self._ticks * self.period

    @property
    def state(self) -> np.ndarray:
        return self._y.copy()

    @property
    def f_cmd(self) -> float:
        """Force command [N]: the strut force the airframe puts on ONE main leg (> 0 compression)."""
        return float(self._out[O_F_MLG])

    @property
    def f_mlg(self) -> float:
        return float(self._out[O_F_MLG])

    @property
    def f_nlg(self) -> float:
        return float(self._out[O_F_NLG])

    @property
    def mlg_tire_force(self) -> float:
        return float(self._out[O_FT_MLG])

    @property
    def nlg_tire_force(self) -> float:
        return float(self._out[O_FT_NLG])

    @property
    def mlg_stroke(self) -> float:
        return float(self._out[O_S_MLG])

    @property
    def nlg_stroke(self) -> float:
        return float(self._out[O_S_NLG])

    @property
    def lift(self) -> float:
        return float(self._out[O_LIFT])

    @property
    def tail_lift(self) -> float:
        return float(self._out[O_TAIL_LIFT])

    @property
    def drag(self) -> float:
        return float(self._out[O_DRAG])

    @property
    def thrust(self) -> float:
        return float(self._out[O_THRUST])

    @property
    def aircraft_speed(self) -> float:
        return self._v

    @property
    def longitudinal_acceleration(self) -> float:
        """dv/dt [m/s^2] used for the braking load transfer (smoothed; 0 when disabled)."""
        return self._a

    @property
    def aircraft_z(self) -> float:
        """CG vertical displacement from the reference [m] (up > 0)."""
        return float(self._y[0])

    @property
    def aircraft_vertical_speed(self) -> float:
        return float(self._y[1])

    @property
    def aircraft_pitch(self) -> float:
        return float(self._y[2])

    @property
    def runway_position(self) -> float:
        """Distance of the MLG along the runway [m] (the NLG is at + wheelbase)."""
        return self._s

    @property
    def x_rw(self) -> float:
        """Runway elevation under the MLG [m]."""
        return float(self.runway.elevation(self._s))

    @property
    def x_rw_nlg(self) -> float:
        return float(self.runway.elevation(self._s + self.wheelbase))

    def signal_values(self) -> list[float]:
        """Current values of the SIGNALS, in their order (SI floats): what the loop records every tick."""
        o = self._out.tolist()
        y = self._y.tolist()
        return [o[O_F_MLG], self._v, y[0], y[1], y[2], self._a, o[O_LIFT], o[O_TAIL_LIFT], o[O_DRAG], o[O_THRUST],
                self.x_rw, self.x_rw_nlg, self._s, o[O_F_MLG], o[O_F_NLG], o[O_S_MLG], o[O_S_NLG], o[O_FT_MLG],
                o[O_FT_NLG]]

    def signals(self) -> dict[str, float]:
        """Current values of the SIGNALS (name -> SI float)."""
        return dict(zip(SIGNALS, self.signal_values()))
