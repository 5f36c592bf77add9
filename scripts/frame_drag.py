"""The I-frame's own drag, which the paper neglects: each maneuver's net motion per cycle against the
frame's rod radius (geometry.frame_radius), relative to the paper's frame of negligible cross section.

Run: python scripts/frame_drag.py [OUT.png] [--fluids free_space,stokes] [--radii 9]
The maneuvers are those of fluids/fidelity.py's net_motion (each stroked maneuver's cycle at stroke l/2, a
quarter pitch revolution, the k = 2 step per period) at b/a = l/a = 5; the radii log-spaced from 0.01 a to
0.2 a, with 1e-6 a to show how slowly the frame's share vanishes (like 1 / ln(1 / radius)). Prints the
table and writes the figure (default docs/frame.png).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from quadroar_mj import fluids
from quadroar_mj.fluids import fidelity
from quadroar_mj.swimmer import Swimmer

ROOT = Path(__file__).resolve().parent.parent


def ratios(model_name: str, radii: np.ndarray) -> dict[str, np.ndarray]:
    """Each quantity's net motion at each radius over the same at radius 0 (in stokes the rods coupled
    with the disks: the model is made with each swimmer)."""
    swimmers = [Swimmer(), *(Swimmer(frame_radius=r) for r in radii)]
    models = [None if model_name == "free_space" else fluids.make(model_name, mu=1.0, swimmer=s) for s in swimmers]
    out = {}
    for quantity in fidelity.QUANTITIES:
        motion = np.array([fidelity.net_motion(s, quantity, m) for s, m in zip(swimmers, models, strict=True)])
        out[quantity] = motion[1:] / motion[0]
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", default=str(ROOT / "docs" / "frame.png"))
    ap.add_argument("--fluids", default="free_space,stokes", help="comma-separated fluid models")
    ap.add_argument("--radii", type=int, default=9, help="radii from 0.01 a to 0.2 a (default 9)")
    args = ap.parse_args()
    if args.radii < 2:
        ap.error("--radii: at least 2")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    radii = np.geomspace(0.01, 0.2, args.radii)
    names = [n.strip() for n in args.fluids.split(",") if n.strip()]
    fig, axes = plt.subplots(1, len(names), figsize=(5.2 * len(names), 4.2), sharey=True, squeeze=False)
    for ax, name in zip(axes[0], names, strict=True):
        start = time.perf_counter()
        table = ratios(name, np.concatenate([[1e-6], radii]))
        print(f"{name} ({time.perf_counter() - start:.1f} s): net motion per cycle / the paper's frameless one")
        print("  " + f"{'radius / a':>18}" + "".join(f"{r:8.3g}" for r in [1e-6, *radii]))
        for quantity, row in table.items():
            print("  " + f"{quantity:>18}" + "".join(f"{v:8.3f}" for v in row))
            ax.plot(radii, row[1:], marker="o", ms=3, label=quantity)
        ax.set_xscale("log")
        ax.set_xlabel("frame rod radius / a")
        ax.set_title(f"{name}" + (" (the paper's model)" if name == "free_space" else " (rods coupled with the disks)"))
        ax.grid(True, which="both", alpha=0.3)
        ax.set_ylim(0, 1)
    axes[0, 0].set_ylabel("net motion per cycle / frameless")
    axes[0, -1].legend(fontsize=8, loc="lower left")
    fig.suptitle("The I-frame's drag (b = l = 5 a): rods of radius 0.01 a already cost an eighth to a half")
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
