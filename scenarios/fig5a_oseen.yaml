# Fig. 5(a) with hydrodynamic interactions between the disks (fluid.model oseen: each disk feels the
# others' flow to leading order). At b/a = l/a = 5 they make the rosette about 8 % larger than the
# paper's isolated-disk model (scenarios/fig5a.yaml); MuJoCo runs it on the Python callback.
geometry: {a: 1.0, b: 5.0, l: 5.0}
fluid: {mu: 1.0, model: oseen}
initial: {position: [0, 0, 0], quaternion: [1, 0, 0, 0]}
program: {kind: continuous, omega: 1.0, s0: 3.3333333333333335, nu: [0.5, 0.5, -0.4982561036372695, -0.4982561036372695]}
duration: {periods: 200}
output: {samples_per_period: 8}
