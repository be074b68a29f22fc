"""The App. B vision heuristic on one image: seed → sparse flood fill → boundary → random tests →
App. A hull → polygon in pixels (thesis App. B; DESIGN §7).

The algorithm, exactly (the reference implementation in `tests/unit/vision/vision_reference.py`
follows the same steps with plain Python loops; both must agree point for point):

1. Lattice: the pixels (x, y) = (jδ, iδ), i, j ≥ 0, inside the image (δ = scaled stride).
2. Seeds: the lattice points within `seed_radius` of the seed pixel (raster order); if there are
   none, the lattice point nearest to it (with several candidate seed pixels, steps 2–3 run per
   candidate and the largest blob wins, see `run_heuristic`). Their per-channel median colour
   m₀; the seeds within the colour distance of m₀ start the blob (robust to a seed disk
   straddling a tag or an edge).
3. Flood fill, breadth first, one level (wave) at a time: the 4-neighbours at ±δ of the last
   wave that were never tested are tested against the blob's running mean colour (sum / count
   of all accepted lattice colours so far); accepted ones form the next wave; every point is
   tested once. The running mean is updated after each wave, so that the result does not depend
   on the order of points within a wave.
3b. Split faces: same-colour components within `merge_gap_steps` lattice steps of the blob
   join it (see `merge_split_face`).
4. Boundary: accepted points with at least one in-image 4-neighbour outside the blob, i.e.
   unaccepted and 4-connected through unaccepted points to the lattice border (raster order).
   The rims of holes (the tag) are not boundary: they are inside a convex object.
5. Random tests on the full-resolution image: boundary indices = 100 uniform picks, then each
   boundary index 6 times; per test, r ~ U[0, δ) outward (unit vector from the blob centroid —
   the mean of the accepted lattice positions — to the boundary point) and s ~ U[−δ/2, δ/2)
   sideways (that vector turned +90°); the pixel floor(b + r·û + s·v̂ + ½). A test is accepted
   when the pixel is in the image and its colour is within the colour distance of the final
   blob mean. One fresh `numpy.random.default_rng(rng_seed)` per image draws, in this order,
   the picks (`integers(0, B, size=picks)`), r (`random(N)`·δ), s (`(random(N) − ½)`·δ).
6. Hull: the boundary points and then the accepted tests, relative to the blob centroid, are
   fed in this order to the App. A hull estimator (`ccr_replay.model.hull`) with the vision
   settings; its polygon plus the centroid is the object outline in pixels.

Colour distances are compared squared, d² = Σ_c (colour_c − mean_c)² ≤ distance², in float64.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import cv2
import numpy as np
from scipy import ndimage

from ccr_replay.vision.errors import VisionError
from ccr_replay.vision.hull_adapter import fit_hull_px
from ccr_replay.vision.params import VisionParams

__all__ = [
    "FAILURE_KINDS",
    "HeuristicResult",
    "boundary_lattice_points",
    "flood_fill",
    "merge_split_face",
    "random_tests",
    "run_heuristic",
    "seed_lattice_points",
]

#: Per-frame failure kinds ("no estimate" for that frame), counted by the estimator:
#: no_seed — no palm contact and no previous estimate to seed from;
#: seed_off_image — the seed pixel is outside the image (or behind the camera);
#: occluded — the seed does not sit on a visible object face (blob smaller than
#:   `min_blob_points`), or the blob reaches the image border (object clipped or fill leaked);
#: no_boundary — the blob has no boundary lattice point;
#: degenerate_hull — the hull has fewer than 3 vertices or a tiny area, or does not back-project.
FAILURE_KINDS = ("no_seed", "seed_off_image", "occluded", "no_boundary", "degenerate_hull")


@dataclass(frozen=True)
class HeuristicResult:
    """Everything the heuristic computed on one image (pixels: u right, v down, centres at ints).

    Attributes:
        stride: lattice stride δ [px].
        seed_px: seed pixel (u, v).
        seed_points: (S, 2) int seed lattice points; `seed_accepted` (S,) which started the blob.
        lattice_points: (M, 2) int accepted lattice points (the flood-filled blob), raster order.
        blob_mean_bgr: (3,) final running mean colour of the blob.
        centroid_px: (2,) mean of the accepted lattice positions.
        boundary_points: (B, 2) int boundary lattice points, raster order.
        test_points: (N, 2) int random test pixels (may lie outside the image).
        test_accepted: (N,) bool.
        hull_points: (K, 2) float points fed to the hull estimator (absolute pixels).
        polygon_px: (V, 2) hull polygon [px] (empty on failure before the hull).
        failure: None, or one of `FAILURE_KINDS`.
    """

    stride: int
    seed_px: np.ndarray
    seed_points: np.ndarray
    seed_accepted: np.ndarray
    lattice_points: np.ndarray
    blob_mean_bgr: np.ndarray
    centroid_px: np.ndarray
    boundary_points: np.ndarray
    test_points: np.ndarray
    test_accepted: np.ndarray
    hull_points: np.ndarray
    polygon_px: np.ndarray
    failure: str | None

    @property
    def ok(self) -> bool:
        """True when a polygon was found."""
        return self.failure is None


_EMPTY_I = np.zeros((0, 2), dtype=np.int64)
_TOUCH_POINTS = 3
_EMPTY_F = np.zeros((0, 2), dtype=float)


def _check_image(image: np.ndarray) -> None:
    if not isinstance(image, np.ndarray) or image.dtype != np.uint8:
        raise VisionError("vision: image must be a uint8 numpy array (BGR)")
    if image.ndim != 3 or image.shape[2] != 3 or image.shape[0] < 2 or image.shape[1] < 2:
        raise VisionError(f"vision: image must be H×W×3 BGR, got shape {image.shape}")


def seed_lattice_points(
    seed_px: tuple[float, float], shape: tuple[int, int], stride: int, radius: float
) -> np.ndarray:
    """(S, 2) int lattice points within `radius` of `seed_px`, raster order (step 2)."""
    h, w = shape
    nh = (h - 1) // stride + 1
    nw = (w - 1) // stride + 1
    su, sv = float(seed_px[0]), float(seed_px[1])
    i0 = max(0, int(np.ceil((sv - radius) / stride)))
    i1 = min(nh - 1, int(np.floor((sv + radius) / stride)))
    j0 = max(0, int(np.ceil((su - radius) / stride)))
    j1 = min(nw - 1, int(np.floor((su + radius) / stride)))
    pts = []
    r2 = radius * radius
    if i0 <= i1 and j0 <= j1:
        ii, jj = np.mgrid[i0 : i1 + 1, j0 : j1 + 1]
        x = jj.ravel() * stride
        y = ii.ravel() * stride
        du = x - su
        dv = y - sv
        keep = du * du + dv * dv <= r2
        pts = np.column_stack([x[keep], y[keep]]).astype(np.int64)
        if len(pts):
            return pts
    j = min(max(int(np.floor(su / stride + 0.5)), 0), nw - 1)
    i = min(max(int(np.floor(sv / stride + 0.5)), 0), nh - 1)
    return np.array([[j * stride, i * stride]], dtype=np.int64)


@functools.lru_cache(maxsize=8)
def _padded_state(nh: int, nw: int) -> bytes:
    """Flood-fill state template over the lattice padded by one point on each side
    (row-major, width nw + 2): 0 untested inside, 2 ("tested, rejected") on the padding, so that
    the 4-neighbours p ± 1, p ± (nw + 2) of an inside point need no bounds check."""
    st = np.full((nh + 2, nw + 2), 2, dtype=np.uint8)
    st[1:-1, 1:-1] = 0
    return st.tobytes()


class _Lattice:
    """The lattice colours of one image: `u8` (nh, nw, 3) uint8 BGR (raster order), `padded`
    the same as bytes padded by one black point on each side (width nw + 2, 3 bytes a point),
    `flat` (nh·nw, 3) float64 (computed on first use)."""

    __slots__ = ("_flat", "nh", "nw", "padded", "u8")

    def __init__(self, image: np.ndarray, stride: int):
        h, w = image.shape[:2]
        nh = (h - 1) // stride + 1
        nw = (w - 1) // stride + 1
        if stride > 1 and nh * stride == h and nw * stride == w:
            # nearest-neighbour decimation by an exact integer factor picks pixel (jδ, iδ):
            # the same values as image[::δ, ::δ], about twice as fast as the strided copy
            u8 = cv2.resize(image, (nw, nh), interpolation=cv2.INTER_NEAREST)
        else:
            u8 = np.ascontiguousarray(image[::stride, ::stride])
        self.u8 = u8
        self.nh, self.nw = nh, nw
        pad = np.zeros((nh + 2, nw + 2, 3), dtype=np.uint8)
        pad[1:-1, 1:-1] = u8
        self.padded = pad.tobytes()
        self._flat: np.ndarray | None = None

    @property
    def flat(self) -> np.ndarray:
        """(nh·nw, 3) float64 BGR colours, raster order."""
        if self._flat is None:
            self._flat = self.u8.reshape(-1, 3).astype(np.float64)
        return self._flat


def flood_fill(
    image: np.ndarray,
    seeds: np.ndarray,
    stride: int,
    distance: float,
    lattice: _Lattice | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Steps 2–3: the wave-by-wave sparse flood fill.

    lattice: `_Lattice(image, stride)` when already computed (several seeds).
    Returns (accepted mask over the lattice (nh, nw) bool, seed_accepted (S,) bool,
    final blob mean colour (3,) float64 — NaN when no seed was accepted).

    A blob has a few hundred lattice points tested over tens of waves, so the fill runs on
    plain ints and floats over a padded byte lattice: numpy's fixed cost per call would
    dominate (same float operations as the reference: d² = d₀² + d₁² + d₂², d = colour − mean;
    the sums are exact integers, the mean their correctly rounded quotient).
    """
    lat = lattice if lattice is not None else _Lattice(image, stride)
    nh, nw = lat.nh, lat.nw
    wp = nw + 2
    thr2 = float(distance) * float(distance)
    col = lat.padded
    st = bytearray(_padded_state(nh, nw))  # 0 untested, 1 accepted, 2 rejected, 3 queued
    si = seeds[:, 1] // stride
    sj = seeds[:, 0] // stride
    seed_col = lat.u8[si, sj].astype(np.float64)
    med = np.median(seed_col, axis=0)
    seed_ok = np.square(seed_col - med).sum(axis=1) <= thr2
    pidx = ((si + 1) * wp + sj + 1).tolist()
    wave = []
    t0 = t1 = t2 = 0
    for p in pidx:
        st[p] = 2
    for p, ok in zip(pidx, seed_ok.tolist(), strict=True):
        if ok:
            st[p] = 1
            wave.append(p)
            o = 3 * p
            t0 += col[o]
            t1 += col[o + 1]
            t2 += col[o + 2]
    count = len(wave)
    if count == 0:
        return np.zeros((nh, nw), dtype=bool), seed_ok, np.full(3, np.nan)
    m0, m1, m2 = t0 / count, t1 / count, t2 / count
    while wave:
        cands = []
        for p in wave:
            for q in (p - wp, p + wp, p - 1, p + 1):
                if st[q] == 0:
                    st[q] = 3
                    cands.append(q)
        wave = []
        for q in cands:
            o = 3 * q
            c0 = col[o]
            c1 = col[o + 1]
            c2 = col[o + 2]
            d0 = c0 - m0
            d1 = c1 - m1
            d2 = c2 - m2
            if d0 * d0 + d1 * d1 + d2 * d2 <= thr2:
                st[q] = 1
                wave.append(q)
                t0 += c0
                t1 += c1
                t2 += c2
            else:
                st[q] = 2
        if wave:
            count += len(wave)
            m0, m1, m2 = t0 / count, t1 / count, t2 / count
    state = np.frombuffer(bytes(st), dtype=np.uint8).reshape(nh + 2, wp)[1:-1, 1:-1]
    return state == 1, seed_ok, np.array([m0, m1, m2])


