"""The paper's resistive-model solver: body twist from the shape in bulk, pose composed on SE(3) afterwards.

The twist (V, W) depends on the shape and its rates only (resistance.py), never on the pose, so it is
evaluated for all integration nodes at once. The pose then follows from dg/dt = g xi(t) by a sixth-order
Magnus integrator on SE(3) (unit quaternion + position, never Euler angles), one exponential per step.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import math
import os
from collections.abc import Callable, Sequence

import numpy as np

from . import lie, resistance
from .programs import Program
from .swimmer import Swimmer
from .trajectory import Trajectory

#: Default steps per actuation period: 6e-8 relative position error on the paper's Fig. 8 orbit.
DEFAULT_STEPS_PER_PERIOD = 16
#: About this many steps are composed per chunk (node arrays of ~ 10 MB).
_CHUNK = 1 << 15


@dataclasses.dataclass(frozen=True)
class Settings:
    """Integrator settings: the step is at most period / steps_per_period and ends on every sample."""

    steps_per_period: int = DEFAULT_STEPS_PER_PERIOD

    def __post_init__(self):
        if not isinstance(self.steps_per_period, int) or self.steps_per_period < 1:
            raise ValueError(f"steps_per_period must be a positive integer, got {self.steps_per_period!r}")


def _step_grid(knots: np.ndarray, max_step: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Uniform steps inside each knot interval: (step starts, step lengths, record row per step)."""
    gaps = np.diff(knots)
    counts = np.maximum(1, np.ceil(gaps / max_step - 1e-9).astype(np.int64))
    h = np.repeat(gaps / counts, counts)
    first = np.repeat(knots[:-1], counts)
    within = np.arange(h.size) - np.repeat(np.cumsum(counts) - counts, counts)
    starts = first + within * h
    record = np.full(h.size, -1, dtype=np.int64)
    record[np.cumsum(counts) - 1] = np.arange(1, knots.size)
    return starts, h, record


def integrate(
    swimmer: Swimmer,
    program: Program,
    t: np.ndarray,
    *,
    position=(0.0, 0.0, 0.0),
    quaternion=(1.0, 0.0, 0.0, 0.0),
    settings: Settings = Settings(),
    progress: Callable[[float], None] | None = None,
) -> Trajectory:
    """Integrate the swimmer's pose over the sample times t (increasing, t[0] is the initial pose).

    position/quaternion: the pose at t[0] (world components; scalar-first unit quaternion, body to world).
    progress, if given, is called with the fraction done after each chunk.
    """
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 1 or np.any(np.diff(t) <= 0):
        raise ValueError("sample times must be a non-empty, strictly increasing 1-D array")
    q0 = np.asarray(quaternion, dtype=float)
    q0 = q0 / np.linalg.norm(q0)
    x0 = np.asarray(position, dtype=float).copy()
    breaks = program.breakpoints(t[0], t[-1])
    knots = np.union1d(t, breaks)
    is_sample = np.isin(knots, t)
    max_step = program.period / settings.steps_per_period

    pos_knots = np.empty((knots.size, 3))
    quat_knots = np.empty((knots.size, 4))
    pos_knots[0], quat_knots[0] = x0, q0
    nodes = lie.MAGNUS_NODES
    x, q = x0, q0
    # Chunks of knot intervals keep the step and node arrays small however long the run.
    steps_per_knot = math.ceil((knots[-1] - knots[0]) / max(1, knots.size - 1) / max_step)
    per_chunk = max(1, _CHUNK // max(1, steps_per_knot))
    for lo in range(0, knots.size - 1, per_chunk):
        hi = min(lo + per_chunk, knots.size - 1)
        starts, h, record = _step_grid(knots[lo : hi + 1], max_step)
        record[record >= 0] += lo
        tn = starts[:, None] + h[:, None] * nodes
        shape, rates = program.shape(tn)
        twists = resistance.body_twist(swimmer, shape, rates)
        x, q = lie.compose_magnus(x, q, h, twists, record, pos_knots, quat_knots)
        if progress is not None:
            progress(hi / (knots.size - 1))
    shape, _ = program.shape(t)
    return Trajectory(t=t, position=pos_knots[is_sample], quaternion=quat_knots[is_sample], shape=shape)


def integrate_batch(
    swimmer: Swimmer | Sequence[Swimmer],
    programs: Sequence[Program],
    t: np.ndarray,
    *,
    position=(0.0, 0.0, 0.0),
    quaternion=(1.0, 0.0, 0.0, 0.0),
    settings: Settings = Settings(),
    workers: int | None = None,
    progress: Callable[[int], None] | None = None,
) -> list[Trajectory]:
    """Integrate many parameter sets over the same sample times, in parallel threads.

    swimmer: one Swimmer for all programs, or one per program. The compiled kernels release the GIL,
    so `workers` threads (default: the machine's cores) run side by side. progress(n) is called with
    the number of finished runs.
    """
    swimmers = [swimmer] * len(programs) if isinstance(swimmer, Swimmer) else list(swimmer)
    if len(swimmers) != len(programs):
        raise ValueError(f"got {len(swimmers)} swimmers for {len(programs)} programs")
    workers = workers or os.cpu_count() or 1
    results: list[Trajectory | None] = [None] * len(programs)

    def run(i):
        return i, integrate(swimmers[i], programs[i], t, position=position, quaternion=quaternion, settings=settings)

    with concurrent.futures.ThreadPoolExecutor(max_workers=workers) as pool:
        for done, future in enumerate(
            concurrent.futures.as_completed([pool.submit(run, i) for i in range(len(programs))]), start=1
        ):
            i, traj = future.result()
            results[i] = traj
            if progress is not None:
                progress(done)
    return results


def sample_times(
    program: Program, *, periods: float | None = None, time: float | None = None, samples_per_period: int = 20
) -> np.ndarray:
    """Sample times from 0 over a duration given in body-link periods or in time units.

    A regular grid of samples_per_period per period, plus every breakpoint of the program (phase
    boundaries) and the end; of two points closer than 1e-9 of the grid step, the later is kept.
    """
    if (periods is None) == (time is None):
        raise ValueError("give exactly one of periods or time")
    duration = periods * program.period if periods is not None else time
    dt = program.period / samples_per_period
    n = int(math.floor(duration / dt + 1e-9))
    t = np.arange(n + 1) * dt
    extra = np.append(program.breakpoints(0.0, duration), duration)
    t = np.union1d(t, extra[extra <= duration])
    return t[np.concatenate([np.diff(t) > 1e-9 * dt, [True]])]  # of two close points, keep the later
