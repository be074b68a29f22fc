"""Model benchmark: App. D feasibility maps, vectorised exact solver vs per-cell linprog.

Both evaluate the same App. D LPs (D.37–D.46) for the five motions of Figs. D-7/D-8 on the
App. D triangle. The baseline, measured in the same run, builds the rows per cell and calls
scipy's `linprog` (HiGHS) once per motion and cell; the default path builds the rows for all
cells at once and solves every LP exactly by vertex enumeration in NumPy. Prints ms per grid
cell (5 LPs) for both, the speed-up ratio, and whether the maps are identical.

    .venv/bin/python benchmarks/bench_model.py [--n-theta 13 --n-s 9]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ccr_replay.model import APPD_MU_PAIRS, FeasibilityParams, feasibility_map
from ccr_replay.shapes import load_shape


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-theta", type=int, default=13)
    ap.add_argument("--n-s", type=int, default=9)
    args = ap.parse_args()
    shape = load_shape("appd_triangle")
    cells = args.n_theta * args.n_s
    t_fast = t_ref = 0.0
    same = True
    for mu_h, mu_g in APPD_MU_PAIRS:
        p = FeasibilityParams(mu_hand=mu_h, mu_ground=mu_g, n_theta=args.n_theta, n_s=args.n_s)
        t0 = time.perf_counter()
        fast = feasibility_map(shape.polygon, shape.mass, p, solver="vertices")
        t1 = time.perf_counter()
        ref = feasibility_map(shape.polygon, shape.mass, p, solver="linprog")
        t2 = time.perf_counter()
        t_fast += t1 - t0
        t_ref += t2 - t1
        same &= all(np.array_equal(fast.maps[m], ref.maps[m]) for m in fast.maps)
    n = 3 * cells
    print(f"grid {args.n_theta}×{args.n_s} × 3 μ pairs = {n} cells, 5 LPs each")
    print(f"baseline  per-cell linprog : {1e3 * t_ref / n:8.3f} ms/cell")
    print(f"vectorised vertex solver   : {1e3 * t_fast / n:8.3f} ms/cell")
    print(f"speed-up                   : {t_ref / t_fast:8.1f}×   identical maps: {same}")


if __name__ == "__main__":
    main()
