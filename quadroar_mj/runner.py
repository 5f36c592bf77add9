"""The one way from a scenario to a trajectory: a table of backends behind one interface.

Every caller (the command line, the Python API, the renderer, and on top of them sweeps and environments)
goes scenario -> runner -> backend -> trajectory. A backend (``Backend``) is a name, the settings it
records, ``prepare`` (what can fail before any work: building native code) and ``integrate`` (the run
itself); ``stream`` gives a run in pieces as it is computed. ``run`` adds what every backend shares: the
checks of the result (finite, no state MuJoCo had to reset), the maneuver phases and waypoint errors, a
partial trajectory when a contact-free solver reaches a wall, and the provenance metadata that makes the
output reproducible from its own file.

Errors: a ScenarioError (exit status 2 on the command line) names a scenario key the backend cannot run
with; a RunError (exit 1) is a run that failed for another reason (a solver that could not go on).
"""

from __future__ import annotations

import abc
import dataclasses
import time
from collections.abc import Callable, Iterator

import numpy as np

from . import __version__, analytic, provenance
from . import fluid as fluids
from .scenario import Scenario, ScenarioError
from .scene import Scene
from .swimmer import Swimmer
from .trajectory import Trajectory

Progress = Callable[[float], None]
Log = Callable[[str], None]


class RunError(RuntimeError):
    """A run that failed for a reason other than a bad scenario key (exit status 1 on the command line)."""


class Backend(abc.ABC):
    """A way to integrate a scenario's motion."""

    name: str
    description: str

    def settings(self, scn: Scenario) -> dict:
        """The numerical settings this backend runs the scenario with (recorded in the metadata)."""
        return {}

    def prepare(self, scn: Scenario) -> None:  # noqa: B027 (optional hook)
        """Whatever can fail before any work starts (ScenarioError naming the key)."""

    @abc.abstractmethod
    def integrate(self, scn: Scenario, t: np.ndarray, *, progress: Progress | None, log: Log | None) -> Trajectory:
        """The trajectory at the sample times t (raw: the runner checks it and adds the metadata)."""

    @abc.abstractmethod
    def session(self, swimmer: Swimmer, fluid_model: str, scene: Scene | None, *, piece: float, steps: int):
        """A run advanced piece by piece, the program chosen as it goes (``session``)."""


class Analytic(Backend):
    name = "analytic"
    description = "the paper's resistive model solved directly (Magnus or Runge-Kutta), no contact"

    def settings(self, scn):
        return {"steps_per_period": scn.analytic.steps_per_period}

    def integrate(self, scn, t, *, progress, log):
        return self.from_pose(scn, t, scn.position, scn.quaternion, self.fluid(scn), progress)

    @staticmethod
    def fluid(scn):
        """The solver's own paper model (None) unless the scenario asks for another fluid."""
        return scn.fluid() if scn.fluid_model != "free_space" else None

    @staticmethod
    def from_pose(scn, t, position, quaternion, fluid, progress=None) -> Trajectory:
        """The scenario's motion over t from a pose (run's start, or where a stream's last piece ended);
        the scene's walls bound the swimmer: the solver stops where a disk would cross one."""
        return analytic.integrate(
            scn.swimmer,
            scn.program,
            t,
            position=position,
            quaternion=quaternion,
            settings=scn.analytic,
            progress=progress,
            fluid=fluid,
            boundaries=scn.scene.boundaries,
        )

    def session(self, swimmer, fluid_model, scene, *, piece, steps):
        return AnalyticSession(swimmer, fluid_model, scene)


class AnalyticSession:
    """The analytic solver advanced piece by piece from a pose and a shape (no contact: a piece that
    would take a disk across a wall is undone, and says so)."""

    def __init__(self, swimmer: Swimmer, fluid_model: str, scene: Scene | None = None):
        self.swimmer = swimmer
        # the solver's own paper model in free space, as Analytic.fluid
        self.fluid = None if fluid_model == "free_space" else _session_fluid(swimmer, fluid_model, scene)
        self.boundaries = scene.boundaries if scene is not None else None

    def reset(self, position, quaternion, shape) -> None:
        self.state = (np.array(position, float), np.array(quaternion, float), np.array(shape, float))

    def advance(self, program, t0: float, t1: float):
        """Run the program over [t0, t1] from the state; returns (position, quaternion, shape, contact)."""
        x, q, _ = self.state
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


