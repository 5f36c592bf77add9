"""The closed-loop planner's baseline on each environment: success rate and mean return over seeded
episodes (discrete primitives, the analytic backend, each environment's default fluid).

Run: python scripts/baseline_envs.py [--episodes 100] [--env Quadroar/NearWall-v0 ...]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import quadroar_mj.envs  # noqa: F401 (registers the ids)
from quadroar_mj.envs import policy


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--backend", default="analytic")
    parser.add_argument("--env", nargs="+", choices=quadroar_mj.envs.IDS, help="only these (default: all)")
    args = parser.parse_args()
    print(f"{args.episodes} episodes each, {args.backend} backend, discrete primitives")
    print("| environment | success | mean return | mean steps | steps in contact |")
    print("|---|---|---|---|---|")
    for env_id in args.env or quadroar_mj.envs.IDS:
        env = gym.make(env_id, action="discrete", backend=args.backend)
        planner = policy.ClosedLoop(env)
        start = time.perf_counter()
        results = [policy.episode(env, planner, seed) for seed in range(args.episodes)]
        env.close()
        success = np.mean([r["success"] for r in results])
        mean_return = np.mean([r["return"] for r in results])
        steps = np.mean([r["steps"] for r in results])
        contacts = sum(r["contacts"] for r in results)
        print(
            f"| `{env_id}` | {100 * success:.0f} % | {mean_return:.2f} | {steps:.0f} | {contacts} |"
            f" ({time.perf_counter() - start:.0f} s)"
        )


if __name__ == "__main__":
    main()
