"""quadroar view: the scenario live in MuJoCo's interactive viewer (the program drives the servos, the
run's own fluid model; space pauses, the right arrow steps)."""

from __future__ import annotations

from . import common


def add(sub) -> None:
    cmd = sub.add_parser(
        "view",
        help="the scenario live in MuJoCo's interactive viewer: the servos, the fluid; space pauses, right steps",
        parents=[common.SCENARIO, common.QUIET],
    )
    cmd.add_argument("--speed", type=float, default=1.0, help="body-link periods per second (default 1)")
    cmd.set_defaults(func=main)


def main(args) -> int:
    from .. import viewing

    reporter = common.Reporter(args.quiet)
    if not viewing.has_display():
        raise common.UsageError("view: MuJoCo's viewer needs a display (DISPLAY is unset); use quadroar render")
    if not (args.speed > 0 and args.speed < float("inf")):
        raise common.UsageError(f"--speed: expected a positive finite number, got {args.speed!r}")
    scn = common.load(args)
    reporter.log("view: space pauses and resumes, the right arrow steps once while paused; close the window to end")
    live = viewing.view(scn, speed=args.speed)
    reporter.log(f"view: ended at t = {live.data.time:.6g} ({live.data.time / scn.program.period:.4g} periods)")
    return 0
