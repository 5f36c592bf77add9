<!-- The Quadroar in a closed box tank, |X_i| < 18: six plane walls facing inwards (see scene_wall.xml). -->
<mujoco model="quadroar tank">
  <include file="scene.xml"/>
  <include file="walls.xml"/>

  <worldbody>
    <geom name="wall_x+" class="wall" rgba="0.75 0.85 0.95 0.15" pos="18 0 0" zaxis="-1 0 0" size="18 18 6"/>
    <geom name="wall_x-" class="wall" rgba="0.75 0.85 0.95 0.15" pos="-18 0 0" zaxis="1 0 0" size="18 18 6"/>
    <geom name="wall_y+" class="wall" rgba="0.75 0.85 0.95 0.15" pos="0 18 0" zaxis="0 -1 0" size="18 18 6"/>
    <geom name="wall_y-" class="wall" rgba="0.75 0.85 0.95 0.15" pos="0 -18 0" zaxis="0 1 0" size="18 18 6"/>
    <geom name="wall_z+" class="wall" rgba="0.75 0.85 0.95 0.15" pos="0 0 18" zaxis="0 0 -1" size="18 18 6"/>
    <geom name="wall_z-" class="wall" rgba="0.75 0.85 0.95 0.15" pos="0 0 -18" zaxis="0 0 1" size="18 18 6"/>
  </worldbody>
</mujoco>
