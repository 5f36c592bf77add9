"""Tabulate one disk's resistance near a no-slip wall with the Stokes model, for fluid.model walls:
quadroar_mj/data/wall_table.npz (the grid and the canonical frame: quadroar_mj/wall_table.py).

Run: python scripts/make_wall_table.py [--degree 7] [--refine 1.0]   (a few minutes on two cores)
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from tqdm import tqdm

from quadroar_mj import wall_table


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--degree", type=int, default=wall_table.DEGREE)
    ap.add_argument("--refine", type=float, default=1.0)
    args = ap.parse_args()
    start = time.perf_counter()
    bar = tqdm(total=wall_table.GAPS.size * wall_table.T.size, unit="disk")
    table = wall_table.compute(args.degree, args.refine, progress=lambda k, n: bar.update(k - bar.n))
    bar.close()
    wall_table.FILE.parent.mkdir(exist_ok=True)
    np.savez_compressed(
        wall_table.FILE, gaps=wall_table.GAPS, t=wall_table.T, resistance=table, degree=args.degree, refine=args.refine
    )
    print(f"wrote {wall_table.FILE} in {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
