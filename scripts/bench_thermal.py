"""Benchmark thermal noise (quadroar_mj/brownian.py, sweeps/ensemble.py) against the deterministic run of
the same scenario in the same process.

Run: python scripts/bench_thermal.py [--replicas 1000] [--wall-replicas 100] [--periods 100] [--workers 2]
Prints three measurements against issue 27's targets:
1. one thermal analytic run in free space (fig4_k2 with thermal noise, --periods periods) over the same
   run without noise (best of 3 each): at most 2x;
2. an ensemble of --replicas replicas x --periods periods in free space (`quadroar ensemble`'s engine,
   --workers processes, the cluster's start and the store included): within 60 s for 1000 x 100;
3. the same with `disk_walls` beside a wall (the gallery's `sediment`, a swimmer holding its shape under
   its weight), --wall-replicas replicas, and what that gives for 1000 at the same rate: within 10 minutes;
4. one run of sediment over --periods periods in MuJoCo (the overdamped step near walls, mj/overdamped.py)
   against the analytic backend's (best of 3 each).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from quadroar_mj import runner, scenario
from quadroar_mj.sweeps import ensemble


def best_of(fn, repeat: int = 3) -> float:
    fn()
    out = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        out.append(time.perf_counter() - start)
    return min(out)


def timed_runs(*runs) -> tuple[float, ...]:
    """The best of 3 seconds of each (scenario, backend) run."""
    return tuple(
        best_of(lambda scn=scn, backend=backend: runner.run(scn, backend, with_metadata=False)) for scn, backend in runs
    )


def timed_ensemble(base: str, replicas: int, overrides: dict, workers: int) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        ensemble.run(base, replicas, Path(tmp) / "e.zarr", overrides=overrides, workers=workers)
        return time.perf_counter() - start


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--replicas", type=int, default=1000)
    ap.add_argument("--wall-replicas", type=int, default=100)
    ap.add_argument("--periods", type=float, default=100.0)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    if min(args.replicas, args.wall_replicas) < 2 or args.periods <= 0 or args.workers < 1:
        ap.error("replicas: at least 2; periods: positive; workers: at least 1")

    free = {"duration.periods": args.periods, "output.samples_per_period": 4}
    thermal = {**free, "thermal.kT": 0.01, "thermal.seed": 0}
    plain_run = scenario.load("fig4_k2", free)
    noisy_run = scenario.load("fig4_k2", thermal)
    t_plain, t_noisy = timed_runs((plain_run, "analytic"), (noisy_run, "analytic"))
    print(
        f"1. one run of {args.periods:g} periods, free space: thermal {t_noisy:.3f} s, deterministic "
        f"{t_plain:.3f} s: {t_noisy / t_plain:.2f}x (the target: at most 2x)"
    )

    timed_ensemble("fig4_k2", 4, thermal, args.workers)  # the kernels compiled, the cluster's code imported
    t_free = timed_ensemble("fig4_k2", args.replicas, thermal, args.workers)
    print(
        f"2. {args.replicas} replicas x {args.periods:g} periods, free space, {args.workers} workers: {t_free:.1f} s "
        f"({t_free / t_plain / args.replicas:.2f} deterministic runs' time a replica; the target: 60 s for "
        "1000 x 100)"
    )

    wall = {"duration.periods": args.periods}
    timed_ensemble("sediment", 4, {**wall, "duration.periods": 2}, args.workers)
    t_wall = timed_ensemble("sediment", args.wall_replicas, wall, args.workers)
    scaled = t_wall * 1000 / args.wall_replicas
    print(
        f"3. {args.wall_replicas} replicas x {args.periods:g} periods, disk_walls beside a wall (sediment): "
        f"{t_wall:.1f} s; 1000 at that rate: {scaled / 60:.1f} min (the target: 10 min)"
    )

    near = scenario.load("sediment", wall)
    t_analytic, t_mujoco = timed_runs((near, "analytic"), (near, "mujoco"))
    print(
        f"4. one sediment run of {args.periods:g} periods: MuJoCo (the overdamped step) {t_mujoco:.2f} s, analytic "
        f"{t_analytic:.2f} s: {t_mujoco / t_analytic:.1f}x"
    )


if __name__ == "__main__":
    main()
