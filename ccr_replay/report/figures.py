"""Report figures (matplotlib, no pyplot state): Chapter 5 styles of the thesis.

Every function takes plain data (the archive's time series and JSON records) and returns a
`matplotlib.figure.Figure`, or None when the data it needs is absent. Colours follow Fig. 5-3a
and 5-4: ground truth black, estimates blue, commanded intervals grey; sticking grey, sliding
blue. Units on the axes: θ in degrees, s in millimetres, forces in newtons, time in seconds.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.patches import Patch

__all__ = [
    "ESTIMATE_COLOURS",
    "GEOMETRY_COLOURS",
    "MODE_COLOURS",
    "confusion_figure",
    "control_figure",
    "error_boxplot_figure",
    "frames_figure",
    "gt_accuracy_figure",
    "project_plane_points",
    "timeline_figure",
    "timings_figure",
    "traces_figure",
]

GT_COLOUR = "black"
#: Estimate sources and their colours (the first is the thesis' blue).
ESTIMATE_COLOURS: dict[str, str] = {"kin": "#1f5fbf", "vis": "#49a6e9", "fr": "#1f5fbf"}
SHADE = "0.88"
MODE_COLOURS: dict[str, str] = {
    "none": "#f2f2f2",
    "stick": "0.55",
    "slide_positive": "#1f5fbf",
    "slide_negative": "#e07b00",
}
GEOMETRY_COLOURS: dict[str, str] = {"none": "#f2f2f2", "point": "#7a3db8", "flush": "#2a9d57"}
_SOURCE_NAMES = {
    "gt": "ground truth",
    "oracle": "sim oracle",
    "kin": "kinematic estimate",
    "vis": "vision heuristic",
    "fr": "friction estimator",
}
# (quantity, axis label, scale from SI to the plotted unit, command key)
_TRACE_QUANTITIES = (
    ("theta_o", "θ_o [deg]", 180.0 / np.pi, "delta_theta_o"),
    ("s_hand", "s_h [mm]", 1000.0, "delta_s_hand"),
    ("s_ground", "s_g [mm]", 1000.0, "delta_s_ground"),
)


def _fixed_layout(fig: Figure, left: float, right: float, top: float, bottom: float,
                  hspace: float = 0.2, wspace: float = 0.2) -> None:
    """Margins in inches (a fixed layout: one draw per save, unlike constrained layout)."""
    w, h = fig.get_size_inches()
    fig.subplots_adjust(left=left / w, right=1.0 - right / w, top=1.0 - top / h,
                        bottom=bottom / h, hspace=hspace, wspace=wspace)


def source_name(source: str) -> str:
    """Human-readable name of a time-series source prefix."""
    return _SOURCE_NAMES.get(source, source)


def _shade_commands(ax: Any, commands: Sequence[dict[str, Any]], key: str | None) -> None:
    for c in commands:
        t0, t1 = c.get("t_start"), c.get("t_stop")
        if t0 is None or t1 is None:
            continue
        if key is None or abs(float(c.get(key) or 0.0)) > 0.0:
            ax.axvspan(float(t0), float(t1), color=SHADE, lw=0, zorder=0)


def traces_figure(
    ts: pd.DataFrame,
    commands: Sequence[dict[str, Any]],
    truth: str,
    estimates: Sequence[str] = (),
) -> Figure | None:
    """Fig. 5-3a: θ_o, s_h, s_g of `truth` (black) and `estimates` (blue) against time.

    Grey bands mark the commanded intervals of primitives that change that variable.
    """
    rows = [q for q in _TRACE_QUANTITIES if f"{truth}_{q[0]}" in ts.columns]
    if not rows or not np.isfinite(ts[f"{truth}_{rows[0][0]}"].to_numpy(float)).any():
        return None
    fig = Figure(figsize=(8.0, 2.1 * len(rows) + 0.6))
    axes = fig.subplots(len(rows), 1, sharex=True, squeeze=False)[:, 0]
    _fixed_layout(fig, 0.85, 0.2, 0.45, 0.55, hspace=0.12)
    t = ts["t"].to_numpy(float)
    for ax, (q, label, scale, key) in zip(axes, rows, strict=True):
        _shade_commands(ax, commands, key)
        ref = ts[f"{truth}_{q}"].to_numpy(float)
        if q == "theta_o":
            ref = _unwrap_nan(ref)
        ax.plot(t, ref * scale, color=GT_COLOUR, lw=1.2, label=source_name(truth))
        for src in estimates:
            col = f"{src}_{q}"
            if col in ts.columns:
                v = ts[col].to_numpy(float)
                if q == "theta_o":  # drawn on the truth's branch: truth + wrap(est − truth)
                    d = np.mod(v - ref + np.pi, 2 * np.pi) - np.pi
                    v = np.where(np.isfinite(ref), ref + d, _unwrap_nan(v))
                ax.plot(t, v * scale, lw=1.0,
                        color=ESTIMATE_COLOURS.get(src, "#1f5fbf"), label=source_name(src))
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    if commands:
        handles.append(Patch(color=SHADE, label="commanded"))
        labels.append("commanded")
    axes[0].legend(handles, labels, loc="upper left", fontsize=8, ncol=4)
    axes[-1].set_xlabel("t [s]")
    return fig


def _unwrap_nan(a: np.ndarray) -> np.ndarray:
    """Angles [rad] unwrapped over their finite samples (NaN kept), shifted by a multiple of 2π
    so that their median lies in (−π, π]: continuous traces without ±π jumps."""
    out = np.array(a, dtype=float)
    m = np.isfinite(out)
    if m.any():
        out[m] = np.unwrap(out[m])
        k = np.round(np.median(out[m]) / (2 * np.pi))
        out[m] -= 2 * np.pi * k
    return out


def _runs(values: Sequence[object], t: np.ndarray) -> list[tuple[float, float, object]]:
    """Run-length segments (t_start, width, label) of a label sequence sampled at t."""
    out: list[tuple[float, float, object]] = []
    if len(t) == 0:
        return out
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.01
    start = 0
    for i in range(1, len(values) + 1):
        if i == len(values) or values[i] != values[start]:
            t0 = float(t[start])
            t1 = float(t[i]) if i < len(values) else float(t[-1]) + dt
            out.append((t0, t1 - t0, values[start]))
            start = i
    return out


def _clean_labels(col: pd.Series) -> list[object]:
    return [None if (v is None or (isinstance(v, float) and np.isnan(v))) else v for v in col]


def timeline_figure(
    ts: pd.DataFrame,
    rows: Sequence[tuple[str, str]],
    kind: str = "mode",
    commands: Sequence[dict[str, Any]] = (),
) -> Figure | None:
    """Contact-configuration timeline: one stripe per (label, column), coloured by mode/geometry.

    `rows` pairs a stripe label (e.g. "hand · GT") with a time-series column of labels. Blank
    where a source has no value (no GT at that time).
    """
    rows = [(lab, col) for lab, col in rows if col in ts.columns]
    if not rows:
        return None
    colours = MODE_COLOURS if kind == "mode" else GEOMETRY_COLOURS
    fig = Figure(figsize=(8.0, 0.3 * len(rows) + 1.5))
    ax = fig.subplots()
    _fixed_layout(fig, 1.45, 0.2, 0.35, 0.95)
    t = ts["t"].to_numpy(float)
    for k, (_, col) in enumerate(rows):
        y = len(rows) - 1 - k
        for t0, w, lab in _runs(_clean_labels(ts[col]), t):
            if lab is None:
                continue
            ax.broken_barh([(t0, w)], (y - 0.4, 0.8), color=colours.get(str(lab), "red"), lw=0)
    for c in commands:
        if c.get("t_start") is not None:
            ax.axvline(float(c["t_start"]), color="0.3", lw=0.5, ls=":")
    ax.set_yticks(range(len(rows)))
    ax.set_yticklabels([lab for lab, _ in reversed(rows)], fontsize=8)
    ax.set_xlabel("t [s]")
    ax.set_xlim(float(t[0]) if len(t) else 0.0, float(t[-1]) if len(t) else 1.0)
    ax.set_ylim(-0.6, len(rows) - 0.4)
    fig.legend(handles=[Patch(color=v, label=k.replace("_", " ")) for k, v in colours.items()],
               loc="lower center", ncol=len(colours), fontsize=8, frameon=False)
    ax.set_title(f"contact {kind} per contact (dotted: primitive starts)", fontsize=9)
    return fig


def confusion_figure(items: Sequence[tuple[str, dict[str, Any]]]) -> Figure | None:
    """Heat maps of confusion matrices (rows GT, columns estimate), counts annotated.

    `items` pairs a title with a `Confusion.to_dict()` record; the title gets the conservative
    rate P(GT slide | est stick) when it is defined.
    """
    items = [(title, d) for title, d in items if d and d.get("n", 0) > 0]
    if not items:
        return None
    ncol = min(3, len(items))
    nrow = int(np.ceil(len(items) / ncol))
    fig = Figure(figsize=(3.3 * ncol + 0.4, 3.3 * nrow + 0.3))
    axes = np.atleast_1d(fig.subplots(nrow, ncol, squeeze=False)).ravel()
    _fixed_layout(fig, 1.0, 0.15, 0.6, 0.9, hspace=0.75, wspace=0.75)
    for ax in axes[len(items):]:
        ax.set_axis_off()
    for ax, (title, d) in zip(axes, items, strict=False):
        labels = [str(x).replace("slide_", "slide ") for x in d["labels"]]
        m = np.asarray(d["matrix"], dtype=float)
        row = m.sum(axis=1, keepdims=True)
        frac = np.divide(m, row, out=np.zeros_like(m), where=row > 0)
        ax.imshow(frac, cmap="Blues", vmin=0.0, vmax=1.0)
        for i in range(m.shape[0]):
            for j in range(m.shape[1]):
                ax.text(j, i, f"{int(m[i, j])}", ha="center", va="center", fontsize=8,
                        color="white" if frac[i, j] > 0.6 else "black")
        ax.set_xticks(range(len(labels)))
        ax.set_xticklabels(labels, rotation=35, ha="right", fontsize=7)
        ax.set_yticks(range(len(labels)))
        ax.set_yticklabels(labels, fontsize=7)
        ax.set_xlabel("estimate", fontsize=8)
        ax.set_ylabel("truth", fontsize=8)
        sub = title
        cr = d.get("conservative_rate")
        if cr is not None:
            sub += f"\nP(slide | est. stick) = {cr:.3f}"
        ax.set_title(sub, fontsize=8)
    return fig


def gt_accuracy_figure(ts: pd.DataFrame) -> Figure | None:
    """Camera ground truth minus simulator oracle against time, for θ_o, s_h, s_g."""
    rows = [q for q in _TRACE_QUANTITIES
            if f"gt_{q[0]}" in ts.columns and f"oracle_{q[0]}" in ts.columns]
    if not rows:
        return None
    fig = Figure(figsize=(8.0, 1.8 * len(rows) + 0.6))
    axes = fig.subplots(len(rows), 1, sharex=True, squeeze=False)[:, 0]
    _fixed_layout(fig, 0.85, 0.2, 0.45, 0.55, hspace=0.12)
    t = ts["t"].to_numpy(float)
    for ax, (q, label, scale, _) in zip(axes, rows, strict=True):
        e = ts[f"gt_{q}"].to_numpy(float) - ts[f"oracle_{q}"].to_numpy(float)
        if q == "theta_o":
            e = np.mod(e + np.pi, 2 * np.pi) - np.pi
        ax.plot(t, e * scale, color=GT_COLOUR, lw=0.9)
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.set_ylabel("Δ" + label)
        ax.grid(alpha=0.3)
    axes[0].set_title("ground truth − oracle", fontsize=9)
    axes[-1].set_xlabel("t [s]")
    return fig


def error_boxplot_figure(
    ts: pd.DataFrame, pairs: Sequence[tuple[str, str]]
) -> Figure | None:
    """Fig. 5-3b: box plots of |candidate − reference| per quantity, one box per pair.

    Median blue, box 25–75 %, whiskers 1.5 × IQR, outliers not drawn (as in the thesis).
    """
    panels = []
    for q, label, scale, _ in _TRACE_QUANTITIES:
        data, names = [], []
        for cand, ref in pairs:
            c, r = f"{cand}_{q}", f"{ref}_{q}"
            if c in ts.columns and r in ts.columns:
                e = ts[c].to_numpy(float) - ts[r].to_numpy(float)
                if q == "theta_o":
                    e = np.mod(e + np.pi, 2 * np.pi) - np.pi
                e = np.abs(e[np.isfinite(e)]) * scale
                if e.size:
                    data.append(e)
                    names.append(f"{cand} vs {ref}")
        if data:
            panels.append((label, data, names))
    if not panels:
        return None
    fig = Figure(figsize=(2.6 * len(panels) + 0.6, 3.2))
    axes = np.atleast_1d(fig.subplots(1, len(panels), squeeze=False)).ravel()
    _fixed_layout(fig, 0.75, 0.15, 0.4, 0.85, wspace=0.55)
    for ax, (label, data, names) in zip(axes, panels, strict=True):
        ax.boxplot(data, whis=1.5, showfliers=False,
                   medianprops={"color": "#1f5fbf", "lw": 1.6})
        ax.set_xticks(range(1, len(names) + 1))
        ax.set_xticklabels(names, rotation=25, ha="right", fontsize=7)
        ax.set_ylabel("|error| " + label.split(" ")[1], fontsize=8)
        ax.set_title(label.split(" ")[0], fontsize=9)
        ax.grid(alpha=0.3, axis="y")
    return fig


def control_figure(motions: Sequence[dict[str, Any]]) -> Figure | None:
    """Fig. 5-5: (a) control error q0 + Δq − q(t) during each commanded motion, per quantity;
    (b) histogram of realised / commanded increments (1 = fully realised, dashed blue)."""
    qs = [q for q in _TRACE_QUANTITIES if any(m["quantity"] == q[0] for m in motions)]
    if not qs:
        return None
    fig = Figure(figsize=(10.0, 1.9 * len(qs) + 0.8))
    gs = fig.add_gridspec(len(qs), 2, width_ratios=(2.2, 1.0))
    _fixed_layout(fig, 0.85, 0.2, 0.45, 0.55, hspace=0.15, wspace=0.3)
    ax0 = None
    for k, (q, label, scale, _) in enumerate(qs):
        ax = fig.add_subplot(gs[k, 0], sharex=ax0)
        ax0 = ax0 or ax
        for m in motions:
            if m["quantity"] == q:
                ax.plot(m["error_t"], np.asarray(m["error"]) * scale, color=GT_COLOUR, lw=0.9)
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.set_ylabel("error " + label, fontsize=8)
        ax.grid(alpha=0.3)
        if k == 0:
            ax.set_title("(a) control error during commanded motions", fontsize=9)
        if k == len(qs) - 1:
            ax.set_xlabel("t [s]")
    axh = fig.add_subplot(gs[:, 1])
    ratios = np.array([m["ratio"] for m in motions], dtype=float)
    ratios = ratios[np.isfinite(ratios)]
    axh.hist(np.clip(ratios, -0.5, 2.0), bins=np.linspace(-0.5, 2.0, 26), color="0.45")
    axh.axvline(1.0, color="#1f5fbf", ls="--", lw=1.4)
    axh.set_xlabel("realised / commanded (clipped to [−0.5, 2])", fontsize=8)
    axh.set_ylabel("motions")
    axh.set_title(f"(b) {len(ratios)} commanded motions", fontsize=9)
    return fig


def project_plane_points(
    points: np.ndarray, K: np.ndarray, T_plane_camera: np.ndarray, z: float = 0.0
) -> np.ndarray:
    """Pixel coordinates (u, v) of points (x, y) of the plane P at height z_P = z [m].

    `T_plane_camera` is the 4×4 pose of the camera optical frame in P; `K` the 3×3 intrinsics.
    Points behind the camera come out NaN.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    T = np.linalg.inv(np.asarray(T_plane_camera, dtype=float))
    hom = np.column_stack([p, np.full(len(p), z), np.ones(len(p))])
    cam = (T @ hom.T)[:3]
    uvw = np.asarray(K, dtype=float) @ cam
    with np.errstate(invalid="ignore", divide="ignore"):
        uv = (uvw[:2] / uvw[2]).T
    uv[cam[2] <= 0] = np.nan
    return uv


