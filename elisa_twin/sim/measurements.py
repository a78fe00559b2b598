"""What the rig's sensors see at the controller tick (SI units).

One mutable record shared by the discrete blocks (sequencer, controllers, drum drive) and the
actuator components at the controller tick; the loop owns it and fills it from the plant kernel's outputs
(plant.py O_*) at the tick (`read_tick`), the same in both inner loops. Every base step the actuators'
kernels read the plant outputs themselves (kernels.py). The sensors' dynamics and A/D are in the blocks
that read them (control/sensors.py).
"""

from __future__ import annotations

from dataclasses import dataclass

from elisa_twin.sim import plant as P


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
    drum_speed: float = 0.0       # rad/s
    drum_tip_speed: float = 0.0   # m/s
    slip: float = 0.0             # -

    def read_tick(self, t: float, o, force_hla: float) -> None:
        """From the plant outputs o at the controller tick t [s]: what the RT computer samples."""
        self.t = t
        self.wheel_speed = o[P.O_WHEEL_SPEED]
        self.hla_stroke = o[P.O_HLA_STROKE]
        self.hla_stroke_rate = o[P.O_HLA_STROKE_RATE]
        self.load_cell_force = o[P.O_LOAD_CELL]
        self.force_hla = force_hla
        self.platform_z = o[P.O_PLATFORM_Z]
        self.platform_v = o[P.O_PLATFORM_V]
        self.tire_force = o[P.O_FN]
        self.drum_speed = o[P.O_DRUM_SPEED]
        self.drum_tip_speed = o[P.O_VDRUM]
        self.slip = o[P.O_SLIP]
