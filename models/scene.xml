<!-- The Quadroar in a floor-free tank of fluid: lights, cameras and a visual-only tank around the swimmer.
     The fluid itself is attached by quadroar_mj (see models/quadroar_free_space.xml for the viewer). -->
<mujoco model="quadroar scene">
  <include file="quadroar.xml"/>

  <statistic center="0 0 0" extent="20"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.35 0.35 0.35" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <global azimuth="-60" elevation="-25" offwidth="1280" offheight="720"/>
    <quality shadowsize="2048"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.35 0.55 0.7" rgb2="0.05 0.1 0.18" width="512" height="3072"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.1 0.2 0.3" rgb2="0.2 0.3 0.4" width="512" height="512"
             mark="edge" markrgb="0.3 0.45 0.55"/>
    <material name="tank" texture="grid" texrepeat="8 8" reflectance="0" rgba="1 1 1 0.35"/>
  </asset>

  <worldbody>
    <light name="key" pos="0 -30 40" dir="0 0.6 -0.8" directional="true" diffuse="0.6 0.6 0.6"/>
    <light name="fill" pos="30 30 20" dir="-0.6 -0.6 -0.4" directional="true" diffuse="0.25 0.25 0.3"/>
    <!-- The tank's bottom, far below the swimmer and without collision: a visual reference only. The third
         size is the grid spacing the renderer draws the plane with: a fine one costs 3x the frame rate. -->
    <geom name="tank_bottom" type="plane" size="80 80 8" pos="0 0 -40" material="tank" contype="0"
          conaffinity="0" group="1"/>
    <camera name="overview" pos="30 -45 30" xyaxes="0.83 0.55 0 -0.3 0.45 0.84" fovy="45"/>
    <camera name="side" pos="0 -60 0" xyaxes="1 0 0 0 0 1" fovy="40"/>
  </worldbody>
</mujoco>
