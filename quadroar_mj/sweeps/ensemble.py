"""Ensembles of a thermal scenario: N replicas (seeds) on the sweep engine into one labelled dataset with a
replica dimension (``thermal.seed``), and their statistics written beside them.

The statistics over the replicas, at each sample time t (from the scenario's own sample times):

- ``msd`` (and ``msd_se``, its standard error): the mean-square displacement of the reference point,
  mean |X(t) - X(0)|^2;
- ``orientation_correlation`` (``_se``), per body axis (x1, x2, x3): mean u(t) . u(0);
- ``ensemble_velocity`` (``_se``): the replicas' mean velocity (X(T) - X(0)) / T, averaged, with its
  standard error, in world components.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from .. import lie, runner, scenario
from ..scenario import ScenarioError
from .execute import sweep
from .store import open_dataset

#: The dimension of the replicas.
REPLICA = "thermal.seed"
#: The most replicas an ensemble runs.
MAX_REPLICAS = 100_000


def statistics(t: np.ndarray, position: np.ndarray, quaternion: np.ndarray) -> dict[str, np.ndarray]:
    """The ensemble's statistics (module docstring) from its replicas' samples: t (T,), position (N, T, 3),
    quaternion (N, T, 4); standard errors over the N replicas (at least two)."""
    n = position.shape[0]
    if n < 2:
        raise ValueError("an ensemble's statistics need at least two replicas")
    root = math.sqrt(n)
    square = ((position - position[:, :1]) ** 2).sum(axis=-1)  # (N, T)
    Q = lie.quat_to_matrix(quaternion)  # (N, T, 3, 3): columns are the body axes in the world
    seen = np.einsum("ntia,nia->nta", Q, Q[:, 0])  # u_a(t) . u_a(0), per axis a
    duration = t[-1] - t[0]
    velocity = (position[:, -1] - position[:, 0]) / duration if duration > 0 else np.zeros((n, 3))
    return {
        "msd": square.mean(axis=0),
        "msd_se": square.std(axis=0, ddof=1) / root,
        "orientation_correlation": seen.mean(axis=0),
        "orientation_correlation_se": seen.std(axis=0, ddof=1) / root,
        "ensemble_velocity": velocity.mean(axis=0),
        "ensemble_velocity_se": velocity.std(axis=0, ddof=1) / root,
    }


def check(scn: scenario.Scenario, replicas, backend: str | None = None) -> None:
    """Whether an ensemble of the scenario can run: thermal noise, a count of replicas from 2 to
    MAX_REPLICAS, at most scenario.MAX_SAMPLES samples in all (unless output.allow_large), and one replica
    within the backend's guards (runner.check_size); ScenarioError naming the key otherwise."""
    if scn.thermal is None:
        raise ScenarioError("thermal", "an ensemble needs thermal noise: set thermal.kT", scn.source)
    if isinstance(replicas, bool) or not isinstance(replicas, int) or not 2 <= replicas <= MAX_REPLICAS:
        raise ScenarioError("replicas", f"expected an integer from 2 to {MAX_REPLICAS}, got {replicas!r}")
    samples = replicas * scn.sample_times().size  # the trajectories the store keeps: the run's guard, in all
    if samples > scenario.MAX_SAMPLES and not scn.allow_large:
        raise ScenarioError(
            "replicas",
            f"{replicas} replicas of {samples // replicas} samples are {samples:.3g} samples in all; at most "
            f"{scenario.MAX_SAMPLES:.0e}: fewer replicas or samples{scenario.ALLOW}",
            scn.source,
        )
    runner.check_size(scn, backend or runner.default_backend(scn))


def run(
    base: str | os.PathLike,
    replicas: int,
    out: str | os.PathLike,
    *,
    overrides: Mapping[str, Any] | None = None,
    backend: str | None = None,
    first_seed: int = 0,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
):
    """Run `replicas` replicas of a thermal scenario (seeds first_seed, first_seed + 1, ...) on the sweep
    engine into the Zarr store `out`, add their statistics, and return the Dataset. ScenarioError naming
    the key for a scenario without thermal noise or a bad count."""
    scn = scenario.load(str(base), dict(overrides or {}))
    check(scn, replicas, backend)
    seeds = list(range(first_seed, first_seed + replicas))
    sweep(
        str(base),
        out,
        axes={REPLICA: seeds},
        overrides=overrides,
        backend=backend,
        trajectories=True,
        workers=workers,
        progress=progress,
    )
    ds = open_dataset(out)
    t = scn.sample_times()
    position = np.asarray(ds["trajectory_position"].values)[:, : t.size]
    quaternion = np.asarray(ds["trajectory_quaternion"].values)[:, : t.size]
    kept = np.isfinite(position).all(axis=(1, 2)) & np.isfinite(quaternion).all(axis=(1, 2))
    if kept.sum() < 2:
        raise ScenarioError("thermal", "fewer than two replicas finished: see the store's error variable")
    stats = statistics(t, position[kept], quaternion[kept])
    import xarray as xr

    dims = {"msd": ("sample",), "orientation_correlation": ("sample", "axis"), "ensemble_velocity": ("xyz",)}
    variables = {}
    for name, value in stats.items():
        variables[name] = (dims[name.removesuffix("_se")], value)
    variables["t"] = (("sample",), t)
    extra = xr.Dataset(variables, coords={"axis": ["x1", "x2", "x3"]})
    extra.attrs["replicas_used"] = int(kept.sum())
    extra.to_zarr(out, mode="a")
    return open_dataset(out)
