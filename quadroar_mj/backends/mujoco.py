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
    brownian = True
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

        if overdamped_run(scn, scn.fluid()):  # thermal noise near walls: drag "none", light masses
            if scn.mujoco.regime.inertia == "matched":
                raise ScenarioError("mujoco.inertia", MATCHED_OVERDAMPED, scn.source)
            return
        check_frame(scn.swimmer, scn.mujoco.drag, scn.source)
        if scn.mujoco.regime.inertia == "light" and scn.mujoco.drag in ("plugin", "native", "callback"):
            raise ScenarioError("mujoco.inertia", LIGHT_EXPLICIT.format(drag=scn.mujoco.drag), scn.source)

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
        if regime.min_runs > 1 and not scn.brownian:  # a Brownian run is one run (thermal_run)
            raise ScenarioError(
                "mujoco.extrapolate" if regime.extrapolate else "mujoco.tolerance",
                "a MuJoCo run streams only as one run: set mujoco.extrapolate: false and mujoco.tolerance: 0 "
                "(extrapolation and the accuracy control combine whole runs at halved steps)",
                scn.source,
            )
        units = natural_units(scn) if scn.brownian else None  # as thermal_run, so that the pieces are its run
        prepared = prepare_one_run(scn, t, regime, units)
        _, program, _, position, times, _ = _in_units(scn, t, regime, units)
        steps = stepper.stepping(prepared, program, times, position=position, quaternion=scn.quaternion)
        restore = (lambda piece: piece) if units is None else units.restore
        last = 0
        for reached in steps:
            if reached - last >= every or reached == t.size - 1:
                yield restore(steps.piece(last, reached))
                last = reached
        check_trajectory(restore(steps.trajectory()), scn, self.name)  # the whole run's warning counters

    def session(self, swimmer, fluid_model, scene, *, piece, steps, thermal=None):
        from ..mj import session

        fluid = session_fluid(swimmer, fluid_model, scene)
        return session.Session(swimmer, fluid, piece=piece, steps=steps, scene=scene, thermal=thermal)


#: Why a thermal run near walls refuses matched inertia (mj/overdamped.py).
MATCHED_OVERDAMPED = (
    "matched inertia with thermal noise near walls: MuJoCo's overdamped step there (mj/overdamped.py) needs "
    "masses light against the drag; leave mujoco.inertia unset (light there)"
)


def overdamped_run(scn: Scenario, fluid) -> bool:
    """Whether a MuJoCo run of the scenario takes the overdamped step (mj.overdamped.needs). It then drags
    the disks itself, whatever mujoco.drag says."""
    from ..mj import overdamped

    return overdamped.needs(fluid, scn.swimmer, scn.thermal)


#: Why light inertia is refused on an explicit drag path: the disks' light masses (mujoco.disk_mass, 1e-3)
#: against an explicit drag of order 16 mu a need a step below 2 m / c, some 50,000 a period, where MuJoCo
#: stops at max_steps_per_period (the run went bad with mjWARN_BADQACC after every refinement).
LIGHT_EXPLICIT = (
    "light with mujoco.drag: {drag} (an explicit drag) is unstable at every step MuJoCo takes: the light "
    "masses need tens of thousands of steps a period; use mujoco.inertia: matched (the default there), or "
    "mujoco.drag: actuators (the implicit drag that light inertia is for)"
)


def check_frame(swimmer, drag_path: str, source=None) -> None:
    """Raise ScenarioError (key mujoco.drag) for a frame of finite radius on the actuator drag path, which
    cannot carry its drag (mj.build.NO_FRAME_ACTUATORS)."""
    if swimmer.frame_radius > 0.0 and drag_path == "actuators":
        from ..mj.build import NO_FRAME_ACTUATORS

        raise ScenarioError("mujoco.drag", NO_FRAME_ACTUATORS, source)


