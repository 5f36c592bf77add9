<!-- The Quadroar next to one plane wall at X1 = 15 (the fluid on X1 < 15). Walls are the geoms named
     wall*: planes whose z axis points into the fluid. They collide with the swimmer's collision geoms
     (conaffinity 2) and, with fluid.model: walls, stiffen the disks' drag near them. -->
<mujoco model="quadroar wall">
  <include file="scene.xml"/>
  <include file="walls.xml"/>

  <worldbody>
    <geom name="wall" class="wall" pos="15 0 0" zaxis="-1 0 0" size="40 40 5"/>
  </worldbody>
</mujoco>
