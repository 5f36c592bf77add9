"""Scenario files: YAML in, a validated Scenario out, or a ScenarioError naming the key path.

The schema (docs/scenarios.md) is the contract shared by every backend: geometry, fluid, initial
pose, program, duration, output, and one optional section per backend for its numerical settings.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import os
import re
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from . import analytic, lie, paths, provenance, regime, stokes
from . import fluid as fluids
from . import scene as scenes
from .programs import Continuous, PiecewiseLinear, Program
from .swimmer import ParameterError, Swimmer


class ScenarioError(ValueError):
    """A scenario key that is missing, unknown, of the wrong type or out of range."""

    def __init__(self, key: str, message: str, source: str | None = None):
        self.key, self.message, self.source = key, message, source
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{key}: {message}" if key else f"{where}{message}")


_MISSING = object()


class _Section:
    """A mapping under a key path; every read is checked, and unread keys are reported as unknown."""

    def __init__(self, data: Any, path: str, allowed: tuple[str, ...]):
        if data is None:
            data = {}
        if not isinstance(data, Mapping):
            raise ScenarioError(
                path, f"expected a mapping with keys {', '.join(allowed)}; got {type(data).__name__} {data!r}"
            )
        self.data, self.path = data, path
        for key in data:
            if key not in allowed:
                raise ScenarioError(self._key(str(key)), f"unknown key; expected one of {', '.join(allowed)}")

    def _key(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def has(self, key: str) -> bool:
        return key in self.data

    def section(self, key: str, allowed: tuple[str, ...], required: bool = False) -> _Section:
        if required and key not in self.data:
            raise ScenarioError(self._key(key), f"missing; expected a mapping with keys {', '.join(allowed)}")
        return _Section(self.data.get(key), self._key(key), allowed)

    def number(self, key: str, default=_MISSING, *, positive=False, nonnegative=False) -> float:
        value = self.data.get(key, default)
        if value is _MISSING:
            raise ScenarioError(self._key(key), "missing; expected a number")
        if value is None and key in self.data:
            raise ScenarioError(self._key(key), "expected a number, got null (leave the key out for its default)")
        if value is None and default is None:
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ScenarioError(self._key(key), f"expected a finite number, got {value!r}")
        if positive and value <= 0:
            raise ScenarioError(self._key(key), f"expected a positive number, got {value!r}")
        if nonnegative and value < 0:
            raise ScenarioError(self._key(key), f"expected a number >= 0, got {value!r}")
        return float(value)

    def integer(self, key: str, default=_MISSING, *, minimum: int = 1) -> int:
        value = self.data.get(key, default)
        if value is _MISSING:
            raise ScenarioError(self._key(key), "missing; expected an integer")
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise ScenarioError(self._key(key), f"expected an integer >= {minimum}, got {value!r}")
        return value

    def boolean(self, key: str, default=_MISSING) -> bool:
        value = self.data.get(key, default)
        if value is _MISSING:
            raise ScenarioError(self._key(key), "missing; expected true or false")
        if not isinstance(value, bool):
            raise ScenarioError(self._key(key), f"expected true or false, got {value!r}")
        return value

    def vector(self, key: str, length: int, default=_MISSING) -> np.ndarray:
        value = self.data.get(key, default)
        if value is _MISSING:
            raise ScenarioError(self._key(key), f"missing; expected a list of {length} numbers")
        ok = (
            isinstance(value, (list, tuple))
            and len(value) == length
            and all(not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v) for v in value)
        )
        if not ok:
            raise ScenarioError(self._key(key), f"expected a list of {length} finite numbers, got {value!r}")
        return np.array(value, dtype=float)

    def choice(self, key: str, options: tuple[str, ...], default=_MISSING) -> str:
        value = self.data.get(key, default)
        if value is _MISSING:
            raise ScenarioError(self._key(key), f"missing; expected one of {', '.join(options)}")
        if value is None and default is None:
            return None
        if value not in options:
            raise ScenarioError(self._key(key), f"expected one of {', '.join(options)}, got {value!r}")
        return value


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

    def __post_init__(self):
        if isinstance(self.scene, str):  # dataclasses.replace(scn, scene="free"), for scripts and tests
            object.__setattr__(self, "scene", scenes.Scene(self.scene))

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

    def solver_steps(self, backend: str) -> tuple[str, float]:
        """(the key that sets it, the fewest solver steps) of a run in a backend."""
        if backend == "analytic":
            return "analytic.steps_per_period", self.periods * self.analytic.steps_per_period
        return "mujoco.steps_per_period", self.mujoco.regime.min_steps(self.periods)

    def memory(self, backend: str) -> float:
        """The peak memory a run in a backend is estimated to take, in bytes (BYTES_PER_SAMPLE)."""
        return self.periods * self.samples_per_period * BYTES_PER_SAMPLE[backend]

    def check_size(self, backend: str) -> None:
        """The guards before work: a run of at most MAX_STEPS solver steps that fits in the memory this
        machine has (unless output.allow_large says otherwise); raises ScenarioError naming the key."""
        if self.allow_large:
            return
        key, steps = self.solver_steps(backend)
        if not steps <= MAX_STEPS:
            raise ScenarioError(
                key,
                f"{steps:.3g} solver steps for this duration in the {backend} backend; at most {MAX_STEPS:.0e}: "
                f"shorten the run or lower it{ALLOW}",
                self.source,
            )
        need, free = self.memory(backend), provenance.available_memory()
        if free is not None and need > MEMORY_SHARE * free:
            raise ScenarioError(
                "duration",
                f"the {backend} run needs about {need / 2**30:.3g} GiB for its "
                f"{self.periods * self.samples_per_period:.3g} samples, and this machine has "
                f"{free / 2**30:.3g} GiB available: shorten the run or lower output.samples_per_period{ALLOW}",
                self.source,
            )

    def fluid(self) -> fluids.FluidModel:
        """The fluid model (fluid.model), with the scene's walls."""
        walls = self.scene.walls if self.has_walls else None
        return fluids.make(self.fluid_model, mu=self.swimmer.mu, walls=walls, resolution=self.fluid_resolution)

    def to_yaml(self) -> str:
        """The scenario as YAML text that loads back to an equal scenario (loads(scn.to_yaml()) == scn)."""
        return yaml.safe_dump(_plain(self.data), sort_keys=False, default_flow_style=None, width=110)

    def with_overrides(self, overrides: Mapping[str, Any]) -> Scenario:
        """A new scenario with dotted keys set (see apply_overrides), checked whole again."""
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
        )

    def __eq__(self, other):
        if not isinstance(other, Scenario):
            return NotImplemented
        return self._identity() == other._identity()

    __hash__ = None


