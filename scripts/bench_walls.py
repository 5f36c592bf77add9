"""Benchmark wall scenarios: wall time of each, against the same program in free space (native path).

Run: python scripts/bench_walls.py [--periods 50] [--repeat 5] [--fluid disk_walls]
Each time is the best of --repeat runs after a warm-up run, all in this one process; a scenario's three
runs (its walls, free space at its defaults, free space at its step settings) take turns, so that the
machine's drifts in speed touch them alike.
"""

from __future__ import annotations

import argparse
import dataclasses
import timeit
from pathlib import Path

from quadroar_mj import analytic, scenario
from quadroar_mj.backends import mujoco as mjb
from quadroar_mj.mj import run as mb
from quadroar_mj.regime import Regime

ROOT = Path(__file__).resolve().parent.parent
NAMES = ("wall_headon", "wall_45", "wall_slide", "wall_orbit", "corner", "tank")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--periods", type=float, default=50)
    ap.add_argument("--repeat", type=int, default=5, help="best of this many runs, after one warm-up run")
    ap.add_argument("--fluid", help="the wall scenes' fluid.model (default: each scenario's own)")
    args = ap.parse_args()

    def best(fn, *call_args, **kwargs):
        fn(*call_args, **kwargs)  # warm-up: compiled kernels, the scene's cached walls
        return min(timeit.repeat(lambda: fn(*call_args, **kwargs), number=1, repeat=args.repeat))

    def seconds(*call_args, **kwargs):
        return best(mb.simulate, *call_args, **kwargs)

    def interleaved(*runs):
        """The best time of each run (a callable), the runs taking turns --repeat times after a warm-up."""
        for run in runs:
            run()
        times = [[] for _ in runs]
        for _ in range(args.repeat):
            for run, spent in zip(runs, times, strict=True):
                spent.append(timeit.timeit(run, number=1))
        return [min(spent) for spent in times]

    print(
        f"{'scenario':<12} {'walls (s)':>10} {'free space (s)':>15} {'speed':>6}   "
        f"{'free, same steps (s)':>20} {'speed':>6}"
    )
    for name in NAMES:
        scn = scenario.load(ROOT / "scenarios" / f"{name}.yaml")
        if args.fluid:
            scn = dataclasses.replace(scn, fluid_model=args.fluid)
        t = analytic.sample_times(scn.program, periods=args.periods, samples_per_period=scn.samples_per_period)
        free = dataclasses.replace(scn, scene="free", fluid_model="free_space")
        # free space at its own defaults (the accuracy control: three runs or more, extrapolated); replacing the scene
        # keeps the wall scenario's settings, so they are given here; then with the wall run's settings (no
        # extrapolation)
        wall, free_time, same = interleaved(
            lambda scn=scn, t=t: mjb.simulate(scn, t),
            lambda free=free, t=t: mjb.simulate(free, t, regime=Regime(), drag="native"),
            lambda free=free, scn=scn, t=t: mjb.simulate(free, t, regime=scn.mujoco.regime, drag=scn.mujoco.drag),
        )
        print(f"{name:<12} {wall:10.3f} {free_time:15.3f} {free_time / wall:6.0%}   {same:20.3f} {same / wall:6.0%}")

    # The analytic solver near a wall (wall_slide never touches it): the pose-dependent Runge-Kutta path
    # against the free-space Magnus path and against MuJoCo, same program and samples.
    scn = scenario.load(ROOT / "scenarios" / "wall_slide.yaml")
    t = scn.sample_times()
    kw = {"position": scn.position, "quaternion": scn.quaternion}
    fluid = scn.fluid()

    near = best(analytic.integrate, scn.swimmer, scn.program, t, fluid=fluid, **kw)
    free_magnus = best(analytic.integrate, scn.swimmer, scn.program, t, **kw)
    mujoco = seconds(scn, t)
    print(
        f"\nanalytic, wall_slide ({t[-1] / scn.program.period:.0f} periods): with the walls {near:.3f} s, "
        f"free space (Magnus) {free_magnus:.3f} s, MuJoCo with the walls {mujoco:.3f} s"
    )


if __name__ == "__main__":
    main()
