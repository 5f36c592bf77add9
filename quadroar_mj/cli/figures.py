"""quadroar figures: the paper's Figs. 4-8 and the fluid models against Stokes flow, free and near a wall."""

from __future__ import annotations

from .. import scenario
from . import common


def add(sub) -> None:
    cmd = sub.add_parser(
        "figures",
        help="regenerate the paper's Figs. 4-8 and the fluid models against Stokes flow, free and near a wall "
        "(PNG and SVG)",
        parents=[common.QUIET],
    )
    cmd.add_argument("outdir")
    cmd.set_defaults(func=main)


def main(args) -> int:
    from .. import plots

    reporter = common.Reporter(args.quiet)
    outdir = common.check_folder("OUTDIR", args.outdir)
    folder = common.scenario_dir()

    def run(path):
        if not path.is_file():
            raise common.UsageError(f"figure scenario {path} is missing: run from a checkout of the repository")
        scn = scenario.load(path)
        return scn, common.simulate(scn, "analytic", common.Reporter(quiet=True))

    paper = sum(len(v) for v in plots.PAPER_FIGURES.values())
    fluids = len(plots.FLUID_SPACINGS) * len(plots.FLUID_MODELS)
    total = paper + fluids + len(plots.WALL_HEIGHTS)
    with reporter.progress("figures") as update:
        written = plots.paper_figures(folder, outdir, run=run, progress=lambda n: update(n / total))
        written += plots.fluid_figure(outdir, progress=lambda n: update((paper + n) / total))
        written += plots.wall_figure(outdir, progress=lambda n: update((paper + fluids + n) / total))
    for path in written:
        print(path)
    return 0
