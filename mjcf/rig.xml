<!--
  E-LISA iron bird: the rig's mechanics (docs/design.md §3). z up, x along the drum surface motion, SI units.
  Values here are the baseline's; elisa_twin/model/mujoco_rig.py rebuilds positions, masses, inertias,
  stiffnesses and the inertia-disk stack from the rig parameters with mujoco.MjSpec (never by copying
  this file). mjcf/README.md gives the source of every number.

  Kinematic tree (all slides vertical):
    world ─ hla_cylinder   (slide cylinder_mount: attachment to the frame, stiffness/damping, eq. 6)
          ─ hla_rod        (slide rod_slide; tendon rod_attachment to the platform, eq. 5 and 7)
          ─ platform       (slide platform_slide: guides with Coulomb friction and viscous drag)
              └ leg        (slide leg_mount: leg attachment to the platform, eq. 7-8)
                  └ axle   (slide shock_stroke: s >= 0 compression, end-stops at 0 and stroke_max)
                      └ wheel (hinge wheel_spin, positive when rolling on the drum)
          ─ drum           (hinge drum_spin, positive when the top surface moves +x)
          ─ inertia_disks  (hinge flywheel_spin = gear_ratio * drum_spin, equality gearbox)
  Forces computed in Python enter through named motor actuators; MuJoCo contact is off (the tire
  force is computed, eq. 8-10).
