"""Friction figures (matplotlib object API, no pyplot state, Agg-safe): Fig. 5-4 style cones and
the App. A step-by-step figure.

- `hand_cone_figure`: F_t (vertical) against F_n (horizontal) [N], hand components of the wrench
  by the hand on the object, with the estimated boundaries F_t = ±μ_h F_n.
- `ground_cone_figure`: F_y against F_x [N] in the plane frame P, with the estimated hull, its
  "slides +x"/"slides −x"/lift-off rows and, when known, the true cone |F_x| ≤ μ_g (m g − F_y).
- Measured wrenches are coloured by the true contact mode when given: stick grey, slide blue
  (thesis Fig. 5-4); without truth, by the estimated mode (said in the legend).
- `hull_steps_figure`: supporting lines, internal polygon, star and its internal polygon,
  inverse curvature with the kept edges, final estimate next to the exact hull (App. A).
- `cone_figures_from_archive`: both cone figures from a results archive's time series and its
  friction report (used by `ccr_replay.report.build`).
- `save_figure`: PNG or SVG by suffix, written to a temporary file then renamed.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from ccr_replay.model.hull import HullStages, exact_hull

__all__ = [
    "SLIDE_COLOUR",
    "STICK_COLOUR",
    "cone_figures_from_archive",
    "ground_cone_figure",
    "hand_cone_figure",
    "hull_steps_figure",
    "save_figure",
]

STICK_COLOUR = "0.6"
SLIDE_COLOUR = "#1f5fbf"
_BOUND_COLOUR = "black"
_TRUE_COLOUR = "#d04a02"
_MAX_POINTS = 20000


def _thin(mask_len: int, max_points: int = _MAX_POINTS) -> np.ndarray:
    """Indices of at most `max_points` evenly spread samples."""
    if mask_len <= max_points:
        return np.arange(mask_len)
    return np.linspace(0, mask_len - 1, max_points).astype(int)


def _scatter_by_mode(ax, x, y, slide, truth_label: str) -> None:
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    idx = _thin(len(x))
    x, y = x[idx], y[idx]
    if slide is None:
        ax.scatter(x, y, s=3, c=STICK_COLOUR, lw=0, label="measured")
        return
    sl = np.asarray(slide, dtype=bool)[idx]
    ax.scatter(x[~sl], y[~sl], s=3, c=STICK_COLOUR, lw=0, label=f"stick ({truth_label})")
    ax.scatter(x[sl], y[sl], s=3, c=SLIDE_COLOUR, lw=0, label=f"slide ({truth_label})")


def _finish(ax, xlabel: str, ylabel: str, title: str | None) -> None:
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, lw=0.3, alpha=0.5)
    if title:
        ax.set_title(title)
    ax.legend(loc="best", fontsize=7, markerscale=3)


def hand_cone_figure(
    f_normal: ArrayLike,
    f_tangent: ArrayLike,
    mu_hand: float,
    slide: ArrayLike | None = None,
    *,
    mu_true: float | None = None,
    truth_label: str = "true",
    title: str | None = "Hand friction cone",
) -> Figure:
    """Fig. 5-4 style hand cone: F_t vs F_n [N] with F_t = ±μ_h F_n (estimate, solid) and the
    true cone (dashed) when `mu_true` is given. `slide`: per-sample bool (True = sliding)."""
    fig = Figure(figsize=(5.0, 4.2), layout="constrained")
    ax = fig.add_subplot()
    fn = np.asarray(f_normal, dtype=float)
    _scatter_by_mode(ax, fn, f_tangent, slide, truth_label)
    top = max(float(np.nanmax(fn)) if len(fn) else 1.0, 1.0) * 1.05
    xs = np.array([0.0, top])
    ax.plot(xs, mu_hand * xs, color=_BOUND_COLOUR, lw=1.2, label=f"estimate μ_h = {mu_hand:.3f}")
    ax.plot(xs, -mu_hand * xs, color=_BOUND_COLOUR, lw=1.2)
    if mu_true is not None and math.isfinite(mu_true):
        ax.plot(xs, mu_true * xs, "--", color=_TRUE_COLOUR, lw=1.0,
                label=f"true μ_h = {mu_true:.3f}")
        ax.plot(xs, -mu_true * xs, "--", color=_TRUE_COLOUR, lw=1.0)
    ax.set_xlim(min(0.0, float(np.nanmin(fn)) if len(fn) else 0.0), top)
    _finish(ax, "F_n [N]", "F_t [N]", title)
    return fig


def _line_in_box(a: np.ndarray, b: float, box: tuple[float, float, float, float]):
    """Segment of the line a·p = b inside the box (x0, x1, y0, y1), or None."""
    x0, x1, y0, y1 = box
    pts = []
    if abs(a[1]) > 1e-12:
        for x in (x0, x1):
            y = (b - a[0] * x) / a[1]
            if y0 <= y <= y1:
                pts.append((x, y))
    if abs(a[0]) > 1e-12:
        for y in (y0, y1):
            x = (b - a[1] * y) / a[0]
            if x0 <= x <= x1:
                pts.append((x, y))
    if len(pts) < 2:
        return None
    pts = np.array(pts)
    return pts[[int(np.argmin(pts[:, 0] + pts[:, 1])), int(np.argmax(pts[:, 0] + pts[:, 1]))]]


def _closed(poly: np.ndarray) -> np.ndarray:
    return np.vstack([poly, poly[:1]])


def ground_cone_figure(
    f_x: ArrayLike,
    f_y: ArrayLike,
    polygon: ArrayLike | None,
    rows: Mapping[str, ArrayLike] | None = None,
    slide: ArrayLike | None = None,
    *,
    mu_true: float | None = None,
    weight_true: float | None = None,
    truth_label: str = "true",
    title: str | None = "Ground friction cone",
) -> Figure:
    """Fig. 5-4 style ground cone: F_y vs F_x [N] in P.

    polygon: the estimated hull (k, 2) or None (prior only). rows: optional mapping with
    a_pos, b_pos, a_neg, b_neg, a_lift, b_lift (rows over (F_x, F_y[, τ])), drawn as lines.
    The true cone |F_x| ≤ μ_g (W − F_y) is dashed when `mu_true` and `weight_true` (m g) are given.
    """
    fig = Figure(figsize=(5.0, 4.2), layout="constrained")
    ax = fig.add_subplot()
    fx = np.asarray(f_x, dtype=float)
    fy = np.asarray(f_y, dtype=float)
    _scatter_by_mode(ax, fx, fy, slide, truth_label)
    xs = [fx, [0.0]]
    ys = [fy, [0.0]]
    if polygon is not None and len(polygon):
        poly = np.asarray(polygon, dtype=float)
        xs.append(poly[:, 0])
        ys.append(poly[:, 1])
    xall, yall = np.concatenate(xs), np.concatenate(ys)
    span = max(float(np.nanmax(xall) - np.nanmin(xall)), float(np.nanmax(yall) - np.nanmin(yall)),
               1.0)
    box = (float(np.nanmin(xall)) - 0.15 * span, float(np.nanmax(xall)) + 0.15 * span,
           float(np.nanmin(yall)) - 0.15 * span, float(np.nanmax(yall)) + 0.15 * span)
    if polygon is not None and len(polygon):
        ax.plot(*_closed(np.asarray(polygon, dtype=float)).T, color=_BOUND_COLOUR, lw=1.6,
                label="estimated hull")
    if rows:
        styles = {"pos": ("#1f9e3a", "slides +x rows"), "neg": ("#8a2be2", "slides −x rows"),
                  "lift": ("0.3", "lift-off row")}
        for key, (colour, label) in styles.items():
            b = np.asarray(rows.get(f"b_{key}", []), dtype=float).reshape(-1)
            if len(b) == 0:
                continue
            a = np.asarray(rows.get(f"a_{key}", []), dtype=float).reshape(len(b), -1)
            first = True
            for ak, bk in zip(a, b, strict=False):
                seg = _line_in_box(ak[:2], float(bk), box)
                if seg is not None:
                    ax.plot(seg[:, 0], seg[:, 1], ":", color=colour, lw=1.0,
                            label=label if first else None)
                    first = False
    if mu_true is not None and weight_true is not None and math.isfinite(mu_true):
        yb = np.array([box[2], weight_true])
        ax.plot(mu_true * (weight_true - yb), yb, "--", color=_TRUE_COLOUR, lw=1.0,
                label=f"true cone μ_g = {mu_true:.2f}, mg = {weight_true:.2f} N")
        ax.plot(-mu_true * (weight_true - yb), yb, "--", color=_TRUE_COLOUR, lw=1.0)
    ax.set_xlim(box[0], box[1])
    ax.set_ylim(box[2], box[3])
    ax.set_aspect("equal", adjustable="box")
    _finish(ax, "F_x [N]", "F_y [N]", title)
    return fig


def hull_steps_figure(
    points: ArrayLike,
    stages: HullStages,
    *,
    title: str | None = "App. A hull estimator, step by step",
) -> Figure:
    """App. A step-by-step figure (Figs. A-4..A-6): 2×3 panels on the same points.

    1 supporting lines n̂_j·p = b_j; 2 internal polygon; 3 star chords and their internal
    polygon; 4 inverse curvature γ_k against the edge normal angle, kept edges marked;
    5 kept edges and the final estimate; 6 estimate and exact hull (scipy) over the points.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    idx = _thin(len(pts), 5000)
    fig = Figure(figsize=(12.0, 7.5), layout="constrained")
    axes = fig.subplots(2, 3)
    lo = pts.min(axis=0) if len(pts) else np.array([-1.0, -1.0])
    hi = pts.max(axis=0) if len(pts) else np.array([1.0, 1.0])
    pad = 0.25 * float(np.max(hi - lo) or 1.0)
    box = (lo[0] - pad, hi[0] + pad, lo[1] - pad, hi[1] + pad)

    def base(ax, name: str) -> None:
        ax.scatter(pts[idx, 0], pts[idx, 1], s=2, c=STICK_COLOUR, lw=0)
        ax.set_xlim(box[0], box[1])
        ax.set_ylim(box[2], box[3])
        ax.set_aspect("equal", adjustable="box")
        ax.set_title(name, fontsize=9)

    ax = axes[0, 0]
    base(ax, f"1. supporting lines ({len(stages.offsets)} directions)")
    for th, b in zip(stages.directions, stages.offsets, strict=True):
        seg = _line_in_box(np.array([math.cos(th), math.sin(th)]), float(b), box)
        if seg is not None:
            ax.plot(seg[:, 0], seg[:, 1], color=SLIDE_COLOUR, lw=0.5)
    ax = axes[0, 1]
    base(ax, "2. internal polygon")
    if stages.internal is not None:
        ax.plot(*_closed(stages.internal.vertices).T, "k-", lw=1.0)
        ax.plot(*stages.internal.vertices.T, "k.", ms=3)
    ax = axes[0, 2]
    base(ax, "3. star and its internal polygon")
    if stages.internal is not None:
        v = stages.internal.vertices
        for i in range(len(v)):
            j = (i + 2) % len(v)
            ax.plot([v[i, 0], v[j, 0]], [v[i, 1], v[j, 1]], color=SLIDE_COLOUR, lw=0.4)
    if stages.star is not None:
        ax.plot(*_closed(stages.star.vertices).T, "k-", lw=1.2)
    ax = axes[1, 0]
    ax.set_title("4. inverse curvature γ_k, kept edges", fontsize=9)
    basis = stages.star if stages.star is not None else stages.internal
    if basis is not None and len(stages.curvature):
        ang = np.degrees(basis.angles)
        ax.plot(ang, stages.curvature, ".-", color=STICK_COLOUR, lw=0.8, ms=3)
        sel = stages.selected
        ax.plot(ang[sel], stages.curvature[sel], "o", color=SLIDE_COLOUR, ms=5, label="kept")
        ax.axhline(0.0, color="k", lw=0.5)
        ax.legend(fontsize=7)
    ax.set_xlabel("edge normal angle [deg]")
    ax.set_ylabel("γ_k [-]")
    ax = axes[1, 1]
    base(ax, "5. kept edges and estimate")
    if basis is not None:
        for k in stages.selected:
            seg = _line_in_box(basis.normals[k], float(basis.offsets[k]), box)
            if seg is not None:
                ax.plot(seg[:, 0], seg[:, 1], ":", color=SLIDE_COLOUR, lw=1.0)
    if stages.estimate is not None:
        ax.plot(*_closed(stages.estimate.vertices).T, "k-", lw=1.6)
    ax = axes[1, 2]
    base(ax, "6. estimate vs exact hull")
    if len(pts) >= 3:
        try:
            ex = exact_hull(pts)
            ax.plot(*_closed(ex).T, "--", color=_TRUE_COLOUR, lw=1.0, label="exact hull")
        except Exception:  # degenerate point sets have no exact hull to draw
            pass
    if stages.estimate is not None:
        ax.plot(*_closed(stages.estimate.vertices).T, "k-", lw=1.6,
                label=f"estimate ({stages.estimate.n_edges} edges)")
    ax.legend(fontsize=7, loc="best")
    if title:
        fig.suptitle(title)
    return fig


