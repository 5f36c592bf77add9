# The swimmer lying parallel to the wall X1 = 15, three radii from it (its I-frame in the wall's plane:
# body x3 along world +X1), direct strokes along -X3, in Stokes flow with Blake's images (fluid.model
# stokes). The disks' interactions through the wall pull it toward the wall during each stroke (about a
# tenth of its forward speed), and the turning disks of the re-orientation phases, which the isolated-disk
# models ignore, move it too: over the 20 cycles it ends 0.09 a farther from the wall, 0.1 a sideways and
# 4.5 % farther along than with fluid.model walls.
scene: wall
fluid: {model: stokes}
initial: {position: [12, 0, 0], quaternion: [0.7071067811865476, 0, 0.7071067811865476, 0]}
program:
  kind: maneuvers
  nu_s: 1.0
  nu_disk: 1.0
  steps:
    - {maneuver: direct, cycles: 20, stroke: 2.5}
output: {samples_per_period: 4}