#: The most samples a run may write (about 1.2 GB of npz), and how far a waypoint may lie from the start
#: in units of max(l, b): guards before work, so that a typo cannot start a run that never ends.
MAX_SAMPLES = 10_000_000
MAX_REACH = 1e4
#: How far from the origin a swimmer may start, in disk radii.
MAX_POSITION = 1e12
#: The most solver steps a run may take (regime.MAX_STEPS).
MAX_STEPS = regime.MAX_STEPS
#: A run's peak memory per sample, measured with tracemalloc (Fig. 5(a), 4e5 samples, run and saved):
#: 190 B analytic, 650 B MuJoCo (its Romberg table included); with a margin.
BYTES_PER_SAMPLE = {"analytic": 256, "mujoco": 1024}
#: The share of the machine's available memory a run may be estimated to take.
MEMORY_SHARE = 0.8
ALLOW = " (or set output.allow_large: true to run it anyway)"

TOP_KEYS = ("geometry", "fluid", "initial", "program", "duration", "output", "scene", "analytic", "mujoco")
#: Scenes by name (models/scene*.xml, scene.NAMES); a scene may also be given in YAML (walls, box).
SCENE_NAMES = scenes.NAMES
SCENE_KEYS = ("walls", "box")
#: fluid.model: the paper's isolated disks, the near-wall hydrodynamics, or disks that interact (fluid.py).
FLUID_MODELS = tuple(fluids.MODELS)


