# Paper Fig. 5(a): planar rosette with 7 lobes. s0 = 2l/3, nu = (w/2, w/2, -w/(2+eps), -w/(2+eps)),
# eps = 0.007, 2010 body-link periods.
geometry: {a: 1.0, b: 5.0, l: 5.0}
fluid: {mu: 1.0}
initial: {position: [0, 0, 0], quaternion: [1, 0, 0, 0]}
program:
  kind: continuous
  omega: 1.0
  s0: 3.3333333333333335
  nu: [0.5, 0.5, -0.4982561036372695, -0.4982561036372695]
  theta0: [0, 0, 0, 0]
duration: {periods: 2010}
output: {samples_per_period: 20}
