"""The App. A hull estimator (`ccr_replay.model.hull`) with the vision settings (DESIGN §7).

The heuristic's accepted boundary samples are fed in order to the model's estimator through its
batched feed (`OnlineHullEstimator.add_many`, bit-identical to feeding them one by one), and its
`build()` polygon is the outline.
"""

from __future__ import annotations

import math

import numpy as np

from ccr_replay.model.hull import HullParams, OnlineHullEstimator
from ccr_replay.vision.params import VisionParams

__all__ = ["fit_hull_px", "hull_params"]

#: `add_many` chunk and dense threshold for ~470 points per frame, 16 directions, α = 0.9
#: (measured on the triangle_mixed fixture, CPU ms/frame of the feed, printed by
#: `benchmarks/bench_vision.py LOG`): candidate by candidate in plain floats
#: (`_DENSE = inf`) is 0.6–0.7 at chunks 96–192 against 0.95–1.0 with the model's default
#: channel-parallel rounds at 32–64; the result does not depend on either.
_CHUNK = 128
_DENSE = math.inf


def hull_params(params: VisionParams) -> HullParams:
    """The model's `HullParams` for the vision settings in `params` (DESIGN §7: 16 directions,
    α = 0.9, Δ_max ratio 10, curvature threshold −0.5; the model's warm-up length)."""
    base = HullParams.vision()
    return HullParams(
        n_directions=params.hull_directions,
        alpha=params.hull_alpha,
        step_ratio=round(params.hull_delta_max_ratio),
        warmup_samples=base.warmup_samples,
        curvature_threshold=params.hull_curvature_threshold,
    )


def fit_hull_px(points: np.ndarray, params: VisionParams) -> np.ndarray | None:
    """The App. A estimate (V, 2), CCW in the points' own axes, of (n, 2) points fed in order;
    None when the estimator has no bounded polygon."""
    if len(points) < 3:
        return None
    est = OnlineHullEstimator(hull_params(params))
    est.add_many(points, chunk=_CHUNK, dense_per_round=_DENSE)
    poly = est.build()
    return None if poly is None else poly.vertices
