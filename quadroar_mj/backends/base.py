"""The contract every backend implements, and what a run returns: its trajectory and its terminal event.

Errors: a ScenarioError (exit status 2 on the command line) names a scenario key the backend cannot run
with; a RunError (exit 1) is a run that failed for another reason (a solver that could not go on).
"""

from __future__ import annotations

import abc
import dataclasses
from collections.abc import Callable, Iterator

import numpy as np

from .. import fluids
from ..scenario import Scenario
from ..scene import Scene
from ..swimmer import Swimmer
from ..trajectory import Trajectory

Progress = Callable[[float], None]
Log = Callable[[str], None]


class RunError(RuntimeError):
    """A run that failed for a reason other than a bad scenario key (exit status 1 on the command line)."""


@dataclasses.dataclass(frozen=True)
class Event:
    """A terminal event that ended a run before its last sample (as ``solve_ivp``'s ``status`` 1): what
    happened and when. The run's trajectory holds the samples up to there."""

    reason: str
    time: float
    message: str  # one line for the user: what happened and what to do about it


@dataclasses.dataclass(frozen=True)
class Outcome:
    """What a backend's ``integrate`` returns: the raw trajectory (the runner checks it and adds the
    metadata) and the terminal event that ended it early, if one did."""

    trajectory: Trajectory
    event: Event | None = None


class Backend(abc.ABC):
    """A way to integrate a scenario's motion. To add one, subclass this in a module of its own under
    ``quadroar_mj/backends/`` and add one line to ``backends.REGISTRY``; nothing else in the package names
    backends. A backend provides, in the order the runner uses it:

    1. ``name`` (the registry key and the command line's ``--backend`` choice), ``title`` (its name in
       sentences) and ``description`` (one line for help texts); ``contact``: whether it resolves contact
       with walls (the runner's default backend for a scene with walls is the first registered one that
       does); ``brownian``: whether it runs Brownian dynamics (a scenario's ``thermal`` noise and
       ``external`` force; the default backend for such a scenario is the first that does).
    2. ``settings(scn)``: the numerical settings it runs the scenario with, recorded in the metadata.
    3. ``steps(scn, periods)``: (the scenario key that sets them, the fewest solver steps of the run, or
       of a run of that many periods), and ``bytes_per_sample``: its peak memory per output sample. The
       runner's size guards read both before any work; ``seconds(scn, periods)``: the wall-clock time it
       expects (None if it cannot say).
    4. ``prepare(scn)``: whatever can fail before any work starts (building native code), raising a
       ScenarioError that names the key.
    5. ``integrate(scn, t, *, progress, log)``: the run at the sample times t, as an ``Outcome``. A
       terminal event (a disk reaching a wall in a solver without contact) ends the run: the outcome holds
       the samples up to it and the event, and raises nothing. ``progress(fraction)`` is called as the run
       goes (never backwards), ``log(line)`` with what the user should read.
    6. ``stream(scn, t, every)``: the same run in consecutive pieces as they are computed (each starts at
       the sample where the last ended), for long runs stored as they go. A terminal event is a RunError
       there (a stream cannot end early and say so).
    7. ``session(swimmer, fluid_model, scene, *, piece, steps, thermal)``: a run advanced piece by piece by
       its caller, the program chosen as it goes (the environments): ``reset(position, quaternion, shape,
       seed=None)``, ``advance(program, t0, t1)`` -> (position, quaternion, shape, contact), ``close()``;
       thermal (brownian.Thermal or None): noise in every piece, restarted from reset's seed.
    8. ``batch``: how many sweep points one task runs together (1: one point a task).
    9. ``fluid(scn)``: the fluid model the runner evaluates the run's results with (its energetics):
       the scenario's by default; a backend that compiled the fluid its own way may give that form, so
       that a first run compiles it once.
    """

    name: str
    title: str
    description: str
    contact: bool = False
    brownian: bool = False
    bytes_per_sample: int
    batch: int = 1

    def settings(self, scn: Scenario) -> dict:
        """The numerical settings this backend runs the scenario with (recorded in the metadata)."""
        return {}

    @abc.abstractmethod
    def steps(self, scn: Scenario, periods: float | None = None) -> tuple[str, float]:
        """(the key that sets it, the fewest solver steps) of the scenario's run (of `periods` periods)."""

    def seconds(self, scn: Scenario, periods: float) -> float | None:
        """The wall-clock time a run of that many periods is expected to take, if the backend can say."""
        return None

    def fluid(self, scn: Scenario) -> fluids.FluidModel:
        """The fluid model the runner evaluates the run's results with (item 9)."""
        return scn.fluid()

    def prepare(self, scn: Scenario) -> None:  # noqa: B027 (optional hook)
        """Whatever can fail before any work starts (ScenarioError naming the key)."""

    @abc.abstractmethod
    def integrate(self, scn: Scenario, t: np.ndarray, *, progress: Progress | None, log: Log | None) -> Outcome:
        """The run at the sample times t (raw: the runner checks it and adds the metadata)."""

    @abc.abstractmethod
    def stream(self, scn: Scenario, t: np.ndarray, every: int) -> Iterator[Trajectory]:
        """The run in consecutive pieces of at least `every` samples, as the backend computes them."""

    @abc.abstractmethod
    def session(
        self, swimmer: Swimmer, fluid_model: str, scene: Scene | None, *, piece: float, steps: int, thermal=None
    ):
        """A run advanced piece by piece, the program chosen as it goes."""


def session_fluid(swimmer: Swimmer, fluid_model: str, scene: Scene | None) -> fluids.FluidModel:
    """A session's fluid model, with its scene's walls (as Scenario.fluid makes a scenario's)."""
    walls = scene.walls if scene is not None and scene.has_walls else None
    return fluids.make(fluid_model, mu=swimmer.mu, walls=walls, swimmer=swimmer)


def check_trajectory(traj: Trajectory, scn: Scenario, name: str) -> None:
    """A run's result must be finite, and MuJoCo must not have reset a state that went bad (the path
    jumps there, though it stays finite): else a RunError, and nothing is written."""
    counts = traj.extra.get("mujoco_warnings")
    if counts is not None:
        unstable = [w for w in mujoco_bad_state_warnings() if counts[w]]
        if unstable:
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


def contact_hint() -> str:
    """What to tell a user whose run reached a wall in a backend without contact: the ones with it."""
    from ..backends import REGISTRY

    names = " or ".join(f"--backend {name}" for name, b in REGISTRY.items() if b.contact)
    return f"{names} has contact"
