"""quadroar compare: both backends on one scenario, their difference over time, MuJoCo's own error
estimate, and the paper's closed-form rates next to what each backend measures."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .. import paper
from ..trajectory import atomic_output
from . import common


def add(sub) -> None:
    cmd = sub.add_parser(
        "compare",
        help="run both backends; plot their difference; table of closed-form rates",
        parents=[common.SCENARIO, common.QUIET],
    )
    cmd.add_argument("-o", "--out", default="compare", help="output folder (default: compare)")
    cmd.set_defaults(func=main)


def main(args) -> int:
    from .. import plots

    reporter = common.Reporter(args.quiet)
    outdir = common.check_folder("-o", args.out)
    scn = common.load(args)
    an = common.simulate(scn, "analytic", reporter)
    mj = common.simulate(scn, "mujoco", reporter)
    if "stopped" in an.metadata:  # the analytic solver has no contact: compare up to where it stopped
        stop = an.metadata["stopped"]
        print(
            f"the analytic run stopped at t = {stop['time']:.6g} ({stop['reason']}): both backends are compared "
            f"up to there ({an.t.size} of {mj.t.size} samples)"
        )
    cmp, table = comparison(scn, an, mj, str(args.scenario))
    name = Path(args.scenario).stem
    regime, drag = scn.mujoco.regime, scn.mujoco.drag
    with common.writing("-o", outdir):
        plots.save_figure(plots.compare_plot(cmp, f"{name}: MuJoCo ({drag}) vs analytic"), outdir / f"{name}_compare")
        with atomic_output(outdir / f"{name}_compare.json") as tmp:
            tmp.write_text(json.dumps(table, indent=2))
    width = max(map(len, cmp.rates))
    print(
        f"the paper's closed-form rates (isolated disks in free space, stroke {table['stroke_for_rates']:g}) "
        f"against both backends in free space, MuJoCo with this scenario's settings ({drag}, from "
        f"{regime.steps_per_period} steps/period, {'extrapolated' if regime.extrapolate else 'not extrapolated'}, "
        f"mujoco.tolerance {regime.tolerance:g}):"
    )
    print(f"{'rate':<{width}}  {'closed form':>14} {'analytic':>14} {'mujoco':>14} {'mujoco err':>11}")
    for key, (c, a, m) in cmp.rates.items():
        print(f"{key:<{width}}  {c:14.9f} {a:14.9f} {m:14.9f} {abs(m / c - 1):10.2e}")
    estimate = table["mujoco_error_estimate_over_size"]
    attitude = table["mujoco_attitude_error_estimate_rad"]
    print(
        f"max |X_mj - X_an| / orbit size {table['max_position_error_over_size']:.3e} (MuJoCo's own estimate "
        f"{'none: a single run' if estimate is None else f'{estimate:.3e}'}), "
        f"max attitude error {table['max_attitude_error_rad']:.3e} rad (estimate "
        f"{'none' if attitude is None else f'{attitude:.3e}'}); MuJoCo runs at "
        f"{', '.join(map(str, table['mujoco_steps_per_period']))} steps/period, mujoco.tolerance {regime.tolerance:g}; "
        f"wrote {outdir / (name + '_compare')}.png/.svg/.json"
    )
    return 0


def comparison(scn, an, mj, source: str):
    """(plots.Comparison, the JSON table) of the two backends' runs of a scenario, with the paper's
    closed-form rates against what each backend measures in free space at half the stroke. Where the
    analytic run ended early (a terminal event), over its samples only."""
    from .. import analytic, lie, plots
    from ..mj import accuracy

    n = min(an.t.size, mj.t.size)
    if not np.array_equal(an.t[:n], mj.t[:n]):
        raise common.CommandError("the two backends' runs have different sample times: nothing to compare")

    size = max(np.ptp(an.position, axis=0).max(), scn.swimmer.a)
    stroke = min(scn.swimmer.l, scn.swimmer.stroke_max) / 2
    regime, drag = scn.mujoco.regime, scn.mujoco.drag
    closed = paper.rates(scn.swimmer, stroke)
    analytic_rates = plots.measured_rates(
        scn.swimmer, stroke, lambda prog, t: analytic.integrate(scn.swimmer, prog, t, settings=scn.analytic)
    )
    mujoco_rates = plots.measured_rates(
        scn.swimmer, stroke, lambda prog, t: accuracy.integrate(scn.swimmer, prog, t, regime=regime, drag=drag)
    )
    cmp = plots.Comparison(
        t_periods=an.t[:n] / scn.program.period,
        position_error=np.linalg.norm(mj.position[:n] - an.position[:n], axis=1) / size,
        attitude_error=lie.rotation_angle(mj.quaternion[:n], an.quaternion[:n]),
        rates={k: (closed[k], analytic_rates[k], mujoco_rates[k]) for k in closed},
    )
    table = {
        "scenario": source,
        "samples_compared": int(n),
        "analytic_stopped": an.metadata.get("stopped"),
        "orbit_size": float(size),
        "max_position_error_over_size": float(cmp.position_error.max()),
        "max_attitude_error_rad": float(cmp.attitude_error.max()),
        # MuJoCo's own estimates of its errors (extrapolation.Romberg.estimate: from the three runs alone the
        # column below, |T[2][2] - T[2][1]|; with more, the row above, |T[k][2] - T[k-1][2]| / 7)
        "mujoco_error_estimate_over_size": (
            float(mj.extra["step_error"][:n].max() / size) if "step_error" in mj.extra else None
        ),
        "mujoco_attitude_error_estimate_rad": (
            float(mj.extra["attitude_step_error"][:n].max()) if "attitude_step_error" in mj.extra else None
        ),
        "mujoco_tolerance": regime.tolerance,
        "mujoco_steps_per_period": [int(n) for n in mj.extra["steps_per_period"]],
        "rates": {k: {"closed_form": v[0], "analytic": v[1], "mujoco": v[2]} for k, v in cmp.rates.items()},
        "stroke_for_rates": stroke,
    }
    return cmp, table
