"""quadroar run: simulate a scenario and write its trajectory."""

from __future__ import annotations

from ..trajectory import WRITERS
from . import common
from .signals import Interrupt


def add(sub) -> None:
    cmd = sub.add_parser(
        "run",
        help="simulate a scenario and write its trajectory",
        parents=[common.SCENARIO, common.BACKEND, common.QUIET],
    )
    cmd.add_argument("-o", "--out", required=True, help="output file, .npz (all arrays) or .csv")
    cmd.set_defaults(func=main)


def main(args) -> int:
    reporter = common.Reporter(args.quiet)
    scn = common.load(args)
    out = common.check_file("--out", args.out, tuple(WRITERS))
    backend = common.backend(args, scn, reporter)
    common.warm_up(scn, backend, reporter)
    traj = common.simulate(scn, backend, reporter)
    Interrupt.check()  # a Ctrl-C during the last chunk: write nothing
    with common.writing("--out", out):
        traj.save(out)
    x = traj.position[-1]
    reporter.log(
        f"{backend}: {traj.t.size} samples over t = {traj.t[-1]:.6g} "
        f"({traj.t[-1] / scn.program.period:.6g} periods) in {traj.metadata['wall_time_s']:.2f} s; "
        f"final X_c = ({x[0]:.6g}, {x[1]:.6g}, {x[2]:.6g}); wrote {out}"
    )
    energy = traj.metadata.get("energetics")
    if energy is not None:
        reporter.log(
            f"{backend}: mean power {energy['mean_power']:.6g}, energy per period {energy['energy_per_period']:.6g}; "
            f"Lighthill efficiency {energy['lighthill_efficiency']:.3g} (translation), "
            f"{energy['rotational_efficiency']:.3g} (rotation)"
        )
    return 0
