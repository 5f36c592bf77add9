"""Benchmark the fluid models: periods per second of the Fig. 5(a) orbit in each backend, in one process.

Run: python scripts/bench_fluids.py [--periods 50] [--wall-periods 10] [--repeat 3]
Each time is the best of --repeat runs after a warm-up run (compiled kernels, the Stokes self block); the
ratios are against the paper's free-space model in the same backend, measured in the same run. MuJoCo's
first runs go side by side on the machine's cores (mj.run.integrate's workers), except on the Python
callback. The analytic rows take each model as the analytic backend runs it (backends.analytic.with_native:
oseen, frameless stokes and the near-wall models in the native library's C).
"""

from __future__ import annotations

import argparse
import timeit
from pathlib import Path

from quadroar_mj import analytic, fluid, scenario
from quadroar_mj import regime as settings
from quadroar_mj.backends import analytic as ab
from quadroar_mj.backends import mujoco as mjb
from quadroar_mj.mj import run as mb

ROOT = Path(__file__).resolve().parent.parent


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--periods", type=float, default=50)
    ap.add_argument("--wall-periods", type=float, default=10)
    ap.add_argument("--repeat", type=int, default=3, help="best of this many runs, after one warm-up run")
    args = ap.parse_args()
    scn = scenario.load(ROOT / "scenarios" / "fig5a.yaml")
    sw, prog = scn.swimmer, scn.program
    t = analytic.sample_times(prog, periods=args.periods, samples_per_period=scn.samples_per_period)

    def best(fn):
        fn()
        return min(timeit.repeat(fn, number=1, repeat=args.repeat))

    print(f"Fig. 5(a), {args.periods:g} periods: periods per second (ratio to free space, same backend)")
    base = best(lambda: analytic.integrate(sw, prog, t))
    print(f"  analytic free_space (Magnus)   {args.periods / base:10.0f}")
    for name in ("oseen", "stokes"):
        model = ab.with_native(fluid.make(name, mu=sw.mu))  # as the analytic backend runs it: in C
        sec = best(lambda model=model: analytic.integrate(sw, prog, t, fluid=model))
        print(f"  analytic {name:<21} {args.periods / sec:10.1f}   ({base / sec:.4f})")
    mj_base = best(lambda: mb.integrate(sw, prog, t))  # the engine plugin, its defaults
    print(f"  mujoco free_space (plugin)     {args.periods / mj_base:10.0f}")
    # the defaults' accuracy control makes three runs (16 to 64 steps a period) when their own estimate meets
    # the tolerance, as it does here (over 50 periods); a tolerance of 1e-3 takes a fourth run (to 128)
    tight = settings.Regime(tolerance=1e-3)
    for name in ("stokes",):
        model = fluid.make(name, mu=sw.mu)
        sec = best(lambda model=model: mb.integrate(sw, prog, t, fluid=model, regime=tight))
        print(f"  mujoco {name} (plugin), tol 1e-3 {args.periods / sec:7.1f}   ({mj_base / sec:.4f})")
    py_free = best(lambda: mb.integrate(sw, prog, t, fluid=fluid.FreeSpace(sw.mu), drag="callback"))
    print(f"  mujoco free_space (callback)   {args.periods / py_free:10.1f}   ({mj_base / py_free:.4f})")
    pairs = [(name, drag) for name in ("oseen", "stokes") for drag in ("callback", "native", "plugin")]
    for name, drag in pairs:
        model = fluid.make(name, mu=sw.mu)
        sec = best(lambda model=model, drag=drag: mb.integrate(sw, prog, t, fluid=model, drag=drag))
        label = f"{name} ({drag})"
        print(f"  mujoco {label:<23} {args.periods / sec:10.1f}   ({mj_base / sec:.4f})")

    # Near a wall: scenarios/wall_stokes.yaml (three radii from the wall) and wall_slide.yaml (the near disks
    # half a radius from it), the Stokes model and its table (disk_walls) against the sphere-factor model
    # (walls) on the same path.
    for name in ("wall_stokes", "wall_slide"):
        near = scenario.load(ROOT / "scenarios" / f"{name}.yaml")
        tw = analytic.sample_times(near.program, periods=args.wall_periods, samples_per_period=4)
        kw = {"position": near.position, "quaternion": near.quaternion}
        print(f"{name}, {args.wall_periods:g} periods: periods per second (ratio to walls, same backend)")
        for backend in ("analytic", "mujoco"):
            times = {}
            for model in ("walls", "disk_walls", "stokes"):
                scn = near.with_overrides({"fluid.model": model})  # its drag path resolved for the model
                if backend == "analytic":
                    fl = ab.fluid(scn)  # as the backend runs it (stokes and disk_walls in C)
                    times[model] = best(
                        lambda fl=fl, near=near, tw=tw, kw=kw: analytic.integrate(
                            near.swimmer, near.program, tw, fluid=fl, **kw
                        )
                    )
                else:
                    times[model] = best(lambda scn=scn, tw=tw: mjb.simulate(scn, tw))
            for model, sec in times.items():
                print(f"  {backend} {model:<10} {args.wall_periods / sec:10.1f}   ({times['walls'] / sec:.4f})")


if __name__ == "__main__":
    main()
