"""Friction benchmark: cost per sample and polygon rebuild of the App. A hull estimator and of the
whole friction stage, next to the exact scipy hull on the same stream (issue 7, DESIGN §6, §10).

Stream: N hand forces (F_x, F_y) [N] inside a ground cone |F_x| ≤ 0.6 (3 N − F_y), a third on each
sliding boundary, σ = 0.05 N noise, fed as the stage feeds them (point + mirrored point).

Printed, all measured in this run:
- App. A: µs per point (`add`, the streaming path) and per point in batch (`add_many`), ms per
  polygon rebuild, state size (constant);
- exact hull (scipy Qhull, all points kept): ms per rebuild on all points so far at the end of
  the stream, and the cost per sample if it were rebuilt every 100 samples like App. A;
- ratios App. A / exact;
- the friction stage: µs per wrench sample (everything: cones, classifier, walls, rebuilds);
- an App. A reproduction summary on random triangles/pentagons (edge count rate, area ratios
  with 1% gross outliers vs the exact hull).

    .venv/bin/python benchmarks/bench_friction.py [--samples N] [--seeds S]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.spatial import ConvexHull

from ccr_replay.friction import FrictionEstimator, FrictionParams, WrenchSample
from ccr_replay.model.hull import (
    HullParams,
    OnlineHullEstimator,
    exact_hull,
    polygon_area,
)


def _stream(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    fy = -rng.uniform(3, 25, n)
    frac = rng.uniform(-1, 1, n)
    third = n // 3
    frac[:third] = 1.0
    frac[third : 2 * third] = -1.0
    pts = np.column_stack([frac * 0.6 * (3.0 - fy), fy])[rng.permutation(n)]
    return pts + rng.normal(0, 0.05, (n, 2))


def _best(fn, repeat: int = 5) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _best_cpu(fn, repeat: int = 5) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def _polygon(rng, k):
    ang = 2 * np.pi * np.arange(k) / k + rng.uniform(-0.35, 0.35, k) * np.pi / k + rng.uniform(
        0, 2 * np.pi)
    r = rng.uniform(0.7, 1.0, k)
    return np.column_stack([r * np.cos(ang), r * np.sin(ang)])


def _uniform_in(rng, poly, n):
    a, b, c = poly[0], poly[1:-1], poly[2:]
    areas = 0.5 * np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    tri = rng.choice(len(areas), n, p=areas / areas.sum())
    u = rng.random((n, 2))
    flip = u.sum(axis=1) > 1
    u[flip] = 1 - u[flip]
    return a + u[:, :1] * (b[tri] - a) + u[:, 1:] * (c[tri] - a)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=12000, help="wrench samples (200 Hz: 60 s)")
    ap.add_argument("--seeds", type=int, default=20, help="reproduction seeds per shape")
    args = ap.parse_args()
    n = args.samples
    pts = _stream(n)
    mirrored = np.empty((2 * n, 2))
    mirrored[0::2] = pts
    mirrored[1::2] = pts * [-1.0, 1.0]

    # --- App. A, streaming and batch -------------------------------------------------------
    est = OnlineHullEstimator()
    t0 = time.perf_counter()
    for p in mirrored:
        est.add(p)
    t_add = (time.perf_counter() - t0) / len(mirrored)
    t_batch = _best(lambda: OnlineHullEstimator().add_many(mirrored), 3) / len(mirrored)
    t_build = _best(est.build, 20)
    poly = est.build()
    state_bytes = est.filter.state_nbytes

    # --- exact hull on the same stream ----------------------------------------------------
    t_exact_end = _best(lambda: ConvexHull(mirrored), 20)
    t_exact_stream = 0.0
    for k in range(200, 2 * n + 1, 200):  # every 100 wrench samples = 200 points
        t1 = time.perf_counter()
        ConvexHull(mirrored[:k])
        t_exact_stream += time.perf_counter() - t1
    exact = exact_hull(mirrored)

    # --- the whole stage ------------------------------------------------------------------
    stage = FrictionEstimator(FrictionParams())
    samples = []
    for i, (fx, fy) in enumerate(pts):
        # palm normal along the force: F_n = |F|, F_t = 0
        samples.append(WrenchSample(i / 200.0, fx, fy, 0.0, float(np.hypot(fx, fy)), 0.0))
    t0 = time.perf_counter()
    for s in samples:
        stage.update(s)
    t_stage = (time.perf_counter() - t0) / n

    print(f"stream: {n} wrench samples ({2 * n} hull points with the mirrored ones)")
    print(f"App. A add (streaming):     {t_add * 1e6:8.1f} µs/point")
    print(f"App. A add_many (batch):    {t_batch * 1e6:8.1f} µs/point")
    print(f"App. A rebuild:             {t_build * 1e3:8.2f} ms  "
          f"({poly.n_edges if poly else 0} edges), amortised every 100 samples: "
          f"{t_build / 100 * 1e6:.1f} µs/sample")
    print(f"App. A state:               {state_bytes} bytes, constant")
    print(f"exact hull, all {2 * n} pts:  {t_exact_end * 1e3:8.2f} ms  ({len(exact)} vertices), "
          f"memory {mirrored.nbytes} bytes and growing")
    print(f"exact hull every 100 samples over the stream: {t_exact_stream / n * 1e6:.1f} "
          "µs/sample amortised")
    print(f"ratio rebuild App. A / exact (end of stream): {t_build / t_exact_end:.2f}")
    print(f"ratio per sample App. A (2 add + rebuild/100) / exact every 100: "
          f"{(2 * t_add + t_build / 100) / (t_exact_stream / n):.2f} streaming, "
          f"{(2 * t_batch + t_build / 100) / (t_exact_stream / n):.2f} batched (as the stage)")
    print(f"friction stage:             {t_stage * 1e6:8.1f} µs/wrench sample "
          f"({1.0 / 200.0 / t_stage:.0f}× faster than a 200 Hz stream)")

    # --- add_many chunk size: friction batches and vision-like frames --------------------------
    # friction: the stage feeds 200 points (100 samples + mirrored) per rebuild; vision: ~470
    # boundary points of an object outline per frame, 16 directions, α = 0.9 (HullParams.vision)
    rng = np.random.default_rng(7)
    frames = []
    for _ in range(30):
        tri = _polygon(rng, 3) * 80.0
        edge = rng.integers(0, 3, 470)
        u = rng.random((470, 1))
        frames.append(tri[edge] + u * (np.roll(tri, -1, axis=0)[edge] - tri[edge])
                      + rng.normal(0, 1.5, (470, 2)))
    print("add_many chunk (result identical for every chunk; CPU time, best of 3):")
    print(f"  {'chunk':>6} {'friction µs/point':>18} {'vision ms/frame':>16}")
    base = None
    rows: dict[int, tuple[float, float]] = {}
    for chunk in (32, 48, 64, 96, 128, 256, 512):
        def fr(c=chunk):
            h = OnlineHullEstimator()
            for k in range(0, len(mirrored), 200):
                h.add_many(mirrored[k : k + 200], chunk=c)

        def vi(c=chunk):
            for f in frames:
                OnlineHullEstimator(HullParams.vision()).add_many(f, chunk=c)

        t_fr = _best_cpu(fr, 3) / len(mirrored)
        t_vi = _best_cpu(vi, 3) / len(frames)
        rows[chunk] = (t_fr, t_vi)
        if chunk == 512:
            base = (t_fr, t_vi)
        print(f"  {chunk:>6} {t_fr * 1e6:18.2f} {t_vi * 1e3:16.3f}"
              + {64: "   (default for 16 directions)", 256: "   (default for 64 directions)"}
              .get(chunk, ""))
    d_fr, d_vi = rows[4 * 64][0], rows[4 * 16][1]  # BoundaryFilter.CHUNK_PER_CHANNEL × m
    print(f"  default / chunk 512 (the old default): friction {d_fr / base[0]:.2f}, "
          f"vision {d_vi / base[1]:.2f}")
    vis = [OnlineHullEstimator(HullParams.vision()) for _ in frames]
    for h, f in zip(vis, frames, strict=True):
        h.add_many(f)
    t_vb = _best_cpu(lambda: [h.build() for h in vis], 5) / len(vis)
    print(f"App. A rebuild, vision settings (16 directions): {t_vb * 1e3:.3f} ms/frame")

    # --- App. A reproduction summary ---------------------------------------------------------
    for outliers in (0.0, 0.01):
        ok, ratio_est, ratio_exact = 0, [], []
        for k in (3, 5):
            for seed in range(args.seeds):
                rng = np.random.default_rng(1000 * k + seed)
                poly_true = _polygon(rng, k)
                p = _uniform_in(rng, poly_true, 3000) + rng.normal(0, 0.01, (3000, 2))
                if outliers:
                    bad = rng.random(3000) < outliers
                    p[bad] = rng.uniform(-2.5, 2.5, (int(bad.sum()), 2))
                h = OnlineHullEstimator()
                h.add_many(p)
                e = h.build()
                area = polygon_area(poly_true)
                ratio_exact.append(polygon_area(exact_hull(p)) / area)
                if e is not None:
                    ok += e.n_edges == k
                    ratio_est.append(e.area() / area)
        print(f"App. A reproduction, {2 * args.seeds} shapes, outliers {outliers:.0%}: edge count "
              f"{ok / (2 * args.seeds):.0%}, area/true median estimate "
              f"{np.median(ratio_est):.3f}, exact hull {np.median(ratio_exact):.3f}")


if __name__ == "__main__":
    main()
