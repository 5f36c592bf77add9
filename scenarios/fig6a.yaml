# Paper Fig. 6(a): s0 = l/2, nu = (w/2, w/2, -w/(2+eps), -w/(2+eps)), eps = 0.005, 15000 body-link periods.
geometry: {a: 1.0, b: 5.0, l: 5.0}
fluid: {mu: 1.0}
initial: {position: [0, 0, 0], quaternion: [1, 0, 0, 0]}
program:
  kind: continuous
  omega: 1.0
  s0: 2.5
  nu: [0.5, 0.5, -0.49875311720698257, -0.49875311720698257]
  theta0: [0, 0, 0, 0]
duration: {periods: 15000}
output: {samples_per_period: 4}