def _dilate4(mask: np.ndarray, steps: int) -> np.ndarray:
    """`mask` grown by `steps` 4-neighbour steps (Manhattan), within its own extent."""
    grown = mask.copy()
    for _ in range(steps):
        g = grown.copy()
        g[1:, :] |= grown[:-1, :]
        g[:-1, :] |= grown[1:, :]
        g[:, 1:] |= grown[:, :-1]
        g[:, :-1] |= grown[:, 1:]
        grown = g
    return grown


def _bbox(mask: np.ndarray, margin: int) -> tuple[slice, slice] | None:
    """Rows and columns of the mask's bounding box grown by `margin`, clipped to the mask."""
    rows = np.flatnonzero(mask.any(axis=1))
    if rows.size == 0:
        return None
    cols = np.flatnonzero(mask.any(axis=0))
    nh, nw = mask.shape
    return (slice(max(int(rows[0]) - margin, 0), min(int(rows[-1]) + margin + 1, nh)),
            slice(max(int(cols[0]) - margin, 0), min(int(cols[-1]) + margin + 1, nw)))


def merge_split_face(
    mask: np.ndarray,
    lattice: _Lattice,
    mean: np.ndarray,
    distance: float,
    steps: int,
) -> np.ndarray:
    """Step 3b: add to the blob every 4-connected component of lattice points within the colour
    distance of the blob's final mean that comes within `steps` lattice steps (Manhattan) of
    the blob and does not reach the lattice border.

    A large tag can split the face: the lattice cannot pass strips narrower than about δ
    between the tag's quiet zone and the object's edges (a 15 cm triangle with a 45 mm tag).
    """
    nh, nw = lattice.nh, lattice.nw
    thr2 = float(distance) * float(distance)
    box = _bbox(mask, steps)
    if box is None:
        return mask
    # the blob grown by `steps` lies inside its bounding box grown by `steps`
    sub = mask[box]
    grown_sub = _dilate4(sub, steps)
    # fast exit (same result): no same-colour point in the ring around the blob
    d = lattice.u8[box][grown_sub & ~sub].astype(np.float64) - mean
    if not np.any(np.square(d, out=d).sum(axis=1) <= thr2):
        return mask
    grown = np.zeros_like(mask)
    grown[box] = grown_sub
    d = lattice.flat - mean
    col = (np.square(d, out=d).sum(axis=1) <= thr2).reshape(nh, nw)
    labels, n = ndimage.label(col & ~mask)
    if n == 0:
        return mask
    near = np.zeros(n + 1, dtype=bool)
    near[labels[grown]] = True
    for edge in (labels[0], labels[-1], labels[:, 0], labels[:, -1]):
        near[edge] = False
    near[0] = False
    return mask | near[labels]


