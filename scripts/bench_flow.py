"""Benchmark the flow field and the tracers (quadroar_mj/flowfield.py, tracers.py), against the Stokes
solve of the same instant in the same process.

Run: python scripts/bench_flow.py [--repeat 3] [--tracers 10000] [--periods 2]
Prints the time of a 200 x 200 field in a plane through the swimmer (Stokes flow, free space and beside a
wall), of its snapshot (the densities), and of the tracers over --periods periods, with the rate that
gives for 100 periods. Each time is the best of --repeat after a warm-up (the tracers: one run after a
short warm-up).
"""

from __future__ import annotations

import argparse
import timeit

import numpy as np

from quadroar_mj import flowfield, scenario, tracers


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--tracers", type=int, default=10000)
    ap.add_argument("--periods", type=float, default=2.0)
    ap.add_argument("--steps", type=int, default=16, help="Runge-Kutta steps per period (default 16)")
    args = ap.parse_args()

    def best(fn):
        fn()
        return min(timeit.repeat(fn, number=1, repeat=args.repeat))

    for name, overrides in (("fig4_k2", {"fluid.model": "stokes"}), ("wall_stokes", {})):
        scn = scenario.load(name, overrides)
        shape, rates = scn.program.shape(np.array([0.3]))
        state = (scn, scn.position, scn.quaternion, shape[0], rates[0])
        snap = flowfield.at_state(*state)
        centre = np.mean([d.centre for d in snap.disks], axis=0)
        s = np.linspace(-15.0, 15.0, 200)
        A, B = np.meshgrid(s, s)
        e1, e2 = np.eye(3)[0], np.eye(3)[2]
        grid = (
            centre + A.reshape(-1, 1) * e1 + B.reshape(-1, 1) * e2 + scn.swimmer.b * np.eye(3)[1]
        )  # through two disks
        if snap.walls is not None:
            n = snap.walls[0, :3]
            grid = grid[grid @ n > snap.walls[0, 3]]
        t_snap = best(lambda state=state: flowfield.at_state(*state))
        t_field = best(lambda snap=snap, grid=grid: snap.velocity(grid))
        t_solve = best(
            lambda scn=scn, snap=snap: scn.fluid().resistance(
                np.array([d.centre for d in snap.disks]), np.array([d.axes for d in snap.disks]), np.ones(4)
            )
        )
        print(
            f"{name:<12} field of {grid.shape[0]} points: {t_field:.3f} s ({t_field / t_solve:.0f} Stokes "
            f"solves of {1e3 * t_solve:.2f} ms); snapshot {1e3 * t_snap:.2f} ms"
        )
    scn = scenario.load("fig4_k2", {"fluid.model": "stokes"})
    points = tracers.cloud(scn, args.tracers, seed=0)
    times = np.array([0.0, args.periods * scn.program.period])
    tracers.advect(scn, points[:100], times[:2] / 8, steps_per_period=args.steps)  # warm-up: compiled kernels
    spent = timeit.timeit(lambda: tracers.advect(scn, points, times, steps_per_period=args.steps), number=1)
    print(
        f"tracers: {args.tracers} over {args.periods:g} periods at {args.steps} steps a period in {spent:.1f} s: "
        f"{100 * spent / args.periods:.0f} s for 100 periods (the target: 60 s)"
    )


if __name__ == "__main__":
    main()
