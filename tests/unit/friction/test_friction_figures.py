"""Friction figures: the drawn boundaries are the estimates given, files are real PNG/SVG."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ccr_replay.model.hull import OnlineHullEstimator
from ccr_replay.report.friction_figures import (
    cone_figures_from_archive,
    ground_cone_figure,
    hand_cone_figure,
    hull_steps_figure,
    save_figure,
)


def _line_slopes(ax) -> list[float]:
    out = []
    for line in ax.get_lines():
        x, y = line.get_xdata(), line.get_ydata()
        if len(x) == 2 and x[1] != x[0]:
            out.append((y[1] - y[0]) / (x[1] - x[0]))
    return out


def test_hand_cone_draws_estimate_and_truth(tmp_path) -> None:
    rng = np.random.default_rng(0)
    fn = rng.uniform(5, 20, 300)
    ft = rng.uniform(-0.4, 0.4, 300) * fn
    fig = hand_cone_figure(fn, ft, 0.42, np.abs(ft) > 0.3 * fn, mu_true=0.5)
    ax = fig.axes[0]
    slopes = sorted(round(s, 6) for s in _line_slopes(ax))
    assert slopes == [-0.5, -0.42, 0.42, 0.5]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "stick (true)" in labels and "slide (true)" in labels
    png = save_figure(fig, tmp_path / "hand.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    svg = save_figure(fig, tmp_path / "hand.svg")
    assert b"<svg" in svg.read_bytes()[:500]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["hand.png", "hand.svg"]  # no temps


def test_ground_cone_and_steps_figures() -> None:
    rng = np.random.default_rng(1)
    fy = -rng.uniform(3, 20, 2000)
    fx = rng.uniform(-1, 1, 2000) * 0.6 * (3 - fy)
    est = OnlineHullEstimator()
    est.add_many(np.column_stack([fx, fy]))
    stages = est.build_stages()
    assert stages.estimate is not None
    poly = stages.estimate.vertices
    fig = ground_cone_figure(fx, fy, poly, None, None, mu_true=0.6, weight_true=3.0)
    ax = fig.axes[0]
    hull_line = next(ln for ln in ax.get_lines() if ln.get_label() == "estimated hull")
    np.testing.assert_allclose(hull_line.get_xydata()[:-1], poly)  # closed outline of the estimate
    fig = hull_steps_figure(np.column_stack([fx, fy]), stages)
    assert len(fig.axes) == 6
    # panel 4 plots γ_k per edge of the star polygon, kept edges marked
    kept = next(ln for ln in fig.axes[3].get_lines() if ln.get_label() == "kept")
    assert len(kept.get_xdata()) == len(stages.selected) == stages.estimate.n_edges


def test_cone_figures_from_archive_columns() -> None:
    n = 200
    rng = np.random.default_rng(2)
    ts = pd.DataFrame({
        "t": np.arange(n) * 0.005,
        "f_normal": rng.uniform(3, 10, n),
        "f_tangent": rng.uniform(-1, 1, n),
        "f_x": rng.uniform(-2, 2, n),
        "f_y": -rng.uniform(3, 10, n),
        "oracle_hand_mode": ["stick"] * (n - 10) + ["slide_positive"] * 10,
        "oracle_ground_mode": ["stick"] * n,
        "oracle_mu_hand": 0.5,
        "oracle_mu_ground": 0.8,
        "oracle_mass": 0.3,
    })
    report = {"mu_hand": 0.3, "ground_polygon": [[0, 0], [3, -10], [-3, -10]],
              "ground_rows": {"a_pos": [[0.96, 0.29, 0]], "b_pos": [0.0],
                              "a_neg": [[-0.96, 0.29, 0]], "b_neg": [0.0],
                              "a_lift": [], "b_lift": []}}
    figs = dict(cone_figures_from_archive(ts, report))
    assert set(figs) == {"hand_cone", "ground_cone"}
    labels = [t.get_text() for t in figs["ground_cone"].axes[0].get_legend().get_texts()]
    assert any(lbl.startswith("true cone μ_g = 0.80") for lbl in labels)
    assert "slides +x rows" in labels and "slides −x rows" in labels
