"""What the rig's sensors see, updated by the loop every base step (SI units).

One mutable record shared by the discrete blocks (sequencer, controllers, drum drive) and the
actuator components; the loop owns it. Ideal sensors for now: later issues add sensor dynamics
and A/D resolution in the blocks that read them.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(slots=True)
class Measurements:
    t: float = 0.0
    force_hla: float = 0.0        # N, load cell (positive pushes the platform down)
    hla_stroke: float = 0.0       # m, LVDT (rod extension from mid-stroke)
    hla_stroke_rate: float = 0.0  # m/s
    load_cell_force: float = 0.0  # N, force in the rod-platform attachment (> 0 pushes the platform down)
    platform_z: float = 0.0       # m, platform position from the reference pose
    platform_v: float = 0.0       # m/s
    tire_force: float = 0.0       # N, tire normal force
    wheel_speed: float = 0.0      # rad/s
    wheel_other_torque: float = 0.0  # N m, torque on the wheel from all but the brake (eq. 14's T_other)
    drum_speed: float = 0.0       # rad/s
    drum_tip_speed: float = 0.0   # m/s
    slip: float = 0.0             # -
