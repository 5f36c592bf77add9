"""Passive tracers in the flow the swimmer drives, and what they measure: how far the fluid is carried
(the drift) and how well it is mixed.

A tracer moves with the fluid, dx/dt = u(x, t), u the flow of the swimmer at its pose and shape state at
time t (flowfield.py). The swimmer's pose comes from the analytic solver at every stage time, so the
swimmer's own motion is in the flow. The integrator is the classical fourth-order Runge-Kutta method on
steps of at most period / steps_per_period between the program's breakpoints (where a pulsed program's
rates jump), so that it keeps its order: the error falls like h^4 (tests/test_flow.py measures it).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from . import analytic, flowfield, runner
from .scenario import Scenario

#: Runge-Kutta steps per period unless told: tracers 2 a from a disk move by ~1e-6 a from the converged
#: path over a period of fig4_k2 (tests/test_flow.py).
STEPS_PER_PERIOD = 32


def _grid(scn: Scenario, times: np.ndarray, steps_per_period: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(step starts, step lengths, record row of each step or -1): uniform steps inside the intervals
    between the output times and the program's breakpoints."""
    knots = np.union1d(times, scn.program.breakpoints(times[0], times[-1]))
    knots = knots[(knots >= times[0]) & (knots <= times[-1])]
    starts, h, record = analytic.step_grid(knots, scn.program.period / steps_per_period)
    is_time = np.isin(knots, times)
    row = np.cumsum(is_time) - 1  # the output row of each knot
    out = np.where(record >= 0, np.where(is_time[np.maximum(record, 0)], row[np.maximum(record, 0)], -1), -1)
    return starts, h, out


def advect(
    scn: Scenario,
    points,
    times,
    *,
    steps_per_period: int = STEPS_PER_PERIOD,
    progress: Callable[[float], None] | None = None,
) -> np.ndarray:
    """Tracer positions (len(times), P, 3) at the times (increasing, from 0 or later) of tracers at points
    (P, 3) at times[0]; NaN for a tracer that leaves the fluid (behind a wall)."""
    times = np.asarray(times, dtype=float)
    points = np.array(points, dtype=float).reshape(-1, 3)
    if times.ndim != 1 or times.size < 1 or np.any(np.diff(times) <= 0) or not times[0] >= 0:
        raise ValueError("times: expected an increasing array of times from 0 on")
    if isinstance(steps_per_period, bool) or not isinstance(steps_per_period, int) or steps_per_period < 1:
        raise ValueError(f"steps_per_period: expected a positive integer, got {steps_per_period!r}")
    out = np.empty((times.size, *points.shape))
    out[0] = points
    if times.size == 1:
        return out
    starts, h, record = _grid(scn, times, steps_per_period)
    stage_times = np.union1d(np.concatenate([[0.0], starts, starts + 0.5 * h, starts + h]), [])
    swimmer = _Swimmer(scn, stage_times)
    x = points
    for k in range(h.size):
        t, dt = starts[k], h[k]
        k1 = swimmer.velocity(t, x)
        k2 = swimmer.velocity(t + 0.5 * dt, x + 0.5 * dt * k1)
        k3 = swimmer.velocity(t + 0.5 * dt, x + 0.5 * dt * k2)
        k4 = swimmer.velocity(t + dt, x + dt * k3)
        x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if record[k] >= 0:
            out[record[k]] = x
        if progress is not None:
            progress((k + 1) / h.size)
    return out


