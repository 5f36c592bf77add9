"""The Quadroar as a stirrer: passive tracers about the swimmer over a few periods of each maneuver and
continuous mode, ranked by how much they mix and how far they carry the fluid (quadroar_mj/tracers.py).

Run: python scripts/mixing.py [OUT.png] [--tracers 3000] [--periods 20] [--fluid free_space]
Tracers start in a cube of half-width 1.2 (l + a) about the swimmer. Each carries a passive scalar, +1 if
it starts above the swimmer's plane (body x3 > 0) and -1 below; the measure is its variance coarse-grained
on cells of three radii (world axes, a cell boundary on the plane, so that every cell starts pure), relative
to the start (tracers.scalar_variance), and its loss per period that the program runs (a pulsed program
ends after its cycles and the fluid rests). The stirring is the tracers' root-mean-square net displacement
a period, the drift their mean one. Prints the table (best mixer first) and writes the figure (default
docs/mixing.png).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from quadroar_mj import lie, scenario, tracers

ROOT = Path(__file__).resolve().parent.parent
NAMES = ("direct", "transverse", "yaw", "roll", "pitch", "fig4_k2", "fig5a", "fig8")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", default=str(ROOT / "docs" / "mixing.png"))
    ap.add_argument("--tracers", type=int, default=3000)
    ap.add_argument("--periods", type=float, default=20.0)
    ap.add_argument("--fluid", default="free_space")
    ap.add_argument(
        "--cell", type=float, default=3.0, help="the coarse-graining cell, in disk radii (default 3: 27 tracers a cell)"
    )
    args = ap.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = []
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for name in NAMES:
        scn = scenario.load(name, {"fluid.model": args.fluid})
        T = scn.program.period
        times = np.linspace(0.0, args.periods * T, int(args.periods) + 1)
        start = time.perf_counter()
        half = 1.2 * (scn.swimmer.l + scn.swimmer.a)
        points = tracers.cloud(scn, args.tracers, half_width=half, seed=0)
        body = (points - scn.position) @ lie.quat_to_matrix(np.asarray(scn.quaternion, float))
        values = np.where(body[:, 2] > 0, 1.0, -1.0)
        paths = tracers.advect(scn, points, times, steps_per_period=16)
        origin = scn.position  # the swimmer's plane (world x3 at the start) on a cell boundary
        var = np.array([tracers.scalar_variance(p, values, args.cell, origin) for p in paths])
        var /= var[0]
        mean, _ = tracers.drift(paths[0], paths[-1], 1.0)
        # a pulsed program ends after its cycles (the fluid then rests): rates per period it runs
        active = min(args.periods, scn.sample_times()[-1] / T)
        rms = np.sqrt(np.nanmean(np.sum((paths[-1] - paths[0]) ** 2, axis=1))) / active
        loss = (1.0 - var[-1]) / active
        rows.append((name, loss, var[-1], active, rms, np.linalg.norm(mean) / active, time.perf_counter() - start))
        ax.plot(times / T, var, label=name)
    rows.sort(key=lambda r: -r[1])
    print(
        f"{'scenario':<11} {'variance lost a period':>22} {'left':>7} {'periods run':>12} {'rms a period':>13} "
        f"{'drift a period':>15} {'time (s)':>9}"
    )
    for name, loss, v, active, rms, d, spent in rows:
        print(f"{name:<11} {loss:22.4f} {v:7.3f} {active:12.3g} {rms:13.4f} {d:15.4f} {spent:9.1f}")
    print(f"({args.fluid}, {args.tracers} tracers, {args.periods:g} periods, cells of {args.cell:g} a)")
    ax.set_xlabel("periods")
    ax.set_ylabel("scalar variance / its start")
    ax.set_title(f"mixing: {args.tracers} tracers, cells of {args.cell:g} a, {args.fluid}")
    ax.legend(fontsize=8, ncol=2)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
