# Paper Fig. 5(c), a slowly precessing orbit with 10 bundles: s0 = 2l/3, nu = (w/2, w/2, -w/(2+eps), -w/(2+eps)), eps = 0.0051, 6000 body-link periods.
geometry: {a: 1.0, b: 5.0, l: 5.0}
fluid: {mu: 1.0}
initial: {position: [0, 0, 0], quaternion: [1, 0, 0, 0]}
program:
  kind: continuous
  omega: 1.0
  s0: 3.3333333333333335
  nu: [0.5, 0.5, -0.49872824298039997, -0.49872824298039997]
  theta0: [0, 0, 0, 0]
duration: {periods: 6000}
output: {samples_per_period: 10}
