"""The MuJoCo backend's numerical settings (scenario section ``mujoco``), as frozen objects that check
their own values: the scenario reader builds them at load for every backend, so that a bad ``mujoco:``
value is an error whichever backend runs, and the backend gets them ready-made. No mujoco import here.
"""

from __future__ import annotations

import dataclasses
import math

#: Drag paths a scenario may ask for (mujoco.drag); mj.build.build knows one more, "none" (rendering).
DRAGS = ("native", "actuators", "callback")
#: Inertia models (model.py's docstring): light for the implicit actuators, matched for the callbacks.
INERTIAS = ("light", "matched")
#: Steps per period in scenes with walls, where Richardson extrapolation is off by default.
WALL_STEPS_PER_PERIOD = 64


@dataclasses.dataclass(frozen=True)
class Regime:
    """MuJoCo numerical settings (scenario section ``mujoco``).

    steps_per_period: time steps per body-link period (the error is first order in the step);
    disk_mass, frame_mass: masses with "light" inertia (the frame's is shared by its five links);
    thickness: disk thickness as a fraction of the radius (visual and inertia only; the drag is that of a
    thin disk); servo_damping: servo kv in units of the drag it works against (tracking error ~ 1/that);
    inertia: "light" or "matched" (module docstring);
    extrapolate: run at dt and dt/2 and combine (Richardson): second order instead of first. For smooth
    motion only; turn it off when contacts make the motion non-smooth.
    contact_margin: the contact skin of the swimmer's collision geoms, in disk radii (_set_contacts):
    a wall pushes back within it, so the swimmer rests about this far from a wall. It must exceed the
    distance a disk rim travels in one step, or a rim can pass the skin in one step and penetrate.
    """

    steps_per_period: int = 32
    disk_mass: float = 1e-3
    frame_mass: float = 1e-3
    thickness: float = 0.1
    servo_damping: float = 1e3
    inertia: str | None = None  # "light" or "matched"; default: matched for explicit drag paths
    extrapolate: bool = True
    contact_margin: float = 0.25

    def __post_init__(self):
        if self.inertia not in (None, "light", "matched"):
            raise ValueError(f"inertia must be 'light' or 'matched', got {self.inertia!r}")
        if not isinstance(self.steps_per_period, int) or self.steps_per_period < 4:
            raise ValueError(f"steps_per_period must be an integer >= 4, got {self.steps_per_period!r}")
        for key in ("disk_mass", "frame_mass", "thickness", "servo_damping", "contact_margin"):
            value = getattr(self, key)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{key} must be a positive number, got {value!r}")
        if not isinstance(self.extrapolate, bool):
            raise ValueError(f"extrapolate must be true or false, got {self.extrapolate!r}")


@dataclasses.dataclass(frozen=True)
class MujocoSettings:
    """A scenario's MuJoCo run: the regime and the drag path, both resolved (defaults filled in from the
    scene and the fluid model by ``resolve``)."""

    regime: Regime = Regime()
    drag: str = "native"

    def __post_init__(self):
        if self.drag not in DRAGS:
            raise ValueError(f"drag must be one of {', '.join(DRAGS)}, got {self.drag!r}")


def resolve(given: dict, *, walls: bool, coupled: bool, native: bool) -> tuple[MujocoSettings, str | None]:
    """The settings from the keys a scenario gave (given: key -> checked value), with the defaults of its
    scene and fluid: with walls, no Richardson extrapolation (contacts are not smooth) and, to make up for
    it, WALL_STEPS_PER_PERIOD steps; a coupled fluid on the native callback if it has a compiled full
    resistance (native), else on the Python one. Returns (settings, None), or (None, (key, message)) for
    a combination the backend cannot run."""
    default = "native" if native else "callback"
    drag = given.get("drag", default)
    if coupled and drag != default and not (native and drag == "callback"):
        return None, (
            "drag",
            "the fluid model couples the disks, which "
            + (
                "the native or the Python callback applies: mujoco.drag: native or callback"
                if native
                else "only the Python callback applies here: mujoco.drag: callback"
            ),
        )
    if walls and drag == "actuators":
        return None, (
            "drag",
            "a scene with walls runs on the native or the Python callback drag, not on the actuators: "
            "their implicit drag is invisible to MuJoCo's contact solver, which then launches the swimmer "
            "off a wall (and with fluid.model walls their coefficients would be constant)",
        )
    keys = {k: v for k, v in given.items() if k != "drag"}
    if walls:
        keys.setdefault("extrapolate", False)
        if not keys["extrapolate"]:
            # first order without extrapolation: twice the steps, for about the cost of a free-space run
            keys.setdefault("steps_per_period", WALL_STEPS_PER_PERIOD)
    return MujocoSettings(Regime(**keys), drag), None
