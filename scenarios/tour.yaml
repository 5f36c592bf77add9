# Every maneuver once, then two waypoints (the example of the scenario schema).
geometry: {a: 1.0, b: 5.0, l: 5.0}
fluid: {mu: 1.0}
initial: {position: [0, 0, 0], quaternion: [1, 0, 0, 0]}
program:
  kind: maneuvers
  nu_s: 1.0            # body-link speed during strokes
  nu_disk: 1.0         # disk angular speed during re-orientations
  steps:
    - {maneuver: direct, cycles: 2, stroke: 2.0}
    - {maneuver: transverse, cycles: 2, stroke: 2.0, theta0: 0.9553}
    - {maneuver: yaw, cycles: 1, stroke: 2.0}
    - {maneuver: roll, cycles: 1, stroke: 2.0, theta0: 0.6}
    - {maneuver: pitch, revolutions: 0.5}
    - {waypoints: [[10, 0, 0], [10, 10, 5]], tolerance: 0.5}
output: {samples_per_period: 8}