def boundary_lattice_points(mask: np.ndarray, stride: int) -> np.ndarray:
    """Step 4: (B, 2) int accepted lattice points with an in-image 4-neighbour outside the
    blob — unaccepted and 4-connected through unaccepted points to the lattice border. Holes
    (the tag, a highlight) are inside a convex object: their rims are not boundary.

    Computed on the blob's bounding box grown by one point (clipped to the lattice): every
    point outside the box is unaccepted and connected to the border outside the box, so an
    unaccepted point in the box reaches the lattice border iff it reaches the box's edge.
    """
    box = _bbox(mask, 1)
    if box is None:
        return _EMPTY_I
    sub = mask[box]
    labels, n = ndimage.label(~sub)  # 4-connected components of the unaccepted points
    exterior = np.zeros(n + 1, dtype=bool)
    for edge in (labels[0], labels[-1], labels[:, 0], labels[:, -1]):
        exterior[edge] = True
    exterior[0] = False  # label 0: accepted points
    outside = exterior[labels]
    out = np.zeros_like(sub)
    out[1:, :] |= outside[:-1, :]
    out[:-1, :] |= outside[1:, :]
    out[:, 1:] |= outside[:, :-1]
    out[:, :-1] |= outside[:, 1:]
    out &= sub
    i, j = np.nonzero(out)
    i += box[0].start
    j += box[1].start
    return np.column_stack([j * stride, i * stride]).astype(np.int64)


