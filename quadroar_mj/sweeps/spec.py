"""Parameter surveys: a base scenario, axes over any of its keys, every point run on Dask, the results
written to Zarr as a labelled xarray Dataset.

A sweep file (docs/sweeps.md)::

    base: fig4_k2                     # a gallery name or a path
    backend: analytic
    set: {duration.periods: 10}       # overrides for every point
    axes:
      geometry.b: [4.0, 5.0, 6.0]     # explicit values (lists too: whole program.nu vectors)
      program.s0: {linspace: [1.0, 2.5, 4]}
      #  fluid.model: [free_space, stokes]
      #  spacing: {zip: {geometry.b: [4, 6], geometry.l: [4, 6]}}          # keys that vary together
      #  draw: {random: {seed: 1, count: 8, keys: {program.s0: {uniform: [1, 2]}}}}
    record: {trajectories: false, orbit: false}   # orbit: each point's Lyapunov exponent and orbit type

One dimension per axis, named by its scenario key (or by the axis name for zip and random axes). The grid
is their outer product. From Python, ``derived`` adds keys computed from the point (the detuning eps of
Figs. 5-8 enters nu non-linearly), and axes that no key takes (free parameters such as eps) may feed it.

Execution: a Dask cluster of worker *processes* (MuJoCo's callbacks are process-global), a local one sized
to the machine by default or an existing one by address. Analytic points go in batches per task, MuJoCo
points one per task. Each task writes its points' own region of the store (chunks of one point: no two
tasks share a chunk, no lock); a point's ``done`` flag is written last, so ``resume`` reruns exactly the
points that are not complete, and a task rerun after a worker died rewrites the same values in the same
places. A failed point records its error and the sweep goes on.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .. import runner, scenario
from ..scenario import ScenarioError, Section

#: What is recorded per point: name -> trailing dimensions.
QUANTITIES = {
    "final_position": ("xyz",),
    "final_quaternion": ("wxyz",),
    "mean_velocity": ("xyz",),
    "mean_rotation_rate": ("xyz",),
    "min_wall_gap": (),
    "mean_power": (),
    "energy_per_period": (),
    "lighthill_efficiency": (),
    "wall_time": (),
}


SWEEP_KEYS = ("base", "backend", "set", "axes", "record")


RECORD_KEYS = ("trajectories", "orbit")


#: What ``record: {orbit: true}`` adds per point: the largest Lyapunov exponent per period of the run's
#: orbit (orbits.lyapunov, over the run's duration) and the orbit's type (orbits.classify) as a string.
ORBIT_QUANTITIES = ("lyapunov", "orbit")
#: The longest orbit type ("quasi-periodic").
ORBIT_WIDTH = 16


#: The longest error message kept per point.
ERROR_WIDTH = 300


#: The most points one sweep may have (the store has one chunk per point and variable).
MAX_POINTS = 1_000_000


class SweepError(ScenarioError):
    """A sweep file's key that is missing, unknown or out of range (exit status 2)."""


@dataclasses.dataclass(frozen=True)
class Axis:
    """One dimension of the grid: its name, the scenario keys it sets, and per point of it one value per
    key (``values[i][k]`` for keys[k]); ``coords`` label the dimension."""

    name: str
    keys: tuple[str, ...]
    values: tuple[tuple[Any, ...], ...]

    def __len__(self) -> int:
        return len(self.values)

    def coords(self) -> dict[str, tuple]:
        """Coordinate arrays along this dimension: the dimension's own (its values, when it sets one key
        to numbers or strings; else 0..n-1) and one per key for zipped and random axes."""
        out = {}
        if len(self.keys) == 1 and self.keys[0] == self.name and _scalar_values([v[0] for v in self.values]):
            out[self.name] = [v[0] for v in self.values]
        else:
            out[self.name] = list(range(len(self.values)))
            for k, key in enumerate(self.keys):
                column = [v[k] for v in self.values]
                if key != self.name and _scalar_values(column):
                    out[key] = column
        return out


