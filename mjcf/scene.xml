<!-- Scene for viewing the rig on its own: floor, sky and lights around rig.xml. -->
<mujoco model="elisa_rig_scene">
  <include file="rig.xml"/>
  <visual>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.6 0.6 0.6"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.75 0.75 0.75" rgb2="0.65 0.65 0.65" width="256" height="256"/>
    <material name="floor_grid" texture="grid" texrepeat="8 8"/>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.85 0.9 1" rgb2="0.4 0.5 0.6" width="256" height="256"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="6 6 0.1" material="floor_grid" contype="0" conaffinity="0"/>
  </worldbody>
</mujoco>