class _Swimmer:
    """The swimmer's flow at the stage times: its poses from one analytic run, one snapshot a time."""

    def __init__(self, scn: Scenario, times: np.ndarray):
        self.scn = dataclasses.replace(scn, thermal=None)
        times = times[np.concatenate([[True], np.diff(times) > 1e-12 * scn.program.period])]
        traj = runner.run(self.scn, "analytic", t=times, with_metadata=False)
        if traj.t.size < times.size:
            raise ValueError(f"the swimmer reached a wall at t = {traj.t[-1]:g}: the tracers stop with it")
        self.times, self.traj = traj.t, traj
        self.shape, self.rates = scn.program.shape(traj.t)
        self.fluid = self.scn.fluid()  # one model for every instant
        self._last: tuple[int, flowfield.Snapshot] | None = None

    def velocity(self, t: float, x: np.ndarray) -> np.ndarray:
        k = int(np.argmin(np.abs(self.times - t)))
        if self._last is None or self._last[0] != k:
            snap = flowfield.at_state(
                self.scn,
                self.traj.position[k],
                self.traj.quaternion[k],
                self.shape[k],
                self.rates[k],
                self.times[k],
                fluid=self.fluid,
            )
            self._last = (k, snap)
        return self._last[1].velocity(x)


#: The most tracers a video draws (each is a geom of the scene).
MAX_TRACERS = 5000


def paths(scn: Scenario, t: np.ndarray, count: int, progress: Callable[[float], None] | None = None) -> np.ndarray:
    """(len(t), count, 3): `count` tracers seeded about the swimmer (cloud) advected to the times t (a video's
    frames)."""
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= MAX_TRACERS:
        raise ValueError(f"tracers: expected an integer from 1 to {MAX_TRACERS}, got {count!r}")
    return advect(scn, cloud(scn, count), t, progress=progress)


def cloud(scn: Scenario, count: int, *, half_width: float | None = None, seed: int = 0) -> np.ndarray:
    """`count` tracer points uniform in a cube about the swimmer's initial reference point (half-width
    default 2 (l + a)), none within a radius of a disk at t = 0 nor behind a wall."""
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ValueError(f"tracers: expected a positive integer count, got {count!r}")
    sw = scn.swimmer
    half = 2.0 * (sw.l + sw.a) if half_width is None else float(half_width)
    snap = flowfield.snapshot(scn, 0.0)
    rng = np.random.default_rng(seed)
    keep = []
    while sum(len(k) for k in keep) < count:
        P = scn.position + rng.uniform(-half, half, (2 * count, 3))
        near = np.min([flowfield.disk_distance(P, d.centre, d.axes[:, 2], d.radius)[0] for d in snap.disks], axis=0)
        ok = near > sw.a
        if snap.walls is not None:  # unit normals (Snapshot)
            ok &= (P @ snap.walls[:, :3].T - snap.walls[:, 3] > sw.a).all(axis=1)
        keep.append(P[ok])
    return np.concatenate(keep)[:count]


def scalar_variance(points: np.ndarray, values: np.ndarray, cell: float, origin=(0.0, 0.0, 0.0)) -> float:
    """The variance of a passive scalar coarse-grained on cubic cells of side `cell`: each tracer carries
    its value; the variance over tracers of their cell's mean. It starts at the initial pattern's and falls
    towards 0 as the flow mixes tracers of different values into the same cells (the standard mixing
    measure of a coarse-grained scalar, e.g. Thiffeault 2012)."""
    ok = np.isfinite(points).all(axis=1)
    cells = np.floor((points[ok] - np.asarray(origin)) / cell).astype(np.int64)
    _, index = np.unique(cells, axis=0, return_inverse=True)
    index = index.reshape(-1)
    sums = np.bincount(index, weights=values[ok])
    counts = np.bincount(index)
    means = (sums / counts)[index]
    return float(np.mean((means - values[ok].mean()) ** 2))


def drift(start: np.ndarray, end: np.ndarray, volume: float) -> tuple[np.ndarray, np.ndarray]:
    """(the fluid's mean net displacement (3,), the drift volume (3,): that mean times the volume the
    tracers fill) between two positions of the same tracers; those that left the fluid are left out."""
    ok = np.isfinite(end).all(axis=1)
    if not ok.any():
        raise ValueError("every tracer left the fluid")
    mean = (end[ok] - start[ok]).mean(axis=0)
    return mean, mean * float(volume)