def _scalar_values(values) -> bool:
    return all(isinstance(v, (int, float, str)) and not isinstance(v, bool) for v in values) and (
        all(isinstance(v, str) for v in values) or not any(isinstance(v, str) for v in values)
    )


@dataclasses.dataclass(frozen=True)
class Sweep:
    """A checked sweep: the base scenario, the overrides for every point, the axes, the backend."""

    base: str
    backend: str | None
    overrides: Mapping[str, Any]
    axes: tuple[Axis, ...]
    trajectories: bool = False
    derived: Mapping[str, Callable[[dict], Any]] = dataclasses.field(default_factory=dict)
    text: str = ""  # the sweep file as given (for the store's attributes)
    source: str | None = None
    base_data: Mapping[str, Any] = dataclasses.field(default=None, repr=False, compare=False)  # parsed once
    base_path: str | None = None
    orbit: bool = False  # record each point's Lyapunov exponent and orbit type (ORBIT_QUANTITIES)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(a) for a in self.axes)

    @property
    def size(self) -> int:
        return math.prod(self.shape)

    def point(self, index: int) -> dict[str, Any]:
        """The axis values of the flat point index: axis name -> its value (a dict for zipped axes)."""
        out = {}
        for axis, i in zip(self.axes, np.unravel_index(index, self.shape), strict=True):
            row = axis.values[int(i)]
            single = len(axis.keys) == 1 and axis.keys[0] == axis.name
            out[axis.name] = row[0] if single else dict(zip(axis.keys, row, strict=True))
        return out

    def overrides_at(self, index: int) -> dict[str, Any]:
        """Every override of the point: the sweep's set, the axes' keys, then the derived keys."""
        out = dict(self.overrides)
        flat = {}
        for axis, i in zip(self.axes, np.unravel_index(index, self.shape), strict=True):
            for key, value in zip(axis.keys, axis.values[int(i)], strict=True):
                flat[key] = value
        out.update({k: v for k, v in flat.items() if _is_scenario_key(k)})
        if self.derived:
            point = {**flat, **self.point(index)}
            for key, fn in self.derived.items():
                out[key] = fn(point)
        return out

    def scenario(self, index: int) -> scenario.Scenario:
        """The point's scenario: the base file's data (read once) with the point's overrides."""
        if self.base_data is None:
            return scenario.load(self.base, self.overrides_at(index))
        data = scenario.apply_overrides(self.base_data, self.overrides_at(index), self.base_path)
        return scenario.from_dict(data, self.base_path, copy_data=False)  # data: a fresh copy already

    def chunk(self, workers: int = 1) -> tuple[int, ...]:
        """The points of one task, as a block of the grid (whole trailing axes first): at most the
        backend's batch (backends.analytic.BATCH; MuJoCo: one point), in a number of tasks that the workers
        share evenly (13 tasks on 2 workers cannot do better than 7 against 6). The store's chunks are
        these blocks."""
        batch = runner.get_backend(self.backend or runner.default_backend(self.scenario(0))).batch
        count = workers * math.ceil(self.size / (workers * batch))
        room = math.ceil(self.size / count)  # 1 for a backend that runs one point a task
        out = [1] * len(self.shape)
        for k in reversed(range(len(self.shape))):
            take = min(self.shape[k], room)
            out[k] = take
            if take < self.shape[k]:
                break
            room //= take
            if room < 2:
                break
        return tuple(out)

    def blocks(self, chunk: tuple[int, ...]) -> list[tuple[slice, ...]]:
        """The tasks' blocks of the grid (chunk-aligned)."""
        grid = [range(0, n, c) for n, c in zip(self.shape, chunk, strict=True)]
        return [
            tuple(slice(i, min(i + c, n)) for i, c, n in zip(start, chunk, self.shape, strict=True))
            for start in itertools.product(*grid)
        ]


