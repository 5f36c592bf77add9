<!-- What every scene with walls includes: the wall geom class and the contact sensors that the MuJoCo
     backend records per step (npz arrays wall_gap and contact_force). A new scene with walls includes this
     file and adds plane geoms named wall* of class "wall", their z axis pointing into the fluid. -->
<mujoco model="walls">
  <default>
    <default class="wall">
      <!-- Overdamped contact for an inertia-free swimmer: frictionless (in a viscous fluid a lubricating
           film carries the load: normal force only), critically damped (no bounce), impedance ramping
           from soft to nearly hard across the swimmer's contact margin (no jitter), and taking
           precedence over the swimmer's geoms (priority). quadroar_mj.mj.build sets the swimmer's margin
           and, to match it, the solimp width and a time constant of at least 2 steps for each run.
           Walls collide with the swimmer's collision geoms only (conaffinity 2); quadroar_mj.mj.build
           compiles those contacts as contact pairs, the ones MuJoCo's search would find. -->
      <geom type="plane" contype="0" conaffinity="2" priority="1" solimp="0.3 0.999 0.2" solref="0.02 1"
            condim="1" rgba="0.75 0.85 0.95 0.25" group="1"/>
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
