"""The rig's MuJoCo model: built from the parameters with MjSpec, read through named accessors.

This is the only module of `elisa_twin` that knows MJCF names (docs/design.md §2 rule 1). `build_model`
loads `mjcf/rig.xml`, rewrites geometry, masses, inertias, stiffnesses, damping, limits and the
inertia-disk stack from a `Rig` with `mujoco.MjSpec` and compiles it. `RigAdapter` resolves every
address once and offers the index arrays the co-simulation kernel works on.

Pose at qpos = 0 ("reference pose"): the tire touches the drum without deflection, the shock
absorber is fully extended (stroke 0, on its end-stop), the HLA is at mid-stroke and every
attachment is unstretched. Every slide coordinate is a displacement from that pose (z up), so
the tire deflection is `delta = -(q_platform + q_leg_mount + s) + x_rw` and the wheel is lifted
clear of the drum by putting the platform and the rod up by the initial gap.

Sign conventions: `hla_force` > 0 pushes the rod (and the platform) down and the cylinder up;
`shock_absorber_force` > 0 pushes the axle towards extension; `tire_normal_force` > 0 pushes the
axle up; `tire_traction` > 0 accelerates the wheel (torque r_eff f) and brakes the drum (torque
-R f); wheel speed > 0 when rolling, drum speed > 0 when its top surface moves +x.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from elisa_twin.model.params import Rig
from elisa_twin.model.paths import mjcf_dir

GEOM = mujoco.mjtGeom
DISK_SPACING = 0.04          # m, axial gap between inertia disks on the flywheel shaft (visual only)

#: bodies that move, in the order poses are recorded
MOVING_BODIES = ("hla_cylinder", "hla_rod", "platform", "leg", "axle", "wheel", "drum", "inertia_disks")


def _box_inertia(mass: float, sx: float, sy: float, sz: float) -> list[float]:
    """Principal inertia of a solid box of full side lengths sx, sy, sz [kg m^2]."""
    return [mass * (sy ** 2 + sz ** 2) / 12, mass * (sx ** 2 + sz ** 2) / 12, mass * (sx ** 2 + sy ** 2) / 12]


def _spin_inertia(mass: float, polar: float, length: float) -> list[float]:
    """Diagonal inertia (x, y, z) of a body spinning about y with polar inertia `polar` [kg m^2].

    Transverse terms are those of a solid cylinder with the same polar inertia and axial length:
    I_t = I_p / 2 + m L^2 / 12, which satisfies the triangle inequality I_x + I_z >= I_y.
    """
    transverse = polar / 2 + mass * length ** 2 / 12
    return [transverse, polar, transverse]


@dataclass(frozen=True)
class _Heights:
    """The vertical stack, from the drum up [m]: the tire touching the drum, undeflected."""
    drum: float
    platform: float
    rod: float
    cylinder_top: float
    beam: float

    @classmethod
    def of(cls, rig: Rig) -> "_Heights":
        R, r = rig.drum.diameter / 2, rig.wheel.diameter / 2
        drum_z = rig.drum.axis_height
        axle_z = drum_z + R + r
        leg_z = axle_z + rig.leg.strut_length
        platform_z = leg_z + rig.platform.thickness / 2
        rod_z = platform_z + rig.platform.thickness / 2
        cyl_top = rod_z + rig.hla.cylinder_length + 0.05
        return cls(drum_z, platform_z, rod_z, cyl_top, cyl_top + 0.08)


def build_spec(rig: Rig) -> mujoco.MjSpec:
    """rig.xml edited to match `rig` (geometry, masses, stiffnesses, disk stack)."""
    spec = mujoco.MjSpec.from_file(str(mjcf_dir() / "rig.xml"))
    sim = rig.simulation
    spec.option.timestep = sim.timestep
    spec.option.integrator = {"implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
                              "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
                              "Euler": mujoco.mjtIntegrator.mjINT_EULER}[sim.integrator]
    spec.option.gravity = [0.0, 0.0, -sim.gravity]
    z = _Heights.of(rig)
    _drum(spec, rig, z)
    _wheel(spec, rig)
    _axle(spec, rig)
    _leg(spec, rig)
    _platform(spec, rig, z)
    _hla(spec, rig, z)
    _frame(spec, rig, z)
    _inertia_disks(spec, rig, z)
    return spec


def _drum(spec, rig: Rig, z: _Heights) -> None:
    R = rig.drum.diameter / 2
    drum = spec.body("drum")
    drum.pos = [0, 0, z.drum]
    drum.mass = rig.drum.mass
    drum.inertia = _spin_inertia(rig.drum.mass, rig.drum.inertia, rig.drum.width)
    spec.geom("drum_shell").size = [R, rig.drum.width / 2, 0]
    spec.geom("drum_mark").pos = [0.9 * R, 0, 0]
    spec.geom("drum_mark").size = [0.1 * R, rig.drum.width / 2 + 0.005, 0.03]
    spec.geom("drum_shaft").size = [0.08, rig.drum.width / 2 + 0.35, 0]
    spec.joint("drum_spin").damping = [rig.drum.bearing_damping, 0, 0]
    pedestal_h = max(z.drum - 0.1, 0.05) / 2
    for side, sign in (("left", 1), ("right", -1)):
        spec.geom(f"drum_pedestal_{side}").size = [0.2, 0.12, pedestal_h]
        spec.geom(f"drum_pedestal_{side}").pos = [0, sign * (rig.drum.width / 2 + 0.3), 0.1 + pedestal_h]


def _wheel(spec, rig: Rig) -> None:
    r = rig.wheel.diameter / 2
    wheel = spec.body("wheel")
    wheel.mass = rig.wheel.mass
    wheel.inertia = _spin_inertia(rig.wheel.mass, rig.wheel.inertia, rig.wheel.width)
    spec.geom("tire").size = [r, rig.wheel.width / 2, 0]
    spec.geom("wheel_hub").size = [0.56 * r, rig.wheel.width / 2 + 0.005, 0]
    spec.geom("wheel_mark").pos = [0.78 * r, 0, 0]
    spec.geom("wheel_mark").size = [0.2 * r, rig.wheel.width / 2 + 0.007, 0.015]
    spec.geom("brake_housing").size = [0.56 * r, 0.025, 0]
    spec.geom("brake_housing").pos = [0, rig.wheel.width / 2 + 0.03, 0]
    spec.geom("axle_shaft").size = [0.03, rig.wheel.width / 2 + 0.06, 0]
    spec.joint("wheel_spin").damping = [rig.wheel.bearing_damping, 0, 0]


def _axle(spec, rig: Rig) -> None:
    sa = rig.shock_absorber
    axle = spec.body("axle")
    axle.pos = [0, 0, -rig.leg.strut_length]
    axle.mass = sa.axle_mass
    tube = 0.6 * rig.leg.strut_length
    axle.ipos = [0, 0, tube / 2]
    axle.inertia = _box_inertia(sa.axle_mass, 0.09, 0.09, tube)
    spec.geom("piston_tube").pos = [0, 0, tube / 2 + 0.05]
    spec.geom("piston_tube").size = [0.4 * rig.leg.strut_diameter, tube / 2, 0]
    spec.joint("shock_stroke").range = [0.0, sa.stroke_max]


def _leg(spec, rig: Rig) -> None:
    leg = spec.body("leg")
    leg.pos = [0, 0, -rig.platform.thickness / 2]
    leg.mass = rig.leg.mass
    strut = 0.55 * rig.leg.strut_length
    leg.ipos = [0, 0, -strut / 2]
    leg.inertia = _box_inertia(rig.leg.mass, rig.leg.strut_diameter, rig.leg.strut_diameter, strut)
    spec.geom("strut_cylinder").pos = [0, 0, -0.08 - strut / 2]
    spec.geom("strut_cylinder").size = [rig.leg.strut_diameter / 2, strut / 2, 0]
    spec.joint("leg_mount").stiffness = [rig.leg.mount_stiffness, 0, 0]
    spec.joint("leg_mount").damping = [rig.leg.mount_damping, 0, 0]


def _platform(spec, rig: Rig, z: _Heights) -> None:
    """The platform on its guides, and the characterization fixtures (docs/fixtures.md)."""
    pl = rig.platform
    platform = spec.body("platform")
    platform.pos = [0, 0, z.platform]
    platform.mass = pl.mass
    platform.inertia = _box_inertia(pl.mass, pl.size_x, pl.size_y, pl.thickness)
    spec.geom("platform_plate").size = [pl.size_x / 2, pl.size_y / 2, pl.thickness / 2]
    rail_y = pl.size_y / 2 + 0.07
    for side, sign in (("left", 1), ("right", -1)):
        spec.geom(f"guide_carriage_{side}").pos = [0, sign * rail_y, 0]
        spec.geom(f"guide_rail_{side}").pos = [0, sign * rail_y, z.platform + 0.1]
        spec.geom(f"guide_rail_{side}").size = [0.03, 0.03, (pl.travel_up + pl.travel_down) / 2 + 0.4]
    slide = spec.joint("platform_slide")
    slide.range = [-pl.travel_down, pl.travel_up]
    slide.frictionloss = pl.guide_friction
    slide.damping = [pl.guide_damping, 0, 0]
    if pl.fixture == "locked":
        # blocked-load set-up: a stiff spring holds the platform lock_gap above the touching pose (the
        # load path frame - cylinder - oil - rod - load cell - platform - lock - frame), 5 % damping
        slide.stiffness = [pl.lock_stiffness, 0, 0]
        slide.springref = pl.lock_gap
        slide.damping = [pl.guide_damping + 0.1 * (pl.lock_stiffness * pl.mass) ** 0.5, 0, 0]
    elif pl.fixture == "spring":
        # bilateral spring set-up: a light plate (spring_mass) on the spring, at rest lock_gap above the
        # touching pose; the leg parked on the frame there (a weld to the world, its mount joint free), so
        # the load path is frame - cylinder - oil - rod - load cell - plate - spring - frame
        platform.mass = pl.spring_mass
        platform.inertia = _box_inertia(pl.spring_mass, pl.size_x, pl.size_y, pl.thickness)
        slide.stiffness = [pl.spring_stiffness, 0, 0]
        slide.springref = pl.lock_gap
        slide.damping = [pl.guide_damping + pl.spring_damping, 0, 0]
        spec.joint("leg_mount").stiffness = [0.0, 0, 0]
        spec.joint("leg_mount").damping = [0.0, 0, 0]
        park = spec.add_equality(name="leg_parked", type=mujoco.mjtEq.mjEQ_WELD, objtype=mujoco.mjtObj.mjOBJ_BODY,
                                 name1="leg", name2="world")
        park_z = z.platform - pl.thickness / 2 + pl.lock_gap     # the leg's world height, the plate at rest
        park.data[:11] = [0, 0, 0, 0, 0, -park_z, 1, 0, 0, 0, 1]  # anchor, pose of the world in the leg, torquescale
        park.solref = [1e-3, 1.0]                                # stiff: the leg sags 0.7 um under its weight (measured)


def _hla(spec, rig: Rig, z: _Heights) -> None:
    """The HLA's rod and cylinder, their attachments and the stroke limit."""
    hla = rig.hla
    rod_len = cyl_len = hla.cylinder_length
    rod = spec.body("hla_rod")
    rod.pos = [0, 0, z.rod]
    rod.mass = hla.rod_mass
    rod.ipos = [0, 0, rod_len / 2]
    rod.inertia = _box_inertia(hla.rod_mass, 0.05, 0.05, rod_len)
    spec.geom("rod_shaft").pos = [0, 0, rod_len / 2]
    spec.geom("rod_shaft").size = [0.3 * hla.bore_diameter, rod_len / 2, 0]
    cyl = spec.body("hla_cylinder")
    cyl.pos = [0, 0, z.cylinder_top]
    cyl.mass = hla.cylinder_mass
    cyl.ipos = [0, 0, -cyl_len / 2]
    cyl.inertia = _box_inertia(hla.cylinder_mass, 0.15, 0.15, cyl_len)
    spec.geom("cylinder_barrel").pos = [0, 0, -cyl_len / 2]
    spec.geom("cylinder_barrel").size = [0.9 * hla.bore_diameter, cyl_len / 2, 0]
    spec.joint("cylinder_mount").stiffness = [hla.cylinder_attachment_stiffness, 0, 0]
    spec.joint("cylinder_mount").damping = [hla.cylinder_attachment_damping, 0, 0]
    att = spec.tendon("rod_attachment")
    att.stiffness = [hla.rod_attachment_stiffness, 0, 0]
    att.damping = [hla.rod_attachment_damping, 0, 0]
    spec.tendon("hla_stroke").range = [-hla.stroke / 2, hla.stroke / 2]


