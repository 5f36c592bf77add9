# Direct strokes along +X2, parallel to the wall at X1 = 15, with the disks D1 and D3 half a radius from it:
# the wall's drag on the near disks turns the swimmer.
scene: wall
fluid: {model: disk_walls}
initial: {position: [8.5, 0, 0], quaternion: [0.7071067811865476, 0, 0, 0.7071067811865476]}
program:
  kind: maneuvers
  nu_s: 1.0
  nu_disk: 1.0
  steps:
    - {maneuver: direct, cycles: 20, stroke: 3.0}
output: {samples_per_period: 4}
