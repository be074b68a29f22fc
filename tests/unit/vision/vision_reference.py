"""A faithful, simple reference implementation of the App. B heuristic, in plain Python loops.

It follows the algorithm as stated in `ccr_replay/vision/heuristic.py` step by step, with lists,
sets and Python floats instead of array operations. The random numbers come from the same numpy
generator with the same calls (the draws are the algorithm's input, not its logic), and the
hull is the model's online estimator fed one point at a time (`OnlineHullEstimator.add`). The
fast implementation must return the same accepted points and vertices.
"""

from __future__ import annotations

import math
import statistics

import numpy as np

from ccr_replay.model.hull import OnlineHullEstimator
from ccr_replay.vision.hull_adapter import hull_params
from ccr_replay.vision.params import VisionParams


def _fill(pix, seed, nh, nw, stride, radius, thr2):
    """Seeds and wave-by-wave flood fill from one seed pixel; returns (seeds, seed_ok, state,
    mean)."""
    su, sv = seed
    seeds = []
    for i in range(nh):
        for j in range(nw):
            du = j * stride - su
            dv = i * stride - sv
            if du * du + dv * dv <= radius * radius:
                seeds.append((i, j))
    if not seeds:
        j = min(max(math.floor(su / stride + 0.5), 0), nw - 1)
        i = min(max(math.floor(sv / stride + 0.5), 0), nh - 1)
        seeds = [(i, j)]

    def colour(i: int, j: int) -> list[int]:
        return pix[i * stride][j * stride]

    med = [statistics.median(colour(i, j)[k] for i, j in seeds) for k in range(3)]
    state: dict[tuple[int, int], int] = {}  # 1 accepted, 2 rejected
    seed_ok = []
    for p in seeds:
        ok = _dist2(colour(*p), med) <= thr2
        seed_ok.append(ok)
        state[p] = 1 if ok else 2
    wave = [p for p, ok in zip(seeds, seed_ok, strict=True) if ok]
    total = [0, 0, 0]
    for p in wave:
        c = colour(*p)
        for k in range(3):
            total[k] += c[k]
    count = len(wave)
    if count == 0:
        return seeds, seed_ok, state, None
    mean = [total[k] / count for k in range(3)]
    # breadth-first flood fill, one wave at a time, mean updated after each wave
    while wave:
        candidates = set()
        for i, j in wave:
            for ni, nj in ((i - 1, j), (i + 1, j), (i, j - 1), (i, j + 1)):
                if 0 <= ni < nh and 0 <= nj < nw and (ni, nj) not in state:
                    candidates.add((ni, nj))
        next_wave = []
        for p in sorted(candidates):
            if _dist2(colour(*p), mean) <= thr2:
                state[p] = 1
                next_wave.append(p)
            else:
                state[p] = 2
        for p in next_wave:
            c = colour(*p)
            for k in range(3):
                total[k] += c[k]
        count += len(next_wave)
        mean = [total[k] / count for k in range(3)]
        wave = next_wave
    return seeds, seed_ok, state, mean


def _merge_split_face(pix, blob, mean, nh, nw, stride, thr2, steps) -> list:
    """Same-colour components (4-connected, not reaching the border) within `steps` lattice
    steps (Manhattan) of the blob join it; returns the sorted accepted points."""
    same = {
        (i, j)
        for i in range(nh)
        for j in range(nw)
        if (i, j) not in blob and _dist2(pix[i * stride][j * stride], mean) <= thr2
    }
    near = set()
    for i, j in blob:
        for di in range(-steps, steps + 1):
            for dj in range(-(steps - abs(di)), steps - abs(di) + 1):
                near.add((i + di, j + dj))
    merged = set(blob)
    seen = set()
    for start in sorted(same):
        if start in seen:
            continue
        comp, queue = [start], [start]
        seen.add(start)
        while queue:
            i, j = queue.pop()
            for p in ((i - 1, j), (i + 1, j), (i, j - 1), (i, j + 1)):
                if p in same and p not in seen:
                    seen.add(p)
                    comp.append(p)
                    queue.append(p)
        border = any(i in (0, nh - 1) or j in (0, nw - 1) for i, j in comp)
        if not border and any(p in near for p in comp):
            merged.update(comp)
    return sorted(merged)


