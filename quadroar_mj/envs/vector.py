"""A batched vector environment: PointToPoint on the analytic backend, every copy stepped at once.

``gymnasium.make_vec("Quadroar/PointToPoint-v0", num_envs=N, vectorization_mode="vector_entry_point")``.
The paper's free-space model and continuous actions (the sample counts that learning needs): every copy
is stepped by one call of the analytic solver's batched step (analytic.advance_pieces: the twists at all
the copies' Magnus nodes from one call of the compiled kernel, the poses composed in one compiled loop),
and the rewards and observations are computed on arrays. Copy i seeded with seed + i gives the same
transitions as a single PointToPoint environment seeded so, to the last bit (the same node times, the
same kernel, the same composition, the same arithmetic); autoreset as Gymnasium's default (the step after
an episode's end resets that copy and returns its first observation, reward 0).
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .. import analytic
from ..swimmer import Swimmer
from . import core, task

#: The analytic solver's steps per period (analytic.Settings' default): an env step is two Magnus steps.
STEPS_PER_PERIOD = 16


class BatchedPointToPoint(VectorEnv):
    """num_envs PointToPoint environments (analytic, free space, continuous actions) in arrays."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int,
        *,
        goal_distance=(5.0, 15.0),
        tolerance: float = 1.0,
        max_episode_steps: int | None = core.MAX_EPISODE_STEPS,
        geometry: dict | None = None,
        backend: str = "analytic",
        fluid: str = "free_space",
        action: str = "continuous",
        render_mode: str | None = None,
    ):
        if (backend, fluid, action) != ("analytic", "free_space", "continuous") or render_mode is not None:
            raise ValueError(
                "the batched environment is the analytic backend in free space with continuous actions and "
                "no rendering; for the others use vectorization_mode='sync' or 'async'"
            )
        self.num_envs = int(num_envs)
        self.swimmer = Swimmer(**(geometry or {}))
        self.length = max(self.swimmer.l, self.swimmer.b)
        # gymnasium.make_vec passes the registered max_episode_steps; None or -1: no limit (as TimeLimit's)
        limit = max_episode_steps if max_episode_steps is not None and max_episode_steps > 0 else math.inf
        self.goal_distance, self.tolerance, self.max_episode_steps = goal_distance, tolerance, limit
        single = core.PointToPointEnv(goal_distance=goal_distance, tolerance=tolerance, geometry=geometry)
        self.single_observation_space = single.observation_space
        self.single_action_space = single.action_space
        single.close()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.max_step = 2 * math.pi / STEPS_PER_PERIOD
        n = self.num_envs
        self.position, self.quaternion = np.zeros((n, 3)), np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
        self.shape, self.goal = np.zeros((n, 5)), np.zeros((n, 3))
        self.time, self.steps = np.zeros(n), np.zeros(n, dtype=np.int64)
        self.rngs = [seeding.np_random(None)[0] for _ in range(n)]
        self._done = np.zeros(n, dtype=bool)

    def _reset_one(self, i: int) -> None:
        self.position[i], self.quaternion[i] = 0.0, (1.0, 0.0, 0.0, 0.0)
        self.shape[i], self.time[i], self.steps[i] = 0.0, 0.0, 0
        self.goal[i] = task.draw_goal(self.rngs[i], self.position[i], self.goal_distance)

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            seeds = [seed + i for i in range(self.num_envs)] if isinstance(seed, int) else list(seed)
            self.rngs = [seeding.np_random(s)[0] for s in seeds]
        for i in range(self.num_envs):
            self._reset_one(i)
        self._done[:] = False
        return self._observations(), {"distance": task.norm(self.goal - self.position)}

    def _observations(self) -> np.ndarray:
        return task.observation(self.goal, self.position, self.quaternion, self.shape)

    def step(self, actions):
        actions = np.asarray(actions, dtype=float).reshape(self.num_envs, 5)
        restart = self._done.copy()
        end = task.end_shape(self.shape, actions, self.swimmer, core.RATE_S, core.RATE_DISK, core.STEP)
        before = self.position.copy()
        moving = ~restart
        t1 = self.time + core.STEP
        x, q, shape = analytic.advance_pieces(
            self.swimmer,
            self.position[moving],
            self.quaternion[moving],
            self.shape[moving],
            end[moving],
            self.time[moving],
            t1[moving],
            self.max_step,
        )
        self.position[moving], self.quaternion[moving], self.shape[moving] = x, q, shape
        self.time[moving] = t1[moving]
        self.steps[moving] += 1
        reached = task.norm(self.goal - self.position) <= self.tolerance
        rewards = task.goal_reward(self.goal, before, self.position, self.length, reached)
        terminated = reached & moving
        truncated = ~terminated & (self.steps >= self.max_episode_steps) & moving
        for i in np.flatnonzero(restart):
            self._reset_one(i)
        rewards[restart] = 0.0
        self._done = terminated | truncated
        info = {"distance": task.norm(self.goal - self.position)}
        return self._observations(), rewards, terminated, truncated, info

    def close_extras(self, **kwargs):
        pass
