"""Accuracy by step halving: Romberg extrapolation of runs of a first-order method at steps h, h/2,
h/4, ..., and the error estimate that says when to stop halving.

The MuJoCo backend's quasi-static step is first order in h, but over a long run its error has two parts
of different orders (measured on the paper's Fig. 5(a), 2010 periods): an oscillating part, first order,
and the secular drift that builds up the orbit's error, which a period's averaging makes second order
already. Plain Richardson extrapolation (2 X_h/2 - X_h) assumes one first-order term and doubles the
drift: 32 and 64 steps a period extrapolated are 18 % off the analytic orbit, worse than 64 steps alone.
The Romberg table removes both terms:

    T[k][0] = the run at h / 2^k,   T[k][j] = T[k][j-1] + (T[k][j-1] - T[k-1][j-1]) / (2^j - 1),

and column 2 (three runs) is third order. Its error is estimated in two ways. From the three runs alone,
by the column below (the subdiagonal estimate of extrapolation codes, Deuflhard's),

    |T[2][2] - T[2][1]|              (column j: |T[k][j] - T[k][j-1]|, the error of the lower order),

which asymptotically bounds the third-order error from above by a factor that grows as h shrinks; from a
fourth run on, by the same column one row up, sharper,

    |T[k][2] - T[k-1][2]| / 7        (column j: / (2^(j+1) - 1), since T[k-1][j] is 2^(j+1) times off).

The first lets a run that meets its tolerance stop after the three runs its result needs; a fourth run is
made only when the first estimate says the tolerance is not met. Measured against the analytic solver (the
position error over the path's size, nine programs from 20 to 15000 periods): the three-run estimate is
1.14-3.3 times the error of T[2][2] (never below it); the row estimate 0.28-2.3 times that of T[3][2]
(below it on a yaw turn in place, where an error floor of the attitude, not the step, dominates). Fig. 8
(15000 periods, runs at 16 to 128 steps a period): T[3][2] is 2.2e-3 of the orbit's size off the analytic
solver, and the estimate says 3.4e-3; one more run, at 256, gives 1.5e-4 (estimate 2.9e-4).

What is extrapolated matters as much. A long orbit's position is a fast-turning function of the step
(its lobes' phase drifts with the rotation error), so the positions of runs at different steps are far
from the asymptotic regime long before each step is. In free space, though, the swimmer's move between
two samples (body-frame translation and rotation, ``lie.increments``) depends on its shape history only:
those moves are extrapolated, then composed into the path. Fig. 5(a): T[3][2] of the moves is 3.0e-4 off,
of the positions 2.0e-3. Where the fluid depends on the pose (walls, a stratified fluid), the moves
depend on where the swimmer is and the poses themselves are extrapolated.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from . import lie
from .trajectory import Trajectory


@dataclasses.dataclass(frozen=True)
class Estimate:
    """The estimated error of an extrapolated path: per sample, in position (length) and attitude (rad);
    ``relative``: the largest of position / scale and attitude (the number a tolerance is compared to)."""

    position: np.ndarray
    attitude: np.ndarray
    scale: float

    @property
    def relative(self) -> float:
        return float(max(self.position.max() / self.scale, self.attitude.max()))


class Romberg:
    """The Romberg table of runs at halved steps (``add`` them coarsest first, the same sample times).

    column: the table's column the result is taken from (2: third order, three runs; 0: the finest run
    alone, for non-smooth motion such as contact); moves: extrapolate the body-frame moves between samples
    (free space) rather than the poses; floor: the smallest length scale of the relative error (the
    path's extent, or this if larger: a swimmer turning in place has a path of size zero).
    """

    def __init__(self, *, column: int, moves: bool, floor: float):
        if column < 0:
            raise ValueError(f"column must be at least 0, got {column!r}")
        self.column, self.moves, self.floor = column, moves, floor
        self.row: list[np.ndarray] = []  # the last row of the table, columns 0..min(k, column)
        self.previous: np.ndarray | None = None  # T[k-1][column], for the estimate
        self.levels = 0
        self.finest: Trajectory | None = None
        self._composed: tuple[np.ndarray, np.ndarray] | None = None  # the result's path, once per run added

    def add(self, traj: Trajectory) -> None:
        """Add the run at half the step of the last one."""
        coords = self._coordinates(traj)
        if self.levels and coords.shape != self.row[0].shape:
            raise ValueError("the runs of a Romberg table must have the same sample times")
        if len(self.row) > self.column:
            self.previous = self.row[self.column]
        row = [coords]
        for j in range(1, min(self.levels, self.column) + 1):
            row.append(row[j - 1] + (row[j - 1] - self.row[j - 1]) / (2**j - 1))
        self.row = row
        self.levels += 1
        self.finest = traj
        self._composed = None

    @property
    def ready(self) -> bool:
        """Whether the table has its result column (column + 1 runs)."""
        return self.levels > self.column

    @property
    def estimated(self) -> bool:
        """Whether the result has an error estimate: from the runs it needs (column >= 1, the column
        below), or from one run more (the row above)."""
        return self.levels > self.column + 1 or (self.ready and self.column >= 1)

    def result(self) -> Trajectory:
        """The extrapolated path (the finest run's shape and extra arrays)."""
        if not self.ready:
            raise ValueError(f"column {self.column} needs {self.column + 1} runs, the table has {self.levels}")
        x, q = self._result_path()
        return dataclasses.replace(self.finest, position=x, quaternion=q)

    def estimate(self) -> Estimate:
        """The result's estimated error along the path: |T[k][j] - T[k-1][j]| / (2^(j+1) - 1) once the
        table has a run more than the result needs, else (column j >= 1) |T[k][j] - T[k][j-1]|."""
        if not self.estimated:
            needs = self.column + 1 if self.column >= 1 else self.column + 2
            raise ValueError(f"an error estimate of column {self.column} needs {needs} runs")
        x, q = self._result_path()
        if self.levels > self.column + 1:
            xp, qp = self._path(self.previous)
            factor = 2 ** (self.column + 1) - 1
        else:
            xp, qp = self._path(self.row[self.column - 1])
            factor = 1
        scale = max(float(np.ptp(x, axis=0).max()), self.floor)
        return Estimate(
            position=np.linalg.norm(x - xp, axis=1) / factor,
            attitude=lie.rotation_angle(q, qp) / factor,
            scale=scale,
        )

    def _result_path(self) -> tuple[np.ndarray, np.ndarray]:
        if self._composed is None:
            self._composed = self._path(self.row[self.column])
        return self._composed

    def _coordinates(self, traj: Trajectory) -> np.ndarray:
        if self.moves:
            return lie.increments(traj.position, traj.quaternion)
        q = traj.quaternion
        if self.levels:  # the same hemisphere as the first run's, sample by sample
            q = q * np.sign(np.sum(q * self.row[0][:, 3:], axis=1))[:, None]
        return np.concatenate([traj.position, q], axis=1)

    def _path(self, coords: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self.moves:
            return lie.compose_increments(self.finest.position[0], self.finest.quaternion[0], coords)
        q = coords[:, 3:]
        return coords[:, :3].copy(), q / np.linalg.norm(q, axis=1, keepdims=True)