def _continuous(sec: _Section, swimmer: Swimmer, position, quaternion) -> Program:
    """program (continuous): Continuous checks the values; the reader the keys, and k's shorthand."""
    for key in ("omega", "s0"):
        if not sec.has(key):
            raise ScenarioError(f"program.{key}", "missing; expected a number")
    if sec.has("nu") == sec.has("k"):
        raise ScenarioError(
            "program.nu",
            "give either program.nu (four disk rates) or program.k "
            "(nu = omega/k (1, 1, -1, -1) + dnu), not both or neither",
        )
    omega = sec.data["omega"]
    if sec.has("k"):
        k = sec.number("k", positive=True)
        Continuous(omega=omega, s0=0.0, nu=(0.0,) * 4)  # omega checked before k's nu is made of it
        nu = omega / k * np.array([1.0, 1.0, -1.0, -1.0]) + sec.vector("dnu", 4, [0.0, 0.0, 0.0, 0.0])
    else:
        if sec.has("dnu"):
            raise ScenarioError("program.dnu", "goes with program.k, not with program.nu")
        nu = sec.data["nu"]
    program = Continuous(omega=omega, s0=sec.data["s0"], nu=nu, theta0=sec.data.get("theta0", (0.0,) * 4))
    _check_stroke(swimmer, "program.s0", *program.stroke_range(0.0, math.inf))
    return program


def _check_stroke(swimmer: Swimmer, key: str, lo: float, hi: float) -> None:
    try:
        swimmer.check_stroke(key, lo, hi)
    except ParameterError as err:
        raise ScenarioError(err.key, err.message) from None


MANEUVER_KEYS = {
    "direct": ("maneuver", "cycles", "stroke", "reverse"),
    "transverse": ("maneuver", "cycles", "stroke", "theta0", "reverse"),
    "yaw": ("maneuver", "cycles", "stroke", "reverse"),
    "roll": ("maneuver", "cycles", "stroke", "theta0", "reverse"),
    "pitch": ("maneuver", "revolutions"),
}
WAYPOINT_KEYS = ("waypoints", "tolerance", "heading", "stroke")


def _maneuvers(sec: _Section, swimmer: Swimmer, position, quaternion) -> Program:
    from . import maneuvers

    nu_s = sec.number("nu_s", positive=True)
    nu_disk = sec.number("nu_disk", positive=True)
    raw = sec.data.get("steps")
    if not isinstance(raw, list) or not raw:
        raise ScenarioError(
            "program.steps",
            "expected a non-empty list of steps, each a mapping with "
            f"maneuver: {', '.join(MANEUVER_KEYS)}, or waypoints: [[x, y, z], ...]",
        )
    steps = []
    for i, item in enumerate(raw):
        path = f"program.steps[{i}]"
        if not isinstance(item, Mapping) or ("maneuver" in item) == ("waypoints" in item):
            raise ScenarioError(
                path,
                "expected a mapping with either maneuver: (one of "
                f"{', '.join(MANEUVER_KEYS)}) or waypoints: [[x, y, z], ...]",
            )
        if "waypoints" in item:
            step_sec = _Section(item, path, WAYPOINT_KEYS)
            points = item["waypoints"]
            if not isinstance(points, list) or not points:
                raise ScenarioError(f"{path}.waypoints", f"expected a non-empty list of [x, y, z], got {points!r}")
            wp = _Section(
                {f"[{k}]": p for k, p in enumerate(points)},
                f"{path}.waypoints",
                tuple(f"[{k}]" for k in range(len(points))),
            )
            reach = MAX_REACH * max(swimmer.l, swimmer.b)
            for k in range(len(points)):
                far = np.abs(wp.vector(f"[{k}]", 3) - position).max()  # no overflow for huge values
                if not far <= reach:
                    raise ScenarioError(
                        f"{path}.waypoints[{k}]",
                        f"{far:.3g} from the start; at most {reach:.3g} ({MAX_REACH:g} x max(l, b)): "
                        "plan a shorter path",
                    )
            step = {
                "waypoints": [wp.vector(f"[{k}]", 3).tolist() for k in range(len(points))],
                "tolerance": step_sec.number("tolerance", 0.5, positive=True),
            }
            if step_sec.has("heading"):
                heading = step_sec.vector("heading", 3)
                if np.linalg.norm(heading) == 0:
                    raise ScenarioError(f"{path}.heading", "expected a non-zero direction [x, y, z]")
                step["heading"] = heading.tolist()
            if step_sec.has("stroke"):
                step["stroke"] = step_sec.number("stroke", positive=True)
                _check_stroke(swimmer, f"{path}.stroke", 0.0, step["stroke"])
        else:
            name = _Section({"maneuver": item["maneuver"]}, path, ("maneuver",)).choice(
                "maneuver", tuple(MANEUVER_KEYS)
            )
            step_sec = _Section(item, path, MANEUVER_KEYS[name])
            step = {"maneuver": name}
            if name == "pitch":
                rev = step_sec.number("revolutions")
                if rev == 0 or abs(8 * rev - round(8 * rev)) > 1e-9:
                    raise ScenarioError(
                        f"{path}.revolutions",
                        "expected a non-zero multiple of 1/8 (the disks "
                        f"must end on the paper's configurations), got {rev!r}",
                    )
                step["revolutions"] = rev
            else:
                step["cycles"] = step_sec.integer("cycles", 1)
                step["stroke"] = step_sec.number("stroke", positive=True)
                _check_stroke(swimmer, f"{path}.stroke", 0.0, step["stroke"])
                step["reverse"] = step_sec.boolean("reverse", False)
                if name in ("transverse", "roll") and step_sec.has("theta0"):
                    step["theta0"] = step_sec.number("theta0")
        steps.append(step)
    try:
        return maneuvers.build(swimmer, steps, nu_s=nu_s, nu_disk=nu_disk, position=position, quaternion=quaternion)
    except maneuvers.PlanError as err:  # only the planner's own refusals; any other error is a bug to see
        raise ScenarioError("program.steps", str(err)) from None


