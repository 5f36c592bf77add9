"""Benchmark wall scenarios: wall time of each, against the same program in free space (native path).

Run: python scripts/bench_walls.py [--periods 50]
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

from quadroar_mj import analytic, scenario
from quadroar_mj import mujoco_backend as mb

ROOT = Path(__file__).resolve().parent.parent
NAMES = ("wall_headon", "wall_45", "wall_slide", "wall_orbit", "corner")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--periods", type=float, default=50)
    args = ap.parse_args()
    print(
        f"{'scenario':<12} {'walls (s)':>10} {'free space (s)':>15} {'speed':>6}   "
        f"{'free, same steps (s)':>20} {'speed':>6}"
    )
    for name in NAMES:
        scn = scenario.load(ROOT / "scenarios" / f"{name}.yaml")
        t = analytic.sample_times(scn.program, periods=args.periods, samples_per_period=scn.samples_per_period)
        start = time.perf_counter()
        mb.simulate(scn, t)
        wall = time.perf_counter() - start
        free = dataclasses.replace(scn, scene="free", fluid_model="free_space")
        start = time.perf_counter()
        mb.simulate(free, t)  # its defaults: Richardson extrapolation (two runs)
        free_time = time.perf_counter() - start
        regime, drag = mb.settings_from(scn)  # the wall run's own settings: no extrapolation
        start = time.perf_counter()
        mb.simulate(free, t, settings=(regime, drag))
        same = time.perf_counter() - start
        print(f"{name:<12} {wall:10.2f} {free_time:15.2f} {free_time / wall:6.0%}   {same:20.2f} {same / wall:6.0%}")


if __name__ == "__main__":
    main()
