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

from . import analytic, checks, lie, maneuvers, paths, regime
from . import fluid as fluids
from . import scene as scenes
from .checks import ParameterError
from .programs import Continuous, PiecewiseLinear, Program
from .swimmer import Swimmer


class ScenarioError(ValueError):
    """A scenario key that is missing, unknown, of the wrong type or out of range."""

    def __init__(self, key: str, message: str, source: str | None = None):
        self.key, self.message, self.source = key, message, source
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{key}: {message}" if key else f"{where}{message}")


_MISSING = object()
#: Keys that may be given as null: the sections (null is an empty mapping).
NULLABLE = ("geometry", "fluid", "initial", "duration", "output", "analytic", "mujoco")


class Section:
    """A mapping under a key path; every read is checked, and unread keys are reported as unknown."""

    def __init__(self, data: Any, path: str, allowed: tuple[str, ...]):
        if data is None:
            data = {}
        if not isinstance(data, Mapping):
            raise ScenarioError(
                path, f"expected a mapping with keys {', '.join(allowed)}; got {type(data).__name__} {data!r}"
            )
        self.data, self.path = data, path
        for key, value in data.items():
            if key not in allowed:
                raise ScenarioError(self._key(str(key)), f"unknown key; expected one of {', '.join(allowed)}")
            if value is None and key not in NULLABLE:
                raise ScenarioError(self._key(key), "got null (leave the key out for its default)")

    def _key(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def has(self, key: str) -> bool:
        return key in self.data

    def section(self, key: str, allowed: tuple[str, ...], required: bool = False) -> Section:
        if required and key not in self.data:
            raise ScenarioError(self._key(key), f"missing; expected a mapping with keys {', '.join(allowed)}")
        return Section(self.data.get(key), self._key(key), allowed)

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
        if isinstance(self.program, Continuous):
            self.swimmer.check_stroke("program.s0", *self.program.stroke_range(0.0, math.inf))
        if self.has_walls:
            self._check_start()

    def _check_start(self) -> None:
        """Every disk starts in the fluid: a start across a wall is a typo, not a contact."""
        from .trajectory import Trajectory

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
        return fluids.make(self.fluid_model, mu=self.swimmer.mu, walls=walls, resolution=self.fluid_resolution)

    def to_yaml(self) -> str:
        """The scenario as YAML text that loads back to an equal scenario (loads(scn.to_yaml()) == scn)."""
        return yaml.safe_dump(plain(self.data), sort_keys=False, default_flow_style=None, width=110)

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


#: The most samples a run may write (about 1.2 GB of npz): a guard before work, so that a typo cannot
#: start a run that never ends; and how far a waypoint may lie from the start (maneuvers.MAX_REACH).
MAX_SAMPLES = 10_000_000
MAX_REACH = maneuvers.MAX_REACH
#: How far from the origin a swimmer may start, in disk radii.
MAX_POSITION = 1e12
ALLOW = " (or set output.allow_large: true to run it anyway)"

TOP_KEYS = ("geometry", "fluid", "initial", "program", "duration", "output", "scene", "analytic", "mujoco")
#: Scenes by name (models/scene*.xml, scene.NAMES); a scene may also be given in YAML (walls, box).
SCENE_NAMES = scenes.NAMES
SCENE_KEYS = ("walls", "box")
#: fluid.model: the paper's isolated disks, the near-wall hydrodynamics, or disks that interact (fluid.py).
FLUID_MODELS = tuple(fluids.MODELS)


def _continuous(sec: Section, swimmer: Swimmer, position, quaternion) -> Program:
    """program (continuous): Continuous checks the values, the Scenario its stroke; the reader the keys."""
    for key in ("omega", "s0"):
        if not sec.has(key):
            raise ScenarioError(f"program.{key}", "missing; expected a number")
    if sec.has("nu") == sec.has("k"):
        raise ScenarioError(
            "program.nu",
            "give either program.nu (four disk rates) or program.k "
            "(nu = omega/k (1, 1, -1, -1) + dnu), not both or neither",
        )
    given = {key: sec.data[key] for key in ("omega", "s0", "theta0") if sec.has(key)}
    if sec.has("k"):
        return Continuous.from_k(k=sec.data["k"], **given, **({"dnu": sec.data["dnu"]} if sec.has("dnu") else {}))
    if sec.has("dnu"):
        raise ScenarioError("program.dnu", "goes with program.k, not with program.nu")
    return Continuous(nu=sec.data["nu"], **given)


def _maneuvers(sec: Section, swimmer: Swimmer, position, quaternion) -> Program:
    """program (maneuvers): the steps' objects (maneuvers.Stroked, Pitch, Waypoints) and the planner
    check the values; the reader the keys."""
    for key in ("nu_s", "nu_disk"):
        if not sec.has(key):
            raise ScenarioError(f"program.{key}", "missing; expected a number")
    raw = sec.data.get("steps")
    for i, item in enumerate(raw if isinstance(raw, list) else ()):
        path = f"program.steps[{i}]"
        if not isinstance(item, Mapping) or ("maneuver" in item) == ("waypoints" in item):
            raise ScenarioError(
                path,
                f"expected a mapping with either maneuver: (one of {', '.join(maneuvers.MANEUVERS)}) "
                "or waypoints: [[x, y, z], ...]",
            )
        kind = "waypoints" if "waypoints" in item else item["maneuver"]
        if kind in maneuvers.STEP_KEYS:
            Section(item, path, maneuvers.STEP_KEYS[kind])
    try:
        return maneuvers.build(
            swimmer, raw, nu_s=sec.data["nu_s"], nu_disk=sec.data["nu_disk"], position=position, quaternion=quaternion
        )
    except ParameterError as err:
        raise err.under("program") from None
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
    """The reader: it checks the keys (unknown, missing, which go together) and hands the values to the
    objects that check them (Swimmer, Scene, the programs, analytic.Settings, regime.Regime, Scenario)."""
    root = Section(data, "", TOP_KEYS)
    geo = root.section("geometry", ("a", "b", "l", "stroke_min", "stroke_max"))
    fluid = root.section("fluid", ("mu", "model", "resolution"))
    scene = _scene(root)
    # near walls the default is the cheap disk-correct wall model (its table of the Stokes model)
    fluid_model = fluid.data.get("model", "disk_walls" if scene.has_walls else "free_space")
    resolution = fluid.data.get("resolution")
    fluids.check(fluid_model, resolution, bounded=scene.has_walls)  # before the mujoco section's defaults
    swimmer = Swimmer(
        **{key: geo.data[key] for key in geo.data},
        **({"mu": fluid.data["mu"]} if fluid.has("mu") else {}),
    )

    init = root.section("initial", ("position", "quaternion", "rpy"))
    position = checks.vector("initial.position", init.data.get("position", [0.0, 0.0, 0.0]), 3)
    if init.has("quaternion") and init.has("rpy"):
        raise ScenarioError("initial.rpy", "give either initial.quaternion or initial.rpy, not both")
    if init.has("rpy"):
        quaternion = lie.rpy_to_quat(checks.vector("initial.rpy", init.data["rpy"], 3))
    else:
        quaternion = checks.vector("initial.quaternion", init.data.get("quaternion", [1.0, 0.0, 0.0, 0.0]), 4)

    prog_raw = root.data.get("program")
    if not isinstance(prog_raw, Mapping):
        raise ScenarioError(
            "program", f"missing or not a mapping; expected program.kind, one of {', '.join(PROGRAM_KINDS)}"
        )
    kind = Section({"kind": prog_raw.get("kind", _MISSING)}, "program", ("kind",)).choice("kind", tuple(PROGRAM_KINDS))
    allowed, parse = PROGRAM_KINDS[kind]
    program = parse(Section(prog_raw, "program", allowed), swimmer, position, quaternion)

    # A pulsed program lasts as long as its steps take; a duration, if given, cuts or pads it.
    natural_end = float(program.times[-1]) if isinstance(program, PiecewiseLinear) else None
    dur = root.section("duration", ("periods", "time"), required=natural_end is None)
    periods = dur.data.get("periods")
    time = dur.data.get("time", natural_end if not dur.has("periods") else None)
    out = root.section("output", ("samples_per_period", "allow_large"))

    ana = root.section("analytic", BACKEND_KEYS["analytic"])
    settings = analytic.Settings(**ana.data)  # it checks its values (ParameterError naming the key)
    mujoco = _mujoco(root.section("mujoco", BACKEND_KEYS["mujoco"]), scene.has_walls, fluid_model)
    return Scenario(
        swimmer,
        program,
        position,
        quaternion,
        periods,
        time,
        out.data.get("samples_per_period", 20),
        settings,
        mujoco,
        source,
        scene,
        fluid_model,
        resolution,
        copy.deepcopy(dict(data)) if copy_data else data,
        out.data.get("allow_large", False),
    )


def _scene(root: Section) -> scenes.Scene:
    """scene: a name (models/scene*.xml) or a mapping of walls and/or a box; scene.Wall and box_walls
    check the values."""
    raw = root.data.get("scene", "free")
    if not isinstance(raw, Mapping):
        return scenes.Scene(raw)
    sec = Section(raw, "scene", SCENE_KEYS)
    if not raw:
        raise ScenarioError("scene", f"expected walls: [...] and/or box: {{...}}, or one of {', '.join(SCENE_NAMES)}")
    walls = []
    if sec.has("walls"):
        items = raw["walls"]
        if not isinstance(items, list) or not items:
            raise ScenarioError("scene.walls", "expected a non-empty list of {point: [x, y, z], normal: [x, y, z]}")
        for k, item in enumerate(items):
            wall = Section(item, f"scene.walls[{k}]", ("point", "normal"))
            try:
                walls.append(scenes.Wall(wall.data.get("point"), wall.data.get("normal")))
            except ParameterError as err:
                raise err.under(f"scene.walls[{k}]") from None
    if sec.has("box"):
        box = sec.section("box", ("center", "half_size"))
        try:
            walls.extend(scenes.box_walls(box.data.get("center", [0.0, 0.0, 0.0]), box.data.get("half_size")))
        except ParameterError as err:
            raise err.under("scene.box") from None
    return scenes.Scene("custom", tuple(walls))


def _mujoco(sec: Section, walls: bool, fluid_model: str) -> regime.MujocoSettings:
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
        node[last] = plain(value)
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


def plain(value):
    """Plain YAML values (dict, list, str, int, float, bool, None) from numpy scalars and arrays, tuples."""
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value
