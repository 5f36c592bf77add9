"""The Stokes model's tables: convergence of the interactions in the resolution, and how far the paper's
isolated-disk model (free_space) and the leading-order interactions (oseen) are from Stokes flow.

Run: python scripts/stokes_tables.py [--spacings 5 10 20]
Prints Markdown tables (the README's "Stokes flow" section is made from them).
"""

from __future__ import annotations

import argparse
import time

from quadroar_mj import fidelity


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spacings", type=float, nargs="+", default=[5.0, 10.0, 20.0])
    args = ap.parse_args()
    start = time.perf_counter()
    print("Interaction part: largest error of R at degree p over the largest interaction entry\n")
    spacings, degrees = (3.0, 5.0, 10.0), (1, 2, 3, 4, 5, 6)
    table = fidelity.convergence_table(spacings, degrees)
    print("| b/a = l/a | " + " | ".join(f"p = {p}" for p in degrees) + " |")
    print("|---|" + "---|" * len(degrees))
    for ba, row in zip(spacings, table, strict=True):
        print(f"| {ba:g} | " + " | ".join(f"{e:.1e}" for e in row) + " |")

    print("\nPercent off Stokes flow, free_space (the paper) / oseen\n")
    values = fidelity.model_table(args.spacings)
    print("| quantity | " + " | ".join(f"b/a = l/a = {ba:g}" for ba in args.spacings) + " |")
    print("|---|" + "---|" * len(args.spacings))
    for name, v in values.items():  # columns: free_space, oseen, stokes
        cells = [f"{100 * (p / s - 1):+.1f} / {100 * (o / s - 1):+.2f}" for p, o, s in v]
        print(f"| {name} | " + " | ".join(cells) + " |")
    print("\nStokes-flow values (distance or angle per cycle; k = 2: X3 per period):")
    for name, v in values.items():
        print(f"  {name}: " + ", ".join(f"{s:.6g}" for s in v[:, 2]))
    print(f"\n({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