class MuJoCo(Backend):
    name = "mujoco"
    description = "MuJoCo with the fluid as a passive force, servos for the shape, contact with walls"

    def settings(self, scn):
        return {**dataclasses.asdict(scn.mujoco.regime), "drag": scn.mujoco.drag}

    def prepare(self, scn):
        from .mj import native

        if scn.mujoco.drag == "native":
            try:
                native.library()
            except native.NativeBuildError as err:
                raise ScenarioError(
                    "mujoco.drag", f"{str(err).splitlines()[0]} (or set mujoco.drag: callback)", scn.source
                ) from None

    def integrate(self, scn, t, *, progress, log):
        from .mj import regime, run

        try:
            return run.simulate(scn, t, progress=progress, log=log)
        except regime.RegimeError as err:
            raise ScenarioError("mujoco", str(err), scn.source) from None

    def session(self, swimmer, fluid_model, scene, *, piece, steps):
        from .mj import run

        fluid = _session_fluid(swimmer, fluid_model, scene)
        return run.Session(swimmer, fluid, piece=piece, steps=steps, scene=scene)


#: The backends by name (the command line's --backend choices).
BACKENDS: dict[str, Backend] = {b.name: b for b in (Analytic(), MuJoCo())}


def get_backend(name: str) -> Backend:
    if name not in BACKENDS:
        raise ValueError(f"unknown backend {name!r}; expected one of {', '.join(BACKENDS)}")
    return BACKENDS[name]


def _session_fluid(swimmer: Swimmer, fluid_model: str, scene: Scene | None) -> fluids.FluidModel:
    """A session's fluid model, with its scene's walls (as Scenario.fluid makes a scenario's)."""
    walls = scene.walls if scene is not None and scene.has_walls else None
    return fluids.make(fluid_model, mu=swimmer.mu, walls=walls)


def session(
    backend: str,
    swimmer: Swimmer,
    fluid_model: str = "free_space",
    scene: Scene | None = None,
    *,
    piece: float,
    steps: int = 4,
):
    """A run that a caller advances piece by piece, choosing the program as it goes (the environments):
    ``reset(position, quaternion, shape)``, then ``advance(program, t0, t1)`` -> (position, quaternion,
    shape, contact), and ``close()``. piece: the usual length of a piece in time units; steps: MuJoCo's
    steps in it (one run at that step, no accuracy control). analytic: the solver from the pose, a piece
    that would cross a wall undone (contact True); mujoco: its own state carried over, contact True
    while the swimmer is within a wall's contact skin."""
    return get_backend(backend).session(swimmer, fluid_model, scene, piece=piece, steps=steps)


def default_backend(scn: Scenario) -> str:
    """analytic in free space; MuJoCo (which has contact) in a scene with walls."""
    return "mujoco" if scn.has_walls else "analytic"


