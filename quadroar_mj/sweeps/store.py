"""The sweep's store: the Zarr layout its tasks write into (one chunk a task), made or checked before
they run, and read back as an xarray Dataset."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from .. import provenance, runner, scenario
from .spec import ERROR_WIDTH, ORBIT_WIDTH, QUANTITIES, Sweep, SweepError


def fresh(array, block: tuple[slice, ...]) -> np.ndarray:
    """A block of an array as the store's fill value makes it (NaN, or an empty string)."""
    shape = tuple(s.stop - s.start for s in block) + tuple(array.shape[len(block) :])
    fill = array.fill_value
    if fill is None:  # Zarr v2 strings and flags have none: empty, false
        fill = "" if array.dtype.kind == "U" else 0
    return np.full(shape, fill, dtype=array.dtype)


def template(sweep: Sweep, samples: int | None, chunk: tuple[int, ...]):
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
    if sweep.orbit:
        variables["lyapunov"] = (dims, da.full(shape, np.nan, chunks=ones))
        variables["orbit"] = (dims, da.full(shape, "", chunks=ones, dtype=f"<U{ORBIT_WIDTH}"))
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
            "sweep": sweep.text or json.dumps(describe(sweep)),
            "base_scenario": scenario.load(sweep.base, sweep.overrides).to_yaml(),
            "backend": sweep.backend or runner.default_backend(sweep.scenario(0)),
            "axes": json.dumps([{"name": a.name, "keys": list(a.keys)} for a in sweep.axes]),
            "provenance": json.dumps(provenance.record()),
            "quantities": json.dumps(QUANTITIES),
        }
    )
    return ds


def describe(sweep: Sweep) -> dict:
    """A sweep given from Python, as data (its derived keys by name only)."""
    return {
        "base": sweep.base,
        "backend": sweep.backend,
        "set": scenario.plain(dict(sweep.overrides)),
        "axes": {
            a.name: {"keys": list(a.keys), "values": scenario.plain([list(v) for v in a.values])} for a in sweep.axes
        },
        "derived": sorted(sweep.derived),
        "record": {"trajectories": sweep.trajectories, "orbit": sweep.orbit},
    }


def open_store(sweep: Sweep, store: Path, resume: bool, workers: int = 1) -> tuple[np.ndarray, tuple[int, ...]]:
    """Create the store (or, resuming, check that it holds this sweep); returns its done flags and its
    chunk (the tasks' blocks)."""
    import xarray as xr
    import zarr

    chunk = sweep.chunk(workers)
    dataset = template(sweep, samples(sweep) if sweep.trajectories else None, chunk)
    if resume and store.exists():
        existing = xr.open_zarr(store, consolidated=None)
        if existing.attrs.get("sweep") != dataset.attrs["sweep"] or tuple(existing["done"].shape) != sweep.shape:
            raise SweepError("", f"{store} holds another sweep: resume it with its own file, or choose a new -o")
        return existing["done"].values, tuple(zarr.open_group(str(store), mode="r")["done"].chunks)
    if store.exists() and any(store.iterdir()):
        raise SweepError("", f"{store} exists: remove it, choose a new -o, or --resume it")
    # chunks of a few points: compressing them costs more time than it saves room
    encoding = {name: {"compressors": None} for name in dataset.data_vars}
    dataset.to_zarr(store, mode="w", compute=False, zarr_format=2, encoding=encoding)
    return np.zeros(sweep.shape, dtype=bool), chunk


def samples(sweep: Sweep) -> int:
    """The most samples a point's trajectory has (shorter ones are padded with NaN)."""
    return max(sweep.scenario(i).sample_times().size for i in range(sweep.size))


def open_dataset(store: str | os.PathLike):
    """The sweep's results as an xarray Dataset (lazy: dask arrays over the store)."""
    import xarray as xr

    return xr.open_zarr(store, consolidated=None)
