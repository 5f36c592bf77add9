"""The analytic backend: the paper's resistive model solved directly (analytic.py), with no contact.

A disk that reaches a wall is a terminal event: the run ends there and its outcome keeps the samples up
to it (``Event("contact", t)``), as solve_ivp ends at a terminal event.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator

import numpy as np

from .. import analytic, brownian, fluids, forces, warm
from ..mj import native
from ..scenario import Scenario
from ..scene import Scene
from ..swimmer import Swimmer
from ..trajectory import Trajectory
from .base import Backend, Event, Outcome, RunError, contact_hint, session_fluid

#: A run's peak memory per sample, measured with tracemalloc (Fig. 5(a), 4e5 samples, run and saved):
#: 414 B (190 B before the disks' loads, two (N, 4, 3) arrays); with a margin.
BYTES_PER_SAMPLE = 512
#: The most points an analytic sweep task runs in one go (the batch a worker gets): a task costs about
#: 14 ms of Zarr writes and scheduling, 0.2 ms a point at 64 points (2-3 % of a 100-period point).
BATCH = 64


class Analytic(Backend):
    name = "analytic"
    title = "analytic"
    description = "the paper's resistive model solved directly (Magnus or Runge-Kutta), no contact"
    contact = False
    brownian = True
    bytes_per_sample = BYTES_PER_SAMPLE
    batch = BATCH

    def settings(self, scn):
        if scn.brownian:
            return {"steps_per_period": scn.analytic.steps_per_period, "method": "brownian (Euler-Maruyama on SE(3))"}
        return {"steps_per_period": scn.analytic.steps_per_period}

    def steps(self, scn, periods=None):
        """The run's steps counted at the cost of its fluid model's step (FluidModel.analytic_cost: the
        Runge-Kutta path near walls, Stokes solves), in steps of the paper's model."""
        periods = scn.periods if periods is None else periods
        model = fluids.MODELS[scn.fluid_model]
        free, bounded = model.analytic_cost
        cost = bounded if scn.has_walls else free
        if scn.brownian and (scn.has_walls or model.coupled):  # steps from Python (near walls: the drift's two
            cost = BROWNIAN_STEP + (3.0 * cost if scn.has_walls else cost)  # more resistances)
        elif scn.brownian:  # compiled over the steps: 1.7 deterministic steps a step (scripts/bench_thermal.py)
            cost = 2.0 * cost
        return "analytic.steps_per_period", periods * scn.analytic.steps_per_period * cost

    def fluid(self, scn):
        """The run's model (with_native), for the runner's evaluations (the energetics)."""
        return with_native(scn.fluid())

    def integrate(self, scn, t, *, progress, log):
        model = fluid(scn)  # built once for the run and its loads
        if scn.brownian or scn.has_walls or (model is not None and not analytic.shape_only(model)):
            warm.start(analytic.warm_kernels(scn.swimmer, model))  # (the Magnus path starts its own helper)
        if scn.brownian:
            run = brownian_run(scn, model)
            traj = run.advance(t, progress)[0]
            if log is not None and run.rejected[0]:
                log(f"{run.rejected[0]} steps rejected at a wall (a disk would have crossed it)")
            return Outcome(_with_loads(scn, traj, model))
        try:
            return Outcome(from_pose(scn, t, scn.position, scn.quaternion, model, progress))
        except analytic.ContactError as err:
            if err.trajectory is None or err.trajectory.t.size < 2:
                raise RunError(f"{scn.source or 'scenario'}: {err} ({contact_hint()})") from None
            return Outcome(err.trajectory, Event("a disk reaches a wall", float(err.time), f"{err}"))

    def stream(self, scn, t, every) -> Iterator[Trajectory]:
        model = fluid(scn)  # built once for all the pieces
        x, q = scn.position, scn.quaternion
        run = brownian_run(scn, model) if scn.brownian else None  # its noise goes on from piece to piece
        for lo in range(0, t.size - 1, every):
            if run is not None:
                yield _with_loads(scn, run.advance(t[lo : min(lo + every, t.size - 1) + 1])[0], model)
                continue
            window = t[lo : min(lo + every, t.size - 1) + 1]
            try:
                piece = from_pose(scn, window, x, q, model)
            except analytic.ContactError as err:
                raise RunError(f"{scn.source or 'scenario'}: {err} ({contact_hint()})") from None
            yield piece
            x, q = piece.position[-1], piece.quaternion[-1]

    def session(self, swimmer, fluid_model, scene, *, piece, steps, thermal=None):
        return Session(swimmer, fluid_model, scene, thermal)


#: What one Brownian step from Python (brownian.py: near walls, or in a coupled fluid) costs beyond its
#: fluid's, in paper steps (about 115 us a step for one replica, against 5.7 us).
BROWNIAN_STEP = 20.0