#: Program kinds: name -> (allowed keys, parser(section, swimmer, position, quaternion)).
PROGRAM_KINDS: dict[str, tuple[tuple[str, ...], Callable[..., Program]]] = {
    "continuous": (("kind", "omega", "s0", "nu", "k", "dnu", "theta0"), _continuous),
    "maneuvers": (("kind", "nu_s", "nu_disk", "steps"), _maneuvers),
}

#: Backend sections: name -> allowed keys; the backend reads its own section.
BACKEND_KEYS: dict[str, tuple[str, ...]] = {
    "analytic": ("steps_per_period",),
    "mujoco": tuple(f.name for f in dataclasses.fields(regime.Regime)) + ("drag",),
}


def from_dict(data: Any, source: str | None = None, *, copy_data: bool = True) -> Scenario:
    """Validate a parsed scenario; raises ScenarioError naming the first bad key. The scenario keeps a
    deep copy of data (copy_data=False: data itself, for a caller that made it and lets it go, such as
    apply_overrides' result)."""
    try:
        return _from_dict(data, source, copy_data)
    except ScenarioError as err:
        if err.source is None and source is not None:
            raise ScenarioError(err.key, err.message, source) from None
        raise
    except ParameterError as err:
        raise ScenarioError(err.key, err.message, source) from None


