<!--
  The three-sphere swimmer of Najafi and Golestanian (Phys. Rev. E 69, 062901, 2004) in MuJoCo, with the
  fluid of quadroar_mj's engine plugin: three spheres of radius 0.1 on one line, joined by two arms of
  mean length 10 that two slide servos lengthen and shorten out of phase. The spheres' Stokes drag and
  their Rotne-Prager-Yamakawa interactions come from quadroar.lowre; it also matches each sphere's mass
  to its drag and the time step (inertia: matched), so that the explicit force stays stable while the
  swimmer stays in the inertia-negligible regime (Stokes number ~ omega dt = 0.006).

  Drive it with ctrl = u(t) + (kv / kp) u'(t) on each arm (examples/three_spheres.py does), or move
  the sliders in the viewer:
      python -m mujoco.viewer --mjcf examples/three_spheres.xml
  With interactions "none" it does not swim at all: the scallop theorem's cousin for drag without
  interactions (the spheres' centre of resistance stays put).
-->
<mujoco model="three-sphere swimmer">
  <option timestep="0.001" integrator="implicitfast" gravity="0 0 0" density="0" viscosity="0"/>

  <extension>
    <plugin plugin="quadroar.lowre">
      <instance name="fluid">
        <config key="viscosity" value="1"/>
        <config key="spheres" value="S1 S2 S3"/>
        <config key="interactions" value="rpy"/>
        <config key="inertia" value="matched"/>
      </instance>
    </plugin>
  </extension>

  <default>
    <geom type="sphere" size="0.1" contype="0" conaffinity="0" rgba="0.3 0.5 0.9 1"/>
    <site type="sphere" size="0.1" group="4"/>
    <joint type="slide" axis="1 0 0" limited="false"/>
    <!-- force = kp (ctrl - q) - kv q'; kv is integrated implicitly (implicitfast) -->
    <general gainprm="5000" biastype="affine" biasprm="0 -5000 -10" ctrllimited="false"/>
  </default>

  <worldbody>
    <light pos="0 0 20" dir="0 0 -1"/>
    <body name="middle">
      <freejoint/>
      <geom name="S2"/>
      <site name="S2"/>
      <body name="left" pos="-10 0 0">
        <joint name="arm1" axis="-1 0 0"/>
        <geom name="S1" rgba="0.9 0.3 0.3 1"/>
        <site name="S1"/>
      </body>
      <body name="right" pos="10 0 0">
        <joint name="arm2"/>
        <geom name="S3" rgba="0.3 0.8 0.3 1"/>
        <site name="S3"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <general name="arm1" joint="arm1"/>
    <general name="arm2" joint="arm2"/>
  </actuator>
</mujoco>
