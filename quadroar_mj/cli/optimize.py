"""quadroar optimize: the best periodic stroke for a scenario's maneuver (the analytic solver searches,
MuJoCo confirms), written as a scenario that quadroar run reproduces."""

from __future__ import annotations

import json

from .. import optimizer as optimize
from ..checks import ParameterError
from ..trajectory import atomic_output
from . import common


def add(sub) -> None:
    cmd = sub.add_parser(
        "optimize",
        help="search the best periodic (Fourier) stroke for a scenario's maneuver; write it as a scenario",
        parents=[common.SCENARIO, common.QUIET],
    )
    cmd.add_argument(
        "-o",
        "--out",
        required=True,
        help="the best stroke as a scenario file (.yaml); beside it a .json of what the search found",
    )
    cmd.add_argument(
        "--objective",
        choices=optimize.OBJECTIVES,
        default="efficiency",
        help="efficiency (Lighthill's, along the target) or speed (the most move per period at a power "
        "bound) (default: efficiency)",
    )
    cmd.add_argument(
        "--target",
        default=None,
        help=f"the body axis to move along or turn about: {', '.join(optimize.gaits.COMPONENTS)}, or -x1 ... the "
        "other way (default: the axis of the scenario's own stroke)",
    )
    cmd.add_argument("--harmonics", type=int, default=3, help="harmonics per shape variable (default 3)")
    cmd.add_argument("--restarts", type=int, default=3, help="searches from seeded starts (default 3)")
    cmd.add_argument("--seed", type=int, default=0, help="the restarts' seed (default 0)")
    cmd.add_argument(
        "--max-power",
        type=float,
        default=None,
        help="(speed) the bound on the mean power (default: the scenario's own stroke's)",
    )
    cmd.add_argument("--periods", type=int, default=4, help="the written scenario's duration (default 4)")
    cmd.add_argument("--no-confirm", action="store_true", help="skip the MuJoCo run of the best stroke")
    cmd.set_defaults(func=main)


def main(args) -> int:
    reporter = common.Reporter(args.quiet)
    out = common.check_file("-o", args.out, (".yaml", ".yml"))
    scn = common.load(args)
    with reporter.progress(f"optimize {args.objective}") as update:
        try:
            result = optimize.optimize(
                scn,
                objective=args.objective,
                target=args.target,
                harmonics=args.harmonics,
                restarts=args.restarts,
                seed=args.seed,
                max_power=args.max_power,
                periods=args.periods,
                confirm=not args.no_confirm,
                progress=update,
            )
        except ParameterError as err:
            option = {"max_power": "max-power"}.get(err.key, err.key)
            raise common.UsageError(f"--{option}: {err.message}") from None
    record = out.with_suffix(".json")  # beside it: what the search found, in full
    search = {"harmonics": args.harmonics, "restarts": args.restarts, "seed": args.seed, "periods": args.periods}
    with common.writing("-o", out):
        with atomic_output(record) as tmp:
            tmp.write_text(json.dumps(result.to_data(**search), indent=1, default=float), encoding="utf-8")
        with atomic_output(out) as tmp:
            tmp.write_text(result.to_yaml(), encoding="utf-8")
    reporter.log(f"optimize: {result.summary()}; {result.evaluations} analytic runs; wrote {out} and {record}")
    print(result.summary())
    return 0
