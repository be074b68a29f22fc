"""Exactness of the App. A filter and the half-plane walk against independent reference code.

The references below are written here on purpose in the most literal way (one direction at a
time, one sample at a time, plain Python floats; brute-force clipping of a box): a different
code path from the vectorised estimator. Agreement is required to 1e-12: both evaluate the
same few float operations per step, so only rounding-order differences (~1e-16 relative) may
remain, accumulated over at most a few thousand steps.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ccr_replay.model.hull import (
    BoundaryFilter,
    HullParams,
    OnlineHullEstimator,
    ScalarBoundaryFilter,
    clip_polygon,
    exact_hull,
    halfplane_intersection,
    polygon_area,
    polygon_halfplanes,
)


def _reference_filter(values: list[float], alpha: float, ratio: int, warmup: int) -> list[float]:
    """Eq. (A.3) with the reference implementation's warm-up and step limit, sample by sample."""
    out = []
    b = 0.0
    seen: list[float] = []
    hi, lo = -math.inf, math.inf
    for q in values:
        seen.append(q)
        n = len(seen)
        hi, lo = max(hi, q), min(lo, q)  # max(seen), min(seen), without O(n²)
        if n <= warmup:
            b = min(0.0, sum(seen) / n)
        delta_max = (hi - lo) / min(n, ratio)
        if q > b:
            b = b + min(alpha * (q - b), delta_max)
        out.append(b)
    return out


def _stream(seed: int, n: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    pts = rng.normal([2.0, -1.0], [1.5, 0.7], size=(n, 2))
    bad = rng.random(n) < 0.02
    pts[bad] += rng.normal(0.0, 20.0, size=(int(bad.sum()), 2))  # gross outliers
    return pts


@pytest.mark.parametrize("params", [HullParams(), HullParams.vision()])
def test_direction_filters_match_per_sample_reference(params: HullParams) -> None:
    pts = _stream(3, 600)
    est = OnlineHullEstimator(params)
    history = []
    for p in pts:
        est.add(p)
        history.append(est.offsets)
    history = np.array(history)
    m = params.n_directions
    for j in range(0, m, max(1, m // 16)):
        th = 2.0 * math.pi * j / m
        q = [math.cos(th) * x + math.sin(th) * y for x, y in pts.tolist()]
        ref = _reference_filter(q, params.alpha, params.step_ratio, params.warmup_samples)
        np.testing.assert_allclose(history[:, j], ref, rtol=0, atol=1e-12)


@pytest.mark.parametrize("chunk", [1, 7, 64, 512])
def test_batched_filter_equals_per_sample_reference(chunk: int) -> None:
    # 3000 samples: the warm-up, early chunks with many updates (the "dense" path) and late
    # chunks with few (the "sparse" path) are all exercised
    pts = _stream(4, 3000)
    est = OnlineHullEstimator()
    est.add_many(pts, chunk=chunk)
    assert est.n_samples == 3000
    for j in range(0, 64, 9):
        th = 2.0 * math.pi * j / 64
        q = [math.cos(th) * x + math.sin(th) * y for x, y in pts.tolist()]
        ref = _reference_filter(q, 0.05, 100, 29)
        assert abs(est.offsets[j] - ref[-1]) <= 1e-12


@pytest.mark.parametrize("params", [HullParams(), HullParams.vision()])
@pytest.mark.parametrize("split", [0, 5, 29, 30, 333])
def test_add_many_is_bit_identical_to_add(params: HullParams, split: int) -> None:
    # Same float operations in the same order (element-wise n̂·p, sequential warm-up sum, the
    # same step arithmetic): the batched feed must give exactly the per-point boundaries, also
    # when a call ends inside the warm-up (split < 29) and for any chunk size.
    pts = _stream(6, 1200)
    one = OnlineHullEstimator(params)
    for p in pts:
        one.add(p)
    for chunk in (1, 3, 64, 100, 5000):
        many = OnlineHullEstimator(params)
        many.add_many(pts[:split], chunk=chunk)
        many.add_many(pts[split:], chunk=chunk)
        np.testing.assert_array_equal(many.offsets, one.offsets)
        np.testing.assert_array_equal(many.filter.running_max, one.filter.running_max)


@pytest.mark.parametrize("n", [1, 2, 17, 29])
def test_vectorised_warmup_matches_reference(n: int) -> None:
    # fewer samples than the warm-up: only the one-pass warm-up runs; the boundary is
    # min(0, mean) stepped once towards the last sample (reference: sample by sample)
    rng = np.random.default_rng(n)
    pts = rng.normal([0.5, -0.2], [1.0, 1.0], size=(n, 2))
    est = OnlineHullEstimator(HullParams.vision())
    est.add_many(pts)
    for j in range(16):
        th = 2.0 * math.pi * j / 16
        q = [math.cos(th) * x + math.sin(th) * y for x, y in pts.tolist()]
        ref = _reference_filter(q, 0.9, 10, 29)
        assert abs(est.offsets[j] - ref[-1]) <= 1e-12


def test_bad_chunk_is_refused() -> None:
    from ccr_replay.model.hull import HullError

    with pytest.raises(HullError, match="chunk"):
        OnlineHullEstimator().add_many(np.zeros((3, 2)), chunk=0)


def test_scalar_filter_matches_reference_and_vector_filter() -> None:
    rng = np.random.default_rng(5)
    q = rng.uniform(0.0, 0.6, 800).tolist()
    q[100] = 1.5  # an outlier: the step limit must hold it back
    ref = _reference_filter(q, 0.05, 100, 29)
    sf = ScalarBoundaryFilter(0.05, 100, 29)
    vf = BoundaryFilter(1, 0.05, 100, 29)
    for k, v in enumerate(q):
        assert abs(sf.update(v) - ref[k]) <= 1e-12
        assert abs(float(vf.update(np.array([v]))[0]) - ref[k]) <= 1e-12
    # increase-only from the end of the warm-up on, and never above the largest input
    tail = np.array(ref[29:])
    assert np.all(np.diff(tail) >= 0.0)
    assert tail.max() <= max(q)


def test_warmup_uses_min_of_zero_and_running_mean() -> None:
    # hand-computed: inputs 1, 3 → means 1, 2 → reset to min(0, mean) = 0, then one step:
    # n=1: Δ_max = 0 → b = 0; n=2: Δ_max = (3−1)/2 = 1, α(q−b) = 0.5·3 = 1.5 → b = 1.
    f = ScalarBoundaryFilter(alpha=0.5, step_ratio=100, warmup_samples=2)
    assert f.update(1.0) == 0.0
    assert f.update(3.0) == pytest.approx(1.0, abs=1e-15)
    # n=3, past the warm-up: no reset; q=2 > b=1, α(q−b)=0.5, Δ_max=(3−1)/3 → b = 1.5
    assert f.update(2.0) == pytest.approx(1.5, abs=1e-15)
    # below the boundary: unchanged
    assert f.update(-10.0) == pytest.approx(1.5, abs=1e-15)
    # negative running mean during the warm-up gives a negative boundary
    g = ScalarBoundaryFilter(alpha=0.05, step_ratio=100, warmup_samples=29)
    assert g.update(-2.0) == -2.0


def _box_clip(angles: np.ndarray, offsets: np.ndarray, big: float = 1e4) -> np.ndarray:
    box = np.array([[-big, -big], [big, -big], [big, big], [-big, big]])
    normals = np.column_stack([np.cos(angles), np.sin(angles)])
    return clip_polygon(box, normals, offsets)


def test_halfplane_walk_matches_brute_force_clipping() -> None:
    rng = np.random.default_rng(11)
    checked = 0
    for trial in range(400):
        k = int(rng.integers(3, 70))
        th = 2 * np.pi * np.arange(k) / k if trial % 2 else rng.uniform(0, 2 * np.pi, k)
        # mostly origin-inside regions (bounded when no normal gap reaches π), some empty ones
        b = rng.uniform(-0.5, 2.0, k) if trial % 4 == 0 else rng.uniform(0.1, 2.0, k)
        if trial % 3 == 0:
            b = np.round(b, 1)  # many lines through common points
        est = halfplane_intersection(th, b)
        ref = _box_clip(th, b)
        unbounded = len(ref) > 0 and np.abs(ref).max() > 5e3
        ref_area = polygon_area(ref) if len(ref) >= 3 else 0.0
        if est is None:
            assert unbounded or ref_area < 1e-9
        else:
            checked += 1
            assert not unbounded
            # areas agree to rounding (the box clip accumulates ~1e-12 relative error)
            assert est.area() == pytest.approx(ref_area, rel=1e-9, abs=1e-12)
            # every vertex lies on its two lines and inside all the others
            n = np.column_stack([np.cos(th), np.sin(th)])
            assert np.all(n @ est.vertices.T <= b[:, None] + 1e-9)
    assert checked > 200  # the comparison really ran on bounded cases


def test_halfplane_hand_computed_cases() -> None:
    # unit square |x|, |y| ≤ 1 from 4 lines plus redundant ones (loose, and touching a corner)
    th = np.radians([0, 90, 180, 270, 45, 10])
    b = np.array([1, 1, 1, 1, math.sqrt(2), 5])
    sq = halfplane_intersection(th, b)
    assert sq is not None and sq.n_edges == 4
    assert sq.area() == pytest.approx(4.0, abs=1e-12)
    np.testing.assert_allclose(np.degrees(sq.angles), [0, 90, 180, 270], atol=1e-9)
    # vertex k is where row k−1 meets row k: row 0 (x ≤ 1) and row 3 (y ≥ −1) → (1, −1)
    np.testing.assert_allclose(sq.vertices[0], [1, -1], atol=1e-12)
    # open on one side (a gap of π between normals) → unbounded → None
    assert halfplane_intersection(np.radians([0, 90, 180]), np.ones(3)) is None
    # x ≤ −1 and x ≥ 1 → empty → None
    assert halfplane_intersection(np.radians([0, 90, 180, 270]), [-1, 1, -1, 1]) is None


def test_exact_hull_and_polygon_helpers() -> None:
    pts = np.array([[0, 0], [2, 0], [2, 1], [0, 1], [1, 0.5], [1.0, 0.2]])
    h = exact_hull(pts)
    assert len(h) == 4 and polygon_area(h) == pytest.approx(2.0)  # CCW → positive area
    ang, off = polygon_halfplanes(h)
    # outward normals of an axis-aligned rectangle, offsets = the box sides
    assert sorted(np.round(np.degrees(ang)) % 360) == [0, 90, 180, 270]
    assert sorted(np.round(off, 12)) == [0, 0, 1, 2]
    half = clip_polygon(h, [[1.0, 0.0]], [1.0])  # x ≤ 1
    assert polygon_area(half) == pytest.approx(1.0)
    from ccr_replay.model.hull import HullError

    with pytest.raises(HullError, match="degenerate"):
        exact_hull([[0, 0], [1, 1], [2, 2]])
    with pytest.raises(HullError, match="n_directions"):
        OnlineHullEstimator(HullParams(n_directions=2))
