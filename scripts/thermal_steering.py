"""How small a Quadroar can be and still be steered: in water at 300 K, for stroke frequencies 1, 10 and
100 Hz and disk radii from 10 nm to 100 um (b = l = 5 a), the swimmer's rotational diffusion time against
the time of a quarter turn of the yaw maneuver, the Peclet numbers (brownian.scales), and the closed-loop
planner's success rate on PointToPoint (discrete primitives, the analytic backend with thermal noise, 100
seeded episodes of at most 400 primitives) against size.

The environment's units are the disk radius, the viscosity and 1 / omega (a period is 2 pi), so its kT is
the scenario's (time 1 / f) over 2 pi. The success rate depends on that kT alone; it falls as the swimmer
shrinks, and once two sizes in a row reach none, the smaller ones are not run (taken as none, marked "-").

Run: python scripts/thermal_steering.py [--episodes 100] [--figure docs/thermal.png] [--workers 2]
"""

from __future__ import annotations

import argparse
import concurrent.futures
import math
import time

import gymnasium as gym
import numpy as np

import quadroar_mj.envs  # noqa: F401 (registers the ids)
from quadroar_mj import brownian
from quadroar_mj.envs import policy

RADII = (10e-9, 30e-9, 100e-9, 150e-9, 200e-9, 300e-9, 500e-9, 700e-9, 1e-6, 3e-6, 10e-6, 100e-6)
FREQUENCIES = (1.0, 10.0, 100.0)
WATER, ROOM = 1.0e-3, 300.0


def success_rate(kT: float, episodes: int) -> float:
    """The closed-loop planner's share of PointToPoint episodes that reach the goal at that kT (the
    environment's units)."""
    env = gym.make("Quadroar/PointToPoint-v0", action="discrete", thermal={"kT": kT})
    planner = policy.ClosedLoop(env)
    results = [policy.episode(env, planner, seed) for seed in range(episodes)]
    env.close()
    return float(np.mean([r["success"] for r in results]))


def one_frequency(f: float, episodes: int) -> list[dict]:
    """The rows of one stroke frequency, from the largest swimmer down (none run after two without success)."""
    rows, failures = [], 0
    for a in sorted(RADII, reverse=True):
        numbers = brownian.scales(a, WATER, ROOM, f)
        kT = numbers["kT"] / (2 * math.pi)
        start = time.perf_counter()
        rate = success_rate(kT, episodes) if failures < 2 else None
        failures = failures + 1 if rate == 0.0 else failures
        rows.append({"a": a, "f": f, "kT": kT, "success": rate, **numbers})
        shown = "-" if rate is None else f"{100 * rate:.0f} %"
        took = time.perf_counter() - start
        print(f"a = {a:.0e} m, f = {f:g} Hz: kT = {kT:.3g}, success {shown} ({took:.0f} s)", flush=True)
    return rows


def study(episodes: int, workers: int) -> list[dict]:
    """Every frequency's rows, the frequencies on `workers` processes."""
    with concurrent.futures.ProcessPoolExecutor(workers) as pool:
        done = pool.map(one_frequency, FREQUENCIES, [episodes] * len(FREQUENCIES))
        return [row for rows in done for row in rows]


def table(rows: list[dict]) -> str:
    lines = [
        "| a | f | thermal.kT | rotational diffusion time 1 / D_r | quarter turn (yaw) | Pe_t | Pe_r | success |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in sorted(rows, key=lambda r: (r["f"], r["a"])):
        shown = "-" if r["success"] is None else f"{100 * r['success']:.0f} %"
        lines.append(
            f"| {r['a'] * 1e6:g} um | {r['f']:g} Hz | {r['kT'] * 2 * math.pi:.3g} | "
            f"{1.0 / r['rotational_diffusion'].max():.3g} s | {r['quarter_turn_time']:.3g} s | "
            f"{r['peclet_translation']:.3g} | {r['peclet_rotation']:.3g} | {shown} |"
        )
    return "\n".join(lines)


def figure(rows: list[dict], path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for f in FREQUENCIES:
        mine = sorted((r for r in rows if r["f"] == f), key=lambda r: r["a"])
        a = np.array([r["a"] for r in mine]) * 1e6
        rate = np.array([0.0 if r["success"] is None else r["success"] for r in mine])
        left.semilogx(a, 100 * rate, "o-", label=f"{f:g} Hz")
        right.loglog(a, [r["peclet_rotation"] for r in mine], "o-", label=f"{f:g} Hz")
    left.set(xlabel="disk radius a (um)", ylabel="closed-loop success on PointToPoint (%)", ylim=(-5, 105))
    right.axhline(1.0, color="grey", lw=0.8)
    right.set(xlabel="disk radius a (um)", ylabel="Pe_r = yaw turn rate / rotational diffusion")
    for ax in (left, right):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(title="stroke frequency")
    fig.suptitle("A Quadroar in water at 300 K (b = l = 5 a)")
    fig.savefig(path, dpi=110)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--figure", default=None, help="write the figure here (.png)")
    parser.add_argument("--workers", type=int, default=2, help="processes (one frequency each)")
    args = parser.parse_args()
    rows = study(args.episodes, args.workers)
    print(table(rows))
    if args.figure:
        figure(rows, args.figure)


if __name__ == "__main__":
    main()