def run(
    scn: Scenario,
    backend: str | None = None,
    *,
    t: np.ndarray | None = None,
    progress: Progress | None = None,
    log: Log | None = None,
    with_metadata: bool = True,
) -> Trajectory:
    """Run a scenario in a backend (default_backend if None) at its sample times (or at t); returns the
    checked trajectory with its metadata (with_metadata=False leaves it empty: a sweep records its
    provenance once, in its store)."""
    name = backend or default_backend(scn)
    impl = get_backend(name)
    scn.check_size(name)
    impl.prepare(scn)
    times = scn.sample_times() if t is None else np.asarray(t, dtype=float)
    start = time.perf_counter()
    stopped = None
    try:
        traj = impl.integrate(scn, times, progress=progress, log=log)
    except analytic.ContactError as err:
        if err.trajectory is None or err.trajectory.t.size < 2:
            raise RunError(f"{scn.source or 'scenario'}: {err} (--backend mujoco has contact)") from None
        traj = dataclasses.replace(err.trajectory, extra={"stopped_at": np.array(err.time)})
        stopped = {"reason": "a disk reaches a wall", "time": float(err.time)}
        if log is not None:
            log(
                f"{name}: {err}; the trajectory up to there ({traj.t.size} samples) is kept, its metadata says "
                "where it stopped (--backend mujoco has contact)"
            )
    except ScenarioError:
        raise
    except (ArithmeticError, ValueError, np.linalg.LinAlgError) as err:  # a solver that could not go on
        raise RunError(f"{scn.source or 'scenario'}: the {name} run failed: {err}") from None
    except MemoryError:
        raise RunError(
            f"{scn.source or 'scenario'}: the {name} run ran out of memory (estimated "
            f"{scn.memory(name) / 2**30:.3g} GiB): shorten the run or lower output.samples_per_period"
        ) from None
    elapsed = time.perf_counter() - start
    _check(traj, scn, name)
    traj = _with_phases(traj, scn, name, log)
    if not with_metadata:
        return traj
    return dataclasses.replace(traj, metadata=metadata(scn, name, elapsed, traj, stopped))


def stream(
    scn: Scenario, backend: str | None = None, *, t: np.ndarray | None = None, every: int = 1000
) -> Iterator[Trajectory]:
    """The run in consecutive pieces as the backend computes them, for long runs watched or stored as they
    go: each piece starts at the sample where the previous one ended, so that, the repeated samples
    dropped, they make the trajectory of ``run`` (analytic: to round-off, the pose carried from piece to
    piece; MuJoCo: exactly, one run, which needs mujoco.extrapolate: false and mujoco.tolerance: 0).
    every: samples a piece (at least; MuJoCo cuts at its rollout calls). Pieces carry no metadata; each is
    checked as run's are."""
    name = backend or default_backend(scn)
    impl = get_backend(name)
    scn.check_size(name)
    impl.prepare(scn)
    times = scn.sample_times() if t is None else np.asarray(t, dtype=float)
    if every < 1:
        raise ValueError(f"every: expected at least 1 sample a piece, got {every!r}")
    if name == "analytic":
        yield from _stream_analytic(scn, times, every)
    else:
        yield from _stream_mujoco(scn, times, every)


def _stream_analytic(scn: Scenario, times: np.ndarray, every: int) -> Iterator[Trajectory]:
    fluid = Analytic.fluid(scn)  # built once for all the pieces
    x, q = scn.position, scn.quaternion
    for lo in range(0, times.size - 1, every):
        window = times[lo : min(lo + every, times.size - 1) + 1]
        try:
            piece = Analytic.from_pose(scn, window, x, q, fluid)
        except analytic.ContactError as err:
            raise RunError(f"{scn.source or 'scenario'}: {err} (--backend mujoco has contact)") from None
        _check(piece, scn, "analytic")
        yield piece
        x, q = piece.position[-1], piece.quaternion[-1]


def _stream_mujoco(scn: Scenario, times: np.ndarray, every: int) -> Iterator[Trajectory]:
    from .mj import run as mjrun

    regime, drag = scn.mujoco.regime, scn.mujoco.drag
    if regime.min_runs > 1:
        raise ScenarioError(
            "mujoco.extrapolate" if regime.extrapolate else "mujoco.tolerance",
            "a MuJoCo run streams only as one run: set mujoco.extrapolate: false and mujoco.tolerance: 0 "
            "(extrapolation and the accuracy control combine whole runs at halved steps)",
            scn.source,
        )
    prepared = mjrun.prepare(
        scn.swimmer,
        scn.program,
        times,
        regime=regime,
        fluid=scn.fluid(),
        drag=drag,
        position=scn.position,
        quaternion=scn.quaternion,
        scene=scn.scene if scn.has_walls else None,
    )
    steps = mjrun.stepping(prepared, scn.program, times, position=scn.position, quaternion=scn.quaternion)
    last = 0
    for reached in steps:
        if reached - last >= every or reached == times.size - 1:
            piece = steps.piece(last, reached)
            _check(piece, scn, "mujoco")
            yield piece
            last = reached
    _check(steps.trajectory(), scn, "mujoco")  # the whole run's warning counters: no state was reset


