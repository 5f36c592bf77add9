"""Environment steps per second (one step = one eighth of a body-link period, continuous actions).

Run: python scripts/bench_envs.py [--steps 4000] [--envs 16]

Single environments in each backend; the batched vector environment (vector_entry_point) of --envs
copies; and Gymnasium's synchronous vector environment (a loop over single ones) of the same size, as
ratios in the same run. Targets (issue 14): the batched environment >= 50,000 steps per second and >= 20x
the loop; a single MuJoCo environment >= 500.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import quadroar_mj.envs  # noqa: F401 (registers the ids)


def single(backend: str, steps: int) -> float:
    env = gym.make("Quadroar/PointToPoint-v0", backend=backend, max_episode_steps=-1)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(steps)]
    env.step(actions[0])  # compiled kernels, native callback
    start = time.perf_counter()
    for a in actions:
        env.step(a)
    rate = steps / (time.perf_counter() - start)
    env.close()
    return rate


def vector(n: int, steps: int, mode: str) -> float:
    envs = gym.make_vec("Quadroar/PointToPoint-v0", num_envs=n, vectorization_mode=mode, max_episode_steps=-1)
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps // n, n, 5)).astype(np.float32)
    envs.step(actions[0])
    start = time.perf_counter()
    for a in actions:
        envs.step(a)
    rate = actions.shape[0] * n / (time.perf_counter() - start)
    envs.close()
    return rate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=4000)
    parser.add_argument("--envs", type=int, default=256)
    args = parser.parse_args()
    analytic = single("analytic", args.steps)
    mujoco = single("mujoco", args.steps)
    loop = vector(args.envs, args.steps, "sync")
    batched = vector(args.envs, 20 * args.steps, "vector_entry_point")
    print(f"single analytic environment: {analytic:,.0f} steps/s")
    print(f"single MuJoCo environment:   {mujoco:,.0f} steps/s (target >= 500)")
    print(f"sync vector of {args.envs} (a loop over single ones): {loop:,.0f} steps/s")
    print(
        f"batched vector of {args.envs}: {batched:,.0f} steps/s (target >= 50,000), {batched / loop:.1f}x the loop "
        "(target >= 20)"
    )


if __name__ == "__main__":
    main()
