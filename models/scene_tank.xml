<!-- The Quadroar in a closed box tank, |X_i| < 18: six plane walls facing inwards (see scene_wall.xml). -->
<mujoco model="quadroar tank">
  <include file="scene.xml"/>

  <default>
    <default class="wall">
      <geom type="plane" contype="0" conaffinity="2" priority="1" solimp="0.99 0.999 0.001" solref="0.02 1"
            friction="0.2" condim="3" rgba="0.75 0.85 0.95 0.15" group="1"/>
    </default>
  </default>

  <worldbody>
    <geom name="wall_x+" class="wall" pos="18 0 0" zaxis="-1 0 0" size="18 18 6"/>
    <geom name="wall_x-" class="wall" pos="-18 0 0" zaxis="1 0 0" size="18 18 6"/>
    <geom name="wall_y+" class="wall" pos="0 18 0" zaxis="0 -1 0" size="18 18 6"/>
    <geom name="wall_y-" class="wall" pos="0 -18 0" zaxis="0 1 0" size="18 18 6"/>
    <geom name="wall_z+" class="wall" pos="0 0 18" zaxis="0 0 -1" size="18 18 6"/>
    <geom name="wall_z-" class="wall" pos="0 0 -18" zaxis="0 0 1" size="18 18 6"/>
  </worldbody>
</mujoco>
