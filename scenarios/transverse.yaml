# Transverse strokes along x3 (paper Fig. 2(b)) at the fastest th0 (cos 2 th0 = -1/5).
geometry: {a: 1.0, b: 5.0, l: 5.0}
fluid: {mu: 1.0}
initial: {position: [0, 0, 0], quaternion: [1, 0, 0, 0]}
program:
  kind: maneuvers
  nu_s: 1.0            # body-link speed during strokes
  nu_disk: 1.0         # disk angular speed during re-orientations
  steps:
    - {maneuver: transverse, cycles: 3, stroke: 2.0, theta0: 0.9553166181245093}
output: {samples_per_period: 8}