def _check(traj: Trajectory, scn: Scenario, name: str) -> None:
    counts = traj.extra.get("mujoco_warnings")
    if counts is not None:
        unstable = [w for w in mujoco_bad_state_warnings() if counts[w]]
        if unstable:  # MuJoCo resets a state that went bad: the path jumps, though it stays finite
            names = ", ".join(w.name for w in unstable)
            raise RunError(
                f"{scn.source or 'scenario'}: the MuJoCo state went bad ({names}) and was reset: the run is "
                "invalid; nothing was written (check the scales, or raise mujoco.steps_per_period)"
            )
    finite = np.isfinite(traj.position).all(axis=1) & np.isfinite(traj.quaternion).all(axis=1)
    if not finite.all():
        first = traj.t[np.argmin(finite)]
        raise RunError(
            f"{scn.source or 'scenario'}: the {name} trajectory is not finite from t = {first:.6g} on: the "
            "scenario's scales overflow double precision (geometry, omega or the duration); nothing was written"
        )


def mujoco_bad_state_warnings():
    """MuJoCo's warnings that mean a state went non-finite (or huge) and was reset."""
    import mujoco

    W = mujoco.mjtWarning
    return (W.mjWARN_BADQPOS, W.mjWARN_BADQVEL, W.mjWARN_BADQACC, W.mjWARN_BADCTRL)


def _with_phases(traj: Trajectory, scn: Scenario, name: str, log: Log | None) -> Trajectory:
    """Add a pulsed program's phase index per sample and its waypoint errors (logged)."""
    from . import maneuvers

    if not isinstance(scn.program, maneuvers.ManeuverProgram):
        return traj
    extra = dict(traj.extra, phase=maneuvers.phase_index(scn.program, traj.t))
    report = maneuvers.waypoint_errors(scn.program, traj.t, traj.position)
    extra.update(report)
    if report and log is not None:
        for k, (target, err, tol) in enumerate(
            zip(report["waypoints"], report["waypoint_error"], report["waypoint_tolerance"], strict=True)
        ):
            verdict = "reached" if err <= tol else "MISSED"
            log(
                f"{name}: waypoint {k + 1} {np.array2string(target, precision=4)}: error {err:.3g} "
                f"(tolerance {tol:g}) {verdict}"
            )
    return dataclasses.replace(traj, extra=extra)


def metadata(
    scn: Scenario, name: str, elapsed: float, traj: Trajectory | None = None, stopped: dict | None = None
) -> dict:
    """What makes a result reproducible from its own file: the resolved scenario's YAML text (rerun it
    with quadroar_mj.loads), the backend and its settings, versions, commit, machine, date; the names
    behind the phase and mujoco_warnings arrays."""
    out = {
        "quadroar_mj": __version__,
        "backend": name,
        "backend_settings": get_backend(name).settings(scn),
        "scenario": scn.to_yaml(),
        "scenario_source": scn.source,
        "scene": str(scn.scene),
        "fluid": {"model": scn.fluid_model, "resolution": scn.fluid_resolution},
        "wall_time_s": elapsed,
        "swimmer": {k: getattr(scn.swimmer, k) for k in ("a", "b", "l", "mu", "stroke_min", "stroke_max")},
        "provenance": provenance.record(),
    }
    if stopped is not None:
        out["stopped"] = stopped
    if traj is not None and "phase" in traj.extra:
        out["phases"] = [{"label": p.label, "kind": p.kind, "t0": p.t0, "t1": p.t1} for p in scn.program.phases]
    if traj is not None and "mujoco_warnings" in traj.extra:
        import mujoco

        counts = traj.extra["mujoco_warnings"]
        out["mujoco_warnings"] = {mujoco.mjtWarning(i).name: int(n) for i, n in enumerate(counts)}
    return out
