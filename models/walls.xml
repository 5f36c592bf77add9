<!-- What every scene with walls includes: the wall geom class and the contact sensors that the MuJoCo
     backend records per step (npz arrays wall_gap and contact_force). A new scene with walls includes this
     file and adds plane geoms named wall* of class "wall", their z axis pointing into the fluid. -->
<mujoco model="walls">
  <asset>
    <texture name="wall_grid" type="2d" builtin="checker" rgb1="0.78 0.8 0.78" rgb2="0.72 0.74 0.72"
             width="256" height="256" mark="edge" markrgb="0.35 0.38 0.4"/>
    <material name="wall" texture="wall_grid" texrepeat="1 1" texuniform="true" reflectance="0" rgba="1 1 1 1"/>
  </asset>
  <default>
    <default class="wall">
      <!-- Overdamped contact for an inertia-free swimmer: frictionless (in a viscous fluid a lubricating
           film carries the load: normal force only), critically damped (no bounce), impedance ramping
           from soft to nearly hard across the swimmer's contact margin (no jitter), and taking
           precedence over the swimmer's geoms (priority). quadroar_mj.mj.build sets the swimmer's margin
           and, to match it, the solimp width and a time constant of at least 2 steps for each run.
           Walls collide with the swimmer's collision geoms only (conaffinity 2); quadroar_mj.mj.build
           compiles those contacts as contact pairs, the ones MuJoCo's search would find. -->
      <!-- Drawn solid (opaque, a grid of lines one plane-size spacing apart, the geom's third size), so
           that a video shows where the walls are; the renderer adds their normals and marks contacts. -->
      <geom type="plane" contype="0" conaffinity="2" priority="1" solimp="0.3 0.999 0.2" solref="0.02 1"
            condim="1" material="wall" group="1"/>
    </default>
  </default>

  <!-- No matching criterion: every contact (the swimmer has no self-contacts, so these are wall contacts).
       wall_gap: the smallest signed distance (negative: penetration); wall_force: the largest contact
       force, in the contact frame (normal first). -->
  <sensor>
    <contact name="wall_gap" data="found dist" reduce="mindist"/>
    <contact name="wall_force" data="found force" reduce="maxforce"/>
  </sensor>
</mujoco>