def _is_scenario_key(key: str) -> bool:
    """Axis names that are scenario keys (a top-level section, dotted) set the scenario; others are free
    parameters for ``derived``."""
    return key.split(".")[0].split("[")[0] in scenario.TOP_KEYS


def _values(raw: Any, path: str) -> list:
    """An axis' values: a list, or {linspace: [a, b, n]}, {logspace: [a, b, n]} (decades, as numpy)."""
    if isinstance(raw, list):
        if not raw:
            raise SweepError(path, "expected a non-empty list of values")
        return list(raw)
    if isinstance(raw, Mapping) and len(raw) == 1 and next(iter(raw)) in ("linspace", "logspace"):
        kind = next(iter(raw))
        if not (isinstance(raw[kind], list) and len(raw[kind]) == 3):
            raise SweepError(f"{path}.{kind}", f"expected [start, stop, count], got {raw[kind]!r}")
        lo, hi = (Section({"v": v}, f"{path}.{kind}", ("v",)).number("v") for v in raw[kind][:2])
        count = Section({"count": raw[kind][2]}, f"{path}.{kind}", ("count",)).integer("count", minimum=1)
        fn = np.linspace if kind == "linspace" else np.logspace
        return [float(v) for v in fn(lo, hi, count)]
    raise SweepError(
        path,
        "expected a list of values, {linspace: [start, stop, count]}, {logspace: [start, stop, count]}, "
        "{zip: {key: [...], ...}} or {random: {seed, count, keys}}",
    )


def _random(raw: Any, path: str) -> tuple[tuple[str, ...], list[tuple]]:
    sec = Section(raw, path, ("seed", "count", "keys"))
    seed = sec.integer("seed", minimum=0)
    count = sec.integer("count", minimum=1)
    keys = raw.get("keys")
    if not isinstance(keys, Mapping) or not keys:
        raise SweepError(f"{path}.keys", "expected a mapping of keys to {uniform: [lo, hi]} or {loguniform: [lo, hi]}")
    rng = np.random.default_rng(seed)
    columns = []
    for key, dist in keys.items():
        where = f"{path}.keys.{key}"
        if not (isinstance(dist, Mapping) and len(dist) == 1 and next(iter(dist)) in ("uniform", "loguniform")):
            raise SweepError(where, "expected {uniform: [lo, hi]} or {loguniform: [lo, hi]}")
        kind = next(iter(dist))
        bounds = Section({"bounds": dist[kind]}, where, ("bounds",)).vector("bounds", 2)
        if kind == "loguniform":
            if not (bounds > 0).all():
                raise SweepError(f"{where}.loguniform", "expected positive bounds")
            columns.append(np.exp(rng.uniform(*np.log(bounds), count)))
        else:
            columns.append(rng.uniform(*bounds, count))
    return tuple(str(k) for k in keys), [tuple(float(c[i]) for c in columns) for i in range(count)]


