"""quadroar sweep: a parameter survey on Dask, written to Zarr as a labelled xarray Dataset."""

from __future__ import annotations

import os
import sys

from . import common
from .signals import Terminated


def add(sub) -> None:
    cmd = sub.add_parser(
        "sweep", help="run a parameter survey on Dask and write it to Zarr", parents=[common.QUIET, common.WORKERS]
    )
    cmd.add_argument("sweep", help="sweep YAML file, or a gallery sweep's name (scenarios/sweeps/)")
    cmd.add_argument("-o", "--out", help="output store, a folder ending in .zarr (required unless --dry-run)")
    cmd.add_argument(
        "--scheduler", default=None, metavar="ADDRESS", help="an existing Dask scheduler, e.g. tcp://host:8786"
    )
    cmd.add_argument("--resume", action="store_true", help="skip the points the store already holds")
    cmd.add_argument("--dry-run", action="store_true", help="print the number of points and an estimated time")
    cmd.set_defaults(func=main)


def main(args) -> int:
    from .. import sweeps

    reporter = common.Reporter(args.quiet)
    common.sweep_libraries()
    plan = sweeps.load(sweeps.resolve(args.sweep))
    out = common.store(args)
    if args.workers is not None and args.workers < 1:
        raise common.UsageError(f"--workers {args.workers}: expected at least 1")
    workers = args.workers or os.cpu_count() or 1
    where = f"the scheduler at {args.scheduler}" if args.scheduler else f"{workers} local worker processes"
    if args.dry_run:
        per_point, total = sweeps.estimate(plan, workers)
        print(
            f"{plan.size} points ({' x '.join(f'{a.name} {len(a)}' for a in plan.axes)}), "
            f"{len(sweeps.tasks(plan, workers=workers))} tasks; about {per_point:.3g} s a point here, "
            f"so about {total:.3g} s on {workers} workers (plus the cluster's start-up)"
        )
        return 0
    reporter.log(f"sweep: {plan.size} points on {where} -> {out}")
    try:
        with reporter.progress(f"sweep {out.name}") as update:
            report = sweeps.run(
                plan,
                out,
                workers=workers,
                scheduler=args.scheduler,
                resume=args.resume,
                progress=lambda done, total: update(done / total),
            )
    except (KeyboardInterrupt, Terminated) as err:
        done = int(sweeps.open_dataset(out)["done"].values.sum()) if out.exists() else 0
        word, status = ("terminated", 143) if isinstance(err, Terminated) else ("interrupted", 130)
        print(f"quadroar: {word}; {done} of {plan.size} points are in {out}: --resume continues", file=sys.stderr)
        return status
    reporter.log(
        f"sweep: {report.ran} points run ({report.failed} failed, their errors recorded), {report.skipped} "
        f"already done, in {report.seconds:.1f} s -> {out}"
    )
    return 0