def frames_figure(
    images: Sequence[np.ndarray],
    records: Sequence[dict[str, Any]],
    camera: dict[str, Any],
    force_scale: float = 0.004,
    half_palm: float = 0.05,
) -> Figure | None:
    """Camera frames (BGR) with the GT polygon (black), vision polygon (light blue), palm and
    hand-wrench arrow (blue, `force_scale` m per N in P) overlaid (Fig. 5-8 style)."""
    if not images:
        return None
    K = np.asarray(camera["K"], dtype=float)
    T = np.asarray(camera["T_plane_camera"], dtype=float)
    n = len(images)
    ncol = min(3, n)
    nrow = int(np.ceil(n / ncol))
    h, w = images[0].shape[:2]
    fig = Figure(figsize=(3.2 * ncol, (3.2 * h / w + 0.3) * nrow + 0.3))
    axes = np.atleast_1d(fig.subplots(nrow, ncol, squeeze=False)).ravel()
    _fixed_layout(fig, 0.05, 0.05, 0.45, 0.05, hspace=0.15, wspace=0.04)
    for ax in axes:
        ax.set_axis_off()
    for ax, img, rec in zip(axes, images, records, strict=False):
        ax.imshow(img[:, :, ::-1])
        z = float(rec.get("z_face") or 0.0)
        seen: list[np.ndarray] = []
        for key, colour, style in (("gt_vertices", "black", "-"), ("vis_vertices", "#49a6e9", "--"),
                                   ("kin_vertices", "#1f5fbf", "-")):
            v = rec.get(key)
            if v:
                uv = project_plane_points(np.asarray(v, dtype=float), K, T, z)
                seen.append(uv)
                uv = np.vstack([uv, uv[:1]])
                ax.plot(uv[:, 0], uv[:, 1], style, color=colour, lw=1.4)
        hand = rec.get("hand")
        if hand and all(x is not None for x in hand):
            xh, yh, th = (float(x) for x in hand)
            tang = np.array([np.cos(th), np.sin(th)])
            palm = np.array([[xh, yh] - half_palm * tang, [xh, yh] + half_palm * tang])
            uv = project_plane_points(palm, K, T, z)
            ax.plot(uv[:, 0], uv[:, 1], color="0.2", lw=3)
            wr = rec.get("wrench")
            if wr and all(x is not None for x in wr):
                f = np.array([float(wr[0]), float(wr[1])])
                seg = np.array([[xh, yh], [xh, yh] + force_scale * f])
                uv = project_plane_points(seg, K, T, z)
                ax.annotate("", xy=uv[1], xytext=uv[0],
                            arrowprops={"arrowstyle": "->", "color": "#1f5fbf", "lw": 1.8})
        ax.set_xlim(0, w)
        ax.set_ylim(h, 0)
        pts = np.vstack(seen) if seen else np.zeros((0, 2))
        pts = pts[np.all(np.isfinite(pts), axis=1)]
        if len(pts):  # zoom on the object (half the image, same aspect), kept inside the frame
            cu, cv = pts.mean(axis=0)
            hw, hh = w / 4, h / 4
            u0 = float(np.clip(cu - hw, 0, w - 2 * hw))
            v0 = float(np.clip(cv - hh, 0, h - 2 * hh))
            ax.set_xlim(u0, u0 + 2 * hw)
            ax.set_ylim(v0 + 2 * hh, v0)
        ax.set_title(f"t = {float(rec['t']):.2f} s", fontsize=8)
    return fig


def timings_figure(timings: dict[str, Any]) -> Figure | None:
    """Horizontal bars of wall-clock seconds per stage (reading the log included)."""
    stages = timings.get("stages") or {}
    names = list(stages)
    if not names:
        return None
    secs = [float(stages[k].get("seconds") or 0.0) for k in names]
    fig = Figure(figsize=(7.0, 0.3 * len(names) + 1.2))
    ax = fig.subplots()
    _fixed_layout(fig, 1.3, 0.2, 0.4, 0.5)
    ax.barh(range(len(names)), secs, color="#1f5fbf")
    ax.set_yticks(range(len(names)))
    ax.set_yticklabels(names, fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("wall-clock time [s]")
    rtf = timings.get("realtime_factor")
    if rtf:
        ax.set_title(f"real-time factor {rtf:.1f}× (log duration / processing time)", fontsize=9)
    return fig
