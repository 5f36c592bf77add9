# The Fig. 5(a) rosette started 5 radii from the origin, so that its lobes meet the wall at X1 = 15.
scene: wall
fluid: {model: disk_walls}
initial: {position: [5, 0, 0], quaternion: [1, 0, 0, 0]}
program: {kind: continuous, omega: 1.0, s0: 3.3333333333333335, nu: [0.5, 0.5, -0.4982561036372695, -0.4982561036372695]}
duration: {periods: 600}
output: {samples_per_period: 8}
