"""The one way from a scenario to a trajectory: a scenario, a backend of the registry, a checked result.

Every caller (the command line, the Python API, the renderer, and on top of them sweeps and environments)
goes scenario -> runner -> backend -> trajectory. The backends (``quadroar_mj.backends``) own what is
theirs: settings, step and memory estimates, the run, its stream and sessions. ``run`` adds what every
backend shares: the size guards before work, the checks of the result (finite, no state MuJoCo had to
reset), the maneuver phases and waypoint errors, a terminal event's record (a contact-free solver that
reaches a wall), and the provenance metadata that makes the output reproducible from its own file.

Errors: a ScenarioError (exit status 2 on the command line) names a scenario key the backend cannot run
with; a RunError (exit 1) is a run that failed for another reason (a solver that could not go on).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Iterator

import numpy as np

from . import __version__, backends, provenance
from .backends.base import Backend, Log, Progress, RunError, check_trajectory
from .regime import MAX_STEPS
from .scenario import ALLOW, Scenario, ScenarioError
from .scene import Scene
from .swimmer import Swimmer
from .trajectory import Trajectory

__all__ = ["BACKENDS", "Backend", "RunError", "run", "stream", "session", "default_backend", "check_size"]

#: The backends by name (backends.REGISTRY; the command line's --backend choices).
BACKENDS = backends.REGISTRY
#: The share of the machine's available memory a run may be estimated to take.
MEMORY_SHARE = 0.8


def get_backend(name: str) -> Backend:
    return backends.get(name)


def default_backend(scn: Scenario) -> str:
    """analytic in free space; in a scene with walls the first backend with contact (MuJoCo); analytic
    for Brownian dynamics."""
    return backends.default_for(scn)


def memory(scn: Scenario, backend: str) -> float:
    """The peak memory a run in a backend is estimated to take, in bytes (its bytes_per_sample)."""
    return scn.periods * scn.samples_per_period * backends.get(backend).bytes_per_sample


def check_size(scn: Scenario, backend: str) -> None:
    """The guards before work: a run of at most MAX_STEPS solver steps that fits in the memory this
    machine has (unless output.allow_large says otherwise); raises ScenarioError naming the key."""
    if scn.allow_large:
        return
    key, steps = backends.get(backend).steps(scn)
    if not steps <= MAX_STEPS:
        raise ScenarioError(
            key,
            f"{steps:.3g} solver steps for this duration in the {backend} backend (at the paper model's cost a "
            f"step, in free space); at most {MAX_STEPS:.0e}: "
            f"shorten the run or lower it{ALLOW}",
            scn.source,
        )
    need, free = memory(scn, backend), provenance.available_memory()
    if free is not None and need > MEMORY_SHARE * free:
        raise ScenarioError(
            "duration",
            f"the {backend} run needs about {need / 2**30:.3g} GiB for its "
            f"{scn.periods * scn.samples_per_period:.3g} samples, and this machine has "
            f"{free / 2**30:.3g} GiB available: shorten the run or lower output.samples_per_period{ALLOW}",
            scn.source,
        )


def session(
    backend: str,
    swimmer: Swimmer,
    fluid_model: str = "free_space",
    scene: Scene | None = None,
    *,
    piece: float,
    steps: int = 4,
    thermal=None,
):
    """A run that a caller advances piece by piece, choosing the program as it goes (the environments):
    ``reset(position, quaternion, shape, seed=None)``, then ``advance(program, t0, t1)`` -> (position,
    quaternion, shape, contact), and ``close()``. piece: the usual length of a piece in time units; steps:
    MuJoCo's steps in it (one run at that step, no accuracy control). analytic: the solver from the pose, a
    piece that would cross a wall undone (contact True); mujoco: its own state carried over, contact True
    while the swimmer is within a wall's contact skin. thermal (brownian.Thermal): thermal noise in every
    piece, its stream going on from piece to piece and started again by reset's seed (the analytic
    session's walls then repel, and contact is a rejected step)."""
    return backends.get(backend).session(swimmer, fluid_model, scene, piece=piece, steps=steps, thermal=thermal)


