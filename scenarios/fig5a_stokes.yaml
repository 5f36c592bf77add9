# Fig. 5(a) in Stokes flow (fluid.model stokes: the four disks' flow solved with every interaction, to
# 5e-6 of the converged interactions at this spacing). At b/a = l/a = 5 the interactions make the
# rosette about 7 % larger than the paper's isolated-disk model (scenarios/fig5a.yaml); compare with
# fig5a_oseen (leading-order interactions). MuJoCo runs it on the native callback (coupled path).
geometry: {a: 1.0, b: 5.0, l: 5.0}
fluid: {mu: 1.0, model: stokes}
initial: {position: [0, 0, 0], quaternion: [1, 0, 0, 0]}
program: {kind: continuous, omega: 1.0, s0: 3.3333333333333335, nu: [0.5, 0.5, -0.4982561036372695, -0.4982561036372695]}
duration: {periods: 200}
output: {samples_per_period: 8}
