"""Gymnasium environments of the Quadroar (core.py has the tasks, actions, observations and rewards),
registered on import::

    import gymnasium as gym
    import quadroar_mj.envs  # noqa: F401 (registers the ids)

    env = gym.make("Quadroar/PointToPoint-v0", backend="analytic", action="discrete")

Ids: Quadroar/PointToPoint-v0, Quadroar/PathFollowing-v0, Quadroar/NearWall-v0. Keyword arguments:
backend ("analytic" or "mujoco"), fluid (any fluid.model; NearWall: one for walls), action ("continuous"
or "discrete"), render_mode ("rgb_array"), geometry ({a, b, l, ...}), and the task's own.
"""

from __future__ import annotations

try:
    import gymnasium as gym
except ImportError as err:  # pragma: no cover - the envs extra
    raise ImportError("the environments need Gymnasium: pip install 'quadroar-mj[envs]'") from err

from .core import MAX_EPISODE_STEPS, NearWallEnv, PathFollowingEnv, PointToPointEnv, QuadroarEnv  # noqa: F401

IDS = {
    "Quadroar/PointToPoint-v0": "quadroar_mj.envs.core:PointToPointEnv",
    "Quadroar/PathFollowing-v0": "quadroar_mj.envs.core:PathFollowingEnv",
    "Quadroar/NearWall-v0": "quadroar_mj.envs.core:NearWallEnv",
}

#: Batched vector environments (vectorization_mode="vector_entry_point"), by id.
VECTOR = {"Quadroar/PointToPoint-v0": "quadroar_mj.envs.vector:BatchedPointToPoint"}

for _id, _entry in IDS.items():
    if _id not in gym.registry:
        gym.register(
            id=_id, entry_point=_entry, vector_entry_point=VECTOR.get(_id), max_episode_steps=MAX_EPISODE_STEPS
        )
