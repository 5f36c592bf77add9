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
    record: {trajectories: false}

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
import json
import math
import os
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from . import analytic, lie, provenance, runner, scenario
from .scenario import ScenarioError, Section

#: What is recorded per point: name -> trailing dimensions.
QUANTITIES = {
    "final_position": ("xyz",),
    "final_quaternion": ("wxyz",),
    "mean_velocity": ("xyz",),
    "mean_rotation_rate": ("xyz",),
    "min_wall_gap": (),
    "wall_time": (),
}
SWEEP_KEYS = ("base", "backend", "set", "axes", "record")
RECORD_KEYS = ("trajectories",)
#: The longest error message kept per point.
ERROR_WIDTH = 300
#: glibc's heap trim threshold in the workers of the local cluster (bytes; _client).
WORKER_TRIM_THRESHOLD = 1 << 27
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


# ---------------------------------------------------------------------------------------------------
# per point


def measure(scn: scenario.Scenario, traj, wall_time: float) -> dict[str, np.ndarray]:
    """What a sweep records of one run (QUANTITIES)."""
    duration = float(traj.t[-1] - traj.t[0])
    net = lie.quat_multiply(traj.quaternion[-1], lie.quat_conj(traj.quaternion[0]))
    out = {
        "final_position": traj.position[-1],
        "final_quaternion": traj.quaternion[-1],
        "mean_velocity": (traj.position[-1] - traj.position[0]) / duration,
        "mean_rotation_rate": lie.rotation_vector(net) / duration,
        "wall_time": np.array(wall_time),
        "min_wall_gap": np.array(min_wall_gap(scn, traj)),
    }
    return out


def min_wall_gap(scn: scenario.Scenario, traj) -> float:
    """The smallest distance between a disk's rim and a wall along the trajectory (inf without walls)."""
    if not scn.has_walls:
        return math.inf
    return float(analytic.clearances(scn.swimmer, traj, scn.scene.boundaries).min())


def run_point(sweep: Sweep, index: int) -> tuple[dict[str, np.ndarray], Any, str]:
    """(measurements, trajectory or None, error message) of one point; never raises for a point's own
    failure (a bad scenario, a failed run): its error is the message."""
    try:
        scn = sweep.scenario(index)
        start = time.perf_counter()
        traj = runner.run(scn, sweep.backend, with_metadata=False)
        return measure(scn, traj, time.perf_counter() - start), traj, ""
    except (ScenarioError, runner.RunError, ArithmeticError, ValueError, np.linalg.LinAlgError) as err:
        return {}, None, " ".join(str(err).split())[:ERROR_WIDTH]


def _task(sweep: Sweep, block: tuple[slice, ...], store: str) -> list[tuple[int, str]]:
    """Run the points of a block that are not done yet and write the block (one chunk of each array),
    its done flags last; returns (index, error) per point run."""
    import warnings

    import zarr

    group = zarr.open_group(store, mode="r+")
    names = [*QUANTITIES, "error"] + (["trajectory_position", "trajectory_quaternion"] if sweep.trajectories else [])
    handles = {name: group[name] for name in [*names, "done"]}  # each array's metadata read once
    done = handles["done"][block]
    if done.any():  # resuming: keep the block's finished points
        arrays = {name: handles[name][block] for name in names}
    else:
        arrays = {name: _fresh(handles[name], block) for name in names}
    ran = []
    for local in np.ndindex(done.shape):
        if done[local]:
            continue
        where = tuple(s.start + i for s, i in zip(block, local, strict=True))
        index = int(np.ravel_multi_index(where, sweep.shape))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a point's regime warnings: its error or its numbers say it
            values, traj, error = run_point(sweep, index)
        for name, value in values.items():
            arrays[name][local] = value
        if traj is not None and sweep.trajectories:
            n = min(traj.t.size, arrays["trajectory_position"].shape[done.ndim])
            arrays["trajectory_position"][local][:n] = traj.position[:n]
            arrays["trajectory_quaternion"][local][:n] = traj.quaternion[:n]
        arrays["error"][local] = error
        ran.append((index, error))
    for name, values in arrays.items():
        handles[name][block] = values
    handles["done"][block] = np.ones(done.shape, dtype=bool)  # last: the block is complete only now
    return ran


def _fresh(array, block: tuple[slice, ...]) -> np.ndarray:
    """A block of an array as the store's fill value makes it (NaN, or an empty string)."""
    shape = tuple(s.stop - s.start for s in block) + tuple(array.shape[len(block) :])
    fill = array.fill_value
    if fill is None:  # Zarr v2 strings and flags have none: empty, false
        fill = "" if array.dtype.kind == "U" else 0
    return np.full(shape, fill, dtype=array.dtype)


# ---------------------------------------------------------------------------------------------------
# the store


