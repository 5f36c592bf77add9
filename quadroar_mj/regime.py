"""The MuJoCo backend's numerical settings (scenario section ``mujoco``), as frozen objects that check
their own values: the scenario reader builds them at load for every backend, so that a bad ``mujoco:``
value is an error whichever backend runs, and the backend gets them ready-made. No mujoco import here.
"""

from __future__ import annotations

import dataclasses
import os

from . import checks
from .checks import ParameterError

#: Drag paths a scenario may ask for (mujoco.drag); mj.build.build knows one more, "none" (rendering).
DRAGS = ("plugin", "native", "actuators", "callback")
#: Inertia models (mj/regime.py, match_inertia): light for the implicit actuators, matched for the callbacks.
INERTIAS = ("light", "matched")
#: Steps per period in scenes with walls, where extrapolation and the accuracy control are off by default.
WALL_STEPS_PER_PERIOD = 64
#: The walls' contact law is fixed at this many steps a period (mj.build.contact_timeconst): every finer
#: step has the same contact force at the same penetration, so that wall runs converge with the step.
CONTACT_STEPS_PER_PERIOD = 32
MIN_STEPS_PER_PERIOD = 4
#: The finest step the accuracy control takes by default (mujoco.max_steps_per_period).
MAX_STEPS_PER_PERIOD = 1024
#: The most solver steps a run may take (periods x steps_per_period, over all the runs of either backend):
#: at the solvers' speeds that is hours, and beyond it a typo rather than a plan.
MAX_STEPS = 2e8


@dataclasses.dataclass(frozen=True)
class Regime:
    """MuJoCo numerical settings (scenario section ``mujoco``), each checked here (ParameterError naming
    the scenario key).

    steps_per_period: time steps per body-link period of the coarsest run (the error is first order in
    the step);
    extrapolate: run at the step h and at h/2, h/4, ... and combine the runs (Romberg extrapolation,
    extrapolation.py): third order from three runs. For smooth motion only; turn it off when contacts make
    the motion non-smooth: the result is then the finest run;
    tolerance: the error the run must reach, by its own estimate: the position error as a fraction of the
    path's size (at least the swimmer's length) and the attitude error in radians. Runs at halved steps are
    added until the estimate is below it, or the step would go below max_steps_per_period's (then a warning
    says what was reached). The three runs of the extrapolated result give an estimate of their own
    (extrapolation.Romberg.estimate), so a fourth is made only when they miss the tolerance. 0: no
    control, the fewest runs (three with extrapolate, one without);
    max_steps_per_period: the finest step the accuracy control may take (default MAX_STEPS_PER_PERIOD, or
    the finest of the fewest runs if that is finer);
    disk_mass, frame_mass: masses with "light" inertia (the frame's is shared by its five links);
    thickness: disk thickness as a fraction of the radius (visual and inertia only; the drag is that of a
    thin disk); servo_damping: servo kv in units of the drag it works against (tracking error ~ 1/that);
    inertia: "light" or "matched" (mj/build.py);
    contact_margin: the contact skin of the swimmer's collision geoms, in disk radii (_set_contacts):
    a wall pushes back within it, so the swimmer rests about this far from a wall. It must exceed the
    distance a disk rim travels in one step, or a rim can pass the skin in one step and penetrate.
    """

    steps_per_period: int = 16
    extrapolate: bool = True
    tolerance: float = 0.01
    max_steps_per_period: int | None = None  # default: MAX_STEPS_PER_PERIOD, or the fewest runs' finest
    disk_mass: float = 1e-3
    frame_mass: float = 1e-3
    thickness: float = 0.1
    servo_damping: float = 1e3
    inertia: str | None = None  # "light" or "matched"; default: matched for explicit drag paths
    contact_margin: float = 0.25

    def __post_init__(self):
        if self.inertia is not None:
            checks.choice("mujoco.inertia", self.inertia, INERTIAS)
        for key in ("steps_per_period", "max_steps_per_period"):
            value = getattr(self, key)
            if value is not None or key == "steps_per_period":
                checks.integer(f"mujoco.{key}", value, minimum=MIN_STEPS_PER_PERIOD)
        checks.boolean("mujoco.extrapolate", self.extrapolate)
        for key in ("disk_mass", "frame_mass", "thickness", "servo_damping", "contact_margin"):
            object.__setattr__(self, key, checks.number(f"mujoco.{key}", getattr(self, key), positive=True))
        tolerance = checks.number("mujoco.tolerance", self.tolerance)
        if not tolerance >= 0:
            raise ParameterError(
                "mujoco.tolerance", f"expected a number >= 0 (0: no accuracy control), got {tolerance}"
            )
        object.__setattr__(self, "tolerance", tolerance)
        finest = self.steps_per_period * 2 ** (self.min_runs - 1)
        if self.max_steps_per_period is None:
            object.__setattr__(self, "max_steps_per_period", max(MAX_STEPS_PER_PERIOD, finest))
        if self.max_steps_per_period < finest:
            raise ParameterError(
                "mujoco.max_steps_per_period",
                f"{self.max_steps_per_period} is below the finest of the fewest runs: {self.min_runs} runs from "
                f"mujoco.steps_per_period {self.steps_per_period} reach {finest}",
            )

    @property
    def column(self) -> int:
        """The Romberg column of the result: 2 (third order) with extrapolation, else 0 (the finest run)."""
        return 2 if self.extrapolate else 0

    @property
    def min_runs(self) -> int:
        """The fewest runs: those the result's column needs (its error estimate, with a tolerance, from the
        column below: extrapolation.Romberg.estimate), and one more without extrapolation, whose estimate
        is the difference from the run at twice the step."""
        return self.column + 1 + (1 if self.tolerance > 0 and self.column == 0 else 0)

    def min_steps(self, periods: float) -> float:
        """Solver steps of the fewest runs over a duration (each run has twice the last's steps)."""
        return periods * self.steps_per_period * (2**self.min_runs - 1)

    def min_wall_steps(self, periods: float, workers: int) -> float:
        """Solver steps on the busiest thread when the fewest runs go side by side on `workers` threads,
        the finest first, each to the thread with the fewest steps so far (mj.accuracy.integrate): what the
        wall-clock time goes as. One worker: min_steps."""
        loads = [0.0] * max(1, min(int(workers), self.min_runs))
        for k in reversed(range(self.min_runs)):
            loads[loads.index(min(loads))] += periods * self.steps_per_period * 2**k
        return max(loads)