def _in_units(scn: Scenario, t, regime, units):
    """(swimmer, program, fluid, start position, sample times, regime) of a scenario, in natural units if
    given (mj.units.Units), else its own."""
    sw, program, fluid, position, t = scn.swimmer, scn.program, scn.fluid(), scn.position, np.asarray(t)
    if units is None:
        return sw, program, fluid, position, t, regime
    sw = units.swimmer(sw)
    fluid = fluids.make(scn.fluid_model, mu=sw.mu, resolution=scn.fluid_resolution, swimmer=sw)
    position = np.asarray(position) / units.length
    return sw, units.program(program), fluid, position, t / units.time, units.regime(regime)


def prepare_one_run(scn: Scenario, t, regime, units=None):
    """One MuJoCo run of a scenario prepared at ``regime``'s step (mj.stepper.prepare with the scenario's
    swimmer, program, fluid, drag path, start pose and walls): what a stream and the live viewer step. A
    Brownian scenario's run carries its forces (mj.thermal; near walls mj.overdamped), in ``units`` if
    given (natural units: mj.units.Units)."""
    from ..mj import overdamped, stepper, thermal

    sw, program, fluid, position, t, regime = _in_units(scn, t, regime, units)
    near = overdamped_run(scn, fluid)  # thermal noise near walls: the overdamped step drags the disks
    run = stepper.prepare(
        sw,
        program,
        t,
        regime=regime,
        fluid=fluid,
        drag="none" if near else scn.mujoco.drag,
        position=position,
        quaternion=scn.quaternion,
        scene=scn.scene if scn.has_walls else None,
    )
    if not scn.brownian:
        return run
    heat, push = scn.thermal, scn.external
    if units is not None:  # kT: viscosity x length^3 / time; a force: viscosity x length^2 / time
        if heat is not None:
            heat = dataclasses.replace(heat, kT=heat.kT / units.factor((3, -1, 1)))
        if push is not None:
            force = np.asarray(push.force) / units.factor((2, -1, 1))
            push = dataclasses.replace(push, force=tuple(force), offset=tuple(np.asarray(push.offset) / units.length))
    forces = overdamped.Overdamped if near else thermal.Langevin
    return dataclasses.replace(run, thermal=forces(run.built, fluid, sw, heat, push))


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
    if scn.brownian:  # one run at the scenario's step: its noise is its own, so no runs to combine
        return thermal_run(scn, t, regime, progress)
    units = natural_units(scn)
    sw, program, position, run_regime = scn.swimmer, scn.program, scn.position, regime
    if units is None:
        fluid = scn.fluid()
    else:
        sw, program, run_regime = units.swimmer(sw), units.program(program), units.regime(regime)
        fluid = fluids.make(scn.fluid_model, mu=sw.mu, resolution=scn.fluid_resolution, swimmer=sw)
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


def thermal_run(scn: Scenario, t, regime, progress=None) -> Trajectory:
    """A Brownian run (thermal noise, an external force) in MuJoCo: one run at the regime's step with the
    Langevin forces of mj.thermal (near walls mj.overdamped's step), in natural units where the scenario's
    are not (kT, the force and its offset rescaled with them)."""
    from ..mj import stepper

    units = natural_units(scn)
    run = prepare_one_run(scn, t, regime, units)
    _, program, _, position, t, _ = _in_units(scn, t, regime, units)
    steps = stepper.run_steps(run, program, t, position=position, quaternion=scn.quaternion, progress=progress)
    traj = steps.trajectory()
    return traj if units is None else units.restore(traj)


def natural_units(scn: Scenario):
    """The units a free-space scenario is run in when they are not its own (mj.units: the disk radius,
    the stroke period / 2 pi, the viscosity), or None: a scene with walls keeps its model files' units."""
    from ..mj import units

    if scn.has_walls:
        return None
    natural = units.Units.natural(scn.swimmer, scn.program.period)
    return None if natural.identity else natural
