<!-- The Quadroar in a corner: walls at X1 = 14 and X3 = -10 meeting along a line (see scene_wall.xml). -->
<mujoco model="quadroar corner">
  <include file="scene.xml"/>

  <default>
    <default class="wall">
      <geom type="plane" contype="0" conaffinity="2" priority="1" solimp="0.99 0.999 0.001" solref="0.02 1"
            friction="0.2" condim="3" rgba="0.75 0.85 0.95 0.25" group="1"/>
    </default>
  </default>

  <worldbody>
    <geom name="wall_x" class="wall" pos="14 0 -10" zaxis="-1 0 0" size="30 30 5"/>
    <geom name="wall_z" class="wall" pos="14 0 -10" zaxis="0 0 1" size="30 30 5"/>
  </worldbody>
</mujoco>