def _from_dict(data: Any, source: str | None, copy_data: bool = True) -> Scenario:
    root = _Section(data, "", TOP_KEYS)
    geo = root.section("geometry", ("a", "b", "l", "stroke_min", "stroke_max"))
    fluid = root.section("fluid", ("mu", "model", "resolution"))
    scene = _scene(root)
    walled = scene.name != "free"
    # near walls the physical default is the wall hydrodynamics
    fluid_model = fluid.choice("model", FLUID_MODELS, "walls" if walled else "free_space")
    if fluid_model in fluids.BOUNDED and not walled:
        names = ", ".join(n for n in SCENE_NAMES if n != "free")
        raise ScenarioError(
            "fluid.model", f"{fluid_model} needs a scene with walls: scene: {names}, or walls given in YAML"
        )
    if fluid_model in fluids.UNBOUNDED and walled:
        raise ScenarioError(
            "fluid.model", f"{fluid_model} is for unbounded fluid so far: scene: free (or fluid.model: walls)"
        )
    resolution = None
    if fluid.has("resolution"):
        if fluid_model != "stokes":
            raise ScenarioError("fluid.resolution", f"is a setting of fluid.model stokes, not of {fluid_model}")
        resolution = fluid.integer("resolution")
        if resolution > stokes.MAX_DEGREE:
            raise ScenarioError(
                "fluid.resolution", f"expected a polynomial degree from 1 to {stokes.MAX_DEGREE}, got {resolution!r}"
            )
    swimmer = Swimmer(
        a=geo.number("a", 1.0),
        b=geo.number("b", 5.0),
        l=geo.number("l", 5.0),
        mu=fluid.number("mu", 1.0),
        stroke_min=geo.number("stroke_min", None),
        stroke_max=geo.number("stroke_max", None),
    )

    init = root.section("initial", ("position", "quaternion", "rpy"))
    position = init.vector("position", 3, [0.0, 0.0, 0.0])
    if not np.abs(position).max() <= MAX_POSITION * swimmer.a:
        raise ScenarioError(
            "initial.position",
            f"at most {MAX_POSITION:g} disk radii from the origin (double precision keeps 1e-4 a there), "
            f"got {position.tolist()!r}",
        )
    if init.has("quaternion") and init.has("rpy"):
        raise ScenarioError("initial.rpy", "give either initial.quaternion or initial.rpy, not both")
    if init.has("rpy"):
        quaternion = lie.rpy_to_quat(init.vector("rpy", 3))
    else:
        quaternion = init.vector("quaternion", 4, [1.0, 0.0, 0.0, 0.0])
        norm = np.linalg.norm(quaternion)
        if abs(norm - 1.0) > 1e-6:
            raise ScenarioError("initial.quaternion", f"expected a unit quaternion (w, x, y, z), norm is {norm:.9g}")
        quaternion = quaternion / norm

    prog_raw = root.data.get("program")
    if not isinstance(prog_raw, Mapping):
        raise ScenarioError(
            "program", f"missing or not a mapping; expected program.kind, one of {', '.join(PROGRAM_KINDS)}"
        )
    kind = _Section({"kind": prog_raw.get("kind", _MISSING)}, "program", ("kind",)).choice("kind", tuple(PROGRAM_KINDS))
    allowed, parse = PROGRAM_KINDS[kind]
    program = parse(_Section(prog_raw, "program", allowed), swimmer, position, quaternion)

    # A pulsed program lasts as long as its steps take; a duration, if given, cuts or pads it.
    natural_end = program.times[-1] if isinstance(program, PiecewiseLinear) else None
    dur = root.section("duration", ("periods", "time"), required=natural_end is None)
    given = [key for key in ("periods", "time") if dur.has(key)]
    if len(given) > 1 or (not given and natural_end is None):
        raise ScenarioError("duration", "expected exactly one of duration.periods or duration.time")
    periods = dur.number("periods", None, positive=True)
    time = dur.number("time", None, positive=True) if given else float(natural_end)
    out = root.section("output", ("samples_per_period", "allow_large"))
    samples = out.integer("samples_per_period", 20)
    allow_large = out.boolean("allow_large", False)
    count = (periods if periods is not None else time / program.period) * samples
    if not (count <= MAX_SAMPLES or (allow_large and math.isfinite(count))):
        raise ScenarioError(
            "duration",
            f"{count:.3g} samples ({samples} a period); at most {MAX_SAMPLES:.0e}: shorten the run or lower "
            f"output.samples_per_period{ALLOW if math.isfinite(count) else ''}",
        )

    if walled:
        _check_start(scene, swimmer, program, position, quaternion)
    ana = root.section("analytic", BACKEND_KEYS["analytic"])
    settings = analytic.Settings(**ana.data)  # it checks its values (ParameterError naming the key)
    mujoco = _mujoco(root.section("mujoco", BACKEND_KEYS["mujoco"]), walled, fluid_model)
    return Scenario(
        swimmer,
        program,
        position,
        quaternion,
        periods,
        time,
        samples,
        settings,
        mujoco,
        source,
        scene,
        fluid_model,
        resolution,
        copy.deepcopy(dict(data)) if copy_data else data,
        allow_large,
    )


def _check_start(scene, swimmer: Swimmer, program: Program, position, quaternion) -> None:
    """Every disk starts in the fluid: a start across a wall is a typo, not a contact."""
    from .trajectory import Trajectory

    shape, _ = program.shape(np.array([0.0]))
    start = Trajectory(np.zeros(1), position[None], quaternion[None], shape)
    gaps = analytic.clearances(swimmer, start, scene.boundaries)[0]
    if gaps.min() < 0:
        n = int(np.argmin(gaps))
        raise ScenarioError(
            "initial.position",
            f"disk D{n + 1} starts {-gaps[n] / swimmer.a:.3g} a inside a wall of the scene: start the swimmer in "
            "the fluid (on the side the walls' normals point to)",
        )


