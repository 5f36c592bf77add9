"""Benchmark the MuJoCo backend: steps/s bare and with each drag path, periods/s, error vs the analytic solver.

Run: python scripts/bench_mujoco.py [--steps 100000] [--periods 200] [--full]
Everything is measured in this one process, against the bare model (same swimmer, shape servos, no drag)
stepped the same way. --full also runs the 15000-period Fig. 8 orbit end to end at the defaults (accuracy
control to mujoco.tolerance 0.01), with the analytic solver's time beside it.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import time

import mujoco
import numpy as np
from mujoco import rollout

from quadroar_mj import analytic, lie, paper
from quadroar_mj import regime as settings
from quadroar_mj.fluid import FreeSpace
from quadroar_mj.mj import build
from quadroar_mj.mj import drag as mjdrag
from quadroar_mj.mj import run as mb
from quadroar_mj.programs import Continuous
from quadroar_mj.swimmer import Swimmer

STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS


def best(repeat, fn, *args, **kwargs):
    """The shortest wall time of fn(*args, **kwargs) over `repeat` calls."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn(*args, **kwargs)
        times.append(time.perf_counter() - start)
    return min(times)


def loop_steps(m, d, state, ctrl, n):
    mujoco.mj_setState(m, d, state, STATE)
    for k in range(n):
        d.ctrl[:] = ctrl[k]
        mujoco.mj_step(m, d)


def step_rates(sw, fluid, nstep, repeat):
    """Steps per second of each drag path, by a Python mj_step loop and by mujoco.rollout."""
    dt = 2 * math.pi / settings.Regime().steps_per_period
    rows = {}
    for drag in ("none", "plugin", "native", "actuators", "callback"):
        built = build.build(sw, fluid, timestep=dt, drag=drag)
        m = built.model
        d = mujoco.MjData(m)
        ctrl = np.zeros((nstep, m.nu))
        ctrl[:, built.servo_ids] = 0.3 * np.sin(np.arange(nstep) * dt)[:, None]
        state = np.empty(mujoco.mj_stateSize(m, STATE))
        mujoco.mj_getState(m, d, state, STATE)
        callback = mjdrag.drag_callback(built, fluid)
        n_loop = nstep if drag != "callback" else max(1000, nstep // 20)
        with callback if callback is not None else contextlib.nullcontext():
            t_loop = best(repeat, loop_steps, m, d, state, ctrl, n_loop)
            # rollout runs without the GIL: the Python callback cannot be stepped by it
            t_roll = best(repeat, rollout.rollout, m, d, state, ctrl) if drag != "callback" else float("nan")
        rows[drag] = (n_loop / t_loop, nstep / t_roll)
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=100_000, help="steps per speed measurement")
    ap.add_argument("--periods", type=float, default=200, help="periods of the Fig. 8 orbit to time")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--full", action="store_true", help="also run the full 15000-period Fig. 8 orbit")
    args = ap.parse_args()

    sw = Swimmer()
    fluid = FreeSpace(sw.mu)
    rates = step_rates(sw, fluid, args.steps, args.repeat)
    bare_loop, bare_roll = rates["none"]
    print("steps per second (one thread)          mj_step loop     rollout   vs bare (rollout)")
    names = {
        "none": "bare (servos, no drag)",
        "plugin": "engine plugin (the default)",
        "native": "native C callback",
        "actuators": "implicit drag actuators",
        "callback": "Python mjcb_passive (reference)",
    }
    for drag, (loop, roll) in rates.items():
        ratio = roll / bare_roll if np.isfinite(roll) else loop / bare_loop
        print(f"  {names[drag]:<36} {loop:>10.0f} {roll:>11.0f}   {100 * ratio:5.0f} %")

    eps = 0.002
    fig8 = Continuous(omega=1.0, s0=sw.l / 2, nu=(0.5, 1 / (2 + eps), -0.5, -1 / (2 - eps)))
    fig5a = Continuous(omega=1.0, s0=2 * sw.l / 3, nu=(0.5, 0.5, -1 / 2.007, -1 / 2.007))
    k2 = Continuous(omega=1.0, s0=1.0, nu=(0.5, 0.5, -0.5, -0.5))
    print("\nagreement with the analytic solver (50 periods, 4 samples/period; error / orbit size)")
    print("  drag       settings                     Fig. 5(a)  Fig. 8     estimate   k=2 step   runs  periods/s")
    rows = [
        ("one run, 32 steps/period", dict(steps_per_period=32, extrapolate=False, tolerance=0.0)),
        ("3 runs, no tolerance", dict(tolerance=0.0)),
        ("default (tolerance 0.01)", {}),
        ("tolerance 1e-4", dict(tolerance=1e-4)),
    ]
    for drag in ("plugin", "actuators"):
        for label, keys in rows:
            regime = settings.Regime(**keys)
            errs = []
            for prog in (fig5a, fig8):
                t = analytic.sample_times(prog, periods=50, samples_per_period=4)
                an = analytic.integrate(sw, prog, t)
                mj = mb.integrate(sw, prog, t, regime=regime, drag=drag)
                errs.append(np.abs(mj.position - an.position).max() / np.ptp(an.position, axis=0).max())
            estimate = float(mj.extra["error_estimate"]) if "error_estimate" in mj.extra else float("nan")
            t = np.arange(4) * k2.period
            mj = mb.integrate(sw, k2, t, regime=regime, drag=drag)
            step = (mj.position[3, 2] - mj.position[1, 2]) / 2
            exact = paper.k2_step(k2.s0)
            tp = analytic.sample_times(fig8, periods=args.periods, samples_per_period=4)
            wall = best(1, mb.integrate, sw, fig8, tp, regime=regime, drag=drag)
            runs = mb.integrate(sw, fig8, tp[:9], regime=regime, drag=drag).extra["steps_per_period"].size
            print(
                f"  {drag:<10} {label:<28} {errs[0]:.2e}   {errs[1]:.2e}   {estimate:.2e}   "
                f"{abs(step / exact - 1):.2e}   {runs:>4}  {args.periods / wall:8.0f}"
            )

    default = settings.Regime()
    tp = analytic.sample_times(fig8, periods=args.periods, samples_per_period=4)
    wall = best(args.repeat, mb.integrate, sw, fig8, tp, regime=default)
    print(
        f"\ndefault (native, tolerance {default.tolerance:g}, from {default.steps_per_period} steps/period): "
        f"{args.periods / wall:.0f} periods/s over {args.periods:g} periods"
    )
    if args.full:
        t = analytic.sample_times(fig8, periods=15000, samples_per_period=4)
        start = time.perf_counter()
        an = analytic.integrate(sw, fig8, t)
        analytic_wall = time.perf_counter() - start
        start = time.perf_counter()
        mj = mb.integrate(sw, fig8, t, regime=default)
        wall = time.perf_counter() - start
        size = np.ptp(an.position, axis=0).max()
        err = np.linalg.norm(mj.position - an.position, axis=1).max() / size
        att = lie.rotation_angle(mj.quaternion, an.quaternion).max()
        runs = ", ".join(map(str, mj.extra["steps_per_period"]))
        print(
            f"full Fig. 8 orbit (15000 periods) at the defaults: MuJoCo {wall:.1f} s (runs at {runs} steps/period), "
            f"analytic {analytic_wall:.2f} s; MuJoCo's error {err:.2e} of the orbit size and {att:.2e} rad, "
            f"its own estimate {float(mj.extra['error_estimate']):.2e}"
        )


if __name__ == "__main__":
    main()
