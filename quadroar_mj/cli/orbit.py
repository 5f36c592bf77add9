"""quadroar orbit: a scenario's largest Lyapunov exponent and its orbit's type (periodic, quasi-periodic,
drifting, chaotic) from its return map (orbits.py)."""

from __future__ import annotations

import dataclasses
import math

from . import common
from .signals import Interrupt


def add(sub) -> None:
    cmd = sub.add_parser(
        "orbit",
        help="the largest Lyapunov exponent of a scenario's orbit and its type from the return map",
        description="A twin of the run started delta away in pose, pulled back every --every periods "
        "(Benettin's method; MuJoCo: unrenormalised), gives the largest Lyapunov exponent; the poses at whole "
        "periods give the orbit's type. In free space every exponent is zero (docs/orbits.md).",
        parents=[common.SCENARIO, common.QUIET],
    )
    cmd.add_argument("--periods", type=float, default=None, help="the run's length (default: the scenario's)")
    cmd.add_argument("--every", type=float, default=5.0, help="periods between renormalisations (default 5)")
    cmd.add_argument("--delta", type=float, default=1e-6, help="the twin's initial separation (default 1e-6)")
    cmd.add_argument("--backend", choices=("analytic", "mujoco"), default="analytic", help="default: analytic")
    cmd.set_defaults(func=main)


def main(args) -> int:
    from .. import orbits, runner

    reporter = common.Reporter(args.quiet)
    for option in ("periods", "every", "delta"):
        value = getattr(args, option)
        if value is not None and not (math.isfinite(value) and value > 0):
            raise common.UsageError(f"--{option} {value}: expected a positive finite number")
    scn = common.load(args)
    periods = args.periods if args.periods is not None else scn.periods
    if not 4 <= periods <= 1e6:
        raise common.UsageError(f"--periods {periods:g}: expected from 4 to 1e6 periods")
    reporter.log(f"orbit: {args.scenario}, {periods:g} periods ({args.backend}, {scn.fluid_model})")

    def measure():
        exponent = orbits.lyapunov(scn, periods, delta=args.delta, every=args.every, backend=args.backend)
        run = dataclasses.replace(scn, duration_periods=float(periods), duration_time=None, samples_per_period=1)
        traj = runner.run(run, args.backend, with_metadata=False)
        return exponent, orbits.classify(scn, traj, exponent)

    try:  # on a worker thread: the runs report no progress, and a signal must still stop them at once
        exponent, orbit = Interrupt.waiting(measure)
    except runner.RunError as err:
        raise common.CommandError(common.one_line(err)) from None
    except ValueError as err:
        raise common.UsageError(common.one_line(err)) from None
    T = scn.program.period
    returns = f", returns after {orbit.returns} periods" if orbit.returns else ""
    print(
        f"largest Lyapunov exponent {exponent.value * T:.3e} a period ({exponent.value:.3e} a unit time) over "
        f"{periods:g} periods\norbit: {orbit.kind}{returns}; drift {orbit.drift:.4g} a period, "
        f"extent {orbit.extent:.4g}"
    )
    return 0