def _frame(spec, rig: Rig, z: _Heights) -> None:
    """The frame around the stack (visual: columns clear of the drum, crossbeam, base under the disks)."""
    R = rig.drum.diameter / 2
    half_h = z.beam / 2
    col_x = max(0.85, R + 0.25)
    for name, sx, sy in (("front_left", 1, 1), ("front_right", 1, -1), ("back_left", -1, 1), ("back_right", -1, -1)):
        g = spec.geom(f"frame_column_{name}")
        g.pos = [sx * col_x, sy * 0.65, half_h]
        g.size = [0.08, 0.08, half_h]
    spec.geom("frame_crossbeam").pos = [0, 0, z.beam]
    spec.geom("frame_crossbeam").size = [col_x + 0.1, 0.75, 0.08]
    fly_x = R + rig.inertia_disks.diameter / 2 + 0.3
    spec.geom("frame_base").size = [max(col_x, fly_x + rig.inertia_disks.diameter / 2) + 0.2, 1.0, 0.05]
    spec.geom("frame_base").pos = [-(fly_x + rig.inertia_disks.diameter / 2 - col_x) / 2, 0, 0.05]


def _inertia_disks(spec, rig: Rig, z: _Heights) -> None:
    """The inertia disks on the geared flywheel (none: the flywheel, its gearbox and housing removed)."""
    disks = rig.inertia_disks
    R = rig.drum.diameter / 2
    fly = spec.body("inertia_disks")
    for g in [g for g in fly.geoms if g.name.startswith("inertia_disk_")]:
        spec.delete(g)
    if disks.count == 0:
        spec.delete(spec.equality("gearbox"))
        spec.delete(fly)
        spec.delete(spec.geom("gearbox_housing"))
        return
    rd = disks.diameter / 2
    fly.pos = [-(R + rd + 0.3), 0, z.drum]
    fly.mass = disks.count * disks.mass_each
    stack = disks.count * disks.thickness + (disks.count - 1) * DISK_SPACING
    fly.inertia = _spin_inertia(fly.mass, disks.count * disks.inertia_each, stack)
    steel = spec.geom("drum_shell").rgba
    for i in range(disks.count):
        y = -stack / 2 + disks.thickness / 2 + i * (disks.thickness + DISK_SPACING)
        fly.add_geom(name=f"inertia_disk_{i + 1}", type=GEOM.mjGEOM_CYLINDER, size=[rd, disks.thickness / 2, 0],
                     pos=[0, y, 0], quat=[0.70710678, -0.70710678, 0, 0], contype=0, conaffinity=0,
                     rgba=steel, density=0)
    spec.geom("flywheel_shaft").size = [0.06, stack / 2 + 0.15, 0]
    spec.geom("flywheel_mark").pos = [0.83 * rd, 0, 0]
    spec.geom("flywheel_mark").size = [0.08, stack / 2 + 0.01, 0.02]
    spec.joint("flywheel_spin").damping = [disks.bearing_damping, 0, 0]
    eq = spec.equality("gearbox")
    eq.data[:5] = [0.0, disks.gear_ratio, 0.0, 0.0, 0.0]
    eq.solref = [disks.gearbox_time_constant, 1.0]
    box = spec.geom("gearbox_housing")
    box.pos = [fly.pos[0] / 2, max(rig.drum.width / 2 + 0.5, stack / 2 + 0.3), z.drum]
    box.size = [abs(fly.pos[0]) / 2, 0.1, 0.2]


