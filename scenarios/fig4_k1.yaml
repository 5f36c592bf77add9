# Paper Fig. 4, k = 1: s0 = l/5, nu_n = +-omega/1. no net drift, X3 oscillates with amplitude O(a).
geometry: {a: 1.0, b: 5.0, l: 5.0}
fluid: {mu: 1.0}
initial: {position: [0, 0, 0], quaternion: [1, 0, 0, 0]}
program:
  kind: continuous
  omega: 1.0
  s0: 1.0
  nu: [1.0, 1.0, -1.0, -1.0]
  theta0: [0, 0, 0, 0]
duration: {periods: 20}
output: {samples_per_period: 40}