def random_tests(
    image: np.ndarray,
    boundary: np.ndarray,
    centroid: np.ndarray,
    mean: np.ndarray,
    stride: int,
    distance: float,
    picks: int,
    per_point: int,
    rng_seed: int,
) -> tuple[np.ndarray, np.ndarray]:
    """Step 5: (N, 2) int test pixels and (N,) bool acceptance."""
    nb = len(boundary)
    rng = np.random.default_rng(rng_seed)
    pick = rng.integers(0, nb, size=picks) if picks > 0 else np.zeros(0, dtype=np.int64)
    idx = np.concatenate([pick, np.repeat(np.arange(nb), per_point)])
    n = idx.size
    r = rng.random(n) * stride
    s = (rng.random(n) - 0.5) * stride
    b = boundary[idx].astype(float)
    du = b[:, 0] - centroid[0]
    dv = b[:, 1] - centroid[1]
    norm = np.sqrt(du * du + dv * dv)
    zero = norm == 0.0
    safe = np.where(zero, 1.0, norm)
    ux = np.where(zero, 1.0, du / safe)
    uy = np.where(zero, 0.0, dv / safe)
    px = np.floor(b[:, 0] + r * ux + s * -uy + 0.5).astype(np.int64)
    py = np.floor(b[:, 1] + r * uy + s * ux + 0.5).astype(np.int64)
    h, w = image.shape[:2]
    inside = (px >= 0) & (px < w) & (py >= 0) & (py < h)
    acc = np.zeros(n, dtype=bool)
    if np.any(inside):
        c = image[py[inside], px[inside]].astype(np.int64)
        acc[inside] = np.square(c - mean).sum(axis=1) <= float(distance) * float(distance)
    return np.column_stack([px, py]), acc