def _template(sweep: Sweep, samples: int | None, chunk: tuple[int, ...]):
    """The Dataset the store starts as (metadata only: its chunks are written by the tasks)."""
    import dask.array as da
    import xarray as xr

    dims = tuple(a.name for a in sweep.axes)
    shape = sweep.shape
    ones = chunk  # one chunk per task
    variables = {}
    extra = {"xyz": 3, "wxyz": 4}
    for name, trailing in QUANTITIES.items():
        sizes = tuple(extra[d] for d in trailing)
        variables[name] = (dims + trailing, da.full(shape + sizes, np.nan, chunks=ones + sizes))
    variables["error"] = (dims, da.full(shape, "", chunks=ones, dtype=f"<U{ERROR_WIDTH}"))
    variables["done"] = (dims, da.zeros(shape, chunks=ones, dtype=bool))
    if samples:
        for name, width in (("trajectory_position", 3), ("trajectory_quaternion", 4)):
            variables[name] = (
                dims + ("sample", "xyz" if width == 3 else "wxyz"),
                da.full(shape + (samples, width), np.nan, chunks=ones + (samples, width)),
            )
    coords = {}
    for axis in sweep.axes:
        for key, values in axis.coords().items():
            coords[key] = (axis.name, np.asarray(values))
    coords["xyz"] = ["x", "y", "z"]
    coords["wxyz"] = ["w", "x", "y", "z"]
    ds = xr.Dataset(variables, coords=coords)
    ds.attrs.update(
        {
            "sweep": sweep.text or json.dumps(_describe(sweep)),
            "base_scenario": scenario.load(sweep.base, sweep.overrides).to_yaml(),
            "backend": sweep.backend or runner.default_backend(sweep.scenario(0)),
            "axes": json.dumps([{"name": a.name, "keys": list(a.keys)} for a in sweep.axes]),
            "provenance": json.dumps(provenance.record()),
            "quantities": json.dumps(QUANTITIES),
        }
    )
    return ds


def _describe(sweep: Sweep) -> dict:
    """A sweep given from Python, as data (its derived keys by name only)."""
    return {
        "base": sweep.base,
        "backend": sweep.backend,
        "set": scenario.plain(dict(sweep.overrides)),
        "axes": {
            a.name: {"keys": list(a.keys), "values": scenario.plain([list(v) for v in a.values])} for a in sweep.axes
        },
        "derived": sorted(sweep.derived),
        "record": {"trajectories": sweep.trajectories},
    }


def _open(sweep: Sweep, store: Path, resume: bool, workers: int = 1) -> tuple[np.ndarray, tuple[int, ...]]:
    """Create the store (or, resuming, check that it holds this sweep); returns its done flags and its
    chunk (the tasks' blocks)."""
    import xarray as xr
    import zarr

    chunk = sweep.chunk(workers)
    template = _template(sweep, _samples(sweep) if sweep.trajectories else None, chunk)
    if resume and store.exists():
        existing = xr.open_zarr(store, consolidated=None)
        if existing.attrs.get("sweep") != template.attrs["sweep"] or tuple(existing["done"].shape) != sweep.shape:
            raise SweepError("", f"{store} holds another sweep: resume it with its own file, or choose a new -o")
        return existing["done"].values, tuple(zarr.open_group(str(store), mode="r")["done"].chunks)
    if store.exists() and any(store.iterdir()):
        raise SweepError("", f"{store} exists: remove it, choose a new -o, or --resume it")
    # chunks of a few points: compressing them costs more time than it saves room
    encoding = {name: {"compressors": None} for name in template.data_vars}
    template.to_zarr(store, mode="w", compute=False, zarr_format=2, encoding=encoding)
    return np.zeros(sweep.shape, dtype=bool), chunk


def _samples(sweep: Sweep) -> int:
    """The most samples a point's trajectory has (shorter ones are padded with NaN)."""
    return max(sweep.scenario(i).sample_times().size for i in range(sweep.size))


# ---------------------------------------------------------------------------------------------------
# running


@dataclasses.dataclass
class Report:
    """What a sweep did: points in all, run now, skipped (resumed), failed; the wall time."""

    points: int
    ran: int
    skipped: int
    failed: int
    seconds: float
    store: Path


def tasks(sweep: Sweep, flags: np.ndarray | None = None, chunk: tuple[int, ...] | None = None, workers: int = 1):
    """The blocks that still have points to run (all of them without flags)."""
    blocks = sweep.blocks(chunk or sweep.chunk(workers))
    return blocks if flags is None else [b for b in blocks if not flags[b].all()]


