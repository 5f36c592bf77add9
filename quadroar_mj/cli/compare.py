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
        help="run both backends (or the other one beside a saved run); plot their difference, MuJoCo's error "
        "estimate and the table of closed-form rates",
        parents=[common.SAVED, common.QUIET],
    )
    cmd.add_argument("-o", "--out", default="compare", help="output folder (default: compare)")
    cmd.set_defaults(func=main)


#: Why compare refuses thermal noise: each backend's run is its own realisation of the noise.
NOISY = (
    "thermal: compare puts both backends on one deterministic path, and thermal noise gives each its own "
    "realisation; set thermal.kT: 0, or compare ensembles (quadroar ensemble SCENARIO --backend ...)"
)


def _check_deterministic(scn, source) -> None:
    if scn.noisy:
        raise common.UsageError(f"{source}: {NOISY}")


def main(args) -> int:
    from .. import plots

    reporter = common.Reporter(args.quiet)
    outdir = common.check_folder("-o", args.out, make=False)
    saved = common.load_saved(args)
    if saved is not None:  # the saved run beside the other backend's, at its samples
        scn, first = saved
        _check_deterministic(scn, args.scenario)
        done = first.metadata.get("backend")
        if done not in ("analytic", "mujoco"):
            raise common.UsageError(f"{args.scenario}: a run of backend {done!r}; compare takes analytic or mujoco")
        other = common.simulate(scn, "mujoco" if done == "analytic" else "analytic", reporter, t=first.t)
        an, mj = (first, other) if done == "analytic" else (other, first)
        reporter.log(f"compare: the saved {done} run of {args.scenario} beside a new run of the other backend")
    else:
        scn = common.load(args)
        _check_deterministic(scn, args.scenario)
        an = common.simulate(scn, "analytic", reporter)
        mj = common.simulate(scn, "mujoco", reporter)
    if "step_error" not in mj.extra:  # no accuracy control (contact): a stated estimate from a halved step
        mj = _halved_step_estimate(scn, mj, reporter)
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
        outdir.mkdir(exist_ok=True)
        fig = plots.compare_plot(cmp, f"{name}: MuJoCo ({drag}) vs analytic")
        plots.save_figure(fig, outdir / f"{name}_compare")
        with atomic_output(outdir / f"{name}_compare.json") as tmp:
            tmp.write_text(json.dumps(table, indent=2))
    _print_rates(scn, cmp, table)
    estimate = table["mujoco_error_estimate_over_size"]
    attitude = table["mujoco_attitude_error_estimate_rad"]
    print(
        f"max |X_mj - X_an| / orbit size {table['max_position_error_over_size']:.3e} (MuJoCo's estimate, "
        f"{table['mujoco_error_estimate_kind']}: {estimate:.3e}), max attitude difference "
        f"{table['max_attitude_error_rad']:.3e} rad (estimate {attitude:.3e}); MuJoCo runs at "
        f"{', '.join(map(str, table['mujoco_steps_per_period']))} steps/period, mujoco.tolerance {regime.tolerance:g}"
    )
    if table["mujoco_first_contact_time"] is not None:
        before = table["max_position_error_before_contact_over_size"]
        print(
            f"MuJoCo's first wall contact at t = {table['mujoco_first_contact_time']:.6g}: before it, max "
            f"|X_mj - X_an| / orbit size {'-' if before is None else f'{before:.3e}'} (from there on, the "
            f"contact skin pushes MuJoCo's disks {scn.mujoco.regime.contact_margin:g} a off the wall, which the "
            "analytic solver has not)"
        )
    energy = table["energetics"]
    if all(energy.values()):
        span = "" if an.t.size == mj.t.size else f" (over the {table['samples_compared']} samples compared)"
        print(
            f"mean power dissipated{span}: "
            "analytic {:.6g}, mujoco {:.6g}; Lighthill efficiency {:.4g} and {:.4g}".format(
                energy["analytic"]["mean_power"],
                energy["mujoco"]["mean_power"],
                energy["analytic"]["lighthill_efficiency"],
                energy["mujoco"]["lighthill_efficiency"],
            )
        )
    print(f"wrote {outdir / (name + '_compare')}.png/.svg/.json")
    return 0


def _print_rates(scn, cmp, table) -> None:
    """The table of the paper's closed-form rates against both backends' measured ones."""
    width = max(map(len, cmp.rates))
    free = _free_space_settings(scn)
    print(
        f"the paper's closed-form rates (isolated disks in free space, stroke {table['stroke_for_rates']:g}) "
        f"against both backends in free space, MuJoCo with the settings this scenario's keys give there "
        f"({free.drag}, from {free.regime.steps_per_period} steps/period, "
        f"{'extrapolated' if free.regime.extrapolate else 'not extrapolated'}, "
        f"mujoco.tolerance {free.regime.tolerance:g}):"
    )
    framed = scn.swimmer.frame_radius > 0.0  # the closed forms are the frameless swimmer's: MuJoCo against analytic
    if framed:
        print(
            f"(with the frame's drag, frame_radius {scn.swimmer.frame_radius:g}, the closed forms are the paper's "
            "frameless swimmer's: MuJoCo's error is against the analytic rates)"
        )
    print(f"{'rate':<{width}}  {'closed form':>14} {'analytic':>14} {'mujoco':>14} {'mujoco err':>11}")
    for key, (c, a, m) in cmp.rates.items():
        print(f"{key:<{width}}  {c:14.9f} {a:14.9f} {m:14.9f} {abs(m / (a if framed else c) - 1):10.2e}")


