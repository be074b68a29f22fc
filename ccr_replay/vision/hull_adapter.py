"""The App. A hull estimator (`ccr_replay.model.hull`) with the vision settings, fed a batch.

`OnlineHullEstimator.add_many` runs the increase-only filter (A.3) one sample at a time with
numpy calls on 16-element arrays (~10 µs per sample); a frame feeds ~1000 samples, which alone
would exceed the 5 ms budget (DESIGN §10). `batch_offsets` computes the *same* offsets b_j,
bit for bit (checked against `add_many` in `tests/unit/vision/test_vision_hull_adapter.py`):

- the warm-up samples (b_j reset to min(0, running mean) first) are replayed per channel with
  the same float64 operations as the model's `BoundaryFilter`;
- after the warm-up, b_j changes only at samples with q > b_j. Since b_j never decreases, only
  samples with q above the post-warm-up b_j can do so; those candidates are walked in order
  with the same float64 arithmetic (b += min(α(q − b), Δ_max), Δ_max from the running max/min,
  which are order-exact as cumulative max/min).

The polygon steps (internal polygon, star, curvature selection) are the model's
`build_from_offsets`, unchanged.
"""

from __future__ import annotations

import numpy as np

from ccr_replay.model.hull import HullParams, OnlineHullEstimator, build_from_offsets
from ccr_replay.vision.params import VisionParams

__all__ = ["batch_offsets", "fit_hull_px", "hull_params"]

_CHUNK = 8


def hull_params(params: VisionParams) -> HullParams:
    """The model's `HullParams` for the vision settings in `params` (DESIGN §7)."""
    base = HullParams.vision()
    return HullParams(
        n_directions=params.hull_directions,
        alpha=params.hull_alpha,
        step_ratio=round(params.hull_delta_max_ratio),
        warmup_samples=base.warmup_samples,
        curvature_threshold=params.hull_curvature_threshold,
    )


def batch_offsets(points: np.ndarray, hp: HullParams) -> tuple[np.ndarray, np.ndarray]:
    """Directions' angles (m,) and offsets b_j (m,) after feeding (n, 2) points in order.

    Identical to `OnlineHullEstimator(hp).add_many(points)` followed by `.offsets`: the same
    float64 operations in the same order, per channel, with the samples that cannot raise b_j
    skipped.
    """
    est = OnlineHullEstimator(hp)
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    n = len(pts)
    b = np.zeros(len(est.angles))
    if n == 0:
        return est.angles, b
    # per-point matrix–vector products, batched: the same kernel (and rounding) as the
    # model's `directions @ p` in `OnlineHullEstimator.add`
    q = np.matmul(est.directions[None], pts[:, :, None])[:, :, 0]
    w = min(n, hp.warmup_samples)
    # running max/min over all samples so far (exact, order-independent operations)
    span = np.maximum.accumulate(q, axis=0) - np.minimum.accumulate(q, axis=0)
    counts = np.minimum(np.arange(1, n + 1), hp.step_ratio).astype(float)
    step_max = span / counts[:, None]
    alpha = float(hp.alpha)
    head = q[:w].T.tolist()
    head_steps = step_max[:w].T.tolist()
    for j in range(q.shape[1]):
        bj = 0.0
        mean = 0.0
        col = head[j]
        sm = head_steps[j]
        for k in range(w):  # warm-up: b reset to min(0, running mean) first
            nk = k + 1
            qk = col[k]
            mean = mean * ((nk - 1) / nk) + qk * (1.0 / nk)
            bj = mean if mean < 0.0 else 0.0
            if qk > bj:
                step = alpha * (qk - bj)
                bj += step if step < sm[k] else sm[k]
        if n > w:
            # walk the samples that could raise b_j, re-filtering the rest by the raised b_j
            # every few candidates (b_j only grows, so a skipped sample stays skipped)
            cand = np.flatnonzero(q[w:, j] > bj) + w
            while cand.size:
                head_c = cand[:_CHUNK]
                for qk, sk in zip(
                    q[head_c, j].tolist(), step_max[head_c, j].tolist(), strict=True
                ):
                    if qk > bj:
                        step = alpha * (qk - bj)
                        bj += step if step < sk else sk
                rest = cand[_CHUNK:]
                cand = rest[q[rest, j] > bj]
        b[j] = bj
    return est.angles, b


def fit_hull_px(points: np.ndarray, params: VisionParams) -> np.ndarray | None:
    """The App. A estimate (V, 2) CCW (in the points' own axes) of (n, 2) points, or None."""
    if len(points) < 3:
        return None
    hp = hull_params(params)
    angles, b = batch_offsets(points, hp)
    est = build_from_offsets(angles, b, hp.curvature_threshold).estimate
    return None if est is None else est.vertices