def _dist2(c, m) -> float:
    d0, d1, d2 = c[0] - m[0], c[1] - m[1], c[2] - m[2]
    return d0 * d0 + d1 * d1 + d2 * d2


def _confirmed(blob, stride, palm_px, touch, min_area_px) -> bool:
    """Three lattice points of the blob within `touch` of the palm segment, or enough area."""
    if palm_px is not None:
        (ax, ay), (bx, by) = [(float(u), float(v)) for u, v in palm_px]
        dx, dy = bx - ax, by - ay
        dd = dx * dx + dy * dy
        near = 0
        for i, j in blob:
            px, py = j * stride - ax, i * stride - ay
            t = 0.0 if dd == 0.0 else min(max((px * dx + py * dy) / dd, 0.0), 1.0)
            ex, ey = px - t * dx, py - t * dy
            if math.sqrt(ex * ex + ey * ey) <= touch:
                near += 1
        if near >= 3:
            return True
    return min_area_px is not None and len(blob) * stride * stride >= min_area_px


def reference_heuristic(
    image: np.ndarray,
    seed_px,
    params: VisionParams | None = None,
    palm_px=None,
    min_area_px: float | None = None,
) -> dict:
    """Run the heuristic; returns a dict of plain lists (same fields as `HeuristicResult`).

    seed_px: one seed pixel or a list of candidates (the largest valid blob wins, ties: the
    first; a candidate whose nearest lattice point lies in an earlier blob is skipped; with no
    valid blob the first candidate's blob goes on, and fails).
    """
    params = params or VisionParams()
    h, w = image.shape[:2]
    pix = image.tolist()  # pix[y][x] = [b, g, r]
    scale = w / params.reference_width_px
    stride = max(1, round(params.lattice_stride_px * scale))
    radius = params.seed_radius_px * scale
    thr2 = params.color_distance * params.color_distance
    cands = np.asarray(seed_px, dtype=float).reshape(-1, 2).tolist()
    out: dict = {"stride": stride, "failure": None}
    nh = (h - 1) // stride + 1
    nw = (w - 1) // stride + 1
    touch = params.palm_touch_px * scale
    best = None
    first = None
    covered: set = set()
    for su, sv in cands:
        if not (-0.5 <= su < w - 0.5 and -0.5 <= sv < h - 0.5):
            continue
        near = (
            min(max(math.floor(sv / stride + 0.5), 0), nh - 1),
            min(max(math.floor(su / stride + 0.5), 0), nw - 1),
        )
        if near in covered:
            continue
        seeds, seed_ok, state, mean = _fill(pix, (su, sv), nh, nw, stride, radius, thr2)
        blob = {p for p, s in state.items() if s == 1}
        covered |= blob
        touches = any(i in (0, nh - 1) or j in (0, nw - 1) for i, j in blob)
        valid = len(blob) >= max(1, params.min_blob_points) and not (
            params.reject_border_blobs and touches
        )
        entry = (len(blob), (su, sv), seeds, seed_ok, state, mean)
        if first is None:
            first = entry
        if valid and (best is None or len(blob) > best[0]):
            best = entry
        if valid and _confirmed(blob, stride, palm_px, touch, min_area_px):
            best = entry
            break
    if first is None:
        out["failure"] = "seed_off_image"
        return out
    _, seed, seeds, seed_ok, state, mean = best if best is not None else first
    out["seed_px"] = seed
    out["seed_points"] = [(j * stride, i * stride) for i, j in seeds]
    out["seed_accepted"] = seed_ok
    if mean is None:
        out["failure"] = "occluded"
        out["lattice_points"] = []
        return out

    accepted = sorted(p for p, s in state.items() if s == 1)
    if best is not None and params.merge_gap_steps > 0:
        accepted = _merge_split_face(
            pix, set(accepted), mean, nh, nw, stride, thr2, params.merge_gap_steps
        )
    out["lattice_points"] = [(j * stride, i * stride) for i, j in accepted]
    out["blob_mean_bgr"] = mean
    if len(accepted) < max(1, params.min_blob_points):
        out["failure"] = "occluded"
        return out
    cu = sum(j * stride for i, j in accepted) / len(accepted)
    cv = sum(i * stride for i, j in accepted) / len(accepted)
    out["centroid_px"] = [cu, cv]
    if params.reject_border_blobs and any(
        i in (0, nh - 1) or j in (0, nw - 1) for i, j in accepted
    ):
        out["failure"] = "occluded"
        return out

    # outside: unaccepted lattice points connected to the lattice border through unaccepted
    # points (breadth-first search); holes in the blob are not outside
    acc_set = set(accepted)
    outside = set()
    queue = []
    for i in range(nh):
        for j in range(nw):
            if (i in (0, nh - 1) or j in (0, nw - 1)) and (i, j) not in acc_set:
                outside.add((i, j))
                queue.append((i, j))
    while queue:
        i, j = queue.pop()
        for ni, nj in ((i - 1, j), (i + 1, j), (i, j - 1), (i, j + 1)):
            p = (ni, nj)
            if 0 <= ni < nh and 0 <= nj < nw and p not in acc_set and p not in outside:
                outside.add(p)
                queue.append(p)
    boundary = []
    for i, j in accepted:
        for ni, nj in ((i - 1, j), (i + 1, j), (i, j - 1), (i, j + 1)):
            if 0 <= ni < nh and 0 <= nj < nw and (ni, nj) in outside:
                boundary.append((j * stride, i * stride))
                break
    out["boundary_points"] = boundary
    if not boundary:
        out["failure"] = "no_boundary"
        return out

    # random tests near the boundary on the full-resolution image
    nb = len(boundary)
    rng = np.random.default_rng(params.rng_seed)
    picks = (
        rng.integers(0, nb, size=params.random_picks).tolist() if params.random_picks > 0 else []
    )
    idx = picks + [k for k in range(nb) for _ in range(params.tests_per_boundary_point)]
    rs = (rng.random(len(idx)) * stride).tolist()
    ss = ((rng.random(len(idx)) - 0.5) * stride).tolist()
    tests, test_ok = [], []
    for k, r, s in zip(idx, rs, ss, strict=True):
        bx, by = float(boundary[k][0]), float(boundary[k][1])
        du, dv = bx - cu, by - cv
        norm = math.sqrt(du * du + dv * dv)
        ux, uy = (1.0, 0.0) if norm == 0.0 else (du / norm, dv / norm)
        px = math.floor(bx + r * ux + s * -uy + 0.5)
        py = math.floor(by + r * uy + s * ux + 0.5)
        tests.append((px, py))
        test_ok.append(0 <= px < w and 0 <= py < h and _dist2(pix[py][px], mean) <= thr2)
    out["test_points"] = tests
    out["test_accepted"] = test_ok

    # hull: boundary points then accepted tests, relative to the centroid, one at a time
    hull_pts = [(float(x), float(y)) for x, y in boundary]
    hull_pts += [(float(x), float(y)) for (x, y), ok in zip(tests, test_ok, strict=True) if ok]
    est = OnlineHullEstimator(hull_params(params))
    for x, y in hull_pts:
        est.add((x - cu, y - cv))
    poly = est.build()
    if poly is None or len(poly.vertices) < 3:
        out["failure"] = "degenerate_hull"
        return out
    polygon = [(x + cu, y + cv) for x, y in poly.vertices.tolist()]
    out["polygon_px"] = polygon
    area2 = 0.0
    for k in range(len(polygon)):
        (x0, y0), (x1, y1) = polygon[k], polygon[(k + 1) % len(polygon)]
        area2 += x0 * y1 - x1 * y0
    if abs(area2) / 2 < params.min_hull_area_px2 * scale * scale:
        out["failure"] = "degenerate_hull"
    return out