def _scene(root: _Section) -> scenes.Scene:
    """scene: a name (models/scene*.xml) or a mapping of walls and/or a box."""
    raw = root.data.get("scene", "free")
    if isinstance(raw, Mapping):
        sec = _Section(raw, "scene", SCENE_KEYS)
        if not raw:
            raise ScenarioError(
                "scene", f"expected walls: [...] and/or box: {{...}}, or one of {', '.join(SCENE_NAMES)}"
            )
        walls = []
        if sec.has("walls"):
            items = raw["walls"]
            if not isinstance(items, list) or not items:
                raise ScenarioError("scene.walls", "expected a non-empty list of {point: [x, y, z], normal: [x, y, z]}")
            for k, item in enumerate(items):
                wall = _Section(item, f"scene.walls[{k}]", ("point", "normal"))
                point, normal = wall.vector("point", 3), wall.vector("normal", 3)
                if not np.linalg.norm(normal) > 0:
                    raise ScenarioError(f"scene.walls[{k}].normal", "expected a non-zero direction (into the fluid)")
                walls.append(scenes.Wall(tuple(point), tuple(normal)))
        if sec.has("box"):
            box = sec.section("box", ("center", "half_size"))
            half = box.vector("half_size", 3)
            if not (half > 0).all():
                raise ScenarioError("scene.box.half_size", f"expected three positive numbers, got {half.tolist()!r}")
            walls.extend(scenes.box_walls(box.vector("center", 3, [0.0, 0.0, 0.0]), half))
        return scenes.Scene("custom", tuple(walls))
    name = _Section({"scene": raw}, "", ("scene",)).choice("scene", SCENE_NAMES)
    return scenes.Scene(name)


def _mujoco(sec: _Section, walls: bool, fluid_model: str) -> regime.MujocoSettings:
    """The mujoco section, with the scene's defaults filled in: regime.Regime checks every value (for
    every backend), the reader only the keys."""
    given = {key: sec.data[key] for key in BACKEND_KEYS["mujoco"] if sec.has(key)}
    model = fluids.MODELS[fluid_model]
    settings, problem = regime.resolve(
        given, walls=walls, coupled=model.coupled, native=model.runs_natively(bounded=walls)
    )
    if problem is not None:
        key, message = problem
        raise ScenarioError(f"mujoco.{key}", f"fluid.model {fluid_model}: {message}")
    return settings


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader made strict for scenario files: YAML 1.2 numbers (1e-3 is a float, as YAML 1.1
    would only have 1.0e-3), duplicate keys are errors, and aliases (*name) are refused, so that no file
    can expand into an exponentially large document ("billion laughs")."""

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.MarkedYAMLError(
                None, None, "aliases (*name) are not allowed in scenario files: write the value out", event.start_mark
            )
        return super().compose_node(parent, index)

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.MarkedYAMLError(None, None, f"duplicate key {key!r}", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


# YAML 1.2's core-schema floats, which YAML 1.1 (PyYAML's resolver) reads as strings when they lack a dot
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(\.[0-9]+|[0-9]+\.[0-9]*)([eE][-+]?[0-9]+)?$|^[-+]?[0-9]+[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def parse_text(text: str, source: str | None = None):
    """The YAML document of a scenario's text (strict: _Loader); raises ScenarioError on bad YAML."""
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 (_Loader is a SafeLoader)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(err, "problem", None) or str(err).splitlines()[0]
        raise ScenarioError("", f"not valid YAML{where}: {problem}", source) from None
    except RecursionError:
        raise ScenarioError("", "nested too deeply to be a scenario", source) from None


GALLERY_SUFFIX = ".yaml"


def gallery() -> tuple[str, ...]:
    """The names of the gallery's scenarios (scenarios/*.yaml), which load() takes as well as paths."""
    return tuple(sorted(p.stem for p in paths.SCENARIOS.glob(f"*{GALLERY_SUFFIX}")))


