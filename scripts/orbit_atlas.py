"""An atlas of the continuous modes' orbits over (s0, nu / omega): their type from the return map and their
largest Lyapunov exponent (quadroar_mj/orbits.py), in the paper's model and in Stokes flow.

Run: python scripts/orbit_atlas.py [OUT.png] [--n 16] [--stokes-n 6] [--periods 400]
The modes are the paper's Fig. 5-7 family: nu = omega (r, r, -r (1 - detune), -r (1 - detune)), the
stroke s0 from 0.25 to 4.75 (b = l = 5), r = nu / omega from 0.2 to 1.2. Prints each model's counts of
each type and the largest exponent met; writes the figure (default docs/orbits.png).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from quadroar_mj import orbits, runner, scenario

ROOT = Path(__file__).resolve().parent.parent
KINDS = ("periodic", "quasi-periodic", "drifting", "chaotic")


def point(s0: float, r: float, model: str, periods: float, detune: float) -> orbits.Orbit:
    nu = [r, r, -r * (1 - detune), -r * (1 - detune)]
    scn = scenario.load(
        "fig5a",
        {
            "program.s0": s0,
            "program.nu": nu,
            "fluid.model": model,
            "duration.periods": periods,
            "output.samples_per_period": 1,
        },
    )
    exp = orbits.lyapunov(scn, periods, every=5)
    return orbits.classify(scn, runner.run(scn, "analytic", with_metadata=False), exp)


def atlas(model: str, n: int, periods: float, detune: float):
    s0s, rs = np.linspace(0.25, 4.75, n), np.linspace(0.2, 1.2, n)
    kind = np.zeros((n, n), int)
    drift, lam = np.zeros((n, n)), np.zeros((n, n))
    for i, r in enumerate(rs):
        for j, s0 in enumerate(s0s):
            o = point(s0, r, model, periods, detune)
            kind[i, j], drift[i, j], lam[i, j] = KINDS.index(o.kind), o.drift, o.exponent
    return s0s, rs, kind, drift, lam


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", default=str(ROOT / "docs" / "orbits.png"))
    ap.add_argument("--n", type=int, default=16, help="grid points a side, paper's model (default 16)")
    ap.add_argument("--stokes-n", type=int, default=6, help="grid points a side, Stokes flow (default 6)")
    ap.add_argument("--periods", type=float, default=400)
    ap.add_argument("--detune", type=float, default=0.004)
    args = ap.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    cmap = ListedColormap(["#2ca02c", "#1f77b4", "#ff7f0e", "#d62728"])
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    results = {}
    for k, (model, n) in enumerate((("free_space", args.n), ("stokes", args.stokes_n))):
        start = time.perf_counter()
        s0s, rs, kind, drift, lam = atlas(model, n, args.periods, args.detune)
        results[model] = (kind, drift, lam)
        counts = {name: int((kind == i).sum()) for i, name in enumerate(KINDS)}
        print(
            f"{model}: {n} x {n} modes over {args.periods:g} periods in {time.perf_counter() - start:.0f} s: {counts}; "
            f"largest exponent {lam.max():.2e} a period; drift {drift.min():.3g}-{drift.max():.3g} a period"
        )
        ax = axes[0 if k == 0 else 2]
        ax.pcolormesh(s0s, rs, kind, cmap=cmap, vmin=-0.5, vmax=3.5, shading="nearest")
        ax.set_title(f"orbit type, {model} ({args.periods:g} periods)")
        ax.set_xlabel("s0 (disk radii)")
        ax.set_ylabel("nu / omega")
        if k == 0:
            mesh = axes[1].pcolormesh(s0s, rs, np.log10(np.maximum(drift, 1e-6)), cmap="viridis", shading="nearest")
            fig.colorbar(mesh, ax=axes[1], label="log10 drift per period (a)")
            axes[1].set_title("net drift, free_space")
            axes[1].set_xlabel("s0 (disk radii)")
    handles = [plt.Rectangle((0, 0), 1, 1, color=cmap(i)) for i in range(len(KINDS))]
    fig.legend(handles, KINDS, loc="lower center", ncol=4)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
