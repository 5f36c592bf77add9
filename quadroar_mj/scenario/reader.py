"""Scenario files read strictly: YAML in, a validated Scenario out, or a ScenarioError naming the key path.

The reader checks keys only (unknown, missing, null, which go together); every value is checked once, in
the constructor of the object it becomes, which raises ParameterError naming the key; the reader adds the
file and the key path.
"""

from __future__ import annotations

import copy
import dataclasses
import re
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import yaml

from .. import analytic, brownian, checks, fluids, lie, maneuvers, planner, regime
from .. import scene as scenes
from ..checks import ParameterError
from ..programs import Continuous, Fourier, Hold, PiecewiseLinear, Program
from ..swimmer import Swimmer
from .errors import ScenarioError, check_radians
from .model import Scenario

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

    def _read(self, key: str, default, expected: str):
        """The value under key, or the default; a missing key without one is an error."""
        value = self.data.get(key, default)
        if value is _MISSING:
            raise ScenarioError(self._key(key), f"missing; expected {expected}")
        return value

    def _checked(self, check: Callable, key: str, *args, **kwargs):
        """checks.<check> of the value under its full key path (the rules are the checks module's)."""
        try:
            return check(self._key(key), *args, **kwargs)
        except ParameterError as err:
            raise ScenarioError(err.key, err.message) from None

    def number(self, key: str, default=_MISSING, *, positive=False, nonnegative=False) -> float | None:
        value = self._read(key, default, "a number")
        if value is None:  # only a default of None: a null value is refused when the section is read
            return None
        return self._checked(checks.number, key, value, positive=positive, nonnegative=nonnegative)

    def integer(self, key: str, default=_MISSING, *, minimum: int = 1) -> int:
        return self._checked(checks.integer, key, self._read(key, default, "an integer"), minimum=minimum)

    def boolean(self, key: str, default=_MISSING) -> bool:
        return self._checked(checks.boolean, key, self._read(key, default, "true or false"))

    def vector(self, key: str, length: int, default=_MISSING) -> np.ndarray:
        return self._checked(checks.vector, key, self._read(key, default, f"a list of {length} numbers"), length)

    def choice(self, key: str, options: tuple[str, ...], default=_MISSING) -> str | None:
        value = self._read(key, default, f"one of {', '.join(options)}")
        if value is None:
            return None
        return self._checked(checks.choice, key, value, options)


TOP_KEYS = (
    "geometry",
    "fluid",
    "initial",
    "program",
    "duration",
    "output",
    "scene",
    "thermal",
    "external",
    "analytic",
    "mujoco",
)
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
    if sec.has("theta0"):
        check_radians("program.theta0", sec.data["theta0"])
    if sec.has("k"):
        return Continuous.from_k(k=sec.data["k"], **given, **({"dnu": sec.data["dnu"]} if sec.has("dnu") else {}))
    if sec.has("dnu"):
        raise ScenarioError("program.dnu", "goes with program.k, not with program.nu")
    return Continuous(nu=sec.data["nu"], **given)


def _fourier(sec: Section, swimmer: Swimmer, position, quaternion) -> Program:
    """program (fourier): each shape variable a truncated Fourier series over the period (programs.Fourier
    checks the values, the Scenario the stroke limits; the reader the keys)."""
    if not sec.has("omega"):
        raise ScenarioError("program.omega", "missing; expected a number")
    s = sec.section("s", ("mean", "cos", "sin"), required=True)
    theta = sec.section("theta", ("mean", "rate", "cos", "sin"))
    if theta.has("mean"):
        check_radians("program.theta.mean", theta.data["mean"])
    given = {"s_mean": s.data.get("mean", 0.0), "s_cos": s.data.get("cos", ()), "s_sin": s.data.get("sin", ())}
    for key, name in (("mean", "theta0"), ("rate", "rate"), ("cos", "th_cos"), ("sin", "th_sin")):
        if theta.has(key):
            given[name] = theta.data[key]
    return Fourier(omega=sec.data["omega"], **given)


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
        if "theta0" in item:
            check_radians(f"{path}.theta0", item["theta0"])
        if isinstance(kind, str) and kind in maneuvers.STEP_KEYS:  # else the step's own check names it
            Section(item, path, maneuvers.STEP_KEYS[kind])
    try:
        return planner.build(
            swimmer, raw, nu_s=sec.data["nu_s"], nu_disk=sec.data["nu_disk"], position=position, quaternion=quaternion
        )
    except ParameterError as err:
        raise err.under("program") from None
    except maneuvers.PlanError as err:  # only the planner's own refusals; any other error is a bug to see
        raise ScenarioError("program.steps", str(err)) from None


def _hold(sec: Section, swimmer: Swimmer, position, quaternion) -> Program:
    """program (hold): the shape kept throughout (programs.Hold checks the values, the Scenario the stroke)."""
    if sec.has("theta"):
        check_radians("program.theta", sec.data["theta"])
    given = {key: sec.data[key] for key in ("s", "theta") if sec.has(key)}
    return Hold(**given, **({"unit": sec.data["period"]} if sec.has("period") else {}))


#: Program kinds: name -> (allowed keys, parser(section, swimmer, position, quaternion)).
PROGRAM_KINDS: dict[str, tuple[tuple[str, ...], Callable[..., Program]]] = {
    "continuous": (("kind", "omega", "s0", "nu", "k", "dnu", "theta0"), _continuous),
    "maneuvers": (("kind", "nu_s", "nu_disk", "steps"), _maneuvers),
    "fourier": (("kind", "omega", "s", "theta"), _fourier),
    "hold": (("kind", "s", "theta", "period"), _hold),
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
    geo = root.section("geometry", ("a", "b", "l", "stroke_min", "stroke_max", "frame_radius"))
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
        check_radians("initial.rpy", init.data["rpy"])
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

    thermal = root.section("thermal", ("kT", "seed"), required=False)
    if root.has("thermal") and not thermal.has("kT"):
        raise ScenarioError("thermal.kT", "missing; expected a number (kT, viscosity x length^3 / time)")
    external = root.section("external", ("force", "offset"))
    if root.has("external") and not external.has("force"):
        raise ScenarioError("external.force", "missing; expected a list of 3 numbers (world components)")
    ana = root.section("analytic", BACKEND_KEYS["analytic"])
    settings = analytic.Settings(**ana.data)  # it checks its values (ParameterError naming the key)
    mujoco = _mujoco(root.section("mujoco", BACKEND_KEYS["mujoco"]), scene.has_walls, fluid_model)
    return Scenario(
        swimmer=swimmer,
        program=program,
        position=position,
        quaternion=quaternion,
        duration_periods=periods,
        duration_time=time,
        samples_per_period=out.data.get("samples_per_period", 20),
        analytic=settings,
        mujoco=mujoco,
        source=source,
        scene=scene,
        fluid_model=fluid_model,
        fluid_resolution=resolution,
        data=copy.deepcopy(dict(data)) if copy_data else data,
        allow_large=out.data.get("allow_large", False),
        thermal=brownian.Thermal(**thermal.data) if root.has("thermal") else None,
        external=brownian.External(**external.data) if root.has("external") else None,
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
    return regime.resolve(
        given, walls=walls, fluid=fluid_model, coupled=model.coupled, native=model.runs_natively(bounded=walls)
    )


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