def _start(scn: Scenario, backend: str | None, t: np.ndarray | None) -> tuple[str, Backend, np.ndarray]:
    """The backend's name and object, the guards passed and the backend prepared, and the sample times."""
    name = backend or default_backend(scn)
    impl = backends.get(name)
    check_size(scn, name)
    if scn.brownian and not impl.brownian:
        key = "thermal" if scn.thermal is not None else "external"
        runs = ", ".join(n for n, b in backends.REGISTRY.items() if b.brownian)
        raise ScenarioError(
            key, f"the {impl.title} backend does not run Brownian dynamics yet; run it with {runs}", scn.source
        )
    impl.prepare(scn)
    return name, impl, scn.sample_times() if t is None else np.asarray(t, dtype=float)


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
    provenance once, in its store). A terminal event (a contact-free solver reaching a wall) ends the
    trajectory early: ``extra["stopped_at"]`` and ``metadata["stopped"]`` say when and why."""
    name, impl, times = _start(scn, backend, t)
    start = time.perf_counter()
    try:
        outcome = impl.integrate(scn, times, progress=progress, log=log)
    except (ScenarioError, RunError):
        raise
    except (ArithmeticError, ValueError, np.linalg.LinAlgError) as err:  # a solver that could not go on
        raise RunError(f"{scn.source or 'scenario'}: the {name} run failed: {err}") from None
    except MemoryError:
        raise RunError(
            f"{scn.source or 'scenario'}: the {name} run ran out of memory (estimated "
            f"{memory(scn, name) / 2**30:.3g} GiB): shorten the run or lower output.samples_per_period"
        ) from None
    elapsed = time.perf_counter() - start
    traj, stopped = outcome.trajectory, None
    if outcome.event is not None:
        event = outcome.event
        traj = dataclasses.replace(traj, extra={**traj.extra, "stopped_at": np.array(event.time)})
        stopped = {"reason": event.reason, "time": event.time}
        if log is not None:
            log(
                f"{name}: {event.message}; the trajectory up to there ({traj.t.size} samples) is kept, its "
                f"metadata says where it stopped ({backends.base.contact_hint()})"
            )
    check_trajectory(traj, scn, name)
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
    every: samples a piece (at least; MuJoCo cuts at its rollout calls). Pieces carry the disks' loads but
    no other record and no metadata; each is checked as run's are."""
    name, impl, times = _start(scn, backend, t)
    if every < 1:
        raise ValueError(f"every: expected at least 1 sample a piece, got {every!r}")
    for piece in impl.stream(scn, times, every):
        check_trajectory(piece, scn, name)
        yield piece


def _with_phases(traj: Trajectory, scn: Scenario, name: str, log: Log | None) -> Trajectory:
    """Add a pulsed program's phase index per sample and its waypoint errors (logged)."""
    from . import maneuvers, planner

    if not isinstance(scn.program, maneuvers.ManeuverProgram):
        return traj
    extra = dict(traj.extra, phase=planner.phase_index(scn.program, traj.t))
    report = planner.waypoint_errors(scn.program, traj.t, traj.position)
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
    if traj is not None and "power" in traj.extra and traj.t.size > 1:
        from . import forces

        fluid = get_backend(name).fluid(scn)
        out["energetics"] = forces.energetics(scn.swimmer, fluid, traj, scn.program.period)
    if traj is not None and "phase" in traj.extra:
        out["phases"] = [{"label": p.label, "kind": p.kind, "t0": p.t0, "t1": p.t1} for p in scn.program.phases]
    if traj is not None and "mujoco_warnings" in traj.extra:
        import mujoco

        counts = traj.extra["mujoco_warnings"]
        out["mujoco_warnings"] = {mujoco.mjtWarning(i).name: int(n) for i, n in enumerate(counts)}
    return out
