"""quadroar plot: a run's trajectory (3D view and projections, walls) or its disks' forces, from a scenario or a
saved run; or maps of a sweep (SWEEP.zarr)."""

from __future__ import annotations

from pathlib import Path

from ..trajectory_plots import KINDS
from . import common

#: The options of a sweep's maps (plot SWEEP.zarr), not of a scenario's plot.
SWEEP_OPTIONS = ("var", "component", "x", "y", "over")


def add(sub) -> None:
    cmd = sub.add_parser(
        "plot",
        help="plot a scenario's or a saved run's trajectory (3D view and projections, walls, the gap to them), "
        "its disks' forces, or maps of a sweep (SWEEP.zarr)",
        parents=[common.SAVED, common.BACKEND, common.QUIET],
    )
    cmd.add_argument(
        "--kind",
        choices=KINDS,
        default="path",
        help="path: 3D view and projections (with walls: the walls, the gap and the contact force); forces: "
        "each disk's fluid force and torque over time and per maneuver phase (default: path)",
    )
    cmd.add_argument("--var", help="(sweep) the recorded quantity to map (default mean_velocity)")
    cmd.add_argument("--component", help="(sweep) of a vector: x, y, z (w) or norm (default)")
    cmd.add_argument("--x", help="(sweep) the axis across (default: the first numeric one)")
    cmd.add_argument("--y", help="(sweep) the axis up (default: the second numeric one)")
    cmd.add_argument("--over", metavar="AXIS=VALUE", help="(sweep) divide by the panel at that value")
    cmd.add_argument("-o", "--out", default="trajectory.png", help=".png, .svg or .pdf (default trajectory.png)")
    cmd.set_defaults(func=main)


def main(args) -> int:
    from .. import plots, trajectory_plots

    reporter = common.Reporter(args.quiet)
    out = common.check_file("-o", args.out, (".png", ".svg", ".pdf"))
    if Path(args.scenario).suffix == ".zarr":
        return _sweep(args, out, reporter)
    for option in SWEEP_OPTIONS:
        if getattr(args, option) is not None:
            raise common.UsageError(
                f"--{option}: a setting of a sweep's maps (plot SWEEP.zarr), not of a scenario's plot"
            )
    saved = common.load_saved(args)
    if saved is not None:
        scn, traj = saved
        backend = traj.metadata.get("backend", "saved")
    else:
        scn = common.load(args)
        backend = common.backend(args, scn, reporter)
        traj = common.simulate(scn, backend, reporter)
    title = f"{Path(args.scenario).stem} ({backend}, {traj.t[-1] / scn.program.period:.4g} periods)"
    try:
        fig = trajectory_plots.figure(scn, traj, args.kind, title)
    except ValueError as err:
        raise common.UsageError(f"--kind {args.kind}: {err}") from None
    with common.writing("-o", out):
        plots.save_figure(fig, out.with_suffix(""), formats=(out.suffix[1:],))
    reporter.log(f"plot: wrote {out}")
    return 0


def _sweep(args, out: Path, reporter: common.Reporter) -> int:
    """plot SWEEP.zarr: maps of a recorded quantity over two of the sweep's axes; an ensemble's store
    (quadroar ensemble): its mean-square displacement and orientation correlation."""
    from .. import plots, sweeps

    if args.set:
        raise common.UsageError("--set: a sweep's maps read a finished sweep; set keys in the sweep file")
    if args.kind != "path":
        raise common.UsageError("--kind: a setting of a run's plot, not of a sweep's maps")
    common.sweep_libraries()
    try:
        ds = sweeps.open_dataset(args.scenario)
    except (OSError, ValueError, KeyError) as err:
        raise common.UsageError(f"{args.scenario}: not a sweep's store ({common.one_line(err)})") from None
    try:
        if "msd" in ds:  # an ensemble's store (quadroar ensemble): its statistics
            fig = plots.ensemble(ds)
        else:
            fig = plots.atlas(
                ds,
                var=args.var or "mean_velocity",
                component=args.component or "norm",
                x=args.x,
                y=args.y,
                over=args.over,
            )
    except ValueError as err:
        raise common.UsageError(str(err)) from None
    with common.writing("-o", out):
        plots.save_figure(fig, out.with_suffix(""), formats=(out.suffix[1:],))
    reporter.log(f"plot: wrote {out}")
    return 0