-->
<mujoco model="elisa_rig">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="1e-4" integrator="implicitfast" gravity="0 0 -9.80665">
    <flag contact="disable"/>
  </option>
  <visual>
    <global offwidth="1280" offheight="720"/>
  </visual>

  <default>
    <default class="rig">
      <geom contype="0" conaffinity="0" density="0" group="0"/>
      <joint armature="0"/>
      <motor ctrllimited="false" forcelimited="false"/>
      <default class="steel">
        <geom rgba="0.55 0.57 0.60 1"/>
      </default>
      <default class="frame">
        <geom rgba="0.20 0.35 0.60 1"/>
      </default>
      <default class="hydraulic">
        <geom rgba="0.80 0.65 0.15 1"/>
      </default>
      <default class="gear">
        <geom rgba="0.35 0.35 0.38 1"/>
      </default>
      <default class="rubber">
        <geom rgba="0.08 0.08 0.08 1"/>
      </default>
      <default class="mark">
        <geom rgba="0.95 0.95 0.95 1"/>
      </default>
      <default class="brake">
        <geom rgba="0.70 0.20 0.15 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <light name="key_light" pos="3 -4 7" dir="-0.4 0.5 -0.8" directional="true"/>
    <camera name="side" pos="-0.6 -9.5 2.6" xyaxes="1 0 0 0 0 1"/>
    <camera name="front" pos="9.0 0 2.6" xyaxes="0 1 0 0 0 1"/>

    <!-- static frame: base, columns, crossbeam and the two guide rails -->
    <geom name="frame_base" class="frame" type="box" pos="0 0 0.05" size="1.8 1.0 0.05"/>
    <geom name="frame_column_front_left" class="frame" type="box" pos="0.85 0.65 2.4" size="0.08 0.08 2.35"/>
    <geom name="frame_column_front_right" class="frame" type="box" pos="0.85 -0.65 2.4" size="0.08 0.08 2.35"/>
    <geom name="frame_column_back_left" class="frame" type="box" pos="-0.85 0.65 2.4" size="0.08 0.08 2.35"/>
    <geom name="frame_column_back_right" class="frame" type="box" pos="-0.85 -0.65 2.4" size="0.08 0.08 2.35"/>
    <geom name="frame_crossbeam" class="frame" type="box" pos="0 0 4.7" size="0.95 0.75 0.08"/>
    <geom name="guide_rail_left" class="steel" type="box" pos="0 0.47 3.4" size="0.03 0.03 1.0"/>
    <geom name="guide_rail_right" class="steel" type="box" pos="0 -0.47 3.4" size="0.03 0.03 1.0"/>
    <geom name="drum_pedestal_left" class="frame" type="box" pos="0 0.55 0.6" size="0.2 0.12 0.5"/>
    <geom name="drum_pedestal_right" class="frame" type="box" pos="0 -0.55 0.6" size="0.2 0.12 0.5"/>

    <body name="hla_cylinder" pos="0 0 4.5" childclass="rig">
      <joint name="cylinder_mount" type="slide" axis="0 0 1" stiffness="1.5e8" damping="1.5e4"/>
      <inertial pos="0 0 -0.45" mass="150" diaginertia="10 10 0.25"/>
      <geom name="cylinder_barrel" class="hydraulic" type="cylinder" pos="0 0 -0.45" size="0.07 0.45"/>
      <geom name="servovalve_block" class="hydraulic" type="box" pos="0.1 0 -0.2" size="0.05 0.06 0.12"/>
    </body>

    <body name="hla_rod" pos="0 0 3.28" childclass="rig">
      <joint name="rod_slide" type="slide" axis="0 0 1"/>
      <inertial pos="0 0 0.45" mass="45" diaginertia="3.1 3.1 0.02"/>
      <geom name="rod_shaft" class="steel" type="cylinder" pos="0 0 0.45" size="0.025 0.45"/>
      <geom name="load_cell" class="gear" type="cylinder" pos="0 0 0.04" size="0.05 0.04"/>
      <site name="load_cell_site" pos="0 0 0.04"/>
    </body>

    <body name="platform" pos="0 0 3.24" childclass="rig">
      <joint name="platform_slide" type="slide" axis="0 0 1" range="-0.5 0.3" frictionloss="150" damping="500"/>
      <inertial pos="0 0 0" mass="350" diaginertia="20 30 45"/>
      <geom name="platform_plate" class="steel" type="box" size="0.5 0.4 0.04"/>
      <geom name="guide_carriage_left" class="gear" type="box" pos="0 0.47 0" size="0.06 0.05 0.06"/>
      <geom name="guide_carriage_right" class="gear" type="box" pos="0 -0.47 0" size="0.06 0.05 0.06"/>

      <body name="leg" pos="0 0 -0.04">
        <joint name="leg_mount" type="slide" axis="0 0 1" stiffness="5e7" damping="4.7e3"/>
        <inertial pos="0 0 -0.2" mass="45" diaginertia="1.5 1.5 0.1"/>
        <geom name="leg_trunnion" class="steel" type="box" pos="0 0 -0.04" size="0.12 0.1 0.04"/>
        <geom name="strut_cylinder" class="steel" type="cylinder" pos="0 0 -0.24" size="0.055 0.2"/>

        <body name="axle" pos="0 0 -0.75">
          <joint name="shock_stroke" type="slide" axis="0 0 1" range="0 0.2" solreflimit="0.001 1"/>
          <inertial pos="0 0 0.2" mass="22" diaginertia="0.5 0.5 0.05"/>
          <geom name="piston_tube" class="steel" type="cylinder" pos="0 0 0.3" size="0.045 0.3"/>
          <geom name="axle_shaft" class="steel" type="cylinder" pos="0 0 0" zaxis="0 1 0" size="0.03 0.11"/>
          <geom name="brake_housing" class="brake" type="cylinder" pos="0 0.1 0" zaxis="0 1 0" size="0.14 0.025"/>
          <site name="axle_center" pos="0 0 0"/>

          <body name="wheel" pos="0 0 0">
            <joint name="wheel_spin" type="hinge" axis="0 -1 0" damping="0.05"/>
            <inertial pos="0 0 0" mass="18" diaginertia="0.35 0.6 0.35"/>
            <geom name="tire" class="rubber" type="cylinder" zaxis="0 1 0" size="0.25 0.085"/>
            <geom name="wheel_hub" class="steel" type="cylinder" zaxis="0 1 0" size="0.14 0.09"/>
            <geom name="wheel_mark" class="mark" type="box" pos="0.19 0 0" size="0.05 0.092 0.015"/>
          </body>
        </body>
      </body>
    </body>

    <body name="drum" pos="0 0 1.2" childclass="rig">
      <joint name="drum_spin" type="hinge" axis="0 1 0" damping="2.0"/>
      <inertial pos="0 0 0" mass="2200" diaginertia="1000 1750 1000"/>
      <geom name="drum_shell" class="steel" type="cylinder" zaxis="0 1 0" size="1.0 0.25"/>
      <geom name="drum_mark" class="mark" type="box" pos="0.9 0 0" size="0.1 0.255 0.03"/>
      <geom name="drum_shaft" class="gear" type="cylinder" zaxis="0 1 0" size="0.08 0.6"/>
    </body>

    <body name="inertia_disks" pos="-2.0 0 1.2" childclass="rig">
      <joint name="flywheel_spin" type="hinge" axis="0 1 0" damping="0.3"/>
      <inertial pos="0 0 0" mass="1112" diaginertia="150 200 150"/>
      <geom name="flywheel_shaft" class="gear" type="cylinder" zaxis="0 1 0" size="0.06 0.45"/>
      <geom name="inertia_disk_1" class="steel" type="cylinder" pos="0 -0.2 0" zaxis="0 1 0" size="0.6 0.0155"/>
      <geom name="inertia_disk_2" class="steel" type="cylinder" pos="0 -0.07 0" zaxis="0 1 0" size="0.6 0.0155"/>
      <geom name="inertia_disk_3" class="steel" type="cylinder" pos="0 0.07 0" zaxis="0 1 0" size="0.6 0.0155"/>
      <geom name="inertia_disk_4" class="steel" type="cylinder" pos="0 0.2 0" zaxis="0 1 0" size="0.6 0.0155"/>
      <geom name="flywheel_mark" class="mark" type="box" pos="0.5 0 0" size="0.08 0.23 0.02"/>
    </body>
    <geom name="gearbox_housing" class="gear" type="box" pos="-1.0 0.75 1.2" size="0.9 0.12 0.2"/>
  </worldbody>

  <equality>
    <joint name="gearbox" joint1="flywheel_spin" joint2="drum_spin" polycoef="0 2.5 0 0 0" solref="0.001 1"/>
  </equality>

  <tendon>
    <fixed name="hla_stroke" range="-0.3 0.3">
      <joint joint="cylinder_mount" coef="1"/>
      <joint joint="rod_slide" coef="-1"/>
    </fixed>
    <fixed name="rod_attachment" stiffness="1.5e8" damping="8.2e3" springlength="0">
      <joint joint="rod_slide" coef="1"/>
      <joint joint="platform_slide" coef="-1"/>
    </fixed>
    <fixed name="tire_slip">
      <joint joint="wheel_spin" coef="0.25"/>
      <joint joint="drum_spin" coef="-1.0"/>
    </fixed>
  </tendon>

  <actuator>
    <motor name="hla_force" class="rig" tendon="hla_stroke" gear="1"/>
    <motor name="shock_absorber_force" class="rig" joint="shock_stroke" gear="-1"/>
    <motor name="tire_normal_force" class="rig" site="axle_center" gear="0 0 1 0 0 0"/>
    <motor name="tire_traction" class="rig" tendon="tire_slip" gear="1"/>
    <motor name="wheel_rolling_resistance" class="rig" joint="wheel_spin" gear="1"/>
    <motor name="brake_torque" class="rig" joint="wheel_spin" gear="1"/>
    <motor name="drum_rolling_resistance" class="rig" joint="drum_spin" gear="1"/>
    <motor name="drum_motor" class="rig" joint="drum_spin" gear="1"/>
  </actuator>

  <sensor>
    <tendonpos name="hla_stroke_sensor" tendon="hla_stroke"/>
    <jointpos name="platform_z_sensor" joint="platform_slide"/>
    <jointpos name="shock_stroke_sensor" joint="shock_stroke"/>
    <jointvel name="wheel_speed_sensor" joint="wheel_spin"/>
    <jointvel name="drum_speed_sensor" joint="drum_spin"/>
  </sensor>
</mujoco>
