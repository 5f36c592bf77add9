"""A maneuver study: what each of the paper's five maneuvers achieves per cycle, in the paper's fluid model
(isolated disks) and in the disks' full Stokes flow, on the analytic solver.

    python examples/maneuver_study.py [OUTDIR]

Prints a table and writes OUTDIR/maneuvers.png (default: the current folder).
"""

import sys
from pathlib import Path

import numpy as np

import quadroar_mj as qm
from quadroar_mj import catalog, lie

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path.cwd()
MODELS = ("free_space", "oseen", "stokes")
rows = {}
for name in ("direct", "transverse", "yaw", "roll", "pitch"):
    maneuver = catalog.MANEUVERS[name]
    for model in MODELS:
        scn = qm.load(name, overrides={"fluid.model": model})
        traj = qm.run(scn, backend="analytic")
        step = scn.data["program"]["steps"][0]
        count = step.get("cycles", step.get("revolutions", 1))
        if maneuver.axis < 3:  # a translation: the distance along its body axis (the start is aligned)
            value = (traj.position[-1] - traj.position[0])[maneuver.axis]
        else:  # a rotation: the angle about its axis
            turn = lie.rotation_vector(lie.quat_multiply(lie.quat_conj(traj.quaternion[0]), traj.quaternion[-1]))
            value = turn[maneuver.axis - 3]
        rows.setdefault(name, {})[model] = value / count

unit = {"direct": "a", "transverse": "a", "yaw": "rad", "roll": "rad", "pitch": "rad"}
print(f"{'per cycle':<12}" + "".join(f"{m:>14}" for m in MODELS) + f"{'Stokes / paper':>16}")
for name, values in rows.items():
    cells = "".join(f"{values[m]:>12.5f} {unit[name]:<1}" for m in MODELS)
    print(f"{name:<12}{cells}{values['stokes'] / values['free_space']:>16.4f}")

fig = qm.plot(qm.run(qm.load("yaw")), title="yaw, three cycles (the paper's model)")
import matplotlib.pyplot as plt  # noqa: E402 (after quadroar_mj chose the Agg backend)

bars, ax = plt.subplots(figsize=(7, 3.5))
names = list(rows)
for k, model in enumerate(MODELS):
    ratio = [rows[n][model] / rows[n]["free_space"] for n in names]
    ax.bar(np.arange(len(names)) + 0.27 * (k - 1), ratio, 0.27, label=model)
ax.axhline(1.0, color="0.3", lw=0.8)
ax.set_xticks(range(len(names)), names)
ax.set_ylabel("per cycle / the paper's model")
ax.set_ylim(0.85, 1.15)
ax.legend()
bars.tight_layout()
bars.savefig(out / "maneuvers.png", dpi=110)
fig.savefig(out / "yaw_path.png", dpi=110)
print(f"wrote {out / 'maneuvers.png'} and {out / 'yaw_path.png'}")
