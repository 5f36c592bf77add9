# In the closed box tank (|X_i| < 18): direct strokes into the wall X1 = 18, then transverse strokes
# (along body x3, up) while pressed against it, into the edge it makes with the lid X3 = 18.
scene: tank
fluid: {model: disk_walls}
initial: {position: [0, 0, 0], quaternion: [1, 0, 0, 0]}
program:
  kind: maneuvers
  nu_s: 1.0
  nu_disk: 1.0
  steps:
    - {maneuver: direct, cycles: 12, stroke: 3.0}
    - {maneuver: transverse, cycles: 40, stroke: 3.0}
output: {samples_per_period: 4}