def run(
    sweep: Sweep,
    store: str | os.PathLike,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    client=None,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> Report:
    """Run every point not yet done and write the store; returns a Report. workers: local worker
    processes (default: the machine's cores); scheduler: the address of an existing Dask scheduler;
    client: an existing dask.distributed Client (either replaces the local cluster). progress(done,
    total) in points, after every task."""
    store = Path(store)
    start = time.perf_counter()
    with _client(workers, scheduler, client) as dask_client:
        flags, chunk = _open(sweep, store, resume, max(1, len(dask_client.scheduler_info()["workers"])))
        todo = tasks(sweep, flags, chunk)
        count = int(sum((~flags[b]).sum() for b in todo))
        failed = _submit(dask_client, sweep, todo, count, store, progress) if todo else 0
    return Report(sweep.size, count, sweep.size - count, failed, time.perf_counter() - start, store)


def _submit(client, sweep, blocks, count, store, progress) -> int:
    from dask.distributed import as_completed

    plan = client.scatter(sweep, broadcast=True)  # once per worker, not once per task
    futures = [client.submit(_task, plan, block, str(store), pure=False, retries=2) for block in blocks]
    done, failed = 0, 0
    try:
        for future in as_completed(futures):
            results = future.result()
            done += len(results)
            failed += sum(1 for _, error in results if error)
            if progress is not None:
                progress(done, count)
    except BaseException:
        client.cancel(futures)
        raise
    return failed


class _client:
    """A context manager for the Dask client: the given one, one connected to a scheduler's address, or
    a local cluster of worker processes (one thread each), closed at the end."""

    def __init__(self, workers, scheduler, client):
        self.workers, self.scheduler, self.client = workers, scheduler, client
        self.owned = []

    def __enter__(self):
        if self.client is not None:
            return self.client
        import logging

        from dask.distributed import Client, LocalCluster

        logging.getLogger("distributed").setLevel(logging.ERROR)
        if self.scheduler:
            client = Client(self.scheduler)
            self.owned = [client]
            return client
        import dask

        # Dask's nanny sets glibc's MALLOC_TRIM_THRESHOLD_ to 64 KiB in its workers (for its memory
        # reports); the solvers' many short-lived arrays then cost 20 % more time (measured: 8.4 against
        # 7.0 ms for an analytic point of 100 periods). The workers of our own cluster keep a large one.
        with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": WORKER_TRIM_THRESHOLD}):
            cluster = LocalCluster(
                n_workers=self.workers or os.cpu_count() or 1,
                threads_per_worker=1,
                processes=True,
                dashboard_address=":0",  # a free port: two sweeps on one machine do not collide
                silence_logs=logging.ERROR,
            )
        client = Client(cluster)
        self.owned = [client, cluster]
        return client

    def __exit__(self, *exc):
        for thing in self.owned:
            thing.close()
        return False


def estimate(sweep: Sweep, workers: int | None = None, samples: int = 2) -> tuple[float, float]:
    """(seconds per point, estimated seconds for the sweep on ``workers`` processes) from running the
    first points here, after one untimed run that compiles the kernels."""
    workers = workers or os.cpu_count() or 1
    run_point(sweep, 0)  # compiles
    picks = sorted({0, sweep.size // 2, sweep.size - 1})[:samples]
    start = time.perf_counter()
    for index in picks:
        run_point(sweep, index)
    per_point = (time.perf_counter() - start) / len(picks)
    return per_point, per_point * sweep.size / min(workers, sweep.size)


def gallery() -> tuple[str, ...]:
    """The names of the gallery's sweep files (scenarios/sweeps/*.yaml)."""
    from .paths import SCENARIOS

    return tuple(sorted(p.stem for p in (SCENARIOS / "sweeps").glob("*.yaml")))


def resolve(path_or_name: str | os.PathLike) -> Path:
    """A sweep file: the path, or the gallery's sweep of that name."""
    from .paths import SCENARIOS

    path = Path(path_or_name)
    if path.is_file() or path.suffix.lower() in (".yaml", ".yml") or len(path.parts) > 1:
        return path
    candidate = SCENARIOS / "sweeps" / f"{path}.yaml"
    if candidate.is_file():
        return candidate
    raise SweepError(
        "", f"no sweep file or gallery sweep of that name; the gallery has: {', '.join(gallery())}", str(path)
    )


def sweep(
    spec,
    out: str | os.PathLike,
    *,
    axes: Mapping[str, Any] | None = None,
    overrides: Mapping[str, Any] | None = None,
    backend: str | None = None,
    derived: Mapping[str, Callable[[dict], Any]] | None = None,
    trajectories: bool = False,
    workers: int | None = None,
    scheduler: str | None = None,
    client=None,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
):
    """Run a sweep and return its Dataset (qm.sweep). spec: a sweep file or a gallery sweep's
    name; or, with axes, the base scenario (a gallery name or a path) of a sweep given here: axes (key ->
    values, {linspace: ...}, {zip: ...}, {random: ...}, as in a file; numpy arrays welcome), overrides
    (the file's set), derived (key -> function of the point's axis values, e.g. program.nu from a free
    axis eps)."""
    if axes is None:
        if overrides or derived or backend:
            raise ValueError("overrides, derived and backend go with axes; a sweep file has its own")
        plan = load(resolve(spec))
    else:
        data = {"base": str(spec), "axes": scenario.plain(dict(axes)), "record": {"trajectories": trajectories}}
        if overrides:
            data["set"] = scenario.plain(dict(overrides))
        if backend:
            data["backend"] = backend
        plan = from_dict(data, derived=derived)
    run(plan, out, workers=workers, scheduler=scheduler, client=client, resume=resume, progress=progress)
    return open_dataset(out)


def open_dataset(store: str | os.PathLike):
    """The sweep's results as an xarray Dataset (lazy: dask arrays over the store)."""
    import xarray as xr

    return xr.open_zarr(store, consolidated=None)