def threads(drag: str, workers: int | None = None) -> int:
    """Threads for MuJoCo's fewest runs (mj.accuracy.integrate): `workers`, by default the machine's cores, on
    the compiled drag paths; one on the Python callback, which cannot run side by side."""
    return 1 if drag == "callback" else (workers or os.cpu_count() or 1)


@dataclasses.dataclass(frozen=True)
class MujocoSettings:
    """A scenario's MuJoCo run: the regime and the drag path, both resolved (defaults filled in from the
    scene and the fluid model by ``resolve``)."""

    regime: Regime = Regime()
    drag: str = "plugin"

    def __post_init__(self):
        checks.choice("mujoco.drag", self.drag, DRAGS)


def resolve(given: dict, *, walls: bool, fluid: str, coupled: bool, native: bool) -> MujocoSettings:
    """The settings from the keys a scenario gave (given: key -> value), with the defaults of its scene
    and fluid model (its name, whether it couples the disks, whether the native callback applies it): with
    walls, no extrapolation and no accuracy control (contacts are not smooth) and WALL_STEPS_PER_PERIOD
    steps; a coupled fluid on the native callback if it has a compiled full resistance (native), else on
    the Python one. Raises ParameterError naming mujoco.drag for a combination the backend cannot run."""
    default = "plugin" if native else "callback"
    drag = given.get("drag", default)
    MujocoSettings(drag=drag)  # its value checked before what it is combined with
    if coupled and drag != default and not (native and drag in ("native", "callback")):
        raise ParameterError(
            "mujoco.drag",
            f"fluid.model {fluid}: the fluid model couples the disks, which "
            + (
                "the engine plugin, the native or the Python callback applies: mujoco.drag: plugin, native or callback"
                if native
                else "only the Python callback applies here: mujoco.drag: callback"
            ),
        )
    if walls and drag == "actuators":
        raise ParameterError(
            "mujoco.drag",
            f"fluid.model {fluid}: a scene with walls runs on the plugin's or a callback's drag, not on "
            "the actuators: their implicit drag is invisible to MuJoCo's contact solver, which then launches "
            "the swimmer off a wall (and with fluid.model walls their coefficients would be constant)",
        )
    keys = {k: v for k, v in given.items() if k != "drag"}
    if walls:
        # Contacts are not smooth: no extrapolation, and no error estimate from halved steps (the rest
        # distance at a wall itself changes with the step: 0.13 a at 32 steps a period, 0.16 a at 256)
        keys.setdefault("extrapolate", False)
        keys.setdefault("tolerance", 0.0)
        if keys["extrapolate"] is False:
            keys.setdefault("steps_per_period", WALL_STEPS_PER_PERIOD)
    return MujocoSettings(Regime(**keys), drag)
