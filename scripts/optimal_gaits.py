"""The paper's gaits against the most efficient periodic strokes at the same stroke range and period:
for each of the paper's five maneuvers and the k = 2 continuous mode, in the paper's fluid, in Stokes
flow, and with disk_walls near a wall (the I-frame two radii above the plane X3 = -2 a: a disk turned
edge-on is one radius from it). Prints the README's table (move per period, mean power, efficiency) and
draws docs/gaits.png (the strokes' loops in the (s, th_1) plane, the paper's beside the optimal ones).

Run: MUJOCO_GL=egl python scripts/optimal_gaits.py [--harmonics 3] [--restarts 2] [--fluids free_space ...]
(about 20 minutes on two cores with the three fluids)
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import quadroar_mj as qm
from quadroar_mj import optimizer

DOCS = Path(__file__).resolve().parent.parent / "docs"
GAITS = ("direct", "transverse", "yaw", "roll", "pitch", "fig4_k2")
WALL = {"scene": {"walls": [{"point": [0, 0, -2.0], "normal": [0, 0, 1]}]}, "fluid.model": "disk_walls"}
FLUIDS = {"free_space": {}, "stokes": {"fluid.model": "stokes"}, "disk_walls": WALL}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--harmonics", type=int, default=3)
    parser.add_argument("--restarts", type=int, default=2)
    parser.add_argument("--fluids", nargs="+", default=list(FLUIDS), choices=list(FLUIDS))
    parser.add_argument("--json", default=None, help="also write the rows to this file")
    args = parser.parse_args()
    rows, loops = [], {}
    columns = ["maneuver", "fluid", "target"] + [
        f"{q}, paper / optimal" for q in ("move per period", "mean power", "efficiency")
    ]
    print("| " + " | ".join(columns) + " |")
    print("|---|---|---|---|---|---|")
    for name in GAITS:
        for fluid in args.fluids:
            scn = qm.load(name, overrides=FLUIDS[fluid])
            start = time.perf_counter()
            result = qm.optimize(
                scn, objective="efficiency", harmonics=args.harmonics, restarts=args.restarts, confirm=False
            )
            own, best = result.own, result.best
            row = {
                "maneuver": name,
                "fluid": fluid,
                "target": result.problem.target,
                "paper": own,
                "optimal": best,
                "seconds": time.perf_counter() - start,
            }
            rows.append(row)
            print(
                f"| {name} | {fluid} | {row['target']} | {own['move_per_period']:.4g} / {best['move_per_period']:.4g} "
                f"| {own['mean_power']:.4g} / {best['mean_power']:.4g} | {own['efficiency']:.4g} / "
                f"{best['efficiency']:.4g} ({100 * (best['efficiency'] / own['efficiency'] - 1):+.0f} %) |",
                flush=True,
            )
            if fluid == "free_space":
                t0, period = optimizer.cycle(scn.program)
                t = np.linspace(t0, t0 + period, 200)
                loops[name] = (scn.program.shape(t)[0], result.scenario.program.shape(t - t0)[0])
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1, default=float))
    if loops:
        from quadroar_mj.trajectory_plots import pyplot

        plt = pyplot()
        fig, axes = plt.subplots(1, len(loops), figsize=(3.0 * len(loops), 3.0), squeeze=False)
        for ax, (name, (paper, best)) in zip(axes[0], loops.items(), strict=True):
            if np.ptp(paper[:, 0]) < 1e-9:  # pitch: the body link at rest, the disks turning
                phase = np.linspace(0.0, 1.0, len(paper))
                ax.plot(phase, paper[:, 1], "k--", lw=1, label="the paper's")
                ax.plot(phase, best[:, 1], "C3-", lw=1.5, label="most efficient")
                ax.set_title(name), ax.set_xlabel("t / T"), ax.set_ylabel("$\\theta_1$")
                continue
            ax.plot(paper[:, 1], paper[:, 0], "k--", lw=1, label="the paper's")
            ax.plot(best[:, 1], best[:, 0], "C3-", lw=1.5, label="most efficient")
            ax.set_title(name), ax.set_xlabel("$\\theta_1$"), ax.set_ylabel("s")
        axes[0, 0].legend(fontsize=7)
        fig.suptitle(
            "the strokes in the (theta_1, s) plane (pitch: theta_1 over a period): the paper's gaits and "
            "the most efficient ones, free space"
        )
        fig.tight_layout()
        fig.savefig(DOCS / "gaits.png", dpi=100)


if __name__ == "__main__":
    main()