def _touches_border(mask: np.ndarray) -> bool:
    return bool(mask[0].any() or mask[-1].any() or mask[:, 0].any() or mask[:, -1].any())


def _in_image(seed: np.ndarray, h: int, w: int) -> bool:
    return bool(
        np.all(np.isfinite(seed)) and -0.5 <= seed[0] < w - 0.5 and -0.5 <= seed[1] < h - 0.5
    )


def _segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances [px] of (N, 2) points to the segment a–b."""
    dx, dy = float(b[0] - a[0]), float(b[1] - a[1])
    dd = dx * dx + dy * dy
    px = points[:, 0] - float(a[0])
    py = points[:, 1] - float(a[1])
    t = np.zeros(len(points)) if dd == 0.0 else np.clip((px * dx + py * dy) / dd, 0.0, 1.0)
    ex = px - t * dx
    ey = py - t * dy
    return np.sqrt(ex * ex + ey * ey)


def _confirmed(
    mask: np.ndarray,
    stride: int,
    size: int,
    palm: np.ndarray | None,
    touch: float,
    min_area_px: float | None,
) -> bool:
    """Whether a valid blob is certainly the object, so that no later candidate is tried:
    it touches the palm segment (at least `_TOUCH_POINTS` lattice points within `touch` px: a
    face along the palm, not the corner of a tag's quiet zone near it), or it covers at least
    `min_area_px` px² (size·δ²). Only an early exit: without it the largest valid blob wins."""
    if palm is not None:
        i, j = np.nonzero(mask)
        pts = np.column_stack([j * stride, i * stride]).astype(float)
        if np.count_nonzero(_segment_distance(pts, palm[0], palm[1]) <= touch) >= _TOUCH_POINTS:
            return True
    return min_area_px is not None and size * stride * stride >= min_area_px


def run_heuristic(
    image: np.ndarray,
    seed_px: tuple[float, float] | np.ndarray,
    params: VisionParams | None = None,
    *,
    palm_px: np.ndarray | None = None,
    min_area_px: float | None = None,
) -> HeuristicResult:
    """Run the App. B heuristic on one BGR uint8 image.

    seed_px: the seed pixel (u, v), or (C, 2) candidate seed pixels in order of preference —
    the App. B seed first, then fall-backs (see `VisionEstimator`). Each candidate in the image
    whose nearest lattice point is not already in an earlier candidate's blob is flood-filled;
    among the valid blobs (at least `min_blob_points`, and not touching the image border when
    `reject_border_blobs`) the one with the most lattice points wins (ties: the earlier); with
    no valid blob the first candidate's blob is reported (and fails). With one candidate this
    is exactly App. B. A seed disk on the object's tag fills only a tag cell or the quiet-zone
    ring, so a fall-back seed on the face beats it.

    Candidates are tried in order and the search stops at the first valid blob that is
    certainly the object: one that touches the palm contact segment `palm_px` ((2, 2) end
    points [px]; within `palm_touch_px`, scaled) — the object touches the palm while F_n > 2 N —
    or covers at least `min_area_px` [px²] (used with the previous estimate's area). So the
    fall-backs cost nothing when the App. B seed is good.

    Never raises for a frame on which nothing is found: the result's `failure` says why.
    Raises `VisionError` only for an unusable image array or parameters.
    """
    params = params or VisionParams()
    _check_image(image)
    h, w = image.shape[:2]
    sp = params.scaled(w)
    stride = sp.stride
    cands = np.atleast_2d(np.asarray(seed_px, dtype=float)).reshape(-1, 2)
    seed = cands[0]

    def fail(kind: str, **kw: object) -> HeuristicResult:
        base: dict[str, object] = dict(
            stride=stride,
            seed_px=seed,
            seed_points=_EMPTY_I,
            seed_accepted=np.zeros(0, dtype=bool),
            lattice_points=_EMPTY_I,
            blob_mean_bgr=np.full(3, np.nan),
            centroid_px=np.full(2, np.nan),
            boundary_points=_EMPTY_I,
            test_points=_EMPTY_I,
            test_accepted=np.zeros(0, dtype=bool),
            hull_points=_EMPTY_F,
            polygon_px=_EMPTY_F,
            failure=kind,
        )
        base.update(kw)
        return HeuristicResult(**base)  # type: ignore[arg-type]

    palm = None if palm_px is None else np.asarray(palm_px, dtype=float).reshape(2, 2)
    touch = params.palm_touch_px * w / params.reference_width_px
    best = None
    first = None
    lattice = None
    covered: np.ndarray | None = None
    for cand in cands:
        if not _in_image(cand, h, w):
            continue
        if covered is not None:
            j = min(int(np.floor(cand[0] / stride + 0.5)), covered.shape[1] - 1)
            i = min(int(np.floor(cand[1] / stride + 0.5)), covered.shape[0] - 1)
            if covered[max(i, 0), max(j, 0)]:
                continue
        seeds = seed_lattice_points((cand[0], cand[1]), (h, w), stride, sp.seed_radius)
        if lattice is None:
            lattice = _Lattice(image, stride)
        mask, seed_ok, mean = flood_fill(
            image, seeds, stride, params.color_distance, lattice=lattice
        )
        size = int(mask.sum())
        covered = mask if covered is None else covered | mask
        valid = size >= max(1, params.min_blob_points) and not (
            params.reject_border_blobs and _touches_border(mask)
        )
        entry = (valid, size, cand, seeds, seed_ok, mask, mean)
        if first is None:
            first = entry
        if valid and (best is None or size > best[1]):
            best = entry
        if valid and _confirmed(mask, stride, size, palm, touch, min_area_px):
            best = entry
            break
    if first is None:
        return fail("seed_off_image")
    _, _, seed, seeds, seed_ok, mask, mean = best if best is not None else first
    if best is not None and params.merge_gap_steps > 0 and lattice is not None:
        mask = merge_split_face(mask, lattice, mean, params.color_distance,
                                params.merge_gap_steps)
    i, j = np.nonzero(mask)
    lattice = np.column_stack([j * stride, i * stride]).astype(np.int64)
    common: dict[str, object] = dict(
        seed_points=seeds, seed_accepted=seed_ok, lattice_points=lattice, blob_mean_bgr=mean
    )
    if len(lattice) < max(1, params.min_blob_points):
        return fail("occluded", **common)
    centroid = lattice.mean(axis=0)
    common["centroid_px"] = centroid
    if params.reject_border_blobs and _touches_border(mask):
        return fail("occluded", **common)
    boundary = boundary_lattice_points(mask, stride)
    common["boundary_points"] = boundary
    if len(boundary) == 0:
        return fail("no_boundary", **common)
    tests, acc = random_tests(
        image,
        boundary,
        centroid,
        mean,
        stride,
        params.color_distance,
        params.random_picks,
        params.tests_per_boundary_point,
        params.rng_seed,
    )
    hull_pts = np.concatenate([boundary.astype(float), tests[acc].astype(float)])
    common.update(test_points=tests, test_accepted=acc, hull_points=hull_pts)
    polygon = fit_hull_px(hull_pts - centroid, params)
    if polygon is None or len(polygon) < 3:
        return fail("degenerate_hull", **common)
    polygon = polygon + centroid
    x, y = polygon[:, 0], polygon[:, 1]
    area = 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))
    if not np.all(np.isfinite(polygon)) or area < sp.min_hull_area:
        return fail("degenerate_hull", polygon_px=polygon, **common)
    return HeuristicResult(
        stride=stride,
        seed_px=seed,
        polygon_px=polygon,
        failure=None,
        **common,  # type: ignore[arg-type]
    )