def _slide_mask(ts: pd.DataFrame, contact: str) -> tuple[np.ndarray | None, str]:
    for col, label in ((f"oracle_{contact}_mode", "true"), (f"gt_{contact}_mode", "GT"),
                       (f"fr_{contact}_mode", "estimated")):
        if col in ts.columns:
            return ts[col].astype(str).str.startswith("slide").to_numpy(), label
    return None, ""


def cone_figures_from_archive(
    timeseries: pd.DataFrame, friction: Mapping[str, Any]
) -> list[tuple[str, Figure]]:
    """Both Fig. 5-4 style cones from an archive's time series (columns f_normal, f_tangent,
    f_x, f_y; optional oracle_/gt_/fr_ hand/ground modes, oracle_mu_hand, oracle_mu_ground,
    oracle_mass) and its friction report (mu_hand, ground_polygon, ground_rows)."""
    ts = timeseries
    out: list[tuple[str, Figure]] = []

    def med(col: str) -> float | None:
        if col not in ts.columns:
            return None
        v = pd.to_numeric(ts[col], errors="coerce").to_numpy(dtype=float)
        return float(np.nanmedian(v)) if np.isfinite(v).any() else None

    if {"f_normal", "f_tangent"} <= set(ts.columns) and friction.get("mu_hand") is not None:
        contact = ts["f_normal"].to_numpy(dtype=float) > 0.0
        slide, label = _slide_mask(ts, "hand")
        out.append(("hand_cone", hand_cone_figure(
            ts["f_normal"].to_numpy(dtype=float)[contact],
            ts["f_tangent"].to_numpy(dtype=float)[contact],
            float(friction["mu_hand"]),
            None if slide is None else slide[contact],
            mu_true=med("oracle_mu_hand"), truth_label=label or "true")))
    if {"f_x", "f_y"} <= set(ts.columns):
        slide, label = _slide_mask(ts, "ground")
        mass = med("oracle_mass")
        poly = friction.get("ground_polygon")
        out.append(("ground_cone", ground_cone_figure(
            ts["f_x"].to_numpy(dtype=float), ts["f_y"].to_numpy(dtype=float),
            None if poly is None else np.asarray(poly, dtype=float),
            friction.get("ground_rows"), slide,
            mu_true=med("oracle_mu_ground"),
            weight_true=None if mass is None else mass * 9.81, truth_label=label or "true")))
    return out


def save_figure(fig: Figure, path: str | Path, dpi: int = 110) -> Path:
    """Write `fig` to `path` (format from the suffix: .png, .svg, .pdf) via a temp + rename."""
    path = Path(path)
    fmt = path.suffix.lstrip(".").lower() or "png"
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=f".{fmt}", dir=path.parent)
    os.close(fd)
    try:
        fig.savefig(tmp, format=fmt, dpi=dpi)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
