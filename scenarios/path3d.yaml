# A 3D path: turn (roll, then yaw) towards each waypoint, then stroke to it; end heading along +X2.
geometry: {a: 1.0, b: 5.0, l: 5.0}
fluid: {mu: 1.0}
initial: {position: [0, 0, 0], quaternion: [1, 0, 0, 0]}
program:
  kind: maneuvers
  nu_s: 1.0            # body-link speed during strokes
  nu_disk: 1.0         # disk angular speed during re-orientations
  steps:
    - {waypoints: [[8, 0, 0], [8, 8, 0], [0, 8, 6], [0, 0, 6]], tolerance: 0.5, heading: [0, 1, 0]}
output: {samples_per_period: 8}
