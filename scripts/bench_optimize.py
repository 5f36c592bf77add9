"""Benchmark quadroar optimize: one efficiency search with five harmonics per shape variable (direct
strokes), in the paper's fluid (target: under 60 s on two cores) and in Stokes flow (under 10 minutes);
each against a baseline measured in the same process, one candidate's analytic run of a period.

Run: python scripts/bench_optimize.py [--harmonics 5] [--restarts 3] [--fluids free_space stokes]
"""

from __future__ import annotations

import argparse
import time

import quadroar_mj as qm
from quadroar_mj import optimizer

TARGETS = {"free_space": 60.0, "stokes": 600.0}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--harmonics", type=int, default=5)
    parser.add_argument("--restarts", type=int, default=3)
    parser.add_argument("--fluids", nargs="+", default=list(TARGETS), choices=list(TARGETS))
    args = parser.parse_args()
    for fluid in args.fluids:
        scn = qm.load("direct", overrides={} if fluid == "free_space" else {"fluid.model": fluid})
        problem, start, _ = optimizer.problem_for(scn, objective="efficiency", target="x1", harmonics=args.harmonics)
        problem.measure(start)  # compiled and warm
        begin = time.perf_counter()
        for _ in range(20):
            problem.measure(start)
        candidate = (time.perf_counter() - begin) / 20
        begin = time.perf_counter()
        result = qm.optimize(scn, harmonics=args.harmonics, restarts=args.restarts, confirm=False)
        elapsed = time.perf_counter() - begin
        verdict = "met" if elapsed <= TARGETS[fluid] else "MISSED"
        print(
            f"{fluid:>10}: {elapsed:6.1f} s for {result.evaluations} candidates "
            f"({elapsed / candidate:.0f} x one candidate's run of {1e3 * candidate:.2f} ms; "
            f"{elapsed / result.evaluations / candidate:.2f} x per candidate); "
            f"target {TARGETS[fluid]:.0f} s {verdict}; "
            f"efficiency {result.own['efficiency']:.4g} -> {result.best['efficiency']:.4g}"
        )


if __name__ == "__main__":
    main()
