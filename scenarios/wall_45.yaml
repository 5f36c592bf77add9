# Transverse strokes towards the plane wall at X1 = 15 at 45 degrees (x3 along (X1 + X2) / sqrt 2).
scene: wall
fluid: {model: disk_walls}
initial: {position: [0, 0, 0], rpy: [0, 1.5707963267948966, 0.7853981633974483]}
program:
  kind: maneuvers
  nu_s: 1.0
  nu_disk: 1.0
  steps:
    - {maneuver: transverse, cycles: 40, stroke: 3.0}
output: {samples_per_period: 4}
