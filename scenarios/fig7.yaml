# Paper Fig. 7 (the single cardioid turn of Fig. 6(c) up close): s0 = l/10, nu = (w/2, w/2, -w/(2+eps), -w/(2+eps)), eps = 0.005, 1200 body-link periods.
geometry: {a: 1.0, b: 5.0, l: 5.0}
fluid: {mu: 1.0}
initial: {position: [0, 0, 0], quaternion: [1, 0, 0, 0]}
program:
  kind: continuous
  omega: 1.0
  s0: 0.5
  nu: [0.5, 0.5, -0.49875311720698257, -0.49875311720698257]
  theta0: [0, 0, 0, 0]
duration: {periods: 1200}
output: {samples_per_period: 40}
