"""A model of your own in quadroar_mj's fluid: Najafi and Golestanian's three-sphere swimmer
(examples/three_spheres.xml), plain MuJoCo with the engine plugin quadroar.lowre, driven by two arms a
quarter period apart. Does it swim at Golestanian and Ajdari's speed, and only with the hydrodynamic
interactions on?

    python examples/three_spheres.py [OUTDIR]

Prints the speeds and writes OUTDIR/three_spheres.png (default: the current folder). Nothing here but
`import mujoco`: the plugin is registered by quadroar_mj's entry point.
"""

import math
import sys
from pathlib import Path

import mujoco
import numpy as np

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path.cwd()
XML = Path(__file__).with_name("three_spheres.xml")
A, L, D, OMEGA, PERIODS = 0.1, 10.0, 0.5, 2 * math.pi, 5  # radius, mean arm, arm amplitude, frequency


def swim(interactions: str):
    """The middle sphere's x over time, with the plugin's interactions set as asked."""
    spec = mujoco.MjSpec.from_file(str(XML))
    fluid = spec.plugins[0]
    fluid.config = {**fluid.config, "interactions": interactions}
    m = spec.compile()
    d = mujoco.MjData(m)
    tau = -m.actuator_biasprm[0, 2] / m.actuator_gainprm[0, 0]  # ctrl = u + (kv / kp) u'
    n = round(PERIODS * 2 * math.pi / OMEGA / m.opt.timestep)
    t, x = np.empty(n + 1), np.empty(n + 1)
    t[0], x[0] = 0.0, d.qpos[0]
    for k in range(n):
        phase = OMEGA * d.time
        u = D * np.array([math.cos(phase), math.sin(phase)])
        du = D * OMEGA * np.array([-math.sin(phase), math.cos(phase)])
        d.ctrl[:] = u + tau * du
        mujoco.mj_step(m, d)
        t[k + 1], x[k + 1] = d.time, d.qpos[0]
    return t, x


# Golestanian & Ajdari (2008): V = K d1 d2 omega sin(phi1 - phi2), K = (a/6)(1/L1^2 + 1/L2^2 - 1/(L1+L2)^2)
theory = (A / 6) * (2 / L**2 - 1 / (2 * L) ** 2) * D * D * OMEGA
runs = {name: swim(name) for name in ("rpy", "none")}
period = 2 * math.pi / OMEGA
for name, (t, x) in runs.items():
    last = t >= t[-1] - period - 1e-9
    speed = (x[-1] - x[last][0]) / period
    print(f"interactions {name:>4}: speed {speed:.4e} = {speed / theory:.4f} x Golestanian-Ajdari's {theory:.4e}")

import matplotlib.pyplot as plt  # noqa: E402

fig, ax = plt.subplots(figsize=(6, 3.5))
for name, (t, x) in runs.items():
    ax.plot(t / period, x, label=f"interactions: {name}")
ax.plot(t / period, theory * t, "k--", lw=0.8, label="Golestanian & Ajdari")
ax.set_xlabel("periods"), ax.set_ylabel("middle sphere's x")
ax.legend()
fig.tight_layout()
fig.savefig(out / "three_spheres.png", dpi=110)
print(f"wrote {out / 'three_spheres.png'}")
