# Paper Fig. 4, k = 2: continuous transverse stroke, s0 = l/5, nu_n = +-omega/2.
# |X3| grows by (5 - 2 sqrt 6) pi s0 ~ 0.3174 s0 per period (retrograde: X3 decreases).
geometry: {a: 1.0, b: 5.0, l: 5.0}
fluid: {mu: 1.0}
initial: {position: [0, 0, 0], quaternion: [1, 0, 0, 0]}
program:
  kind: continuous
  omega: 1.0
  s0: 1.0
  nu: [0.5, 0.5, -0.5, -0.5]
  theta0: [0, 0, 0, 0]
duration: {periods: 20}
output: {samples_per_period: 40}
