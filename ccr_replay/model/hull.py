"""Online 2D convex hull estimator of the thesis' Appendix A, and the exact hull for comparison.

The estimator keeps, for m fixed directions n̂_j = (cos θ_j, sin θ_j), θ_j = 2πj/m (eq. A.2), an
estimate b_j of the support value max_i n̂_j·r_i of the points seen so far, through the
increase-only low-pass filter of eq. (A.3) with the reference implementation's live details
(DESIGN §6, facts from the thesis authors' public code):

- during the first `warmup_samples` samples (29) the boundary is reset to min(0, running mean of
  q) before the update, the sample itself included;
- then, if q > b_j: b_j += min(α (q − b_j), Δ_max) with Δ_max = (max q − min q)/min(n, ratio),
  where max/min/mean run over all n samples so far (this one included).

Only O(m) numbers are kept, whatever the number of samples (constant memory).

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

    `update(q)` takes one value per channel; `values` are the boundaries b. State: b, running
    max/min/mean and the sample count (constant memory).
    """

    def __init__(self, n_channels: int, alpha: float, step_ratio: int, warmup_samples: int):
        self.alpha = float(alpha)
        self.step_ratio = int(step_ratio)
        self.warmup_samples = int(warmup_samples)
        self.values = np.zeros(n_channels)
        self._max = np.full(n_channels, -np.inf)
        self._min = np.full(n_channels, np.inf)
        self._mean = np.zeros(n_channels)
        self.n_samples = 0

    def update(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """Feed one sample (one value per channel); returns the updated boundaries (a view)."""
        n = self.n_samples + 1
        self.n_samples = n
        np.maximum(self._max, q, out=self._max)
        np.minimum(self._min, q, out=self._min)
        # running mean, as mean_n = mean_{n-1}·(n−1)/n + q/n
        self._mean *= (n - 1) / n
        self._mean += q * (1.0 / n)
        b = self.values
        if n <= self.warmup_samples:
            np.minimum(self._mean, 0.0, out=b)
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

    def update_many(self, q: NDArray[np.float64], chunk: int = 512) -> NDArray[np.float64]:
        """Feed (n, k) samples in order; same boundaries as n calls to `update`.

        After the warm-up the boundaries only increase, so a sample at or below the boundary
        at the start of a chunk cannot move it later in that chunk: only the few samples above
        it are stepped through one by one, with the running max/min taken by cumulative
        reductions. Same arithmetic per step as `update` (the running mean, used only in the
        warm-up, may differ in the last bit).
        """
        q = np.asarray(q, dtype=float).reshape(-1, len(self.values))
        start = 0
        while start < len(q) and self.n_samples < self.warmup_samples:
            self.update(q[start].copy())
            start += 1
        b = self.values
        alpha, ratio = self.alpha, self.step_ratio
        for c0 in range(start, len(q), chunk):
            block = q[c0 : c0 + chunk]
            n0 = self.n_samples
            cmax = np.maximum.accumulate(np.vstack([self._max, block]), axis=0)[1:]
            cmin = np.minimum.accumulate(np.vstack([self._min, block]), axis=0)[1:]
            counts = n0 + 1 + np.arange(len(block))
            inv = 1.0 / np.minimum(counts, ratio)
            rows, cols = np.nonzero(block > b[None, :])
            if len(rows):
                order = np.lexsort((rows, cols))  # per direction, in time order
                rows, cols = rows[order], cols[order]
                qv = block[rows, cols]
                smax = (cmax[rows, cols] - cmin[rows, cols]) * inv[rows]
                counts_j = np.bincount(cols, minlength=len(b))
                n_rounds = int(counts_j.max())
                if len(rows) > 8 * n_rounds:
                    # dense: step all directions at once, the r-th candidate of each per round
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
                            bl[j] = bj + min(alpha * (r_q - bj), r_s)
                    b[:] = bl
            self._max = cmax[-1].copy()
            self._min = cmin[-1].copy()
            n1 = n0 + len(block)
            self._mean = (self._mean * n0 + block.sum(axis=0)) / n1
            self.n_samples = n1
        return b

    @property
    def running_max(self) -> NDArray[np.float64]:
        """Largest value seen per channel (−inf before any sample)."""
        return self._max.copy()


class ScalarBoundaryFilter:
    """`BoundaryFilter` for one channel, in plain floats (the hand cone's θ filter)."""

    def __init__(self, alpha: float, step_ratio: int, warmup_samples: int):
        self.alpha = float(alpha)
        self.step_ratio = int(step_ratio)
        self.warmup_samples = int(warmup_samples)
        self.value = 0.0
        self._max = -math.inf
        self._min = math.inf
        self._mean = 0.0
        self.n_samples = 0

    def update(self, q: float) -> float:
        """Feed one value; returns the updated boundary."""
        n = self.n_samples + 1
        self.n_samples = n
        self._max = max(self._max, q)
        self._min = min(self._min, q)
        self._mean = self._mean * ((n - 1) / n) + q * (1.0 / n)
        if n <= self.warmup_samples:
            self.value = min(self._mean, 0.0)
        if q > self.value:
            step_max = (self._max - self._min) * (1.0 / min(n, self.step_ratio))
            self.value += min(self.alpha * (q - self.value), step_max)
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
    th = _wrap_2pi(np.asarray(angles, dtype=float))
    b = np.asarray(offsets, dtype=float)
    if th.shape != b.shape or th.ndim != 1:
        raise HullError("halfplane_intersection: angles and offsets must be 1-D and equal length")
    if len(th) < 3 or not (np.all(np.isfinite(th)) and np.all(np.isfinite(b))):
        return None
    order = np.lexsort((b, th))  # by angle, then tighter offset first
    th = th[order]
    b = b[order]
    # parallel duplicates: keep the first (smallest b) of each run of equal angles
    keep = np.ones(len(th), dtype=bool)
    keep[1:] = np.abs(np.diff(th)) > 1e-12
    if abs(th[-1] - th[0] - _TWO_PI) < 1e-12 and len(th) > 1:
        keep[-1] = keep[-1] and b[-1] < b[0]
    th = th[keep]
    b = b[keep]
    normals = np.column_stack([np.cos(th), np.sin(th)])
    scale = max(1.0, float(np.max(np.abs(b))))
    tol = rel_tol * scale
    # the walk runs on plain floats: for the 16–64 lines of App. A this is several times
    # faster than per-line numpy calls
    nx = normals[:, 0].tolist()
    ny = normals[:, 1].tolist()
    bl = b.tolist()
    tl = th.tolist()

    def meet(i: int, j: int):
        det = nx[i] * ny[j] - ny[i] * nx[j]
        if abs(det) < 1e-14:
            return None
        return ((bl[i] * ny[j] - bl[j] * ny[i]) / det, (nx[i] * bl[j] - nx[j] * bl[i]) / det)

    # p violates (or, unless keep_touching, lies on) line i: the previous boundary is redundant
    margin = tol if keep_touching else -tol

    def outside(i: int, p) -> bool:
        return nx[i] * p[0] + ny[i] * p[1] > bl[i] + margin

    dq: list[int] = []
    pts: list[tuple[float, float]] = []  # pts[k] = meet(dq[k], dq[k+1])
    for i in range(len(tl)):
        while len(dq) >= 2 and outside(i, pts[-1]):
            dq.pop()
            pts.pop()
        while len(dq) >= 2 and outside(i, pts[0]):
            dq.pop(0)
            pts.pop(0)
        if dq:
            if tl[i] - tl[dq[-1]] >= math.pi - 1e-12:
                return None  # unbounded between these two normals
            p = meet(dq[-1], i)
            if p is None:
                return None
            pts.append(p)
        dq.append(i)
    while len(dq) >= 3 and outside(dq[0], pts[-1]):
        dq.pop()
        pts.pop()
    while len(dq) >= 3 and outside(dq[-1], pts[0]):
        dq.pop(0)
        pts.pop(0)
    if len(dq) < 3:
        return None
    if tl[dq[0]] + _TWO_PI - tl[dq[-1]] >= math.pi - 1e-12:
        return None
    last = meet(dq[-1], dq[0])
    if last is None:
        return None
    # vertex k is where row k−1 meets row k
    verts = np.array([last, *pts], dtype=float)
    if not np.all(normals @ verts.T <= b[:, None] + 1e3 * tol):
        return None  # the walk closed on an empty intersection
    if polygon_area(verts) <= tol * tol:
        return None
    idx = np.asarray(dq)
    return HullEstimate(normals=normals[idx], offsets=b[idx], angles=th[idx], vertices=verts)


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


def _curvature(poly: HullEstimate) -> NDArray[np.float64]:
    """γ_k = 2π·(l_k/P)/(θ_{k+1} − θ_{k−1}) − 1 per edge k (row k runs from vertex k to k+1)."""
    v = poly.vertices
    lengths = np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1)
    perim = float(lengths.sum())
    th = poly.angles
    span = _wrap_2pi(np.roll(th, -1) - np.roll(th, 1))
    span = np.where(span <= 0.0, _TWO_PI, span)  # k = 3 edge case: θ_{k+1} ≡ θ_{k−1} mod 2π
    return _TWO_PI * (lengths / perim) / span - 1.0


