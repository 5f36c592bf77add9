# A passive, bottom-heavy Quadroar of disk radius 1 um sedimenting onto the bottom of a dish in water at
# 300 K: its weight less buoyancy (8.3 fN, the force 1 um below its centre) against thermal noise, the
# near-wall hydrodynamics of disk_walls. Units: um, mPa s, s (kT = 4.142); kT / F = 0.5 um.
scene: {walls: [{point: [0, 0, -6], normal: [0, 0, 1]}]}
fluid: {model: disk_walls}
initial: {rpy: [0.4, 0.3, 0.0]}
program: {kind: hold}
thermal: {kT: 4.142, seed: 2}
external: {force: [0, 0, -8.284], offset: [0, 0, -1.0]}
duration: {periods: 300}
output: {samples_per_period: 4}
