"""A wall study: a swimmer stroking along a wall (wall_slide), started at different distances from it, in
MuJoCo with the near-wall hydrodynamics (disk_walls) and contact. How far does it go, how much does it
turn, and where does the wall stop mattering?

    python examples/wall_study.py [OUTDIR]

Prints a table and writes OUTDIR/wall_study.png (default: the current folder).
"""

import sys
from pathlib import Path

import numpy as np

import quadroar_mj as qm
from quadroar_mj import lie
from quadroar_mj.trajectory_plots import wall_series

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path.cwd()
WALL = 15.0  # scene "wall": the plane X1 = 15, the fluid on the side X1 < 15
base = qm.load("wall_slide", overrides={"program.steps[0].cycles": 10})
reach = base.swimmer.b + base.swimmer.a  # the near disks' rims, from the frame centre, across the flanges
gaps = np.array([0.5, 1.0, 2.0, 4.0, 8.0, 16.0])  # the near rims' distance from the wall, in radii
# far from any wall disk_walls is the disks' point-force interactions (oseen): the reference without the wall
free = qm.run(base.with_overrides({"scene": "free", "fluid.model": "oseen"}), backend="analytic")
distance0 = np.linalg.norm(free.position[-1] - free.position[0])

print(f"{'gap / a':>8} {'travel / no wall':>17} {'turn (deg)':>11} {'drift off the wall':>19} {'closest gap':>12}")
rows = []
for gap in gaps:
    start = [WALL - reach - gap, 0.0, 0.0]
    traj = qm.run(base.with_overrides({"initial.position": start}), backend="mujoco")
    moved = traj.position[-1] - traj.position[0]
    yaw = np.degrees(lie.quat_to_rpy(traj.quaternion)[-1, 2] - lie.quat_to_rpy(traj.quaternion)[0, 2])
    closest = wall_series(traj, base.swimmer, base.scene.walls)["gap"].min()
    rows.append((gap, np.linalg.norm(moved) / distance0, yaw, -moved[0], closest))
    print(f"{gap:>8.2f} {rows[-1][1]:>17.4f} {yaw:>11.2f} {-moved[0]:>19.3f} {closest:>12.3f}")

import matplotlib.pyplot as plt  # noqa: E402

rows = np.array(rows)
fig, axes = plt.subplots(1, 2, figsize=(9, 3.5))
axes[0].semilogx(rows[:, 0], rows[:, 1], "o-")
axes[0].axhline(1.0, color="0.4", lw=0.8)
axes[0].set_xlabel("start gap / a"), axes[0].set_ylabel("travel / travel without the wall")
axes[1].semilogx(rows[:, 0], rows[:, 2], "o-", color="C1")
axes[1].set_xlabel("start gap / a"), axes[1].set_ylabel("turn over 10 cycles (degrees)")
fig.suptitle("direct strokes along a wall (MuJoCo, disk_walls, contact)")
fig.tight_layout()
fig.savefig(out / "wall_study.png", dpi=110)
print(f"wrote {out / 'wall_study.png'}")
