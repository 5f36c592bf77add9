# Transverse strokes into the corner of scene_corner.xml (walls X1 = 14 and X3 = -10), at 45 degrees to both.
scene: corner
fluid: {model: disk_walls}
initial: {position: [0, 0, 0], rpy: [0, 2.356194490192345, 0]}
program:
  kind: maneuvers
  nu_s: 1.0
  nu_disk: 1.0
  steps:
    - {maneuver: transverse, cycles: 60, stroke: 3.0}
output: {samples_per_period: 4}
