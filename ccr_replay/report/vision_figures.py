"""App. B style debug figure of the vision heuristic on one frame (thesis Figs. B-2 to B-7).

Panels over the image: (1) seed lattice points (accepted green, rejected red) and the seed
pixel; (2) the flood-filled lattice; (3) boundary lattice points; (4) random tests near the
boundary (accepted cyan, rejected magenta); (5) the points fed to the hull and the hull
polygon; (6) the final vertices. Pixels: u right, v down, centres at integers.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ccr_replay.vision import HeuristicResult

__all__ = ["vision_debug_figure"]


def _show(ax, image: np.ndarray, title: str) -> None:
    ax.imshow(image[:, :, ::-1], interpolation="nearest")
    ax.set_title(title, fontsize=8)
    ax.set_axis_off()


def _closed(poly: np.ndarray) -> np.ndarray:
    return np.vstack([poly, poly[:1]])


def vision_debug_figure(
    image: np.ndarray, result: HeuristicResult, title: str = "", zoom: bool = True
) -> Figure:
    """Six panels (App. B steps) for one BGR frame and its `HeuristicResult`.

    zoom: crop every panel to the blob's bounding box plus a margin (else the whole image).
    """
    fig = Figure(figsize=(10.5, 7.0), layout="constrained")
    axes = fig.subplots(2, 3).ravel()
    h, w = image.shape[:2]
    pts = [
        p
        for p in (result.lattice_points, result.seed_points, result.polygon_px)
        if p is not None and len(p)
    ]
    if zoom and pts:
        allp = np.vstack(pts).astype(float)
        m = 6 * result.stride
        u0, v0 = np.maximum(allp.min(axis=0) - m, 0)
        u1, v1 = np.minimum(allp.max(axis=0) + m, [w - 1, h - 1])
    else:
        u0, v0, u1, v1 = 0, 0, w - 1, h - 1
    ms = 2.0
    ax = axes[0]
    _show(ax, image, "B-2: seed lattice points")
    sp, sa = result.seed_points, result.seed_accepted
    if len(sp):
        ax.plot(sp[sa, 0], sp[sa, 1], "o", color="lime", ms=3)
        ax.plot(sp[~sa, 0], sp[~sa, 1], "x", color="red", ms=3)
    ax.plot([result.seed_px[0]], [result.seed_px[1]], "+", color="yellow", ms=8)
    ax = axes[1]
    _show(ax, image, f"B-3: flood fill ({len(result.lattice_points)} lattice points)")
    lp = result.lattice_points
    if len(lp):
        ax.plot(lp[:, 0], lp[:, 1], ".", color="lime", ms=ms)
    ax = axes[2]
    _show(ax, image, f"B-4: boundary ({len(result.boundary_points)})")
    bp = result.boundary_points
    if len(bp):
        ax.plot(bp[:, 0], bp[:, 1], ".", color="orange", ms=ms + 1)
    if np.all(np.isfinite(result.centroid_px)):
        ax.plot([result.centroid_px[0]], [result.centroid_px[1]], "+", color="yellow", ms=8)
    ax = axes[3]
    tp, ta = result.test_points, result.test_accepted
    _show(ax, image, f"B-5: random tests ({int(ta.sum())}/{len(ta)} accepted)")
    if len(tp):
        ax.plot(tp[ta, 0], tp[ta, 1], ".", color="cyan", ms=ms)
        ax.plot(tp[~ta, 0], tp[~ta, 1], ".", color="magenta", ms=ms)
    ax = axes[4]
    _show(ax, image, "B-6: hull of accepted samples")
    hp = result.hull_points
    if len(hp):
        ax.plot(hp[:, 0], hp[:, 1], ".", color="cyan", ms=ms)
    if len(result.polygon_px) >= 3:
        c = _closed(result.polygon_px)
        ax.plot(c[:, 0], c[:, 1], "-", color="#49a6e9", lw=1.5)
    ax = axes[5]
    label = "B-7: vertices" if result.ok else f"no estimate: {result.failure}"
    _show(ax, image, label)
    if len(result.polygon_px) >= 3:
        c = _closed(result.polygon_px)
        ax.plot(c[:, 0], c[:, 1], "--", color="#49a6e9", lw=1.2)
        ax.plot(result.polygon_px[:, 0], result.polygon_px[:, 1], "o", mfc="none",
                color="yellow", ms=7, mew=1.5)
    for ax in axes:
        ax.set_xlim(u0, u1)
        ax.set_ylim(v1, v0)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig
