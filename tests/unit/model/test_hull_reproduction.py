"""App. A reproduction (Figs. A-7..A-10): random triangles and pentagons, noisy uniform samples,
with and without 1% gross outliers, 200 seeds per condition (100 triangles + 100 pentagons).

Shapes: regular polygons of circumradius 0.7–1.0 with every vertex angle jittered by up to
±35% of half the vertex spacing, so that no two faces are nearly parallel (the thesis notes
that near-parallel faces get merged, Fig. A-10 — that case is reported, not tested, here).
Samples: 3000 uniform points in the polygon, Gaussian noise σ = 0.01 (1% of the size), in
random order. Outliers: 1% of the samples replaced by points uniform in [−2.5, 2.5]².

The measured numbers are printed (run with `-s`); the assertions leave margin below them
(measured on this machine: edge count recovered in 96% of the noise-only cases, normal error
median ~0.8°, p95 ~3°, area ratio ~0.93; with outliers the exact hull's area ratio is ~15×
while the estimate's is ~1.9, and the edge count is recovered in only ~5% of the cases).
"""

from __future__ import annotations

import numpy as np

from ccr_replay.model.hull import (
    OnlineHullEstimator,
    exact_hull,
    polygon_area,
    polygon_halfplanes,
)

N_POINTS = 3000
NOISE = 0.01


def _polygon(rng: np.random.Generator, k: int) -> np.ndarray:
    ang = (2 * np.pi * np.arange(k) / k + rng.uniform(-0.35, 0.35, k) * np.pi / k
           + rng.uniform(0, 2 * np.pi))
    r = rng.uniform(0.7, 1.0, k)
    return np.column_stack([r * np.cos(ang), r * np.sin(ang)])  # CCW


def _uniform_in(rng: np.random.Generator, poly: np.ndarray, n: int) -> np.ndarray:
    """Uniform samples in a convex polygon (fan triangles picked by area)."""
    a = poly[0]
    b, c = poly[1:-1], poly[2:]
    areas = 0.5 * np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    tri = rng.choice(len(areas), n, p=areas / areas.sum())
    u = rng.random((n, 2))
    flip = u.sum(axis=1) > 1
    u[flip] = 1 - u[flip]
    return a + u[:, :1] * (b[tri] - a) + u[:, 1:] * (c[tri] - a)


def _normal_errors(est_angles: np.ndarray, true_angles: np.ndarray) -> np.ndarray:
    d = np.abs((est_angles[:, None] - true_angles[None, :] + np.pi) % (2 * np.pi) - np.pi)
    return np.degrees(d.min(axis=0))


def _run(outlier_fraction: float) -> dict[str, object]:
    recovered = 0
    errors: list[float] = []
    area_est: list[float] = []
    area_exact: list[float] = []
    failures = 0
    for k in (3, 5):
        for seed in range(100):
            rng = np.random.default_rng(1000 * k + seed)
            poly = _polygon(rng, k)
            pts = _uniform_in(rng, poly, N_POINTS) + rng.normal(0, NOISE, (N_POINTS, 2))
            if outlier_fraction:
                bad = rng.random(N_POINTS) < outlier_fraction
                pts[bad] = rng.uniform(-2.5, 2.5, (int(bad.sum()), 2))
            est = OnlineHullEstimator()
            est.add_many(pts)
            e = est.build()
            true_area = polygon_area(poly)
            area_exact.append(polygon_area(exact_hull(pts)) / true_area)
            if e is None:
                failures += 1
                continue
            area_est.append(e.area() / true_area)
            if e.n_edges == k:
                recovered += 1
                errors.extend(_normal_errors(e.angles, polygon_halfplanes(poly)[0]))
    return {
        "rate": recovered / 200,
        "errors": np.array(errors),
        "area_est": np.array(area_est),
        "area_exact": np.array(area_exact),
        "failures": failures,
    }


def _report(name: str, r: dict) -> None:
    err = r["errors"]
    print(
        f"\nApp. A {name}: edge count recovered {r['rate']:.1%} of 200; normal error "
        f"median {np.median(err):.2f}° p95 {np.percentile(err, 95):.2f}°; area/true: estimate "
        f"median {np.median(r['area_est']):.3f}, exact hull median "
        f"{np.median(r['area_exact']):.3f}; no polygon: {r['failures']}"
    )


def test_app_a_reproduction_noise_only() -> None:
    r = _run(0.0)
    _report("noise only", r)
    assert r["rate"] >= 0.85  # "recovers the edge count in most cases"
    assert np.median(r["errors"]) < 2.0 and np.percentile(r["errors"], 95) < 5.0  # degrees
    # the increase-only filter approaches the support values from inside: slightly small
    assert 0.85 < np.median(r["area_est"]) < 1.02
    assert r["failures"] == 0


def test_app_a_reproduction_with_outliers() -> None:
    r = _run(0.01)
    _report("1% gross outliers", r)
    est_err = np.abs(np.log(r["area_est"]))
    exact_err = np.abs(np.log(r["area_exact"]))
    # the exact hull is blown up by the outliers; the estimate far less
    assert np.median(r["area_exact"]) > 4.0
    assert np.median(r["area_est"]) < 2.0
    assert np.median(est_err) < 0.3 * np.median(exact_err)
    # The edge count is only printed here (measured: ~5%): every outlier above a supporting line
    # still moves it by up to Δ_max = range/100 for good (increase-only), so ~30 of them
    # round the polygon off — the reference filter's known trade-off, not asserted on.
