"""quadroar flow: the fluid velocity the swimmer drives at one instant, as streamlines and speed in a plane
through it (flow.py, flowfield_plots.py)."""

from __future__ import annotations

import math

from . import common
from .signals import Interrupt

#: The grid's side is at most this many points (a 200 x 200 field of the Stokes model takes under a second).
MAX_GRID = 1000


def add(sub) -> None:
    from ..flowfield_plots import PLANES

    cmd = sub.add_parser(
        "flow",
        help="the flow the swimmer drives at one instant: streamlines and speed in a plane through it",
        description="The fluid velocity of the scenario's fluid model at time T (the analytic solver runs the "
        "swimmer there), in a plane of the swimmer's body axes through its reference point (or of the world "
        "axes, --world), drawn as streamlines of the in-plane velocity over the speed, with the disks' "
        "sections and the walls. The Stokes model's flow is its own solution; the other models' is each "
        "disk's isolated density carrying the model's wrench (docs/flow.md).",
        parents=[common.SCENARIO, common.QUIET],
    )
    cmd.add_argument("--time", type=float, default=0.0, help="the instant (scenario time units; default 0)")
    cmd.add_argument("--plane", choices=tuple(PLANES), default="x1x3", help="the plane's two axes (default x1x3)")
    cmd.add_argument(
        "--offset",
        type=float,
        default=None,
        help="the plane's distance from the reference point along its normal (default: b for x1x3, through two "
        "disks' centres; 0 otherwise)",
    )
    cmd.add_argument("--world", action="store_true", help="the world's axes instead of the body's")
    cmd.add_argument("--extent", type=float, default=None, help="the half-width of the square (default 3 (l + a))")
    cmd.add_argument("--grid", type=int, default=200, help=f"points along each side (default 200, at most {MAX_GRID})")
    cmd.add_argument("-o", "--out", default="flow.png", help=".png, .svg or .pdf (default flow.png)")
    cmd.set_defaults(func=main)


def main(args) -> int:
    from .. import flowfield, flowfield_plots, plots, runner

    reporter = common.Reporter(args.quiet)
    out = common.check_file("-o", args.out, (".png", ".svg", ".pdf"))
    if not 8 <= args.grid <= MAX_GRID:
        raise common.UsageError(f"--grid {args.grid}: expected from 8 to {MAX_GRID} points a side")
    for option in ("time", "offset", "extent"):
        value = getattr(args, option)
        if value is not None and not math.isfinite(value):
            raise common.UsageError(f"--{option} {value}: expected a finite number")
    if args.time < 0:
        raise common.UsageError(f"--time {args.time}: expected a time of at least 0")
    if args.extent is not None and not args.extent > 0:
        raise common.UsageError(f"--extent {args.extent}: expected a positive half-width")
    scn = common.load(args)
    sw = scn.swimmer
    offset = args.offset if args.offset is not None else (sw.b if args.plane == "x1x3" and not args.world else 0.0)
    extent = args.extent if args.extent is not None else 3.0 * (sw.l + sw.a)
    reporter.log(f"flow: {args.scenario} at t = {args.time:g} ({scn.fluid_model})")
    try:
        snap = Interrupt.waiting(flowfield.snapshot, scn, args.time)  # a signal stops it at once
    except runner.RunError as err:
        raise common.CommandError(common.one_line(err)) from None
    except ValueError as err:
        raise common.UsageError(f"--time {args.time:g}: {common.one_line(err)}") from None
    pl = flowfield_plots.plane(snap.position, snap.quaternion, args.plane, offset, extent, world=args.world)
    axes = "world" if args.world else "body"
    name = scn.source.rsplit("/", 1)[-1] if scn.source else "scenario"
    title = f"{name}: {scn.fluid_model}, t = {args.time:g}, {axes} {args.plane}"
    fig = flowfield_plots.figure(snap, pl, args.grid, title)
    with common.writing("-o", out):
        plots.save_figure(fig, out.with_suffix(""), formats=(out.suffix[1:],))
    reporter.log(f"flow: wrote {out}")
    return 0
