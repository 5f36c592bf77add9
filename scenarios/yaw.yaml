# Yaw about x3 (paper Fig. 3, Appendix A's D_yaw).
geometry: {a: 1.0, b: 5.0, l: 5.0}
fluid: {mu: 1.0}
initial: {position: [0, 0, 0], quaternion: [1, 0, 0, 0]}
program:
  kind: maneuvers
  nu_s: 1.0            # body-link speed during strokes
  nu_disk: 1.0         # disk angular speed during re-orientations
  steps:
    - {maneuver: yaw, cycles: 3, stroke: 3.0}
output: {samples_per_period: 8}
