<!-- The Quadroar in a corner: walls at X1 = 14 and X3 = -10 meeting along a line (see scene_wall.xml). -->
<mujoco model="quadroar corner">
  <include file="scene.xml"/>
  <include file="walls.xml"/>

  <worldbody>
    <geom name="wall_x" class="wall" pos="14 0 -10" zaxis="-1 0 0" size="30 30 5"/>
    <geom name="wall_z" class="wall" pos="14 0 -10" zaxis="0 0 1" size="30 30 5"/>
  </worldbody>
</mujoco>
