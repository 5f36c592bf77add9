"""quadroar ensemble: N replicas of a thermal scenario (seeds) on the sweep engine into one Zarr dataset
with a replica dimension, and their statistics: the mean-square displacement, the body axes' orientation
correlation, the mean velocity with its standard error (sweeps.ensemble)."""

from __future__ import annotations

import os
import sys

from . import common
from .signals import Terminated


def add(sub) -> None:
    cmd = sub.add_parser(
        "ensemble",
        help="N seeded replicas of a thermal scenario into one dataset, with their statistics",
        parents=[common.SCENARIO, common.BACKEND, common.QUIET, common.WORKERS],
    )
    cmd.add_argument("-n", "--replicas", type=int, default=100, help="replicas (seeds; default 100)")
    cmd.add_argument("--first-seed", type=int, default=0, help="the first replica's seed (default 0)")
    cmd.add_argument("-o", "--out", required=True, help="output store, a folder ending in .zarr")
    cmd.set_defaults(func=main, dry_run=False)


def main(args) -> int:
    from ..sweeps import ensemble, open_dataset

    reporter = common.Reporter(args.quiet)
    common.sweep_libraries()
    out = common.store(args)
    if args.workers is not None and args.workers < 1:
        raise common.UsageError(f"--workers {args.workers}: expected at least 1")
    if args.first_seed < 0:
        raise common.UsageError(f"--first-seed {args.first_seed}: expected a seed of at least 0")
    scn = common.load(args)  # checked before the cluster starts: exit 2 naming the key
    ensemble.check(scn, args.replicas, args.backend)
    workers = args.workers or os.cpu_count() or 1
    reporter.log(f"ensemble: {args.replicas} replicas of {args.scenario} on {workers} local worker processes -> {out}")
    try:
        with reporter.progress(f"ensemble {out.name}") as update:
            ds = ensemble.run(
                args.scenario,
                args.replicas,
                out,
                overrides=common.overrides(args.set or ()),
                backend=args.backend,
                first_seed=args.first_seed,
                workers=workers,
                progress=lambda done, total: update(done / total),
            )
    except (KeyboardInterrupt, Terminated) as err:
        done = int(open_dataset(out)["done"].values.sum()) if out.exists() else 0
        word, status = ("terminated", 143) if isinstance(err, Terminated) else ("interrupted", 130)
        print(f"quadroar: {word}; {done} of {args.replicas} replicas are in {out}", file=sys.stderr)
        return status
    v, se = ds["ensemble_velocity"].values, ds["ensemble_velocity_se"].values
    t = ds["t"].values
    corr = ds["orientation_correlation"].values[-1]
    print(f"ensemble of {int(ds['done'].values.sum())} replicas over t = {t[-1]:.4g} ({scn.periods:.4g} periods):")
    print("  mean velocity " + ", ".join(f"{a:.4g} +- {b:.2g}" for a, b in zip(v, se, strict=True)) + " (world)")
    print(f"  mean-square displacement at the end {ds['msd'].values[-1]:.4g} +- {ds['msd_se'].values[-1]:.2g}")
    print("  orientation correlation at the end (x1, x2, x3): " + ", ".join(f"{c:.3g}" for c in corr))
    reporter.log(f"ensemble: wrote {out} (quadroar plot {out} -o ensemble.png draws it)")
    return 0
