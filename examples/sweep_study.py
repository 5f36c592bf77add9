"""A sweep: the k = 2 continuous stroke's drift per period against the disks' spacing b/a = l/a, in the
paper's model and in Stokes flow, as one labelled dataset (Dask workers, a Zarr store).

    python examples/sweep_study.py [OUTDIR]

Prints the table and writes OUTDIR/sweep_study.png and OUTDIR/k2.zarr (default: the current folder).
Needs the sweep extra: pip install -e '.[sweep]'.
"""

import sys
from pathlib import Path

import numpy as np

import quadroar_mj as qm


def main(out: Path) -> None:
    spacing = np.array([3.0, 4.0, 5.0, 7.0, 10.0])
    ds = qm.sweep(
        "fig4_k2",
        out / "k2.zarr",
        axes={"spacing": spacing, "fluid.model": ["free_space", "stokes"]},
        derived={
            "geometry.b": lambda p: p["spacing"],
            "geometry.l": lambda p: p["spacing"],
            "program.s0": lambda p: p["spacing"] / 5,
        },
        overrides={"duration.periods": 4},
        workers=2,
    )
    # the drift along X3 per period, over the stroke s0 (the paper's closed form: -(5 - 2 sqrt 6) pi, any b/a)
    drift = ds["mean_velocity"].sel(xyz="z") * (2 * np.pi) / (ds["spacing"] / 5)
    paper, stokes = (drift.sel({"fluid.model": m}).values for m in ("free_space", "stokes"))
    print(f"{'b/a = l/a':>10} {'paper':>10} {'stokes':>10} {'stokes / paper':>15}")
    for b, p, s in zip(spacing, paper, stokes, strict=True):
        print(f"{b:>10.1f} {p:>10.5f} {s:>10.5f} {s / p:>15.4f}")

    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.plot(spacing, -paper, "o--", label="free_space (the paper)")
    ax.plot(spacing, -stokes, "s-", label="stokes")
    ax.set_xlabel("b/a = l/a"), ax.set_ylabel("|X3| per period / s0"), ax.legend()
    fig.tight_layout()
    fig.savefig(out / "sweep_study.png", dpi=110)
    print(f"wrote {out / 'sweep_study.png'} and the dataset {out / 'k2.zarr'}")


if __name__ == "__main__":  # the sweep's worker processes import this file: they must not run it
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path.cwd())
