# Transverse strokes (along body x3) head-on towards the plane wall at X1 = 15, with near-wall
# hydrodynamics: the swimmer is pitched by 90 degrees so that x3 points along +X1. It slows as the disks'
# resistance grows near the wall and comes to rest against it (hard contact keeps it out).
scene: wall
fluid: {model: disk_walls}
initial: {position: [0, 0, 0], rpy: [0, 1.5707963267948966, 0]}
program:
  kind: maneuvers
  nu_s: 1.0
  nu_disk: 1.0
  steps:
    - {maneuver: transverse, cycles: 30, stroke: 3.0}
output: {samples_per_period: 4}