def resolve_path(path_or_name: str | os.PathLike) -> Path:
    """A scenario file: the path if it names a file (or looks like one), else the gallery's file of that
    name; raises ScenarioError listing the gallery's names when neither exists."""
    path = Path(path_or_name)
    if path.is_file() or path.suffix.lower() in (".yaml", ".yml") or len(path.parts) > 1:
        return path
    candidate = paths.SCENARIOS / f"{path}{GALLERY_SUFFIX}"
    if candidate.is_file():
        return candidate
    raise ScenarioError(
        "", f"no scenario file or gallery scenario of that name; the gallery has: {', '.join(gallery())}", str(path)
    )


def load(path_or_name: str | os.PathLike, overrides: Mapping[str, Any] | None = None) -> Scenario:
    """Read and validate a scenario file, or a gallery scenario by name (gallery()); overrides: dotted
    keys set before validation (apply_overrides)."""
    path = resolve_path(path_or_name)
    return loads(read_text(path), overrides, source=str(path))


def read_text(path: Path) -> str:
    """A scenario file's text; raises ScenarioError if it cannot be read or is not UTF-8."""
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise ScenarioError("", f"cannot read the scenario file: {err.strerror or err}", str(path)) from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ScenarioError("", f"not UTF-8 text (byte {err.start}): a scenario file is YAML", str(path)) from None


def loads(text: str, overrides: Mapping[str, Any] | None = None, *, source: str | None = None) -> Scenario:
    """Validate a scenario given as YAML text (source: where it came from, for messages)."""
    data = parse_text(text, source)
    if overrides:
        data = apply_overrides(data, overrides, source)
    return from_dict(data, source)


#: Keys of which a scenario gives one: setting one by an override drops the others.
EXCLUSIVE = (
    ("duration.periods", "duration.time"),
    ("initial.quaternion", "initial.rpy"),
    ("program.nu", "program.k"),
)
_INDEX = re.compile(r"^([^\[\]]*)((?:\[\d+\])*)$")


def apply_overrides(data: Any, overrides: Mapping[str, Any], source: str | None = None) -> dict:
    """A copy of a scenario's data with dotted keys set: {"duration.periods": 50, "program.steps[0].cycles":
    3}. Missing mappings on the way are made; a value of None removes the key (its default applies); for
    the keys of which a scenario gives one (EXCLUSIVE), setting one removes the others."""
    out = copy.deepcopy(dict(data)) if isinstance(data, Mapping) else {}
    for key, value in overrides.items():
        parts = _split_key(str(key), source)
        for group in EXCLUSIVE:
            if key in group:
                for other in group:
                    if other != key:
                        _remove(out, _split_key(other, source))
        if value is None:
            _remove(out, parts)
            continue
        node = out
        for i, part in enumerate(parts[:-1]):
            nxt = node[part] if _has(node, part) else None
            if nxt is None:
                if isinstance(part, int):
                    raise ScenarioError(_join(parts[: i + 1]), "no such list item to set", source)
                nxt = node[part] = {}
            if not isinstance(nxt, (Mapping, list)):
                raise ScenarioError(_join(parts[: i + 1]), f"is {nxt!r}, not a mapping: cannot set {key}", source)
            node = nxt
        last = parts[-1]
        if isinstance(node, list) and not (isinstance(last, int) and last < len(node)):
            raise ScenarioError(key, "no such list item to set", source)
        if isinstance(node, Mapping) and isinstance(last, int):
            raise ScenarioError(key, "is not a list", source)
        node[last] = _plain(value)
    return out


def _split_key(key: str, source) -> list:
    parts: list = []
    for piece in key.split("."):
        match = _INDEX.match(piece)
        if not piece or not match or not match.group(1):
            raise ScenarioError(
                key, "expected a dotted key such as duration.periods or program.steps[0].cycles", source
            )
        parts.append(match.group(1))
        parts.extend(int(i) for i in re.findall(r"\d+", match.group(2)))
    return parts


def _join(parts) -> str:
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out


def _has(node, part) -> bool:
    if isinstance(node, list):
        return isinstance(part, int) and part < len(node)
    return isinstance(node, Mapping) and part in node


def _remove(out: dict, parts: list) -> None:
    node = out
    for part in parts[:-1]:
        if not _has(node, part):
            return
        node = node[part]
    if isinstance(node, dict) and parts[-1] in node:
        del node[parts[-1]]


def _plain(value):
    """Plain YAML values (dict, list, str, int, float, bool, None) from numpy scalars and arrays, tuples."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value
