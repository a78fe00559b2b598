"""Faults as scenario data: a `[[faults]]` list, each with its kind, its onset (a time,
or an event of the test sequence plus a delay) and its parameters. From its onset a fault stays active
to the end of the run. The RT computer sees the sensor faults; the actuator faults change the plant.

    [[faults]]
    kind = "load_cell_bias"      # one of KINDS
    after = "touchdown"          # an event (touchdown, loaded, braking, ...) or `start = "3 s"`
    delay = "0.5 s"
    bias = "2 kN"

Models (x the true value, y what the RT computer reads, t0 the onset):

    load_cell_bias      y = x + b                                        (zero shift of the bridge)
    load_cell_drift     y = x + r (t - t0)                               (thermal drift of the bridge)
    load_cell_stuck     y = x(t0)                                        (frozen amplifier / A/D)
    load_cell_noise     y = x + n,  n ~ N(0, sigma^2) per sample, seeded (EMI on the bridge leads)
    load_cell_dropout   y = 0                                            (broken cable: the A/D reads 0)
    lvdt_stuck          x_lvdt = x_lvdt(t0)
    valve_null_bias     u_valve = u + u_b                                (null shift of the valve electronics)
    valve_coil_open     u_valve = u_fs                                   (no current: the spool goes to its
                                                                          fail-safe offset, Moog D79x
                                                                          "fail-safe" spools; default -5 %)
    valve_spool_jam     spool held at its position at t0 (contamination: the main spool stuck)
    supply_loss         p_s(t) = p_r + (p_s0 - p_r) exp(-(t - t0) / tau)  (pump trip, the accumulator and
                                                                          lines bleeding down)
    bypass_clogged      by-pass area 0                                    (contamination of the orifice)
    ema_unpowered       EMA i gets no force command: its controller holds it retracted, the other three
                        carry their shares only (the brake control unit does not redistribute)
    ema_jammed          EMA i's drive train seized at t0 (ball-screw nut or gearbox jam): motor, gear, screw
                        and ram held at their positions, speeds 0, restored every base step; its clamp share
                        stays at its value at t0 whatever the command (the anti-skid cannot release it), its
                        motor current rises as its force loop pushes against the jam
    ema_phase_open      one phase (`phase` a, b or c; default a) of EMA i's motor opens at t0 (a broken
                        winding lead or connector): i_phase = 0, the two others in series; the torque
                        T = sqrt(3) p lambda_m cos(theta_el) i_b (phase a open) ripples at twice the
                        electrical frequency and vanishes at two rotor angles per electrical turn
                        (actuators/ema/bldc_motor.py); the field-oriented current loop goes on unaware
    drum_motor_trip     drum drive torque 0
    rt_overrun          the valve command one more controller period late (a missed RT deadline)

`fault_active` (signal) counts the active faults; each onset is an event `fault_<kind>` in the summary.
The HLA faults act on the electro-hydraulic HLA, the ema_* faults on the E-brake: with the ideal models
(characterization options) they are refused when the twin is built (`check_models`).
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import model_validator

from elisa_twin.model.schema import Model, Q

KINDS = ("load_cell_bias", "load_cell_drift", "load_cell_stuck", "load_cell_noise", "load_cell_dropout",
         "lvdt_stuck", "valve_null_bias", "valve_coil_open", "valve_spool_jam", "supply_loss",
         "bypass_clogged", "ema_unpowered", "ema_jammed", "ema_phase_open", "drum_motor_trip", "rt_overrun")
#: the parameter each kind needs (None: none)
NEEDS = {"load_cell_bias": "bias", "load_cell_drift": "rate", "load_cell_noise": "std",
         "valve_null_bias": "offset", "supply_loss": "time_constant", "ema_unpowered": "ema",
         "ema_jammed": "ema", "ema_phase_open": "ema"}


class Fault(Model):
    kind: Literal[KINDS]
    start: Q("s", ge=0) | None = None         # onset time, or
    after: str | None = None                  # an event of the sequence (touchdown, loaded, braking, ...)
    delay: Q("s", ge=0) = 0.0                 # after that event
    bias: Q("N") | None = None                # load_cell_bias
    rate: Q("N/s") | None = None              # load_cell_drift
    std: Q("N", ge=0) | None = None           # load_cell_noise
    seed: int = 0                             # load_cell_noise
    offset: Q("", ge=-1, le=1) | None = None  # valve_null_bias; valve_coil_open's fail-safe (default -0.05)
    time_constant: Q("s", gt=0) | None = None  # supply_loss
    ema: int | None = None                    # ema_unpowered, ema_jammed, ema_phase_open: 1..4
    phase: Literal["a", "b", "c"] = "a"       # ema_phase_open: the open phase

    @model_validator(mode="after")
    def _complete(self):
        if (self.start is None) == (self.after is None):
            raise ValueError(f"fault {self.kind}: give its onset as start = T or after = EVENT, one of them")
        need = NEEDS.get(self.kind)
        if need is not None and getattr(self, need) is None:
            raise ValueError(f"fault {self.kind} needs {need}")
        if self.ema is not None and not 1 <= self.ema <= 4:
            raise ValueError("fault ema must be 1..4")
        return self


#: the kinds that need the electro-hydraulic HLA / the E-brake
HLA_KINDS = {k for k in KINDS if k.startswith(("load_cell", "lvdt", "valve", "bypass", "supply", "rt_"))}
EBRAKE_KINDS = {"ema_unpowered", "ema_jammed", "ema_phase_open"}


def check_models(faults: list[Fault], hla_model: str, brake_model: str) -> None:
    """Refuse a fault that the chosen HLA or brake model cannot have."""
    from elisa_twin.errors import UserError
    for i, f in enumerate(faults):
        if f.kind in HLA_KINDS and hla_model != "electrohydraulic":
            raise UserError(f"{f.kind} needs hla.model = electrohydraulic (is {hla_model})", key=f"scenario.faults.{i}.kind")
        if f.kind in EBRAKE_KINDS and brake_model != "electromechanical":
            raise UserError(f"{f.kind} needs brake.model = electromechanical (is {brake_model})",
                            key=f"scenario.faults.{i}.kind")


class FaultSet:
    """The scenario's faults during one run: onsets checked every controller period (`update`), the
    effects queried by the components at their points of action."""

    def __init__(self, faults: list[Fault]):
        self.faults = list(faults)
        self.reset()

    def reset(self) -> None:
        self.onset: dict[int, float] = {}               # index -> onset time
        self.events: dict[str, float] = {}
        self._held: dict[int, float] = {}               # stuck values
        self._rng = {i: np.random.default_rng(f.seed) for i, f in enumerate(self.faults) if f.kind == "load_cell_noise"}

    @property
    def count(self) -> int:
        return len(self.onset)

    def update(self, t: float, events: dict[str, float]) -> list[Fault]:
        """Activate the faults due at t; returns those that started now."""
        new = []
        for i, f in enumerate(self.faults):
            if i in self.onset:
                continue
            due = f.start if f.start is not None else (events[f.after] + f.delay if f.after in events else None)
            if due is not None and t >= due - 1e-12:
                self.onset[i] = t
                self.events.setdefault(f"fault_{f.kind}", t)
                new.append(f)
        return new

    def _active(self, kind: str):
        return [(i, self.faults[i]) for i in self.onset if self.faults[i].kind == kind]

    def active(self, kind: str) -> bool:
        return any(self.faults[i].kind == kind for i in self.onset)

    # ---- the RT computer's inputs ----------------------------------------------------------------
    def load_cell(self, t: float, y: float) -> float:
        for i, f in self._active("load_cell_stuck"):
            y = self._held.setdefault(i, y)
        for _, f in self._active("load_cell_bias"):
            y += f.bias
        for i, f in self._active("load_cell_drift"):
            y += f.rate * (t - self.onset[i])
        for i, f in self._active("load_cell_noise"):
            y += f.std * self._rng[i].standard_normal()
        if self.active("load_cell_dropout"):
            y = 0.0
        return y

    def lvdt(self, x: float) -> float:
        for i, _ in self._active("lvdt_stuck"):
            x = self._held.setdefault(i, x)
        return x

    # ---- the actuators ------------------------------------------------------------------------------
    def valve(self, u: float, spool_fraction: float) -> float:
        for _, f in self._active("valve_null_bias"):
            u += f.offset
        for i, _ in self._active("valve_spool_jam"):
            u = self._held.setdefault(i, spool_fraction)   # the command the stuck spool answers
        for _, f in self._active("valve_coil_open"):
            u = -0.05 if f.offset is None else f.offset
        return u

    def supply_pressure(self, t: float, p_s0: float, p_r: float) -> float:
        p = p_s0
        for i, f in self._active("supply_loss"):
            p = min(p, p_r + (p_s0 - p_r) * math.exp(-(t - self.onset[i]) / f.time_constant))
        return p

    def jammed_emas(self) -> list[int]:
        """The EMAs (0-based) whose drive train is seized."""
        return [f.ema - 1 for _, f in self._active("ema_jammed")]

    def open_phases(self) -> list[tuple[int, int]]:
        """(EMA 0-based, phase 0-2) of each open motor phase."""
        return [(f.ema - 1, "abc".index(f.phase)) for _, f in self._active("ema_phase_open")]

    def ema_commands(self, f_cmds: np.ndarray) -> np.ndarray:
        for _, f in self._active("ema_unpowered"):
            f_cmds[f.ema - 1] = 0.0
        return f_cmds


__all__ = ["Fault", "FaultSet", "KINDS"]
