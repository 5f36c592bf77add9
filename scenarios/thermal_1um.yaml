# A Quadroar of disk radius 1 um in water at 300 K, stroked at 10 Hz: the direct, yaw and pitch maneuvers
# with the fluid's thermal noise. Units: um, mPa s, s, so kT = 4.142 (quadroar scale --a 1um --f 10Hz gives
# it per stroke period). At this size turning still beats rotational diffusion (Pe_r of about 350).
fluid: {mu: 1.0}
thermal: {kT: 4.142, seed: 1}
program:
  kind: maneuvers
  nu_s: 50.0
  nu_disk: 62.83185307179586
  steps:
    - {maneuver: direct, cycles: 4, stroke: 2.5}
    - {maneuver: yaw, cycles: 6, stroke: 2.5}
    - {maneuver: direct, cycles: 4, stroke: 2.5}
    - {maneuver: pitch, revolutions: 1}
    - {maneuver: direct, cycles: 4, stroke: 2.5}
output: {samples_per_period: 8}
