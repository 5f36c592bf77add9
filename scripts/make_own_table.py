"""Tabulate a lone disk's reduced own block near one wall for the near-wall Stokes solver:
quadroar_mj/data/own_table.npz (the patches and the canonical frame: quadroar_mj/fluids/stokes/own_table.py).

Run: python scripts/make_own_table.py   (about two minutes on two cores)
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from tqdm import tqdm

from quadroar_mj.fluids.stokes import own_table


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    start = time.perf_counter()
    total = sum(p[2].size * p[3].size for p in own_table.patches())
    bar = tqdm(total=total, unit="block")
    table = own_table.compute(args.workers, progress=lambda k, n: bar.update(k - bar.n))
    bar.close()
    own_table.FILE.parent.mkdir(exist_ok=True)
    np.savez_compressed(own_table.FILE, **table)
    entries = table["values"].shape[1]
    print(f"wrote {own_table.FILE} ({entries} entries at {total} nodes) in {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
