"""Benchmark the first run: for each gallery scenario, the seconds from a new process to its first step
and to its first samples, on an empty kernel cache (cold: numba's cache and the native library's cache
both empty) and again with them filled (warm).

Run: python scripts/bench_cold.py [NAME ...] [--backend analytic|mujoco]
Each measurement is a new process (`python -c`) that imports the package, loads the scenario and runs its
first three samples with the scenario's default backend (or --backend). "first step" is when the solver
reports its first progress (everything a command does before its first solver step, and that step);
"samples" is when the run returns them with its metadata (the energetics and the checks after the
steps included): what a user waits for the first time, and the target's measure (--limit). The cold
caches are fresh folders per scenario (NUMBA_CACHE_DIR, XDG_CACHE_HOME), so every scenario is measured as
a first-time user meets it.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

from quadroar_mj import scenario

CODE = """
import sys, time
from quadroar_mj import runner, scenario
first = []
scn = scenario.load(sys.argv[1])
backend = sys.argv[2] if len(sys.argv) > 2 and sys.argv[2] else runner.default_backend(scn)
runner.run(scn, backend, t=scn.sample_times()[:3], progress=lambda f: first or first.append(time.time()))
print(first[0] if first else "nan", backend)
"""


def first_samples(name: str, backend: str | None, cache: str) -> tuple[float, float, str]:
    """Seconds from a new process to the scenario's first step and to its first samples, with the kernel
    caches in `cache`; and the backend that ran."""
    env = dict(os.environ, NUMBA_CACHE_DIR=os.path.join(cache, "numba"), XDG_CACHE_HOME=os.path.join(cache, "xdg"))
    wall, start = time.time(), time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-c", CODE, name, backend or ""], env=env, capture_output=True, text=True, check=False
    )
    seconds = time.perf_counter() - start
    if proc.returncode != 0:
        raise SystemExit(f"{name}: exit {proc.returncode}\n{proc.stderr[-2000:]}")
    stamp, ran = proc.stdout.split()[-2:]
    return float(stamp) - wall, seconds, ran


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help="gallery scenarios (default: all)")
    ap.add_argument("--backend", choices=("analytic", "mujoco"), default=None)
    ap.add_argument("--limit", type=float, default=15.0, help="the target: seconds to the first samples, cold")
    args = ap.parse_args()
    names = args.names or scenario.gallery()
    print(f"{'':<26} {'cold (s)':^19} {'warm (s)':^19}")
    print(f"{'scenario':<16} {'backend':<9} {'first step':>10} {'samples':>8} {'first step':>10} {'samples':>8}")
    worst = 0.0
    for name in names:
        with tempfile.TemporaryDirectory(prefix="qm-cold-") as cache:
            step, cold, backend = first_samples(name, args.backend, cache)
            warm_step, warm, _ = first_samples(name, args.backend, cache)
        worst = max(worst, cold)
        flag = "" if cold <= args.limit else f"  over {args.limit:g} s"
        print(f"{name:<16} {backend:<9} {step:10.1f} {cold:8.1f} {warm_step:10.1f} {warm:8.1f}{flag}", flush=True)
    print(f"slowest cold start: {worst:.1f} s (target {args.limit:g} s)")


if __name__ == "__main__":
    main()
