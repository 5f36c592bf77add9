"""Running a sweep: each point measured, the tasks (blocks of points) on a Dask cluster of worker
processes, each writing its own region of the store."""

from __future__ import annotations

import dataclasses
import math
import os
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .. import analytic, forces, lie, orbits, runner, scenario
from ..scenario import ScenarioError
from .spec import ERROR_WIDTH, ORBIT_QUANTITIES, QUANTITIES, Sweep, from_dict, load, resolve
from .store import fresh, open_dataset, open_store

#: glibc's heap trim threshold in the workers of the local cluster (bytes; Cluster).
WORKER_TRIM_THRESHOLD = 1 << 27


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
    energy = {}
    if "power" in traj.extra and traj.t.size > 1:
        energy = traj.metadata.get("energetics") or forces.energetics(
            scn.swimmer, scn.fluid(), traj, scn.program.period
        )
    for key in ("mean_power", "energy_per_period", "lighthill_efficiency"):
        out[key] = np.array(energy.get(key, math.nan))
    return out


def measure_orbit(scn: scenario.Scenario, traj, backend: str) -> dict[str, np.ndarray]:
    """ORBIT_QUANTITIES of one run: the largest Lyapunov exponent per period over the run's duration
    (orbits.lyapunov, in the sweep's backend) and the orbit's type from it and the run's return map."""
    T = scn.program.period
    exponent = orbits.lyapunov(scn, float(traj.t[-1] - traj.t[0]) / T, backend=backend)
    orbit = orbits.classify(scn, traj, exponent)
    return {"lyapunov": np.array(orbit.exponent), "orbit": np.array(orbit.kind)}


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
        values = measure(scn, traj, time.perf_counter() - start)
        if sweep.orbit:
            values.update(measure_orbit(scn, traj, sweep.backend or runner.default_backend(scn)))
        return values, traj, ""
    except (ScenarioError, runner.RunError, ArithmeticError, ValueError, np.linalg.LinAlgError) as err:
        return {}, None, " ".join(str(err).split())[:ERROR_WIDTH]


def task(sweep: Sweep, block: tuple[slice, ...], store: str) -> list[tuple[int, str]]:
    """Run the points of a block that are not done yet and write the block (one chunk of each array),
    its done flags last; returns (index, error) per point run."""
    import warnings

    import zarr

    group = zarr.open_group(store, mode="r+")
    names = [*QUANTITIES, "error"] + (["trajectory_position", "trajectory_quaternion"] if sweep.trajectories else [])
    names += list(ORBIT_QUANTITIES) if sweep.orbit else []
    handles = {name: group[name] for name in [*names, "done"]}  # each array's metadata read once
    done = handles["done"][block]
    if done.any():  # resuming: keep the block's finished points
        arrays = {name: handles[name][block] for name in names}
    else:
        arrays = {name: fresh(handles[name], block) for name in names}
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
    with Cluster(workers, scheduler, client) as dask_client:
        flags, chunk = open_store(sweep, store, resume, max(1, len(dask_client.scheduler_info()["workers"])))
        todo = tasks(sweep, flags, chunk)
        count = int(sum((~flags[b]).sum() for b in todo))
        failed = _submit(dask_client, sweep, todo, count, store, progress) if todo else 0
    return Report(sweep.size, count, sweep.size - count, failed, time.perf_counter() - start, store)


def _submit(client, sweep, blocks, count, store, progress) -> int:
    from dask.distributed import as_completed

    plan = client.scatter(sweep, broadcast=True)  # once per worker, not once per task
    futures = [client.submit(task, plan, block, str(store), pure=False, retries=2) for block in blocks]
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


class Cluster:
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


def sweep(
    spec,
    out: str | os.PathLike,
    *,
    axes: Mapping[str, Any] | None = None,
    overrides: Mapping[str, Any] | None = None,
    backend: str | None = None,
    derived: Mapping[str, Callable[[dict], Any]] | None = None,
    trajectories: bool = False,
    orbit: bool = False,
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
    axis eps); trajectories, orbit: the sweep file's record."""
    if axes is None:
        if overrides or derived or backend:
            raise ValueError("overrides, derived and backend go with axes; a sweep file has its own")
        plan = load(resolve(spec))
    else:
        record = {"trajectories": trajectories, "orbit": orbit}
        data = {"base": str(spec), "axes": scenario.plain(dict(axes)), "record": record}
        if overrides:
            data["set"] = scenario.plain(dict(overrides))
        if backend:
            data["backend"] = backend
        plan = from_dict(data, derived=derived)
    run(plan, out, workers=workers, scheduler=scheduler, client=client, resume=resume, progress=progress)
    return open_dataset(out)
