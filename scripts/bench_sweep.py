"""Sweep throughput, as ratios in one run: 2 workers against 1, and the sweep against bare qm.run.

Run: python scripts/bench_sweep.py [--points 800] [--big 10000] [--periods 100] [--repeat 3]

1. The same analytic sweep (fig4_k2 over program.s0, --periods each) on a cluster of 1 worker process and
   on one of 2, made as `quadroar sweep` makes its own, each warmed up first (the kernels load in every new
   worker): points per second, ratio.
   Target: 2 workers >= 1.7 x 1 worker.
2. The sweep's per-point overhead over a bare qm.run of the same points in this process: the 1-worker
   sweep's time per added point (a sweep of 2 x --points against one of --points: the store's creation
   and the cluster's round trips, paid once a sweep, cancel) over qm.run's. Target: under 10 %. The fixed
   cost of a sweep is printed beside it.
Every time is the best of --repeat runs (the machine is shared: single runs vary by 20 %).
3. A --big-point sweep of the same kind on 2 workers, from the command's start (the cluster's start-up
   included). Target: 10,000 points of 100 periods in under 60 s.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

import dask
import numpy as np
from dask.distributed import Client, LocalCluster

import quadroar_mj as qm
from quadroar_mj import backends, sweeps


def plan(points: int, periods: float):
    return sweeps.from_dict(
        {
            "base": "fig4_k2",
            "backend": "analytic",
            "set": {"duration.periods": periods},
            "axes": {"program.s0": {"linspace": [0.5, 2.5, points]}},
        }
    )


def timed_sweep(client, sweep, folder: Path, name: str) -> float:
    store = folder / f"{name}.zarr"
    start = time.perf_counter()
    report = sweeps.run(sweep, store, client=client)
    seconds = time.perf_counter() - start
    assert report.failed == 0 and report.ran == sweep.size
    shutil.rmtree(store)
    return seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=800)
    parser.add_argument("--big", type=int, default=10_000)
    parser.add_argument("--periods", type=float, default=100.0)
    parser.add_argument("--repeat", type=int, default=3, help="best of this many runs of each measurement")
    args = parser.parse_args()
    sweep = plan(args.points, args.periods)
    double = plan(2 * args.points, args.periods)
    folder = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    try:
        rates, seconds = {}, {}
        for workers in (1, 2):
            with (
                dask.config.set(
                    {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": sweeps.WORKER_TRIM_THRESHOLD}
                ),
                LocalCluster(n_workers=workers, threads_per_worker=1, dashboard_address=":0") as cluster,
                Client(cluster) as client,
            ):
                timed_sweep(client, plan(4 * backends.analytic.BATCH, args.periods), folder, "warm")
                seconds[workers] = min(timed_sweep(client, sweep, folder, f"w{workers}") for _ in range(args.repeat))
                rates[workers] = args.points / seconds[workers]
                print(
                    f"{workers} worker(s): {args.points} points in {seconds[workers]:.2f} s, "
                    f"{rates[workers]:.1f} points/s"
                )
                if workers == 1:
                    longer = min(timed_sweep(client, double, folder, "double") for _ in range(args.repeat))
        print(f"2 workers / 1 worker: {rates[2] / rates[1]:.2f}x (target >= 1.7)")

        scenarios = [sweep.scenario(i) for i in range(args.points)]
        qm.run(scenarios[0])

        def bare_loop():
            start = time.perf_counter()
            for scn in scenarios:
                qm.run(scn)
            return (time.perf_counter() - start) / args.points

        bare = min(bare_loop() for _ in range(args.repeat))
        per_point = (longer - seconds[1]) / args.points
        fixed = seconds[1] - args.points * per_point
        print(
            f"bare qm.run: {1e3 * bare:.2f} ms a point; the 1-worker sweep {1e3 * per_point:.2f} ms an added point: "
            f"overhead {100 * (per_point / bare - 1):+.1f} % (target < 10 %); a sweep's fixed cost "
            f"{fixed:.2f} s (store, cluster round trips)"
        )

        if not args.big:
            return
        big = plan(args.big, args.periods)
        store = folder / "big.zarr"
        start = time.perf_counter()
        report = sweeps.run(big, store, workers=2)
        seconds = time.perf_counter() - start
        ds = qm.open_sweep(store)
        assert report.failed == 0 and bool(ds["done"].values.all())
        assert np.isfinite(ds["final_position"].values).all()
        print(
            f"{args.big} points of {args.periods:g} periods on 2 workers, cluster start-up included: "
            f"{seconds:.1f} s (target < 60 s)"
        )
    finally:
        shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()
