"""The checked scenario: everything a backend needs to run one simulation, and its error type."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import yaml

from .. import analytic, brownian, checks, fluids, maneuvers, regime
from .. import scene as scenes
from ..checks import ParameterError
from ..programs import Program
from ..swimmer import Swimmer
from .overrides import apply_overrides, plain


@dataclasses.dataclass(frozen=True, eq=False)
class Scenario:
    """Everything a backend needs to run one simulation, checked whole at load (every section, whichever
    backend will run it). ``data`` is the scenario as given (after overrides): ``to_yaml`` writes it."""

    swimmer: Swimmer
    program: Program
    position: np.ndarray
    quaternion: np.ndarray
    duration_periods: float | None
    duration_time: float | None
    samples_per_period: int
    analytic: analytic.Settings
    mujoco: regime.MujocoSettings
    source: str | None = None
    scene: scenes.Scene = scenes.FREE
    fluid_model: str = "free_space"
    fluid_resolution: int | None = None
    data: Mapping[str, Any] = dataclasses.field(default_factory=dict, repr=False)
    allow_large: bool = False
    thermal: brownian.Thermal | None = None
    external: brownian.External | None = None

    def __post_init__(self):
        """The rules of the sections without an object of their own (initial, duration, output, the fluid
        choice) and those across sections, checked here: ParameterError naming the key."""
        if isinstance(self.scene, str):  # dataclasses.replace(scn, scene="free"), for scripts and tests
            object.__setattr__(self, "scene", scenes.Scene(self.scene))
        fluids.check(self.fluid_model, self.fluid_resolution, bounded=self.has_walls)
        position = checks.vector("initial.position", self.position, 3)
        if not np.abs(position).max() <= MAX_POSITION * self.swimmer.a:
            raise ParameterError(
                "initial.position",
                f"at most {MAX_POSITION:g} disk radii from the origin (double precision keeps 1e-4 a there), "
                f"got {position.tolist()!r}",
            )
        quaternion = checks.vector("initial.quaternion", self.quaternion, 4)
        norm = np.linalg.norm(quaternion)
        if abs(norm - 1.0) > 1e-6:
            raise ParameterError("initial.quaternion", f"expected a unit quaternion (w, x, y, z), norm is {norm:.9g}")
        object.__setattr__(self, "position", position)
        object.__setattr__(self, "quaternion", quaternion / norm)
        if (self.duration_periods is None) == (self.duration_time is None):
            raise ParameterError("duration", "expected exactly one of duration.periods or duration.time")
        for key in ("periods", "time"):
            value = getattr(self, f"duration_{key}")
            if value is not None:
                object.__setattr__(self, f"duration_{key}", checks.number(f"duration.{key}", value, positive=True))
        samples = checks.integer("output.samples_per_period", self.samples_per_period)
        object.__setattr__(self, "samples_per_period", samples)
        object.__setattr__(self, "allow_large", checks.boolean("output.allow_large", self.allow_large))
        count = self.periods * samples
        if not (count <= MAX_SAMPLES or (self.allow_large and math.isfinite(count))):
            raise ParameterError(
                "duration",
                f"{count:.3g} samples ({samples} a period); at most {MAX_SAMPLES:.0e}: shorten the run or lower "
                f"output.samples_per_period{ALLOW if math.isfinite(count) else ''}",
            )
        key = getattr(self.program, "stroke_key", None)  # a periodic program: its stroke over any period
        stroke = self.program.stroke_range(0.0, math.inf)
        if key is not None:
            self.swimmer.check_stroke(key, *stroke)
        fluids.check_spacing(self.fluid_model, self.swimmer, stroke, self.fluid_resolution, bounded=self.has_walls)
        if self.has_walls:
            self._check_start()

    def _check_start(self) -> None:
        """Every disk starts in the fluid: a start across a wall is a typo, not a contact."""
        from ..trajectory import Trajectory

        shape, _ = self.program.shape(np.array([0.0]))
        start = Trajectory(np.zeros(1), self.position[None], self.quaternion[None], shape)
        gaps = analytic.clearances(self.swimmer, start, self.scene.boundaries)[0]
        if gaps.min() < 0:
            n = int(np.argmin(gaps))
            raise ParameterError(
                "initial.position",
                f"disk D{n + 1} starts {-gaps[n] / self.swimmer.a:.3g} a inside a wall of the scene: start the "
                "swimmer in the fluid (on the side the walls' normals point to)",
            )

    @property
    def brownian(self) -> bool:
        """Whether the run is Brownian dynamics (thermal noise or an external force: brownian.py)."""
        return self.thermal is not None or self.external is not None

    @property
    def noisy(self) -> bool:
        """Whether the run draws thermal noise (thermal.kT > 0)."""
        return self.thermal is not None and self.thermal.kT > 0

    @property
    def has_walls(self) -> bool:
        return self.scene.has_walls

    def sample_times(self) -> np.ndarray:
        return analytic.sample_times(
            self.program,
            periods=self.duration_periods,
            time=self.duration_time,
            samples_per_period=self.samples_per_period,
        )

    @property
    def periods(self) -> float:
        """The duration in body-link periods."""
        if self.duration_periods is not None:
            return self.duration_periods
        return self.duration_time / self.program.period

    def fluid(self) -> fluids.FluidModel:
        """The fluid model (fluid.model), with the scene's walls."""
        walls = self.scene.walls if self.has_walls else None
        return fluids.make(
            self.fluid_model,
            mu=self.swimmer.mu,
            walls=walls,
            resolution=self.fluid_resolution,
            swimmer=self.swimmer,
        )

    def to_yaml(self) -> str:
        """The scenario as YAML text that loads back to an equal scenario (loads(scn.to_yaml()) == scn)."""
        return yaml.safe_dump(plain(self.data), sort_keys=False, default_flow_style=None, width=110)

    def with_overrides(self, overrides: Mapping[str, Any]) -> Scenario:
        """A new scenario with dotted keys set (see apply_overrides), checked whole again."""
        from .reader import from_dict

        return from_dict(apply_overrides(self.data, overrides), self.source, copy_data=False)

    def _identity(self) -> tuple:
        return (
            self.swimmer,
            self.program,
            tuple(self.position.tolist()),
            tuple(self.quaternion.tolist()),
            self.duration_periods,
            self.duration_time,
            self.samples_per_period,
            self.analytic,
            self.mujoco,
            self.scene,
            self.fluid_model,
            self.fluid_resolution,
            self.allow_large,
            self.thermal,
            self.external,
        )

    def __eq__(self, other):
        if not isinstance(other, Scenario):
            return NotImplemented
        return self._identity() == other._identity()

    __hash__ = None


#: The most samples a run may write (about 1.2 GB of npz): a guard before work, so that a typo cannot
#: start a run that never ends; and how far a waypoint may lie from the start (maneuvers.MAX_REACH).
MAX_SAMPLES = 10_000_000
MAX_REACH = maneuvers.MAX_REACH
#: How far from the origin a swimmer may start, in disk radii.
MAX_POSITION = 1e12
ALLOW = " (or set output.allow_large: true to run it anyway)"
