"""Ground (object–ground) friction cone from the hull of hand forces, thesis §3.1 and DESIGN §6.

Points are the hand force on the object in the plane frame P, (F_x, F_y) [N], plus the mirrored
point (−F_x, F_y) (symmetric friction), and the origin. The App. A estimator runs on the
measured (and mirrored) points; the origin is added to its polygon afterwards, exactly (convex
hull of the estimate's vertices and the origin). Feeding the origin to the filters instead
(or flooring the support values at 0) makes the apex an exact, single-vertex corner, which the
star step and the inverse-curvature selection are not designed for: the apex gets cut or its
two long edges are not local maxima of γ, and the estimate fails. For a flat ground the true
region is
|F_x| ≤ μ_g (m g − F_y) (eqs. 2.46–2.47): apex up at F_y = m g, outward normals (±1, μ_g). The
App. A hull of the points is a conservative (inner) approximation of it.

Hull edges are split by the angle φ of their outward normal:

- φ ∈ (0°, 90° − w): "object slides +x" rows (at that boundary the object slides along +x);
- φ ∈ (90° + w, 180°): "object slides −x" rows;
- |φ − 90°| ≤ w (w = 10°): the lift-off (ground contact) bound;
- the rest (the bottom of the hull, large pressing forces) is discarded.

Rows are returned as wrench rows over (F_x, F_y, τ) in P, with unit normals and a zero τ column,
so that `A @ w ≤ b` with w = (F_x, F_y, τ). Before the first polygon (or for a side without any
row) the prior μ_g is used as |F_x| ≤ μ_g·(−F_y), which leaves out the unknown weight m g and is
therefore inside the true cone whenever the true μ_g ≥ the prior.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from ccr_replay.friction.params import GroundConeParams
from ccr_replay.model.hull import (
    HullStages,
    OnlineHullEstimator,
    clip_polygon,
    exact_hull,
    polygon_area,
    polygon_halfplanes,
)

__all__ = ["GroundCone", "GroundConeEstimator", "prior_ground_rows", "split_ground_rows"]

_Rows = tuple[NDArray[np.float64], NDArray[np.float64]]


def _rows3(normals: NDArray[np.float64], offsets: NDArray[np.float64]) -> _Rows:
    n = np.asarray(normals, dtype=float).reshape(-1, 2)
    return np.column_stack([n, np.zeros(len(n))]), np.asarray(offsets, dtype=float).reshape(-1)


def prior_ground_rows(mu: float) -> tuple[_Rows, _Rows, _Rows]:
    """Prior rows (slides +x, slides −x, lift-off): |F_x| ≤ μ·(−F_y) and F_y ≤ 0."""
    k = 1.0 / math.hypot(1.0, mu)
    pos = _rows3(np.array([[k, k * mu]]), np.zeros(1))
    neg = _rows3(np.array([[-k, k * mu]]), np.zeros(1))
    lift = _rows3(np.array([[0.0, 1.0]]), np.zeros(1))
    return pos, neg, lift


def split_ground_rows(
    normals: NDArray[np.float64], offsets: NDArray[np.float64], liftoff_half_width: float
) -> tuple[_Rows, _Rows, _Rows]:
    """Split hull half-planes n·F ≤ b (unit n over (F_x, F_y)) into (slides +x, slides −x,
    lift-off) wrench rows; see the module docstring for the angle bands."""
    n = np.asarray(normals, dtype=float).reshape(-1, 2)
    b = np.asarray(offsets, dtype=float).reshape(-1)
    phi = np.arctan2(n[:, 1], n[:, 0])  # (−π, π]
    half = math.pi / 2
    lift = np.abs(phi - half) <= liftoff_half_width
    pos = (phi > 0.0) & (phi < half) & ~lift
    neg = (phi > half) & (phi < math.pi) & ~lift
    return _rows3(n[pos], b[pos]), _rows3(n[neg], b[neg]), _rows3(n[lift], b[lift])


@dataclass(frozen=True)
class GroundCone:
    """One ground-cone estimate. Rows act on w = (F_x, F_y, τ) in P [N, N, N·m]: A @ w ≤ b.

    polygon: the estimated hull (k, 2) of (F_x, F_y) [N], CCW; None while only the prior exists.
    from_prior: (slides +x, slides −x, lift-off) — True where that side comes from the prior.
    n_samples: wrench samples fed when this estimate was built.
    """

    polygon: NDArray[np.float64] | None
    a_pos: NDArray[np.float64]
    b_pos: NDArray[np.float64]
    a_neg: NDArray[np.float64]
    b_neg: NDArray[np.float64]
    a_lift: NDArray[np.float64]
    b_lift: NDArray[np.float64]
    from_prior: tuple[bool, bool, bool]
    n_samples: int

    @cached_property
    def _rows_py(self) -> list[list[tuple[float, float, float]]]:
        groups = ((self.a_pos, self.b_pos), (self.a_neg, self.b_neg), (self.a_lift, self.b_lift))
        return [[(ax, ay, bk) for (ax, ay, _), bk in zip(a.tolist(), b.tolist(), strict=True)]
                for a, b in groups]

    def slack(self, f_x: float, f_y: float) -> tuple[float, float, float]:
        """max(A·w − b) per group (slides +x, slides −x, lift-off) [N]; −inf for empty groups."""
        # a handful of rows: plain floats beat numpy's per-call overhead here
        out = [max((ax * f_x + ay * f_y - bk for ax, ay, bk in g), default=-math.inf)
               for g in self._rows_py]
        return out[0], out[1], out[2]


def _cone_from(
    polygon: NDArray[np.float64] | None,
    split: tuple[_Rows, _Rows, _Rows] | None,
    mu_prior: float,
    n_samples: int,
) -> GroundCone:
    prior = prior_ground_rows(mu_prior)
    groups = []
    flags = []
    for i in range(3):
        if split is not None and len(split[i][1]):
            groups.append(split[i])
            flags.append(False)
        else:
            groups.append(prior[i])
            flags.append(True)
    (ap, bp), (an, bn), (al, bl) = groups
    return GroundCone(polygon, ap, bp, an, bn, al, bl, (flags[0], flags[1], flags[2]), n_samples)


class GroundConeEstimator:
    """Streaming ground-cone estimate: `add(f_x, f_y)` per in-contact sample [N, P frame].

    The polygon is rebuilt every `rebuild_every` fed samples; `cone` is the latest estimate.
    A rebuild whose App. A estimate has more than `max_outside_fraction` of its area outside
    the internal polygon (the filtered supporting lines) is refused (counted in `rejected`) and
    the previous cone kept — our addition, for conservatism (DESIGN §6 has no such gate).
    Between rebuilds the points wait in a buffer of at most `rebuild_every` samples and are fed
    to the filters in one batch (`add_many`, same boundaries as one by one) just before the
    rebuild: the cone only changes at rebuilds, so nothing observable differs, and memory stays
    bounded.
    """

    def __init__(self, params: GroundConeParams | None = None):
        self.params = params or GroundConeParams()
        self.hull = OnlineHullEstimator(self.params.hull)
        self.n_samples = 0
        self.cone = _cone_from(None, None, self.params.mu_prior, 0)
        self._pending: list[tuple[float, float]] = []
        self.rejected = 0
        self.last_outside_fraction = math.nan

    def reset(self) -> None:
        """Forget every sample: back to the prior cone (constant memory: a fresh filter)."""
        self.hull = OnlineHullEstimator(self.params.hull)
        self.n_samples = 0
        self.cone = _cone_from(None, None, self.params.mu_prior, 0)
        self._pending.clear()
        self.last_outside_fraction = math.nan

    def add(self, f_x: float, f_y: float) -> bool:
        """Feed one hand force; returns True when this sample triggered a rebuild."""
        self._pending.append((f_x, f_y))
        if self.params.mirror:
            self._pending.append((-f_x, f_y))
        self.n_samples += 1
        if self.n_samples % self.params.rebuild_every == 0:
            self.rebuild()
            return True
        return False

    def _flush(self) -> None:
        if self._pending:
            self.hull.add_many(np.asarray(self._pending, dtype=float))
            self._pending.clear()

    def stages(self) -> HullStages:
        """The App. A intermediates of a rebuild on the current state (for figures); the
        origin is not part of them (it is added to the estimate afterwards)."""
        self._flush()
        return self.hull.build_stages()

    def rebuild(self) -> GroundCone:
        """Rebuild the polygon now (normally automatic every `rebuild_every` samples)."""
        stages = self.stages()
        est = stages.estimate
        if est is None:
            # keep the previous polygon: a rebuild that fails must not widen the cone
            return self.cone
        # the kept edges' intersection may reach far past the data (App. A: "the original
        # polygon may not entirely contain the final estimate"); the internal polygon lies
        # inside the data's hull (b_j never exceeds the largest q_j seen), so measure the
        # estimate against it and refuse a rebuild that sticks out too much
        inside = clip_polygon(est.vertices, stages.internal.normals, stages.internal.offsets)
        outside = 1.0 - (polygon_area(inside) / est.area() if len(inside) >= 3 else 0.0)
        self.last_outside_fraction = outside
        if outside > self.params.max_outside_fraction:
            self.rejected += 1
            return self.cone
        vertices, normals, offsets = est.vertices, est.normals, est.offsets
        if self.params.include_origin and np.any(offsets < 0.0):
            # the origin is outside the estimate: take the hull of both
            vertices = exact_hull(np.vstack([vertices, [[0.0, 0.0]]]))
            ang, offsets = polygon_halfplanes(vertices)
            normals = np.column_stack([np.cos(ang), np.sin(ang)])
        split = split_ground_rows(normals, offsets, self.params.liftoff_half_width)
        self.cone = _cone_from(vertices, split, self.params.mu_prior, self.n_samples)
        return self.cone
