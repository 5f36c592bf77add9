<!-- The Quadroar next to one plane wall at X1 = 15 (the fluid on X1 < 15). Walls are the geoms named
     wall*: planes whose z axis points into the fluid. They collide with the swimmer's collision geoms
     (conaffinity 2) and, with fluid.model: walls, stiffen the disks' drag near them. -->
<mujoco model="quadroar wall">
  <include file="scene.xml"/>

  <default>
    <default class="wall">
      <!-- Overdamped contact for an inertia-free swimmer: nearly hard (solimp close to 1), critically
           damped, and taking precedence over the swimmer's geoms (priority). -->
      <geom type="plane" contype="0" conaffinity="2" priority="1" solimp="0.99 0.999 0.001" solref="0.02 1"
            friction="0.2" condim="3" rgba="0.75 0.85 0.95 0.25" group="1"/>
    </default>
  </default>

  <worldbody>
    <geom name="wall" class="wall" pos="15 0 0" zaxis="-1 0 0" size="40 40 5"/>
  </worldbody>
</mujoco>