def from_dict(data: Any, source: str | None = None, text: str = "", derived=None) -> Sweep:
    """Check a sweep's document (from_text for YAML); raises SweepError naming the key."""
    root = Section(data, "", SWEEP_KEYS)
    base = root.data.get("base")
    if not isinstance(base, str) or not base:
        raise SweepError("base", "expected a gallery name or a scenario file's path", source)
    if not Path(base).is_absolute() and source is not None and (Path(source).parent / base).is_file():
        base = str(Path(source).parent / base)
    backend = root.choice("backend", tuple(runner.BACKENDS), None)
    overrides = root.data.get("set") or {}
    if not isinstance(overrides, Mapping):
        raise SweepError("set", "expected a mapping of dotted scenario keys to values", source)
    raw_axes = root.data.get("axes")
    if not isinstance(raw_axes, Mapping) or not raw_axes:
        raise SweepError("axes", "expected a mapping of scenario keys to their values", source)
    axes = []
    for name, raw in raw_axes.items():
        name, path = str(name), f"axes.{name}"
        if isinstance(raw, Mapping) and "zip" in raw:
            group = Section(raw, path, ("zip",)).data["zip"]
            if not isinstance(group, Mapping) or not group:
                raise SweepError(f"{path}.zip", "expected a mapping of keys to lists of equal length", source)
            columns = {str(k): _values(v, f"{path}.zip.{k}") for k, v in group.items()}
            lengths = {len(v) for v in columns.values()}
            if len(lengths) != 1:
                raise SweepError(f"{path}.zip", f"the lists have different lengths {sorted(lengths)}", source)
            axes.append(Axis(name, tuple(columns), tuple(zip(*columns.values(), strict=True))))
        elif isinstance(raw, Mapping) and "random" in raw:
            keys, rows = _random(Section(raw, path, ("random",)).data["random"], f"{path}.random")
            axes.append(Axis(name, keys, tuple(rows)))
        else:
            axes.append(Axis(name, (name,), tuple((v,) for v in _values(raw, path))))
    for axis in axes:
        for key in axis.keys:
            if not _is_scenario_key(key) and not derived:
                raise SweepError(
                    f"axes.{axis.name}",
                    f"{key} is not a scenario key (one of the sections {', '.join(scenario.TOP_KEYS)}, dotted)",
                    source,
                )
    record = root.section("record", RECORD_KEYS)
    sweep = Sweep(
        base,
        backend,
        dict(overrides),
        tuple(axes),
        record.boolean("trajectories", False),
        dict(derived or {}),
        text,
        source,
        orbit=record.boolean("orbit", False),
    )
    if sweep.size > MAX_POINTS:
        raise SweepError("axes", f"{sweep.size:,} points; at most {MAX_POINTS:,}", source)
    if len({a.name for a in axes}) != len(axes):
        raise SweepError("axes", "two axes have the same name", source)
    try:
        found = scenario.resolve_path(base)
    except ScenarioError as err:
        raise SweepError("base", f"{base}: {err.message}", source) from None
    if not found.is_file():
        raise SweepError("base", f"{base}: no such scenario file", source)
    base_data = scenario.parse_text(scenario.read_text(found), str(found))
    sweep = dataclasses.replace(sweep, base_data=base_data, base_path=str(found))
    try:  # the first point must load: a typo fails here, not on every worker
        sweep.scenario(0)
    except ScenarioError as err:
        values = ", ".join(f"{k}={v!r}" for k, v in sweep.overrides_at(0).items())
        raise SweepError("axes", f"the first point ({values}) does not load: {err}", source) from None
    return sweep


def from_text(text: str, source: str | None = None, derived=None) -> Sweep:
    try:
        return from_dict(scenario.parse_text(text, source), source, text, derived)
    except ScenarioError as err:
        if err.source is None and source is not None:
            raise SweepError(err.key, err.message, source) from None
        raise


def load(path: str | os.PathLike) -> Sweep:
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise SweepError(
            "", f"cannot read the sweep file: {getattr(err, 'strerror', None) or err}", str(path)
        ) from None
    return from_text(text, str(path))


def gallery() -> tuple[str, ...]:
    """The names of the gallery's sweep files (scenarios/sweeps/*.yaml)."""
    from ..paths import SCENARIOS

    return tuple(sorted(p.stem for p in (SCENARIOS / "sweeps").glob("*.yaml")))


def resolve(path_or_name: str | os.PathLike) -> Path:
    """A sweep file: the path, or the gallery's sweep of that name."""
    from ..paths import SCENARIOS

    path = Path(path_or_name)
    if path.is_file() or path.suffix.lower() in (".yaml", ".yml") or len(path.parts) > 1:
        return path
    candidate = SCENARIOS / "sweeps" / f"{path}.yaml"
    if candidate.is_file():
        return candidate
    raise SweepError(
        "", f"no sweep file or gallery sweep of that name; the gallery has: {', '.join(gallery())}", str(path)
    )
