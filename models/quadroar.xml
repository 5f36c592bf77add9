<!--
  The Quadroar (Jalali, Alam & Mousavi): an I-shaped frame whose body link is a linear actuator, and four
  disks that turn about the flange axes. This is the paper's model, a = 1, b = l = 5, in its own file;
  scenes (scene.xml, ...) include it. Other geometries are made from this file by quadroar_mj.mj.build
  (MjSpec edits by name), never by copies.

  Body frame: x1 along the body link, x2 along the flanges, x3 normal to the I-frame. Disk n sits at
  (+-(l + s), +-b, 0): D1 (+, +), D2 (+, -), D3 (-, +), D4 (-, -). Each disk turns about +x2 by th_n;
  th_n = 0 puts it in the I-frame plane (normal along x3). Both slides read +s: the front flange moves by
  +s, the rear one by -s, so the frame centre stays put.

  The fluid: the engine plugin quadroar.lowre (quadroar_mj's native library; `import mujoco` loads it
  wherever quadroar_mj is installed) gives the disk-centre sites D1..D4, whose size is the disk radius,
  the paper's free-space disk drag, and matches the disks' inertia to it and to the time step, so that
  this file swims as it is in any MuJoCo host that has loaded the plugin:
      python -m mujoco.viewer --mjcf models/quadroar.xml
  (move the servo sliders D1..D4 and body_slide_*). quadroar_mj itself reads this file without that
  declaration and attaches each run's own fluid (quadroar_mj.mj.build). The masses written here are tiny
  on purpose: the swimmer lives in the inertia-negligible (Stokes) regime.
-->
<mujoco model="quadroar">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.1963495408" integrator="implicitfast" gravity="0 0 0" density="0" viscosity="0"/>

  <extension>
    <plugin plugin="quadroar.lowre">
      <instance name="fluid">
        <config key="viscosity" value="1"/>
        <config key="disks" value="D1 D2 D3 D4"/>
        <config key="inertia" value="matched"/>
      </instance>
    </plugin>
  </extension>

  <default>
    <default class="quadroar">
      <geom contype="0" conaffinity="0" group="2"/>
      <site group="4"/>
      <general ctrllimited="false" forcelimited="false"/>
      <default class="frame">
        <geom type="capsule" size="0.12" mass="0.00025" rgba="0.55 0.57 0.6 1"/>
      </default>
      <default class="slide">
        <joint type="slide" axis="1 0 0" range="-2 5"/>
      </default>
      <default class="disk">
        <joint type="hinge" axis="0 1 0" limited="false"/>
        <geom type="cylinder" size="1 0.05" mass="0.001"/>
        <site type="sphere" size="1"/>
      </default>
      <!-- Collision geometry (group 3, massless): collides only with geoms of conaffinity 2, the walls of
           walls.xml, never with itself. Its margin is the contact skin (quadroar_mj.mj.build sets it from
           mujoco.contact_margin); the walls' contact parameters take precedence. -->
      <default class="collision">
        <geom group="3" contype="2" conaffinity="0" mass="0" rgba="0.5 0.5 0.5 0.3" margin="0.25" condim="1"/>
      </default>
      <default class="disk_marker">
        <geom type="box" size="0.45 0.06 0.052" mass="0" rgba="1 1 1 1"/>
      </default>
      <default class="servo">
        <general gainprm="100" biastype="affine" biasprm="0 -100 -1000"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="frame" childclass="quadroar">
      <freejoint name="root"/>
      <site name="frame_centre" size="0.1"/>
      <camera name="track" mode="trackcom" pos="12 -17 10" xyaxes="0.82 0.57 0 -0.29 0.42 0.86" fovy="45"/>
      <geom name="body_link" class="frame" fromto="-1.25 0 0 1.25 0 0" size="0.2"/>
      <geom name="body_link_collision" class="collision" type="capsule" fromto="-1.25 0 0 1.25 0 0" size="0.2"/>
      <body name="front_flange" pos="5 0 0">
        <joint name="body_slide_front" class="slide"/>
        <site name="front_flange" size="0.1"/>
        <geom name="front_flange" class="frame" fromto="0 -4 0 0 4 0"/>
        <geom name="front_flange_collision" class="collision" type="capsule" fromto="0 -4 0 0 4 0" size="0.12"/>
        <body name="D1" pos="0 5 0">
          <joint name="D1_hinge" class="disk"/>
          <geom name="D1" class="disk" rgba="0.85 0.2 0.2 1"/>
          <geom name="D1_marker" class="disk_marker" pos="0.5 0 0"/>
          <geom name="D1_collision" class="collision" type="cylinder" size="1 0.05"/>
          <site name="D1" class="disk"/>
        </body>
        <body name="D2" pos="0 -5 0">
          <joint name="D2_hinge" class="disk"/>
          <geom name="D2" class="disk" rgba="0.2 0.7 0.25 1"/>
          <geom name="D2_marker" class="disk_marker" pos="0.5 0 0"/>
          <geom name="D2_collision" class="collision" type="cylinder" size="1 0.05"/>
          <site name="D2" class="disk"/>
        </body>
      </body>
      <body name="rear_flange" pos="-5 0 0">
        <joint name="body_slide_rear" class="slide" axis="-1 0 0"/>
        <site name="rear_flange" size="0.1"/>
        <geom name="rear_flange" class="frame" fromto="0 -4 0 0 4 0"/>
        <geom name="rear_flange_collision" class="collision" type="capsule" fromto="0 -4 0 0 4 0" size="0.12"/>
        <body name="D3" pos="0 5 0">
          <joint name="D3_hinge" class="disk"/>
          <geom name="D3" class="disk" rgba="0.2 0.4 0.9 1"/>
          <geom name="D3_marker" class="disk_marker" pos="0.5 0 0"/>
          <geom name="D3_collision" class="collision" type="cylinder" size="1 0.05"/>
          <site name="D3" class="disk"/>
        </body>
        <body name="D4" pos="0 -5 0">
          <joint name="D4_hinge" class="disk"/>
          <geom name="D4" class="disk" rgba="0.95 0.6 0.1 1"/>
          <geom name="D4_marker" class="disk_marker" pos="0.5 0 0"/>
          <geom name="D4_collision" class="collision" type="cylinder" size="1 0.05"/>
          <site name="D4" class="disk"/>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- The telescopic body link, drawn between the flanges at any stroke (visual only: no stiffness,
       damping or limits, so it adds no force). -->
  <tendon>
    <spatial name="body_link" width="0.1" rgba="0.7 0.72 0.75 1">
      <site site="front_flange"/>
      <site site="rear_flange"/>
    </spatial>
  </tendon>

  <!-- Shape servos: force = kp (q_ref - q) + kv (q_ref' - q') with ctrl = q_ref + (kv / kp) q_ref'.
       The kv part is damping: integrated implicitly (implicitfast) with light inertia, and with matched
       inertia explicitly on a joint armature kv dt (see quadroar_mj.mj.regime). quadroar_mj.mj.build sets kp, kv
       for each run. -->
  <actuator>
    <general name="body_slide_front" class="servo" joint="body_slide_front"/>
    <general name="body_slide_rear" class="servo" joint="body_slide_rear"/>
    <general name="D1" class="servo" joint="D1_hinge"/>
    <general name="D2" class="servo" joint="D2_hinge"/>
    <general name="D3" class="servo" joint="D3_hinge"/>
    <general name="D4" class="servo" joint="D4_hinge"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0 0 0 1 0 0 0 0 0 0 0 0 0"/>
  </keyframe>
</mujoco>
