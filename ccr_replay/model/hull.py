"""Online 2D convex hull estimator of the thesis' Appendix A, and the exact hull for comparison.

The estimator keeps, for m fixed directions n̂_j = (cos θ_j, sin θ_j), θ_j = 2πj/m (eq. A.2), an
estimate b_j of the support value max_i n̂_j·r_i of the points seen so far, through the
increase-only low-pass filter of eq. (A.3) with the reference implementation's live details
(DESIGN §6, facts from the thesis authors' public code):

- during the first `warmup_samples` samples (29) the boundary is reset to min(0, running mean of
  q) before the update, the sample itself included (the mean as the sequential running sum
  divided by n);
- then, if q > b_j: b_j += min(α (q − b_j), Δ_max) with Δ_max = (max q − min q)/min(n, ratio),
  where max/min/mean run over all n samples so far (this one included).

Only O(m) numbers are kept, whatever the number of samples (constant memory). The per-point
(`add`) and batched (`add_many`) feeds evaluate the same float operations in the same order and
give bit-identical boundaries.

The polygon is rebuilt on request (`build`): the half-planes n̂_j·p ≤ b_j are intersected by a
linear-time walk over the angle-sorted normals (the "internal polygon" V_0..V_{N−1}); the "star"
chords V_i→V_{i+2} are intersected the same way (the second internal polygon); per edge k of that
polygon the dimensionless inverse curvature γ_k = 2π·(l_k/P)/(θ_{k+1} − θ_{k−1}) − 1 (eq. A.4,
rescaled so that a regular polygon gives −0.5) selects the edges at strict local maxima with
γ_k > threshold; the estimate is the intersection of those edges' half-planes.

Units are whatever the points carry (N for friction cones, px for the vision heuristic); the
friction defaults are the `HullParams()` defaults, the vision heuristic's reference settings are
`HullParams.vision()`.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ccr_replay.model.errors import ModelError

__all__ = [
    "BoundaryFilter",
    "HullError",
    "HullEstimate",
    "HullParams",
    "HullStages",
    "OnlineHullEstimator",
    "ScalarBoundaryFilter",
    "build_from_offsets",
    "clip_polygon",
    "exact_hull",
    "halfplane_intersection",
    "polygon_area",
    "polygon_halfplanes",
]

_TWO_PI = 2.0 * math.pi


class HullError(ModelError):
    """Invalid hull-estimator parameters or input points."""


@dataclass(frozen=True)
class HullParams:
    """Parameters of the App. A hull estimator (defaults: the friction estimator, DESIGN §6).

    n_directions: number m of fixed normal directions θ_j = 2πj/m [-].
    alpha: low-pass gain α of the increase-only filter (A.3) [-].
    step_ratio: Δ_max = (max q − min q)/min(n, step_ratio), the data-adaptive step limit [-].
    warmup_samples: for samples 1..warmup_samples, b_j is reset to min(0, running mean) [-].
    curvature_threshold: keep edges with inverse curvature γ_k above this value [-]
        (0 for the friction cones; −0.5 in the vision heuristic, where a regular polygon sits).
    """

    n_directions: int = 64
    alpha: float = 0.05
    step_ratio: int = 100
    warmup_samples: int = 29
    curvature_threshold: float = 0.0

    @staticmethod
    def vision() -> HullParams:
        """The vision heuristic's reference settings (DESIGN §7): 16 directions, α = 0.9,
        Δ_max ratio 10, curvature threshold −0.5."""
        return HullParams(n_directions=16, alpha=0.9, step_ratio=10, curvature_threshold=-0.5)

    def validate(self) -> None:
        """Raise `HullError` naming the offending field."""
        if self.n_directions < 3:
            raise HullError(f"hull parameter 'n_directions' must be >= 3, got {self.n_directions}")
        if not 0.0 < self.alpha <= 1.0:
            raise HullError(f"hull parameter 'alpha' must be in (0, 1], got {self.alpha}")
        if self.step_ratio < 1:
            raise HullError(f"hull parameter 'step_ratio' must be >= 1, got {self.step_ratio}")
        if self.warmup_samples < 0:
            raise HullError(
                f"hull parameter 'warmup_samples' must be >= 0, got {self.warmup_samples}"
            )


class BoundaryFilter:
    """The increase-only filter of eq. (A.3) applied to k scalar channels at once.

    `update(q)` takes one value per channel, `update_many(q)` a (n, k) block in order; `values`
    are the boundaries b. State: b, the running max/min, the running sum (needed only during the
    warm-up) and the sample count — constant memory.

    Both paths evaluate the same float operations in the same order per sample (the warm-up
    mean is the sequential running sum divided by n, as `sum(seen) / n`), so they give
    bit-identical boundaries.
    """

    #: default `update_many` chunk per channel: chunk = 4 × channels (`benchmarks/
    #: bench_friction.py` measures 32–512): the vision feed (16 directions, α = 0.9, ~470
    #: points per frame) is fastest at 32–128 (64: about 2× faster than 512), the friction
    #: batches (64 directions, α = 0.05, 200 points) at 256–512.
    CHUNK_PER_CHANNEL = 4
    #: `update_many` steps all channels at once (one numpy round per candidate rank) when a
    #: chunk has more than this many candidates per round, else candidate by candidate in
    #: plain floats; speed only, the result is the same.
    DENSE_PER_ROUND = 8

    def __init__(self, n_channels: int, alpha: float, step_ratio: int, warmup_samples: int):
        self.alpha = float(alpha)
        self.step_ratio = int(step_ratio)
        self.warmup_samples = int(warmup_samples)
        self.values = np.zeros(n_channels)
        self._max = np.full(n_channels, -np.inf)
        self._min = np.full(n_channels, np.inf)
        self._sum = np.zeros(n_channels)
        self.n_samples = 0

    def update(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """Feed one sample (one value per channel); returns the updated boundaries (a view)."""
        q = np.asarray(q, dtype=float)
        n = self.n_samples + 1
        self.n_samples = n
        np.maximum(self._max, q, out=self._max)
        np.minimum(self._min, q, out=self._min)
        b = self.values
        if n <= self.warmup_samples:
            # reset to min(0, running mean), the mean as (sequential sum)/n
            self._sum += q
            np.divide(self._sum, n, out=b)
            np.minimum(b, 0.0, out=b)
        # if q > b: b += min(α (q − b), Δ_max); else unchanged. Δ_max ≥ 0, so clamping the
        # increment at 0 first gives exactly that without a branch.
        step = q - b
        np.maximum(step, 0.0, out=step)
        step *= self.alpha
        step_max = self._max - self._min
        step_max *= 1.0 / min(n, self.step_ratio)
        np.minimum(step, step_max, out=step)
        b += step
        return b

    def _warmup_block(self, block: NDArray[np.float64]) -> None:
        """Feed k ≤ (warm-up samples left) samples in one vectorised pass.

        During the warm-up b is reset before every update, so only the last sample's update
        matters: b = min(0, mean_n) stepped once towards that sample with Δ_max of all n samples.
        The running sum is accumulated sequentially (cumulative sum), as `update` does.
        """
        n = self.n_samples + len(block)
        self.n_samples = n
        np.maximum(self._max, block.max(axis=0), out=self._max)
        np.minimum(self._min, block.min(axis=0), out=self._min)
        self._sum = np.cumsum(np.vstack([self._sum, block]), axis=0)[-1]
        b = self.values
        np.divide(self._sum, n, out=b)
        np.minimum(b, 0.0, out=b)
        step = block[-1] - b
        np.maximum(step, 0.0, out=step)
        step *= self.alpha
        step_max = self._max - self._min
        step_max *= 1.0 / min(n, self.step_ratio)
        np.minimum(step, step_max, out=step)
        b += step

    def update_many(
        self, q: ArrayLike, chunk: int | None = None, dense_per_round: float | None = None
    ) -> NDArray[np.float64]:
        """Feed (n, k) samples in order; bit-identical boundaries to n calls to `update`.

        The warm-up samples are one vectorised pass (`_warmup_block`). After the warm-up the
        boundaries only increase, so a sample at or below the boundary at the start of a chunk
        of `chunk` samples (default `CHUNK_PER_CHANNEL` × channels) cannot move it later in
        that chunk: only
        the samples above it are stepped through, in time order per channel, with the running
        max/min taken by cumulative reductions. Smaller chunks find fewer such candidates (the
        boundaries are fresher) at a higher fixed cost per chunk; the result does not depend on
        the chunk size. `dense_per_round` (default `DENSE_PER_ROUND`; `math.inf`: always
        candidate by candidate) picks how a chunk's candidates are stepped; speed only.
        """
        chunk = self.CHUNK_PER_CHANNEL * len(self.values) if chunk is None else int(chunk)
        dense = self.DENSE_PER_ROUND if dense_per_round is None else dense_per_round
        if chunk < 1:
            raise HullError(f"update_many: 'chunk' must be >= 1, got {chunk}")
        q = np.asarray(q, dtype=float).reshape(-1, len(self.values))
        start = 0
        left = self.warmup_samples - self.n_samples
        if left > 0 and len(q):
            start = min(left, len(q))
            self._warmup_block(q[:start])
        b = self.values
        alpha, ratio = self.alpha, self.step_ratio
        for c0 in range(start, len(q), chunk):
            block = q[c0 : c0 + chunk]
            n0 = self.n_samples
            mask = block > b[None, :]
            if mask.any():
                cmax = np.maximum.accumulate(np.vstack([self._max, block]), axis=0)[1:]
                cmin = np.minimum.accumulate(np.vstack([self._min, block]), axis=0)[1:]
                counts = n0 + 1 + np.arange(len(block))
                inv = 1.0 / np.minimum(counts, ratio)
                cols, rows = np.nonzero(mask.T)  # per channel, in time order
                qv = block[rows, cols]
                smax = (cmax[rows, cols] - cmin[rows, cols]) * inv[rows]
                counts_j = np.bincount(cols, minlength=len(b))
                n_rounds = int(counts_j.max())
                if len(rows) > dense * n_rounds:
                    # dense: step all channels at once, the r-th candidate of each per round
                    # (padding q = −inf, Δ_max = 0 leaves b unchanged)
                    first = np.concatenate([[0], np.cumsum(counts_j)[:-1]])
                    rank = np.arange(len(rows)) - first[cols]
                    qq = np.full((n_rounds, len(b)), -np.inf)
                    ss = np.zeros((n_rounds, len(b)))
                    qq[rank, cols] = qv
                    ss[rank, cols] = smax
                    step = np.empty_like(b)
                    for r in range(n_rounds):
                        np.subtract(qq[r], b, out=step)
                        np.maximum(step, 0.0, out=step)
                        step *= alpha
                        np.minimum(step, ss[r], out=step)
                        b += step
                else:
                    # sparse: plain floats, candidate by candidate
                    bl = b.tolist()
                    for r_q, r_s, j in zip(qv.tolist(), smax.tolist(), cols.tolist(),
                                           strict=True):
                        bj = bl[j]
                        if r_q > bj:
                            bl[j] = bj + min((r_q - bj) * alpha, r_s)
                    b[:] = bl
                self._max = cmax[-1].copy()
                self._min = cmin[-1].copy()
            else:
                np.maximum(self._max, block.max(axis=0), out=self._max)
                np.minimum(self._min, block.min(axis=0), out=self._min)
            self.n_samples = n0 + len(block)
        return b

    @property
    def running_max(self) -> NDArray[np.float64]:
        """Largest value seen per channel (−inf before any sample)."""
        return self._max.copy()

    @property
    def state_nbytes(self) -> int:
        """Bytes of filter state (constant: independent of the number of samples)."""
        return sum(a.nbytes for a in (self.values, self._max, self._min, self._sum))


class ScalarBoundaryFilter:
    """`BoundaryFilter` for one channel, in plain floats (the hand cone's θ filter); the same
    float operations per sample, so the same values as a one-channel `BoundaryFilter`."""

    def __init__(self, alpha: float, step_ratio: int, warmup_samples: int):
        self.alpha = float(alpha)
        self.step_ratio = int(step_ratio)
        self.warmup_samples = int(warmup_samples)
        self.value = 0.0
        self._max = -math.inf
        self._min = math.inf
        self._sum = 0.0
        self.n_samples = 0

    def update(self, q: float) -> float:
        """Feed one value; returns the updated boundary."""
        n = self.n_samples + 1
        self.n_samples = n
        if q > self._max:
            self._max = q
        if q < self._min:
            self._min = q
        if n <= self.warmup_samples:
            self._sum += q
            self.value = min(self._sum / n, 0.0)
        if q > self.value:
            step_max = (self._max - self._min) * (1.0 / min(n, self.step_ratio))
            self.value += min((q - self.value) * self.alpha, step_max)
        return self.value


@dataclass(frozen=True)
class HullEstimate:
    """A convex polygon as rows A p ≤ b (unit outward normals, sorted by angle) and vertices.

    normals: (k, 2) unit outward normals; offsets: (k,) b; angles: (k,) normal angles in
    [0, 2π); vertices: (k, 2) CCW, vertex i is where row i−1 meets row i. Units of the points.
    """

    normals: NDArray[np.float64]
    offsets: NDArray[np.float64]
    angles: NDArray[np.float64]
    vertices: NDArray[np.float64]

    @property
    def n_edges(self) -> int:
        """Number of edges (= rows = vertices)."""
        return len(self.offsets)

    def area(self) -> float:
        """Polygon area (units²)."""
        return polygon_area(self.vertices)


@dataclass(frozen=True)
class HullStages:
    """Every intermediate of one rebuild, for the App. A step-by-step figure.

    directions/offsets: the m supporting lines n̂_j·p = b_j; internal: the first internal polygon;
    star: the second internal polygon (None when the first had fewer than 5 vertices and the
    star step was skipped); curvature: γ_k per edge of the polygon the selection ran on;
    selected: indices of its kept edges; estimate: the final polygon (None when fewer than three
    edges were kept or their intersection is unbounded/empty).
    """

    directions: NDArray[np.float64]
    offsets: NDArray[np.float64]
    internal: HullEstimate | None
    star: HullEstimate | None
    curvature: NDArray[np.float64]
    selected: NDArray[np.int64]
    estimate: HullEstimate | None


def _wrap_2pi(a: NDArray[np.float64] | float) -> NDArray[np.float64]:
    return np.mod(a, _TWO_PI)


def _hpi(
    th_in: list[float], b_in: list[float], rel_tol: float, keep_touching: bool
) -> tuple[list[float], list[float], list[float], list[float], list[tuple[float, float]]] | None:
    """The half-plane walk on plain floats (angles already wrapped to [0, 2π)).

    Returns (angles, offsets, normal x, normal y, vertices) of the kept rows, vertex k where
    row k−1 meets row k; None when empty, unbounded or degenerate. For the 16–64 lines of
    App. A plain floats are several times faster than numpy calls on tiny arrays.
    """
    k = len(th_in)
    if k < 3:
        return None
    order = sorted(range(k), key=lambda i: (th_in[i], b_in[i]))  # by angle, tighter first
    th: list[float] = []
    b: list[float] = []
    for i in order:
        # parallel duplicates: keep the first (smallest b) of each run of equal angles
        if th and abs(th_in[i] - th[-1]) <= 1e-12:
            continue
        th.append(th_in[i])
        b.append(b_in[i])
    if len(th) > 1 and abs(th[-1] - th[0] - _TWO_PI) < 1e-12 and not b[-1] < b[0]:
        th.pop()
        b.pop()
    nx = [math.cos(a) for a in th]
    ny = [math.sin(a) for a in th]
    scale = max(1.0, max(abs(v) for v in b))
    tol = rel_tol * scale
    # p violates (or, unless keep_touching, lies on) line i: the previous boundary is redundant
    margin = tol if keep_touching else -tol

    def meet(i: int, j: int) -> tuple[float, float] | None:
        det = nx[i] * ny[j] - ny[i] * nx[j]
        if abs(det) < 1e-14:
            return None
        return ((b[i] * ny[j] - b[j] * ny[i]) / det, (nx[i] * b[j] - nx[j] * b[i]) / det)

    dq: deque[int] = deque()
    pts: deque[tuple[float, float]] = deque()  # pts[k] = meet(dq[k], dq[k+1])
    for i in range(len(th)):
        ni, mi, bi = nx[i], ny[i], b[i] + margin
        while len(dq) >= 2 and ni * pts[-1][0] + mi * pts[-1][1] > bi:
            dq.pop()
            pts.pop()
        while len(dq) >= 2 and ni * pts[0][0] + mi * pts[0][1] > bi:
            dq.popleft()
            pts.popleft()
        if dq:
            if th[i] - th[dq[-1]] >= math.pi - 1e-12:
                return None  # unbounded between these two normals
            p = meet(dq[-1], i)
            if p is None:
                return None
            pts.append(p)
        dq.append(i)
    while len(dq) >= 3 and nx[dq[0]] * pts[-1][0] + ny[dq[0]] * pts[-1][1] > b[dq[0]] + margin:
        dq.pop()
        pts.pop()
    while len(dq) >= 3 and nx[dq[-1]] * pts[0][0] + ny[dq[-1]] * pts[0][1] > b[dq[-1]] + margin:
        dq.popleft()
        pts.popleft()
    if len(dq) < 3:
        return None
    if th[dq[0]] + _TWO_PI - th[dq[-1]] >= math.pi - 1e-12:
        return None
    last = meet(dq[-1], dq[0])
    if last is None:
        return None
    verts = [last, *pts]
    # the walk closes on garbage when the intersection is empty. Linear-time check: the closed
    # chain of kept rows (normals sorted, every gap < π, so they turn once around) is a convex
    # polygon iff no edge has negative length; then each dropped line need only be tested at
    # its support vertex, the vertex between the kept rows its normal lies between.
    lim = 1e3 * tol
    nk = len(dq)
    for k in range(nk):
        r = dq[k]
        ax, ay = verts[k]
        bx, by = verts[(k + 1) % nk]
        if nx[r] * (by - ay) - ny[r] * (bx - ax) < -lim:  # t̂ = (−n_y, n_x)
            return None
    p = 0
    for i in range(len(th)):
        while p < nk and dq[p] < i:
            p += 1
        if p < nk and dq[p] == i:
            continue
        vx, vy = verts[p % nk]
        if nx[i] * vx + ny[i] * vy > b[i] + lim:
            return None
    if _area(verts) <= tol * tol:
        return None
    return ([th[i] for i in dq], [b[i] for i in dq], [nx[i] for i in dq], [ny[i] for i in dq],
            verts)


def _area(verts: list[tuple[float, float]]) -> float:
    """Shoelace area of a polygon given as a list of (x, y) floats."""
    s = 0.0
    px, py = verts[-1]
    for x, y in verts:
        s += px * y - x * py
        px, py = x, y
    return 0.5 * s


def _estimate(
    walk: tuple[list[float], list[float], list[float], list[float], list[tuple[float, float]]],
) -> HullEstimate:
    th, b, nx, ny, verts = walk
    return HullEstimate(
        normals=np.array([nx, ny]).T.copy(),
        offsets=np.array(b),
        angles=np.array(th),
        vertices=np.array(verts, dtype=float).reshape(-1, 2),
    )


def halfplane_intersection(
    angles: ArrayLike, offsets: ArrayLike, rel_tol: float = 1e-9, keep_touching: bool = False
) -> HullEstimate | None:
    """Intersect the half-planes (cos θ, sin θ)·p ≤ b by a linear walk over sorted angles.

    The angles need not be sorted (they are sorted once, O(k log k)); the walk itself is the
    linear-time deque sweep. Parallel duplicates are dropped (the tighter one is kept). Lines
    that only touch the region at a vertex are dropped too, unless `keep_touching`: then they
    stay as zero-length edges, so that a corner that many supporting lines pass through (e.g.
    the origin added to the ground-cone points) keeps one vertex per line — the "cluster" the
    star step relies on. Returns None when the intersection is empty, unbounded (a gap of π or
    more between consecutive kept normals) or degenerate (zero area).
    """
    th = np.asarray(angles, dtype=float)
    b = np.asarray(offsets, dtype=float)
    if th.shape != b.shape or th.ndim != 1:
        raise HullError("halfplane_intersection: angles and offsets must be 1-D and equal length")
    if len(th) < 3 or not (np.all(np.isfinite(th)) and np.all(np.isfinite(b))):
        return None
    walk = _hpi(_wrap_2pi(th).tolist(), b.tolist(), rel_tol, keep_touching)
    return None if walk is None else _estimate(walk)


def polygon_halfplanes(vertices: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Outward normal angles and offsets of the edges V_k→V_{k+1} of a CCW polygon."""
    v = np.asarray(vertices, dtype=float)
    d = np.roll(v, -1, axis=0) - v
    ang = _wrap_2pi(np.arctan2(-d[:, 0], d[:, 1]))  # direction rotated by −90°
    off = np.cos(ang) * v[:, 0] + np.sin(ang) * v[:, 1]
    return ang, off


def polygon_area(vertices: ArrayLike) -> float:
    """Signed area (shoelace; > 0 for CCW) of a polygon given as (k, 2) vertices."""
    v = np.asarray(vertices, dtype=float)
    if len(v) < 3:
        return 0.0
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def clip_polygon(vertices: ArrayLike, normals: ArrayLike, offsets: ArrayLike) -> np.ndarray:
    """Clip a convex polygon by the half-planes normals·p ≤ offsets (Sutherland–Hodgman).

    Returns the (possibly empty, shape (0, 2)) clipped polygon, CCW if the input was.
    """
    poly = [(float(x), float(y)) for x, y in np.asarray(vertices, dtype=float).reshape(-1, 2)]
    rows = np.asarray(normals, dtype=float).reshape(-1, 2).tolist()
    for (nx, ny), c in zip(rows, np.asarray(offsets, dtype=float).reshape(-1).tolist(),
                           strict=True):
        if not poly:
            break
        out = []
        k = len(poly)
        for i in range(k):
            px, py = poly[i]
            qx, qy = poly[(i + 1) % k]
            sp = nx * px + ny * py - c
            sq = nx * qx + ny * qy - c
            if sp <= 0:
                out.append((px, py))
            if (sp < 0 < sq) or (sq < 0 < sp):
                r = sp / (sp - sq)
                out.append((px + (qx - px) * r, py + (qy - py) * r))
        poly = out
    return np.array(poly, dtype=float).reshape(-1, 2)


def exact_hull(points: ArrayLike) -> np.ndarray:
    """Vertices (CCW) of the exact convex hull of (n, 2) points (scipy Qhull).

    Raises `HullError` when the points are fewer than three or collinear.
    """
    from scipy.spatial import ConvexHull, QhullError

    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 3:
        raise HullError("exact_hull: need at least three 2-D points")
    try:
        hull = ConvexHull(p)
    except QhullError as exc:
        raise HullError(f"exact_hull: degenerate point set ({str(exc).splitlines()[0]})") from None
    return p[hull.vertices]  # Qhull lists 2-D hull vertices counter-clockwise


class OnlineHullEstimator:
    """The App. A hull estimator: `add(point)` per sample, `build()` when a polygon is wanted."""

    def __init__(self, params: HullParams | None = None):
        self.params = params or HullParams()
        self.params.validate()
        m = self.params.n_directions
        self.angles = _TWO_PI * np.arange(m) / m
        self._cos = np.cos(self.angles)
        self._sin = np.sin(self.angles)
        self.directions = np.column_stack([self._cos, self._sin])
        self.filter = BoundaryFilter(
            m, self.params.alpha, self.params.step_ratio, self.params.warmup_samples
        )

    @property
    def n_samples(self) -> int:
        """Number of points fed so far."""
        return self.filter.n_samples

    @property
    def offsets(self) -> NDArray[np.float64]:
        """Current supporting-line offsets b_j (copy), one per direction."""
        return self.filter.values.copy()

    def add(self, point: ArrayLike) -> None:
        """Feed one point (x, y)."""
        x, y = np.asarray(point, dtype=float).reshape(2)
        self.filter.update(self._cos * x + self._sin * y)

    def add_many(
        self, points: ArrayLike, chunk: int | None = None, dense_per_round: float | None = None
    ) -> None:
        """Feed (n, 2) points in order: bit-identical boundaries to n calls to `add`, much
        faster. q = n̂_j·p is the same element-wise x·cos θ_j + y·sin θ_j in both (no matrix
        product, whose summation order may differ); `chunk`: see `BoundaryFilter.update_many`
        (default 4 × directions) and `dense_per_round`: see `BoundaryFilter.update_many`; they
        change the speed, not the result."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        q = p[:, :1] * self._cos + p[:, 1:] * self._sin
        self.filter.update_many(q, chunk=chunk, dense_per_round=dense_per_round)

    def build(self, floor: float | None = None) -> HullEstimate | None:
        """The current estimate (None while no bounded polygon with three edges exists).

        floor: when given, offsets are raised to at least this value first — `floor=0` adds
        the origin to the point set (its support value is 0 in every direction).
        """
        return self.build_stages(floor).estimate

    def build_stages(self, floor: float | None = None) -> HullStages:
        """`build` with every intermediate kept (see `HullStages`)."""
        b = self.filter.values.copy()
        if floor is not None:
            b = np.maximum(b, floor)
        return build_from_offsets(self.angles, b, self.params.curvature_threshold)


def _curvature_floats(th: list[float], verts: list[tuple[float, float]]) -> list[float]:
    """γ_k = 2π·(l_k/P)/(θ_{k+1} − θ_{k−1}) − 1 per edge k (row k runs from vertex k to k+1)."""
    k = len(th)
    lengths = [
        math.hypot(verts[(i + 1) % k][0] - verts[i][0], verts[(i + 1) % k][1] - verts[i][1])
        for i in range(k)
    ]
    perim = sum(lengths)
    out = []
    for i in range(k):
        span = (th[(i + 1) % k] - th[i - 1]) % _TWO_PI
        if span <= 0.0:
            span = _TWO_PI  # k = 3 edge case: θ_{k+1} ≡ θ_{k−1} mod 2π
        out.append(_TWO_PI * (lengths[i] / perim) / span - 1.0)
    return out


def _curvature(poly: HullEstimate) -> NDArray[np.float64]:
    """γ_k per edge of `poly` (see `_curvature_floats`)."""
    return np.array(_curvature_floats(poly.angles.tolist(), [tuple(v) for v in
                                                             poly.vertices.tolist()]))


def _select_floats(gamma: list[float], threshold: float) -> list[int]:
    """Indices of strict cyclic local maxima of γ above the threshold."""
    k = len(gamma)
    return [i for i in range(k)
            if gamma[i] > gamma[i - 1] and gamma[i] > gamma[(i + 1) % k] and gamma[i] > threshold]


def _select_edges(gamma: NDArray[np.float64], threshold: float) -> NDArray[np.int64]:
    """Indices of strict cyclic local maxima of γ above the threshold."""
    return np.array(_select_floats(np.asarray(gamma, dtype=float).tolist(), threshold),
                    dtype=np.int64)


def build_from_offsets(
    angles: NDArray[np.float64], offsets: NDArray[np.float64], curvature_threshold: float = 0.0
) -> HullStages:
    """The App. A polygon steps on given supporting lines (cos θ_j, sin θ_j)·p ≤ b_j.

    Runs on plain floats (the polygons have at most m edges); only the returned stages are
    numpy arrays.
    """
    empty = np.zeros(0, dtype=np.int64)
    th_all = np.asarray(angles, dtype=float)
    b_all = np.asarray(offsets, dtype=float)
    if not (np.all(np.isfinite(th_all)) and np.all(np.isfinite(b_all))):
        return HullStages(angles, offsets, None, None, np.zeros(0), empty, None)
    internal = _hpi(_wrap_2pi(th_all).tolist(), b_all.tolist(), 1e-9, True)
    if internal is None:
        return HullStages(angles, offsets, None, None, np.zeros(0), empty, None)
    star = None
    base = internal
    verts = internal[4]
    k = len(verts)
    if k >= 5:
        scale = 1e-9 * max(1.0, max(max(abs(x), abs(y)) for x, y in verts))
        c_th: list[float] = []
        c_b: list[float] = []
        for i in range(k):
            vx, vy = verts[i]
            dx = verts[(i + 2) % k][0] - vx  # chord V_i → V_{i+2}
            dy = verts[(i + 2) % k][1] - vy
            if math.hypot(dx, dy) <= scale:
                continue  # coincident ends: no line
            a = math.atan2(-dx, dy) % _TWO_PI
            c_th.append(a)
            c_b.append(math.cos(a) * vx + math.sin(a) * vy)
        star = _hpi(c_th, c_b, 1e-9, False)
        if star is not None:
            base = star
    gamma = _curvature_floats(base[0], base[4])
    sel = _select_floats(gamma, curvature_threshold)
    estimate = None
    if len(sel) >= 3:
        est = _hpi([base[0][i] for i in sel], [base[1][i] for i in sel], 1e-9, False)
        estimate = None if est is None else _estimate(est)
    return HullStages(
        angles,
        offsets,
        _estimate(internal),
        None if star is None else _estimate(star),
        np.array(gamma),
        np.array(sel, dtype=np.int64),
        estimate,
    )