def brownian_run(scn: Scenario, fluid_model) -> brownian.Ensemble:
    """The scenario's Brownian dynamics (thermal noise and/or an external force), one replica."""
    return brownian.Ensemble(
        scn.swimmer,
        scn.program,
        positions=scn.position,
        quaternions=scn.quaternion,
        seeds=[scn.thermal.seed if scn.thermal is not None else 0],
        steps_per_period=scn.analytic.steps_per_period,
        fluid=fluid_model,
        boundaries=scn.scene.boundaries,
        external=scn.external,
        kT=scn.thermal.kT if scn.thermal is not None else 0.0,
    )


def fluid(scn: Scenario):
    """The solver's own paper model (None) unless the scenario asks for another fluid (with_native)."""
    return with_native(scn.fluid()) if scn.fluid_model != "free_space" else None


def with_native(model: fluids.FluidModel) -> fluids.FluidModel:
    """The model, handed the native library where it has its resistance in C (FluidModel.use_native: oseen,
    stokes, disk_walls), so that a first run compiles no kernel for it; without a C compiler, as it is (its
    compiled Python kernels, the same R to round-off)."""
    if model.native_resistance_entry() is not None:
        try:
            model.use_native(native.library())
        except native.NativeBuildError:
            pass
    return model


def from_pose(scn: Scenario, t, position, quaternion, fluid_model, progress=None) -> Trajectory:
    """The scenario's motion over t from a pose (a run's start, or where a stream's last piece ended);
    the scene's walls bound the swimmer: the solver stops where a disk would cross one (ContactError)."""
    try:
        traj = analytic.integrate(
            scn.swimmer,
            scn.program,
            t,
            position=position,
            quaternion=quaternion,
            settings=scn.analytic,
            progress=progress,
            fluid=fluid_model,
            boundaries=scn.scene.boundaries,
        )
    except analytic.ContactError as err:
        if err.trajectory is not None:
            err.trajectory = _with_loads(scn, err.trajectory, fluid_model)
        raise
    return _with_loads(scn, traj, fluid_model)


def _with_loads(scn: Scenario, traj: Trajectory, fluid_model) -> Trajectory:
    """The trajectory with each disk's fluid force and torque (forces.analytic_loads, with the external
    force's motion)."""
    loads = forces.analytic_loads(scn.swimmer, fluid_model, traj, scn.program, scn.external)
    return dataclasses.replace(traj, extra={**traj.extra, **loads})


class Session:
    """The analytic solver advanced piece by piece from a pose and a shape (no contact: a piece that
    would take a disk across a wall is undone, and says so)."""

    def __init__(self, swimmer: Swimmer, fluid_model: str, scene: Scene | None = None, thermal=None):
        self.swimmer = swimmer
        # the solver's own paper model in free space, as fluid() gives a scenario's
        self.fluid = None if fluid_model == "free_space" else session_fluid(swimmer, fluid_model, scene)
        self.boundaries = scene.boundaries if scene is not None else None
        self.thermal, self.noise = thermal, None

    def reset(self, position, quaternion, shape, seed: int | None = None) -> None:
        self.state = (np.array(position, float), np.array(quaternion, float), np.array(shape, float))
        if self.thermal is not None and (self.noise is None or seed is not None):
            self.noise = brownian.Ensemble(
                self.swimmer,
                None,
                positions=self.state[0],
                quaternions=self.state[1],
                seeds=[self.thermal.seed if seed is None else seed],
                steps_per_period=analytic.DEFAULT_STEPS_PER_PERIOD,
                fluid=self.fluid,
                boundaries=self.boundaries,
                kT=self.thermal.kT,
            )

    def advance(self, program, t0: float, t1: float):
        """Run the program over [t0, t1] from the state; returns (position, quaternion, shape, contact)."""
        x, q, _ = self.state
        if self.noise is not None:  # Brownian: the walls repel; contact is a step rejected at one
            self.noise.program, self.noise.x[0], self.noise.q[0] = program, x, q
            rejected = int(self.noise.rejected[0])
            traj = self.noise.advance(np.array([t0, t1]))[0]
            self.state = (traj.position[-1], traj.quaternion[-1], traj.shape[-1])
            return (*self.state, bool(self.noise.rejected[0] > rejected))
        try:
            traj = analytic.integrate(
                self.swimmer,
                program,
                np.array([t0, t1]),
                position=x,
                quaternion=q,
                fluid=self.fluid,
                boundaries=self.boundaries,
            )
        except analytic.ContactError:
            return (*self.state, True)  # undone: the swimmer stays where it was
        self.state = (traj.position[-1], traj.quaternion[-1], traj.shape[-1])
        return (*self.state, False)

    def close(self) -> None:
        pass
