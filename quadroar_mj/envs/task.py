"""The tasks' arithmetic on arrays, shared by the single environments and the batched one: what an
observation holds, how a goal is drawn, what a step earns. A batch of copies and one environment give the
same numbers to the last bit (the same operations, written out where numpy's reductions would differ)."""

from __future__ import annotations

import math

import numpy as np

from .. import lie

#: What a step costs, and what reaching the goal earns (PointToPoint, NearWall).
STEP_COST = 0.01
GOAL_BONUS = 10.0
#: How far body x1 may point from a goal's heading for the goal to count as reached.
HEADING_TOLERANCE = math.radians(30)
#: PathFollowing: the weight of the distance to the curve against the arc gained.
CURVE_WEIGHT = 0.1
OBS_SIZE = 19


def to_body(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """R^T v for rotation matrices (..., 3, 3) and vectors (..., 3), written out so that one environment
    and a batch of them give the same numbers to the last bit."""
    return v[..., 0, None] * R[..., 0, :] + v[..., 1, None] * R[..., 1, :] + v[..., 2, None] * R[..., 2, :]


def norm(v: np.ndarray) -> np.ndarray:
    """|v| over the last axis (3), written out for the same reason."""
    return np.sqrt(v[..., 0] * v[..., 0] + v[..., 1] * v[..., 1] + v[..., 2] * v[..., 2])


def observation(goal, position, quaternion, shape, heading=None) -> np.ndarray:
    """(..., OBS_SIZE), body frame: the goal relative to X_c (3), the attitude quaternion (4), s (1), sin and
    cos of the disk angles (8), the goal heading (3; zeros without one)."""
    R = lie.quat_to_matrix(quaternion)
    head = np.zeros(np.shape(position)) if heading is None else to_body(R, heading)
    angles = shape[..., 1:]
    return np.concatenate(
        [to_body(R, goal - position), quaternion, shape[..., :1], np.sin(angles), np.cos(angles), head], axis=-1
    )


def draw_goal(rng: np.random.Generator, position: np.ndarray, distance: tuple[float, float]) -> np.ndarray:
    """A goal at a uniform distance in `distance` from position, in a uniformly random direction."""
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    return position + rng.uniform(*distance) * direction


def goal_reward(goal, before, after, length: float, reached) -> np.ndarray:
    """PointToPoint's reward of a step from X_c before to after: the progress in units of the swimmer's
    length L, less STEP_COST, plus GOAL_BONUS where the goal is reached."""
    progress = (norm(goal - before) - norm(goal - after)) / length
    return progress - STEP_COST + np.where(reached, GOAL_BONUS, 0.0)


def end_shape(shape: np.ndarray, action: np.ndarray, swimmer, rate_s: float, rate_disk: float, step: float):
    """The shape a continuous action (..., 5) in [-1, 1] reaches over one step, the stroke kept within the
    swimmer's limits."""
    action = np.clip(action, -1.0, 1.0)
    rates = np.concatenate([rate_s * action[..., :1], rate_disk * action[..., 1:]], axis=-1)
    end = shape + step * rates
    end[..., 0] = np.clip(end[..., 0], swimmer.stroke_min, swimmer.stroke_max)
    return end