def build_model(rig: Rig) -> mujoco.MjModel:
    model = build_spec(rig).compile()
    ten = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, "tire_slip")
    adr = model.tendon_adr[ten]
    model.wrap_prm[adr] = rig.wheel.diameter / 2      # v_wheel = r * omega_w
    model.wrap_prm[adr + 1] = -rig.drum.diameter / 2  # v_drum  = R * omega_d
    return model


# ---------------------------------------------------------------------------------------------------

#: qpos/qvel slots of the kernel's index array, in this order
JOINTS = ("cylinder_mount", "rod_slide", "platform_slide", "leg_mount", "shock_stroke", "wheel_spin", "drum_spin")
#: actuator slots of the kernel's index array, in this order
ACTUATORS = ("hla_force", "shock_absorber_force", "tire_normal_force", "tire_traction", "wheel_rolling_resistance",
             "brake_torque", "drum_rolling_resistance", "drum_motor")


@dataclass(frozen=True)
class RigAdapter:
    """Addresses of the rig's named elements in one compiled model, resolved once."""

    model: mujoco.MjModel
    qpos_adr: np.ndarray          # int64, one per JOINTS
    dof_adr: np.ndarray           # int64, one per JOINTS
    ctrl_adr: np.ndarray          # int64, one per ACTUATORS
    tire_slip_tendon: int
    tire_slip_wrap: int           # wrap_prm address of the wheel coefficient (r_eff)
    flywheel_qpos: int            # -1 when the rig has no inertia disks
    flywheel_dof: int
    body_ids: dict[str, int]

    @classmethod
    def resolve(cls, model: mujoco.MjModel) -> RigAdapter:
        def obj(kind, name):
            i = mujoco.mj_name2id(model, kind, name)
            if i < 0:
                raise KeyError(f"MJCF element '{name}' not found in the rig model")
            return i

        joints = [obj(mujoco.mjtObj.mjOBJ_JOINT, n) for n in JOINTS]
        acts = [obj(mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in ACTUATORS]
        ten = obj(mujoco.mjtObj.mjOBJ_TENDON, "tire_slip")
        fly = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "flywheel_spin")
        bodies = {n: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in MOVING_BODIES}
        return cls(
            model=model,
            qpos_adr=np.array([model.jnt_qposadr[j] for j in joints], dtype=np.int64),
            dof_adr=np.array([model.jnt_dofadr[j] for j in joints], dtype=np.int64),
            ctrl_adr=np.array(acts, dtype=np.int64),
            tire_slip_tendon=ten,
            tire_slip_wrap=int(model.tendon_adr[ten]),
            flywheel_qpos=int(model.jnt_qposadr[fly]) if fly >= 0 else -1,
            flywheel_dof=int(model.jnt_dofadr[fly]) if fly >= 0 else -1,
            body_ids={n: i for n, i in bodies.items() if i >= 0},
        )

    def joint(self, name: str) -> int:
        """Slot of a joint in the kernel's index arrays."""
        return JOINTS.index(name)

    def moving_mass(self) -> float:
        """Mass the HLA carries when the wheel is off the drum: rod, platform, leg, axle, wheel [kg]."""
        return float(sum(self.model.body_mass[self.body_ids[n]] for n in ("hla_rod", "platform", "leg", "axle", "wheel")))

    def set_state(self, data: mujoco.MjData, positions: dict[str, float], *, drum_speed: float,
                  gear_ratio: float) -> None:
        """Joint positions by name (reference-pose coordinates), drum and geared disks at `drum_speed`."""
        mujoco.mj_resetData(self.model, data)
        for name, value in positions.items():
            data.qpos[self.qpos_adr[self.joint(name)]] = value
        data.qvel[self.dof_adr[self.joint("drum_spin")]] = drum_speed
        if self.flywheel_dof >= 0:
            data.qvel[self.flywheel_dof] = gear_ratio * drum_speed
        mujoco.mj_forward(self.model, data)

    def set_initial_state(self, data: mujoco.MjData, *, gap: float, drum_speed: float, gear_ratio: float) -> None:
        """Platform and rod lifted by `gap` (m), drum (and geared disks) spinning at `drum_speed` (rad/s)."""
        self.set_state(data, {"platform_slide": gap, "rod_slide": gap}, drum_speed=drum_speed, gear_ratio=gear_ratio)
