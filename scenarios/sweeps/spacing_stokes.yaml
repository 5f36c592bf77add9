# The direct stroke's speed over the disks' spacing (b/a, l/a), in the paper's isolated-disk model and in
# Stokes flow with every interaction: `quadroar plot` of its store maps them side by side.
base: ../direct.yaml
backend: analytic
set: {output.samples_per_period: 4}
axes:
  geometry.b: {linspace: [3.0, 10.0, 8]}
  geometry.l: {linspace: [3.0, 10.0, 8]}
  fluid.model: [free_space, stokes]
