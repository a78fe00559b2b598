"""The two actuator block interfaces the loop calls (loop.py), declared once as Protocols.

A load actuator is the HLA with its rig controls (the force and position loops of eq. (1) and Fig. 5); a brake
is the brake with its control unit. Both run at two rates: `control` at the controller tick (its outputs held
until the next), `step` every base step, on the plant kernel's outputs of the step (plant.O_*). `SIGNALS` are
the block's recorded signals (signals.py declares them; the block takes `signals.of(block)`): first those of
`step_signal_values()` (recorded every step), then those of `tick_signal_values()` (set at the tick).
A block whose `step` is a compiled kernel (kernels.KernelBlock) runs in the compiled loop too; its
state is its arrays (`ARRAYS`), which is what it exports.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable


@runtime_checkable
class LoadActuator(Protocol):
    SIGNALS: dict[str, str]
    force: float                                   # N, the force applied at the last base step

    def reset(self, meas=None, hold_force: float | None = None) -> None:
        """The start of a run; `hold_force` [N]: start holding that force (the position loop's hold output)."""

    def control(self, t: float, force_cmd: float, z_ref: float, z_ref_rate: float, meas) -> None:
        """Controller tick: the force command [N], the position set [m] and its rate [m/s]."""

    def switch_force_set(self, force_cmd: float) -> None:
        """Bumpless change of the force set (the descent's to the aircraft model's)."""

    def leave_force_control(self) -> None:
        """The emergency: the position loop takes the valve."""

    def rt_readings(self, meas) -> tuple[float, float, float, float, float]:
        """What the RT computer reads at the tick (the protections' inputs)."""

    def step(self, dt: float, plant_out) -> float:
        """One base step: the force [N] to apply between cylinder and rod."""

    def step_signal_values(self) -> list[float]: ...

    def tick_signal_values(self) -> tuple: ...


@runtime_checkable
class Brake(Protocol):
    SIGNALS: dict[str, str]
    torque: float                                  # N m, the torque applied at the last base step

    def reset(self) -> None: ...

    def control(self, t: float, brake_cmd: float, meas) -> None:
        """Controller tick: the torque demand [N m] after the anti-skid."""

    def step(self, dt: float, plant_out) -> float:
        """One base step: the torque [N m] on the wheel hinge."""

    def limit_summary(self) -> dict | None:
        """The block's end-of-run report of its limits (summary.json), None when none was reached."""

    def step_signal_values(self) -> list[float]: ...

    def tick_signal_values(self) -> tuple: ...
