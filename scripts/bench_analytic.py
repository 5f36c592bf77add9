"""Benchmark the analytic solver on the paper's Fig. 8 orbit: wall time, accuracy, and speed vs scipy DOP853.

Run: python scripts/bench_analytic.py [--periods 15000] [--baseline-periods 20]
Prints one table from one process. The accuracy reference is the same Magnus integrator at 8x the steps
(its own error is 8^6 ~ 2.6e5 times smaller), cross-checked against DOP853 at rtol 1e-12 on a short window.
The DOP853 baseline (rtol 1e-10) runs on a shorter window and is scaled by the ratio of periods.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.integrate import solve_ivp

from quadroar_mj import analytic, lie, resistance
from quadroar_mj.programs import Continuous
from quadroar_mj.swimmer import Swimmer


def dop853(sw, prog, t, rtol):
    def rhs(tt, y):
        shape, rates = prog.shape(np.array([tt]))
        xi = resistance.body_twist(sw, shape, rates)[0]
        q = y[3:] / np.linalg.norm(y[3:])
        return np.concatenate(
            [lie.quat_to_matrix(q) @ xi[:3], 0.5 * lie.quat_multiply(q, np.concatenate([[0.0], xi[3:]]))]
        )

    sol = solve_ivp(rhs, (t[0], t[-1]), [0, 0, 0, 1, 0, 0, 0], method="DOP853", t_eval=t, rtol=rtol, atol=rtol * 1e-2)
    return sol.y[:3].T, sol.nfev


def timed(fn, repeat=1):
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return out, best


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--periods", type=float, default=15000)
    ap.add_argument("--baseline-periods", type=float, default=20)
    ap.add_argument("--samples-per-period", type=int, default=4)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()

    sw = Swimmer()
    eps = 0.002
    prog = Continuous(omega=1.0, s0=sw.l / 2, nu=(0.5, 1 / (2 + eps), -0.5, -1 / (2 - eps)))
    t = analytic.sample_times(prog, periods=args.periods, samples_per_period=args.samples_per_period)

    start = time.perf_counter()
    analytic.integrate(sw, prog, t[:3])
    warmup = time.perf_counter() - start

    traj, wall = timed(lambda: analytic.integrate(sw, prog, t), args.repeat)
    fine = analytic.integrate(sw, prog, t, settings=analytic.Settings(8 * analytic.DEFAULT_STEPS_PER_PERIOD))
    size = np.abs(fine.position).max()
    err = np.abs(traj.position - fine.position).max() / size
    att = lie.rotation_angle(traj.quaternion, fine.quaternion).max()

    tb = analytic.sample_times(prog, periods=args.baseline_periods, samples_per_period=args.samples_per_period)
    (x_dop, nfev), wall_dop = timed(lambda: dop853(sw, prog, tb, 1e-10))
    x_ref, _ = dop853(sw, prog, tb, 1e-12)
    short, wall_short = timed(lambda: analytic.integrate(sw, prog, tb), args.repeat)
    scale_b = np.abs(x_ref).max()
    dop_scaled = wall_dop * args.periods / args.baseline_periods

    rows = [
        (
            "Fig. 8 orbit",
            f"{args.periods:g} periods, {t.size} samples, {analytic.DEFAULT_STEPS_PER_PERIOD} steps/period",
        ),
        ("first call (JIT load/compile)", f"{warmup:.3f} s"),
        (f"analytic wall time (best of {args.repeat})", f"{wall:.3f} s  (target <= 1 s)"),
        ("position error / orbit size", f"{err:.2e}  (orbit size {size:.1f}; target <= 1e-6)"),
        ("attitude error", f"{att:.2e} rad"),
        (f"short window: {args.baseline_periods:g} periods", ""),
        ("  analytic vs DOP853 rtol 1e-12", f"{np.abs(short.position - x_ref).max() / scale_b:.2e} relative"),
        ("  DOP853 rtol 1e-10 vs rtol 1e-12", f"{np.abs(x_dop - x_ref).max() / scale_b:.2e} relative"),
        ("  DOP853 rtol 1e-10 wall time", f"{wall_dop:.3f} s ({nfev} twist evaluations)"),
        ("  analytic wall time", f"{wall_short:.4f} s"),
        ("DOP853 scaled to the full orbit", f"{dop_scaled:.1f} s"),
        ("speed ratio analytic / DOP853", f"{dop_scaled / wall:.0f}x"),
    ]
    width = max(len(r[0]) for r in rows)
    for name, value in rows:
        print(f"{name:<{width}}  {value}")


if __name__ == "__main__":
    main()