def _select_edges(gamma: NDArray[np.float64], threshold: float) -> NDArray[np.int64]:
    """Indices of strict cyclic local maxima of γ above the threshold."""
    prev = np.roll(gamma, 1)
    nxt = np.roll(gamma, -1)
    return np.flatnonzero((gamma > prev) & (gamma > nxt) & (gamma > threshold))


class OnlineHullEstimator:
    """The App. A hull estimator: `add(point)` per sample, `build()` when a polygon is wanted."""

    def __init__(self, params: HullParams | None = None):
        self.params = params or HullParams()
        self.params.validate()
        m = self.params.n_directions
        self.angles = _TWO_PI * np.arange(m) / m
        self.directions = np.column_stack([np.cos(self.angles), np.sin(self.angles)])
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
        p = np.asarray(point, dtype=float)
        self.filter.update(self.directions @ p)

    def add_many(self, points: ArrayLike) -> None:
        """Feed (n, 2) points in order (same boundaries as n calls to `add`, much faster)."""
        q = np.asarray(points, dtype=float).reshape(-1, 2) @ self.directions.T
        self.filter.update_many(q)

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


def build_from_offsets(
    angles: NDArray[np.float64], offsets: NDArray[np.float64], curvature_threshold: float = 0.0
) -> HullStages:
    """The App. A polygon steps on given supporting lines (cos θ_j, sin θ_j)·p ≤ b_j."""
    empty = np.zeros(0, dtype=np.int64)
    internal = halfplane_intersection(angles, offsets, keep_touching=True)
    if internal is None:
        return HullStages(angles, offsets, None, None, np.zeros(0), empty, None)
    star = None
    base = internal
    if internal.n_edges >= 5:
        v = internal.vertices
        chord = np.roll(v, -2, axis=0) - v  # V_i → V_{i+2}
        length = np.hypot(chord[:, 0], chord[:, 1])
        ok = length > 1e-9 * max(1.0, float(np.max(np.abs(v))))  # coincident ends: no line
        ang = _wrap_2pi(np.arctan2(-chord[ok, 0], chord[ok, 1]))
        off = np.cos(ang) * v[ok, 0] + np.sin(ang) * v[ok, 1]
        star = halfplane_intersection(ang, off)
        if star is not None:
            base = star
    gamma = _curvature(base)
    sel = _select_edges(gamma, curvature_threshold)
    estimate = None
    if len(sel) >= 3:
        estimate = halfplane_intersection(base.angles[sel], base.offsets[sel])
    return HullStages(angles, offsets, internal, star, gamma, sel, estimate)
