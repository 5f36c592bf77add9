"""Scenario files: YAML in, a validated Scenario out, or a ScenarioError naming the key path.

The schema (README, "Scenario files") is the contract shared by every backend: geometry, fluid, initial
pose, program, duration, output, and one optional section per backend for its numerical settings.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from . import analytic, lie
from .programs import Continuous, Program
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


@dataclasses.dataclass(frozen=True)
class Scenario:
    """Everything a backend needs to run one simulation."""

    swimmer: Swimmer
    program: Program
    position: np.ndarray
    quaternion: np.ndarray
    duration_periods: float | None
    duration_time: float | None
    samples_per_period: int
    analytic: analytic.Settings
    backend_settings: Mapping[str, Any]
    source: str | None = None

    def sample_times(self) -> np.ndarray:
        return analytic.sample_times(
            self.program,
            periods=self.duration_periods,
            time=self.duration_time,
            samples_per_period=self.samples_per_period,
        )


TOP_KEYS = ("geometry", "fluid", "initial", "program", "duration", "output", "analytic", "mujoco")


def _continuous(sec: _Section) -> Program:
    return Continuous(
        omega=sec.number("omega", positive=True),
        s0=sec.number("s0"),
        nu=tuple(sec.vector("nu", 4)),
        theta0=tuple(sec.vector("theta0", 4, [0.0, 0.0, 0.0, 0.0])),
    )


#: Program kinds: name -> (allowed keys, parser). Later kinds register here.
PROGRAM_KINDS: dict[str, tuple[tuple[str, ...], Callable[[_Section], Program]]] = {
    "continuous": (("kind", "omega", "s0", "nu", "theta0"), _continuous),
}

#: Backend sections: name -> allowed keys; the backend reads its own section.
BACKEND_KEYS: dict[str, tuple[str, ...]] = {
    "analytic": ("steps_per_period",),
    "mujoco": (
        "steps_per_period",
        "disk_mass",
        "frame_mass",
        "thickness",
        "servo_damping",
        "drag",
        "inertia",
        "extrapolate",
    ),
}


def from_dict(data: Any, source: str | None = None) -> Scenario:
    """Validate a parsed scenario; raises ScenarioError naming the first bad key."""
    try:
        return _from_dict(data, source)
    except ScenarioError as err:
        if err.source is None and source is not None:
            raise ScenarioError(err.key, err.message, source) from None
        raise
    except ParameterError as err:
        raise ScenarioError(err.key, err.message, source) from None


def _from_dict(data: Any, source: str | None) -> Scenario:
    root = _Section(data, "", TOP_KEYS)
    geo = root.section("geometry", ("a", "b", "l", "stroke_min", "stroke_max"))
    fluid = root.section("fluid", ("mu", "model"))
    fluid.choice("model", ("free_space",), "free_space")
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
    program = parse(_Section(prog_raw, "program", allowed))

    dur = root.section("duration", ("periods", "time"), required=True)
    if dur.has("periods") == dur.has("time"):
        raise ScenarioError("duration", "expected exactly one of duration.periods or duration.time")
    periods = dur.number("periods", None, positive=True)
    time = dur.number("time", None, positive=True)
    out = root.section("output", ("samples_per_period",))
    samples = out.integer("samples_per_period", 20)

    t_end = periods * program.period if periods is not None else time
    lo, hi = program.stroke_range(0.0, t_end)
    try:
        swimmer.check_stroke("program.s0", lo, hi)
    except ParameterError as err:
        raise ScenarioError(err.key, err.message) from None

    ana = root.section("analytic", BACKEND_KEYS["analytic"])
    settings = analytic.Settings(steps_per_period=ana.integer("steps_per_period", analytic.DEFAULT_STEPS_PER_PERIOD))
    backend_settings = {}
    for name in BACKEND_KEYS:
        if name != "analytic":
            sec = root.section(name, BACKEND_KEYS[name])
            backend_settings[name] = sec
    return Scenario(swimmer, program, position, quaternion, periods, time, samples, settings, backend_settings, source)


def load(path: str | os.PathLike) -> Scenario:
    """Read and validate a scenario file."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise ScenarioError("", f"cannot read the scenario file: {err.strerror or err}", str(path)) from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(err, "problem", None) or str(err).splitlines()[0]
        raise ScenarioError("", f"not valid YAML{where}: {problem}", str(path)) from None
    return from_dict(data, str(path))