def _energetics_compared(scn, an, mj, n: int) -> dict:
    """Each run's energetics over the n samples compared: the runs' own (runner's) when both have n, else
    recomputed on the first n (the analytic run stopped at a wall, where MuJoCo's went on pressed against it:
    over their own spans the two would average different stretches of the stroke)."""
    from .. import backends, forces
    from ..trajectory import Trajectory

    out = {}
    for name, run in (("analytic", an), ("mujoco", mj)):
        if run.t.size == n or "power" not in run.extra or n < 2:
            out[name] = run.metadata.get("energetics") if run.t.size == n else None
            continue
        head = Trajectory(
            t=run.t[:n],
            position=run.position[:n],
            quaternion=run.quaternion[:n],
            shape=run.shape[:n],
            extra={"power": np.asarray(run.extra["power"])[:n]},
        )
        out[name] = forces.energetics(scn.swimmer, backends.get(name).fluid(scn), head, scn.program.period)
    return out


def _free_space_settings(scn):
    """The MuJoCo settings the scenario's own mujoco keys give in free space with the paper's disks, where
    the rate table is measured (a scene with walls turns the accuracy control off by default, for its
    contacts, which free space has not)."""
    from .. import regime
    from ..scenario.reader import BACKEND_KEYS

    section = scn.data.get("mujoco") or {}
    given = {k: section[k] for k in BACKEND_KEYS["mujoco"] if k in section and k != "drag"}
    return regime.resolve(given, walls=False, fluid="free_space", coupled=False, native=True)


def _halved_step_estimate(scn, mj, reporter):
    """MuJoCo's run with an error estimate where its accuracy control is off (walls: contacts are not
    smooth, so no extrapolation): the same run at half the step, and twice the difference taken as the
    error of the coarser run (first order: e_h = C h, so X_h - X_h/2 = e_h / 2; measured in corner before
    its first contact, 5.9e-3 at 64 steps a period against 2 x 3.3e-3). The coarser run is the one
    compared; step_error and attitude_step_error are its estimate."""
    import dataclasses

    from .. import lie

    steps = scn.mujoco.regime.steps_per_period
    finer = common.simulate(scn.with_overrides({"mujoco.steps_per_period": 2 * steps}), "mujoco", reporter, t=mj.t)
    extra = dict(
        mj.extra,
        step_error=2.0 * np.linalg.norm(finer.position - mj.position, axis=1),
        attitude_step_error=2.0 * lie.rotation_angle(finer.quaternion, mj.quaternion),
        error_estimate_kind=np.array(f"2 x the change at a halved step, {steps} to {2 * steps} steps/period"),
    )
    return dataclasses.replace(mj, extra=extra)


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
    regime = scn.mujoco.regime
    # the rates are measured in free space: with the MuJoCo settings the scenario's keys give there (a
    # scene with walls turns the accuracy control off by default, for its contacts, which free space has not)
    free = _free_space_settings(scn)
    closed = paper.rates(scn.swimmer, stroke)
    analytic_rates = plots.measured_rates(
        scn.swimmer, stroke, lambda prog, t: analytic.integrate(scn.swimmer, prog, t, settings=scn.analytic)
    )
    mujoco_rates = plots.measured_rates(
        scn.swimmer,
        stroke,
        lambda prog, t: accuracy.integrate(scn.swimmer, prog, t, regime=free.regime, drag=free.drag),
    )
    touching = np.flatnonzero(np.asarray(mj.extra.get("contact_force", np.zeros(n)))[:n] > 0)
    before = int(touching[0]) if touching.size else n  # MuJoCo's contact skin acts from its first contact on
    kind = str(mj.extra.get("error_estimate_kind", "Romberg, from the runs at halved steps"))
    cmp = plots.Comparison(
        t_periods=an.t[:n] / scn.program.period,
        position_error=np.linalg.norm(mj.position[:n] - an.position[:n], axis=1) / size,
        attitude_error=lie.rotation_angle(mj.quaternion[:n], an.quaternion[:n]),
        rates={k: (closed[k], analytic_rates[k], mujoco_rates[k]) for k in closed},
        position_estimate=mj.extra["step_error"][:n] / size if "step_error" in mj.extra else None,
        attitude_estimate=mj.extra["attitude_step_error"][:n] if "attitude_step_error" in mj.extra else None,
        estimate_label=f"MuJoCo's error estimate ({kind})",
        contact_t=float(an.t[before] / scn.program.period) if before < n else None,
    )
    table = {
        "scenario": source,
        "samples_compared": int(n),
        "mujoco_first_contact_time": float(an.t[before]) if before < n else None,
        "max_position_error_before_contact_over_size": float(cmp.position_error[:before].max()) if before else None,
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
        "mujoco_error_estimate_kind": kind if "step_error" in mj.extra else None,
        "mujoco_tolerance": regime.tolerance,
        # a Brownian run (an external force) is one run at the regime's step
        "mujoco_steps_per_period": [int(n) for n in mj.extra.get("steps_per_period", [regime.steps_per_period])],
        "rates": {k: {"closed_form": v[0], "analytic": v[1], "mujoco": v[2]} for k, v in cmp.rates.items()},
        "energetics": _energetics_compared(scn, an, mj, n),
        "stroke_for_rates": stroke,
    }
    return cmp, table
