"""MuJoCo runs to the accuracy a regime asks for: runs at halved steps combined by Romberg extrapolation
(extrapolation.py) until the backend's own error estimate meets mujoco.tolerance; the fewest runs side by
side on threads.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import dataclasses
import math
import threading
import warnings
from collections.abc import Callable

import numpy as np

from .. import extrapolation, fluids
from .. import regime as settings
from ..programs import Program
from ..regime import DRAGS, MAX_STEPS, WALL_STEPS_PER_PERIOD  # noqa: F401 (part of this module's API)
from ..scene import Scene
from ..swimmer import Swimmer
from ..trajectory import Trajectory
from . import drag
from . import regime as mjregime
from .stepper import prepare, run_steps, walled


def integrate(
    sw: Swimmer,
    program: Program,
    t: np.ndarray,
    *,
    regime: settings.Regime = settings.Regime(),
    fluid: fluids.FluidModel | None = None,
    drag: str = "plugin",
    position=(0, 0, 0),
    quaternion=(1, 0, 0, 0),
    progress: Callable[[float], None] | None = None,
    log: Callable[[str], None] | None = None,
    scene: Scene | str | None = None,
    max_steps: float = settings.MAX_STEPS,
    workers: int | None = None,
) -> Trajectory:
    """Simulate in MuJoCo over the sample times t, to the regime's accuracy: runs at the step h of
    regime.steps_per_period, then h/2, h/4, ..., combined by Romberg extrapolation (extrapolation.py)
    until the error estimate meets regime.tolerance (regime.min_runs at least: the three an extrapolated
    result needs, whose estimate is the column below; then one at a time, none beyond
    regime.max_steps_per_period or max_steps in all: then a RegimeWarning says what was reached).

    workers: threads for the first regime.min_runs runs, which are needed whatever the estimate says
    (default: the machine's cores); they run side by side on the compiled drag paths (MuJoCo's rollout
    and the native callback release the GIL), one at a time on the Python callback. The result is the
    same, bit for bit, whatever the number of workers.

    scene: None (the swimmer alone, in free space) or a Scene (or a scene's name) to run in. The result's
    extra arrays add steps_per_period (of each run) and, with an estimate, step_error (the estimated
    position error per sample), attitude_step_error (rad) and error_estimate (the number compared with the
    tolerance).
    """
    fluid = fluid or fluids.FreeSpace(sw.mu)
    runs = Refinement(
        sw,
        program,
        t,
        regime=regime,
        fluid=fluid,
        drag=drag,
        position=position,
        quaternion=quaternion,
        scene=scene,
        progress=progress,
        log=log,
    )
    workers = settings.threads(drag, workers)
    if workers > 1 and regime.min_runs > 1:
        runs.first_side_by_side(workers)
    return runs.result(runs.refine(max_steps))


class Refinement:
    """The runs of one MuJoCo run to a tolerance: their Romberg table, the steps per period of each, and
    the progress shown, as a share of the runs planned (a run at h / 2^k costs 2^k coarse runs), never
    backwards."""

    def __init__(self, sw, program, t, *, regime, fluid, drag, position, quaternion, scene, progress, log):
        self.sw, self.program, self.t, self.regime, self.fluid, self.drag = sw, program, t, regime, fluid, drag
        self.position, self.quaternion, self.scene, self.progress, self.log = position, quaternion, scene, progress, log
        self.table = extrapolation.Romberg(
            column=regime.column, moves=not (walled(scene) or fluid.pose_dependent), floor=max(sw.l, sw.b)
        )
        self.periods = (t[-1] - t[0]) / program.period
        self.levels: list[int] = []  # steps per period of the runs so far
        self.done, self.planned, self.shown = 0.0, 2.0**regime.min_runs - 1, 0.0

    def make(self, refine: int):
        """The prepared run at the coarse step / refine."""
        return prepare(
            self.sw,
            self.program,
            self.t,
            regime=self.regime,
            fluid=self.fluid,
            drag=self.drag,
            refine=refine,
            position=self.position,
            quaternion=self.quaternion,
            scene=self.scene,
        )

    def advance(self, fraction: float, refine: int) -> None:
        self.shown = max(self.shown, min(1.0, (self.done + refine * fraction) / self.planned))
        self.progress(self.shown)

    def add(self, message: Callable) -> None:
        """One more run, at half the last one's step; message(run): its log line."""
        refine = 2 ** len(self.levels)
        run = self.make(refine)
        if self.log is not None:
            self.log(message(run))
        part = None if self.progress is None else (lambda f, r=refine: self.advance(f, r))
        steps = run_steps(run, self.program, self.t, position=self.position, quaternion=self.quaternion, progress=part)
        self.table.add(steps.trajectory(loads=False))
        self.finest = steps
        self.levels.append(round(run.period_steps))
        self.done += refine

    def first_side_by_side(self, workers: int) -> None:
        """The fewest runs (needed whatever the estimate says), `workers` at a time."""
        runs = [self.make(2**k) for k in range(self.regime.min_runs)]  # compiled before any callback is installed
        if self.log is not None:
            steps = ", ".join(str(round(r.period_steps)) for r in runs)
            self.log(f"{runs[0].summary()}; runs at {steps} steps/period, {min(workers, len(runs))} at a time")
        done = side_by_side(runs, self.program, self.t, self.position, self.quaternion, workers, self.progress)
        for run, steps in zip(runs, done, strict=True):
            self.table.add(steps.trajectory(loads=False))
            self.levels.append(round(run.period_steps))
        self.finest = done[-1]
        self.done, self.shown = self.planned, 1.0

    def refine(self, max_steps: float):
        """Runs at halved steps until the estimate meets the tolerance (the fewest runs first); the last
        estimate (None without a tolerance). A RegimeWarning says where a limit stopped it."""
        regime, levels = self.regime, self.levels
        while self.table.levels < regime.min_runs:
            self.add(
                lambda run: (
                    run.summary()
                    if not levels
                    else f"mujoco: run {len(levels) + 1} at {round(run.period_steps)} steps/period"
                )
            )
        if regime.tolerance == 0:
            return None
        while True:
            estimate = self.table.estimate()
            if estimate.relative <= regime.tolerance:
                return estimate
            finer = 2 * levels[-1]
            if finer > regime.max_steps_per_period or self.periods * (sum(levels) + finer) > max_steps:
                limit = (
                    f"mujoco.max_steps_per_period {regime.max_steps_per_period}"
                    if finer > regime.max_steps_per_period
                    else f"the most solver steps a run may take, {max_steps:.0e},"
                )
                warnings.warn(
                    f"mujoco: the error estimate {estimate.relative:.2g} is above mujoco.tolerance "
                    f"{regime.tolerance:g} after runs at up to {levels[-1]} steps/period ({limit} stops the next): "
                    "raise mujoco.max_steps_per_period or mujoco.tolerance",
                    mjregime.RegimeWarning,
                    stacklevel=3,
                )
                return estimate
            self.planned = self.done + 2 ** len(levels)
            self.add(
                lambda run, estimate=estimate: (
                    f"mujoco: error estimate {estimate.relative:.2g} > mujoco.tolerance {regime.tolerance:g}: "
                    f"one more run, at {round(run.period_steps)} steps/period"
                )
            )

    def result(self, estimate) -> Trajectory:
        """The table's result with the runs' steps per period and, where it has one, the error estimate
        (the loop's last, or, with tolerance 0, the three runs')."""
        result = self.table.result()
        # the disks' loads of the run whose extra arrays the result keeps, the finest (a fluid evaluation a
        # sample: computed for that run alone)
        extra = dict(result.extra, **self.finest.loads(), steps_per_period=np.array(self.levels))
        if self.table.estimated:
            if estimate is None:
                estimate = self.table.estimate()
            extra.update(
                step_error=estimate.position,
                attitude_step_error=estimate.attitude,
                error_estimate=np.array(estimate.relative),
            )
        return dataclasses.replace(result, extra=extra)


class Cancelled(Exception):
    """Another run of a side-by-side set failed or was interrupted: this one stops at its next chunk."""


def side_by_side(runs, program, t, position, quaternion, workers, progress) -> list:
    """The runs' steps (stepper.run_steps, each run's trajectory and loads), `workers` at a time, the
    finest first. Every run's drag callback is
    installed here before any run starts and removed after all have ended, so that the native registry
    does not change while a run steps; progress gets the share of the steps done, never backwards. The
    first error (an interrupt raised from progress, a failed run, a signal here) stops the other runs at
    their next chunk and is raised."""
    lock = threading.Lock()
    cancel = threading.Event()
    planned = sum(run.refine for run in runs)
    done = dict.fromkeys((run.refine for run in runs), 0.0)
    shown = [0.0]

    def part(refine):
        def report(fraction):
            if cancel.is_set():
                raise Cancelled
            if progress is None:
                return
            with lock:
                if cancel.is_set():  # another run's report raised while this one waited for the lock
                    raise Cancelled
                done[refine] = fraction
                value = sum(k * f for k, f in done.items()) / planned
                if value > shown[0]:
                    shown[0] = value
                    try:
                        progress(value)
                    except BaseException:
                        cancel.set()  # at once, not when the main thread sees it: no run reports again
                        raise

        return report

    with contextlib.ExitStack() as stack:
        for run in runs:
            callback = drag.drag_callback(run.built, run.fluid)
            if callback is not None:
                stack.enter_context(callback)
        with concurrent.futures.ThreadPoolExecutor(min(workers, len(runs))) as pool:
            futures = {
                run.refine: pool.submit(
                    run_steps,
                    run,
                    program,
                    t,
                    position=position,
                    quaternion=quaternion,
                    progress=part(run.refine),
                    registered=True,
                )
                for run in sorted(runs, key=lambda run: -run.refine)
            }
            try:
                concurrent.futures.wait(futures.values(), return_when=concurrent.futures.FIRST_EXCEPTION)
                failed = [f for f in futures.values() if f.done() and f.exception() is not None]
                if failed and all(isinstance(f.exception(), Cancelled) for f in failed):
                    # a run stopped by another's error can end first: wait for the one that raised it
                    concurrent.futures.wait(futures.values())
                    failed = [f for f in futures.values() if f.exception() is not None]
                if failed:
                    failed.sort(key=lambda f: isinstance(f.exception(), Cancelled))
                    raise failed[0].exception()
                return [futures[run.refine].result() for run in runs]
            except BaseException:
                cancel.set()  # the others stop at their next chunk; the pool waits for them
                raise


def report(traj: Trajectory, swimmer: Swimmer, regime: settings.Regime, log: Callable[[str], None]) -> None:
    """Log what a run's extra arrays say: shape tracking, wall contacts, the runs and their error estimate."""
    worst = traj.extra["tracking_error"].max(axis=0)
    log(
        f"mujoco: shape tracking error max |s - s_ref| = {worst[:2].max():.2e}, "
        f"max |th - th_ref| = {worst[2:].max():.2e} rad"
    )
    if "wall_gap" in traj.extra:
        gap = float(traj.extra["wall_gap"].min())
        log(
            "mujoco: walls: no contact"
            if math.isinf(gap)
            else f"mujoco: walls: closest approach {gap / swimmer.a:.3g} a "
            f"({'PENETRATION' if gap < 0 else 'clear'}; contact skin {regime.contact_margin:g} a), "
            f"largest contact force {traj.extra['contact_force'].max():.3g}"
        )
    runs = ", ".join(str(n) for n in traj.extra["steps_per_period"])
    how = "extrapolated from runs" if regime.extrapolate and traj.extra["steps_per_period"].size > 1 else "runs"
    if "error_estimate" in traj.extra:
        estimate = float(traj.extra["error_estimate"])
        log(
            f"mujoco: {how} at {runs} steps/period; error estimate {estimate:.2g} (position at most "
            f"{traj.extra['step_error'].max():.3g}, attitude {traj.extra['attitude_step_error'].max():.2g} rad), "
            f"mujoco.tolerance {regime.tolerance:g}: {'met' if estimate <= regime.tolerance else 'NOT MET'}"
        )
    else:
        log(f"mujoco: {how} at {runs} steps/period; no error estimate (mujoco.tolerance 0)")
