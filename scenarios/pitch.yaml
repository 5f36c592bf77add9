# Pitch about x2: all disks turn together with the body link at rest (eq. Omega2-pitch).
geometry: {a: 1.0, b: 5.0, l: 5.0}
fluid: {mu: 1.0}
initial: {position: [0, 0, 0], quaternion: [1, 0, 0, 0]}
program:
  kind: maneuvers
  nu_s: 1.0            # body-link speed during strokes
  nu_disk: 1.0         # disk angular speed during re-orientations
  steps:
    - {maneuver: pitch, revolutions: 1.0}
    - {maneuver: pitch, revolutions: -0.5}
output: {samples_per_period: 8}
