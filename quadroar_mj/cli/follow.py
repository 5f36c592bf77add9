"""quadroar follow: a scenario's waypoints followed closed loop, replanned after every cycle."""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from .. import runner
from ..trajectory import WRITERS
from . import common
from .signals import Interrupt


def add(sub) -> None:
    cmd = sub.add_parser(
        "follow",
        help="follow a scenario's waypoints closed loop: replan after every cycle from the measured pose",
        parents=[common.SCENARIO, common.BACKEND, common.QUIET],
    )
    cmd.add_argument("-o", "--out", required=True, help="output file, .npz or .csv (a sample after every cycle)")
    cmd.add_argument(
        "--predict",
        choices=("paper", "fluid"),
        default="paper",
        help="paper: the primitives' effects in the paper's model; fluid: simulated from each measured pose in "
        "the scenario's fluid (slower; near walls)",
    )
    cmd.add_argument("--stroke", type=float, default=1.0, help="the primitives' stroke (default 1)")
    cmd.set_defaults(func=main)


def main(args) -> int:
    """Closed-loop waypoint following: the scenario's waypoints, replanned after every cycle from the
    measured pose (quadroar_mj.envs.policy)."""
    reporter = common.Reporter(args.quiet)
    scn = common.load(args)
    out = common.check_file("-o", args.out, tuple(WRITERS))
    _check_program(scn, args, reporter)
    # the waypoints as the reader checked them, tolerances (and their default) resolved
    targets = [list(w.target) for w in scn.program.waypoints]
    tolerances = [w.tolerance for w in scn.program.waypoints]
    try:
        from ..envs import policy
    except ImportError as err:
        raise common.UsageError(f"{err}") from None
    backend = common.backend(args, scn, reporter)
    sw = scn.swimmer
    start = time.perf_counter()
    result = Interrupt.waiting(  # on a worker thread: it reports no progress, and a signal must stop it at once
        policy.follow,
        targets,
        tolerance=tolerances,
        backend=backend,
        fluid=scn.fluid_model,
        stroke=args.stroke,
        position=scn.position,
        quaternion=scn.quaternion,
        geometry={k: getattr(sw, k) for k in ("a", "b", "l", "mu", "stroke_min", "stroke_max")},
        walls=scn.scene.walls if scn.has_walls else None,
        predict=args.predict,
    )
    elapsed = time.perf_counter() - start
    traj = result["trajectory"]
    meta = runner.metadata(scn, backend, elapsed)
    meta["closed_loop"] = {
        "predict": args.predict,
        "stroke": args.stroke,
        "waypoints": [list(map(float, w)) for w in targets],
        "tolerance": [float(v) for v in tolerances],
        "error": result["errors"].tolist(),
        "cycles": result["cycles"].tolist(),
        "steps_in_contact": int(result["contacts"]),
    }
    Interrupt.check()
    with common.writing("-o", out):
        dataclasses.replace(traj, metadata=meta).save(out)
    for k, (target, err, tol) in enumerate(zip(targets, result["errors"], tolerances, strict=True)):
        verdict = "reached" if err <= tol else "MISSED"
        reporter.log(
            f"{backend}: waypoint {k + 1} {np.round(target, 4).tolist()}: error {err:.3g} (tolerance {tol:g}) {verdict}"
        )
    reporter.log(f"{backend}: closed loop, {len(traj.t) - 1} cycles in {elapsed:.2f} s; wrote {out}")
    return 0 if (result["errors"] <= np.asarray(tolerances)).all() else 1


def _check_program(scn, args, reporter: common.Reporter) -> None:
    """follow takes a maneuvers program of waypoint steps, and a stroke within the geometry's limits."""
    program = scn.data.get("program", {})
    steps = program.get("steps") if program.get("kind") == "maneuvers" else None
    if not steps:
        raise common.UsageError(f"{scn.source}: follow takes a maneuvers program of waypoint steps (program.steps)")
    for k, step in enumerate(steps):
        if "waypoints" not in step:
            raise common.UsageError(
                f"{scn.source}: program.steps[{k}]: follow takes waypoint steps only, not a maneuver"
            )
        if "heading" in step:
            reporter.log(f"follow: program.steps[{k}].heading is not followed closed loop (the position only)")
    if not 0 < args.stroke <= scn.swimmer.stroke_max:
        raise common.UsageError(f"--stroke {args.stroke}: expected a stroke in (0, {scn.swimmer.stroke_max:g}]")
