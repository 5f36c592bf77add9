"""The MuJoCo backend: a scenario run by the MuJoCo engine of ``quadroar_mj.mj`` (servos for the shape,
the fluid as a passive force, contact with walls), to the accuracy its ``mujoco`` section sets.

This module is the only one that reads a Scenario for MuJoCo: the engine (``mj.accuracy``,
``mj.stepper``) takes a swimmer, a program, a fluid model and sample times. mujoco itself is imported on
first use, so that importing the package stays cheap.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator

import numpy as np

from .. import fluids
from .. import regime as settings
from ..scenario import Scenario, ScenarioError
from ..trajectory import Trajectory
from .base import Backend, Outcome, check_trajectory, session_fluid

#: A run's peak memory per sample, measured with tracemalloc (Fig. 5(a), 4e5 samples, run and saved):
#: 1570 B, its Romberg table and the disks' loads (and the joint velocities they are computed from) of
#: each run included (650 B before the loads); with a margin.
BYTES_PER_SAMPLE = 2048
#: MuJoCo's native steps per second on one core (scripts/bench_mujoco.py: 200k-280k), for estimates.
STEPS_PER_SECOND = 2e5


class MuJoCo(Backend):
    name = "mujoco"
    title = "MuJoCo"
    description = "MuJoCo with the fluid as a passive force, servos for the shape, contact with walls"
    contact = True
    bytes_per_sample = BYTES_PER_SAMPLE
    batch = 1

    def settings(self, scn):
        return {**dataclasses.asdict(scn.mujoco.regime), "drag": scn.mujoco.drag}

    def steps(self, scn, periods=None):
        return "mujoco.steps_per_period", scn.mujoco.regime.min_steps(scn.periods if periods is None else periods)

    def seconds(self, scn, periods):
        """With the paper's drag, the fewest runs side by side on the machine's cores (interacting and
        near-wall fluids cost more a step)."""
        regime = scn.mujoco.regime
        return regime.min_wall_steps(periods, settings.threads(scn.mujoco.drag)) / STEPS_PER_SECOND

    def fluid(self, scn):
        """A coupled fluid on a native drag path through its compiled entry point (mj.drag.CompiledFluid),
        the one the run itself compiled."""
        from ..mj import drag

        return drag.compiled(scn.fluid(), scn.mujoco.drag)

    def prepare(self, scn):
        from ..mj import native

        if scn.mujoco.drag in ("plugin", "native"):
            try:
                native.library()
            except native.NativeBuildError as err:
                raise ScenarioError(
                    "mujoco.drag", f"{str(err).splitlines()[0]} (or set mujoco.drag: callback)", scn.source
                ) from None

    def integrate(self, scn, t, *, progress, log):
        from ..mj import regime

        try:
            return Outcome(simulate(scn, t, progress=progress, log=log))
        except regime.RegimeError as err:
            raise ScenarioError(err.key, str(err), scn.source) from None

    def stream(self, scn, t, every) -> Iterator[Trajectory]:
        from ..mj import stepper

        regime = scn.mujoco.regime
        if regime.min_runs > 1:
            raise ScenarioError(
                "mujoco.extrapolate" if regime.extrapolate else "mujoco.tolerance",
                "a MuJoCo run streams only as one run: set mujoco.extrapolate: false and mujoco.tolerance: 0 "
                "(extrapolation and the accuracy control combine whole runs at halved steps)",
                scn.source,
            )
        prepared = prepare_one_run(scn, t, regime)
        steps = stepper.stepping(prepared, scn.program, t, position=scn.position, quaternion=scn.quaternion)
        last = 0
        for reached in steps:
            if reached - last >= every or reached == t.size - 1:
                yield steps.piece(last, reached)
                last = reached
        check_trajectory(steps.trajectory(), scn, self.name)  # the whole run's warning counters

    def session(self, swimmer, fluid_model, scene, *, piece, steps):
        from ..mj import session

        fluid = session_fluid(swimmer, fluid_model, scene)
        return session.Session(swimmer, fluid, piece=piece, steps=steps, scene=scene)


def prepare_one_run(scn: Scenario, t, regime):
    """One MuJoCo run of a scenario prepared at ``regime``'s step (mj.stepper.prepare with the scenario's
    swimmer, program, fluid, drag path, start pose and walls): what a stream and the live viewer step."""
    from ..mj import stepper

    return stepper.prepare(
        scn.swimmer,
        scn.program,
        t,
        regime=regime,
        fluid=scn.fluid(),
        drag=scn.mujoco.drag,
        position=scn.position,
        quaternion=scn.quaternion,
        scene=scn.scene if scn.has_walls else None,
    )


def simulate(
    scn: Scenario,
    t: np.ndarray,
    *,
    regime: settings.Regime | None = None,
    drag: str | None = None,
    progress=None,
    log=None,
    workers: int | None = None,
) -> Trajectory:
    """Run a scenario in MuJoCo over the sample times t (what the backend's integrate does), with the
    scenario's own regime and drag path unless given; workers: as mj.accuracy.integrate's."""
    from ..mj import accuracy

    regime = scn.mujoco.regime if regime is None else regime
    units = natural_units(scn)
    sw, program, position, run_regime = scn.swimmer, scn.program, scn.position, regime
    if units is None:
        fluid = scn.fluid()
    else:
        sw, program, run_regime = units.swimmer(sw), units.program(program), units.regime(regime)
        fluid = fluids.make(scn.fluid_model, mu=sw.mu, resolution=scn.fluid_resolution)
        position, t = np.asarray(position) / units.length, np.asarray(t) / units.time
        if log is not None:
            log(
                f"mujoco: run in natural units (length a = {units.length:.4g}, time T/2pi = {units.time:.4g}, "
                f"viscosity {units.viscosity:.4g}), where MuJoCo resolves the matched inertia; results in "
                "the scenario's units"
            )
    traj = accuracy.integrate(
        sw,
        program,
        t,
        regime=run_regime,
        fluid=fluid,
        drag=scn.mujoco.drag if drag is None else drag,
        position=position,
        quaternion=scn.quaternion,
        progress=progress,
        log=log,
        scene=scn.scene if scn.has_walls else None,
        max_steps=math.inf if scn.allow_large else settings.MAX_STEPS,
        workers=workers,
    )
    if units is not None:
        traj = units.restore(traj)
    if log is not None:
        accuracy.report(traj, scn.swimmer, regime, log)
    return traj


def natural_units(scn: Scenario):
    """The units a free-space scenario is run in when they are not its own (mj.units: the disk radius,
    the stroke period / 2 pi, the viscosity), or None: a scene with walls keeps its model files' units."""
    from ..mj import units

    if scn.has_walls:
        return None
    natural = units.Units.natural(scn.swimmer, scn.program.period)
    return None if natural.identity else natural
