"""Score a friction replay against the simulator oracle (validation only, DESIGN §3.3).

The stage itself never sees the oracle; this module compares its output, afterwards, with the
`/ccr/sim/state` table of `PlanarLog.oracle()` (columns t, mu_hand, mu_ground, mass and per
contact c ∈ {hand, ground, wall_left, wall_right}: c_mode). Oracle rows are associated with
estimate rows by nearest time within `tolerance` seconds; rows without a partner are left out.

Keys of the result (JSON-ready; None where undefined):

- mu_hand_final: μ_h in use at the end; mu_hand_estimate_final: tan θ at the end (trusted or
  not); mu_hand_max: the largest μ_h in use over the run; mu_hand_true: the oracle's μ_h;
  mu_hand_ratio: mu_hand_final / mu_hand_true.
- ground_cone_contained: fraction of the final estimated ground polygon's area inside the true
  cone |F_x| ≤ μ_g (m g − F_y); ground_cone_contained_min: the worst over all rebuilds;
  ground_from_prior: True when no polygon was ever estimated (the prior cone is unbounded).
- stick_precision, stick_recall, slide_called_stick_rate, slide_given_stick_rate: per contact
  ("hand", "ground"), over rows where the oracle has that contact (and, for the hand, where the
  estimator sees hand contact): precision P(true stick | est stick), recall
  P(est stick | true stick), slide_called_stick_rate P(est stick | true slide), and DESIGN §9's
  conservative rate P(true slide | est stick) = 1 − precision.
- wall_detection: {"precision", "recall", "n_true", "n_estimated"} pooled over both walls, when
  the oracle has any wall contact or the estimator reports any; else None. A true wall contact
  is an oracle wall mode other than "none" whose normal force exceeds `wall_force_min` (0 N:
  a wall that touches without load cannot show in any wrench); `wall_touching` counts the
  oracle rows in touch regardless of force; `wall_detection_touching`: the same scores with
  every touching row as a true contact (geometric contact, loaded or not) — a second view,
  not a replacement: it tells whether false positives are walls in touch without load.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from ccr_replay.friction.errors import FrictionError
from ccr_replay.friction.replay import FrictionRun
from ccr_replay.model.hull import clip_polygon, polygon_area

__all__ = ["GRAVITY", "friction_summary", "score_against_oracle", "true_ground_cone_rows"]

#: Gravitational acceleration [m/s²] (MuJoCo's default, used by the simulator).
GRAVITY = 9.81


def true_ground_cone_rows(mu_ground: float, weight: float) -> tuple[np.ndarray, np.ndarray]:
    """Rows (A (2, 2), b) of |F_x| ≤ μ_g (m g − F_y) over (F_x, F_y) [N]; weight = m g [N]."""
    a = np.array([[1.0, mu_ground], [-1.0, mu_ground]])
    return a, np.array([mu_ground * weight, mu_ground * weight])


def _contained(poly: np.ndarray, a: np.ndarray, b: np.ndarray) -> float | None:
    area = polygon_area(poly)
    if area <= 0:
        return None
    inside = clip_polygon(poly, a, b)
    return float(polygon_area(inside) / area) if len(inside) >= 3 else 0.0


def _rate(num: int, den: int) -> float | None:
    return None if den == 0 else num / den


def _mode_scores(est: np.ndarray, true: np.ndarray) -> dict[str, Any]:
    est_stick = est == "stick"
    true_stick = true == "stick"
    true_slide = np.char.startswith(true.astype(str), "slide")
    tp = int(np.sum(est_stick & true_stick))
    prec = _rate(tp, int(est_stick.sum()))
    return {
        "stick_precision": prec,
        "stick_recall": _rate(tp, int(true_stick.sum())),
        "slide_called_stick_rate": _rate(int(np.sum(est_stick & true_slide)),
                                         int(true_slide.sum())),
        "slide_given_stick_rate": None if prec is None else 1.0 - prec,
        "n_rows": len(est),
        "n_true_stick": int(true_stick.sum()),
        "n_true_slide": int(true_slide.sum()),
        "n_estimated_stick": int(est_stick.sum()),
    }


def _associate(t_est: np.ndarray, t_or: np.ndarray, tolerance: float) -> np.ndarray:
    """Index into t_or (sorted) of the nearest oracle row per estimate row, −1 when too far."""
    j = np.searchsorted(t_or, t_est)
    j0 = np.clip(j - 1, 0, len(t_or) - 1)
    j1 = np.clip(j, 0, len(t_or) - 1)
    pick = np.where(np.abs(t_or[j1] - t_est) < np.abs(t_or[j0] - t_est), j1, j0)
    ok = np.abs(t_or[pick] - t_est) <= tolerance
    return np.where(ok, pick, -1)


def score_against_oracle(
    run: FrictionRun, oracle: pd.DataFrame, tolerance: float = 0.01, wall_force_min: float = 0.0
) -> dict[str, Any]:
    """The friction metrics of the module docstring for `run` against `oracle`."""
    need = ["t", "mu_hand", "mu_ground", "mass", "hand_mode", "ground_mode"]
    missing = [c for c in need if c not in oracle.columns]
    if missing:
        raise FrictionError(f"oracle table: missing column(s) {', '.join(missing)}")
    if len(oracle) == 0:
        raise FrictionError("oracle table: no samples")
    orc = oracle.sort_values("t", kind="stable").reset_index(drop=True)
    ts = run.timeseries
    t_or = orc["t"].to_numpy(dtype=float)
    idx = _associate(ts["t"].to_numpy(dtype=float), t_or, tolerance)
    ok = idx >= 0
    rows = orc.iloc[idx[ok]]
    est = ts[ok]

    mu_true = float(np.nanmedian(orc["mu_hand"].to_numpy(dtype=float)))
    mu_g = float(np.nanmedian(orc["mu_ground"].to_numpy(dtype=float)))
    weight = float(np.nanmedian(orc["mass"].to_numpy(dtype=float))) * GRAVITY
    final = run.final
    out: dict[str, Any] = {
        "mu_hand_final": final.mu_hand,
        "mu_hand_estimate_final": math.tan(final.theta_hand),
        "mu_hand_trusted": bool(final.hand_trusted),
        "mu_hand_max": float(ts["mu_hand"].max()) if len(ts) else None,
        "mu_hand_true": mu_true,
        "mu_hand_ratio": final.mu_hand / mu_true if mu_true > 0 else None,
        "mu_ground_true": mu_g,
        "weight_true": weight,
        "n_rows_scored": int(ok.sum()),
    }

    a, b = true_ground_cone_rows(mu_g, weight)
    poly = final.ground.polygon
    out["ground_from_prior"] = poly is None
    out["ground_polygon_edges"] = 0 if poly is None else len(poly)
    out["ground_cone_contained"] = None if poly is None else _contained(poly, a, b)
    fr = [c for c in (_contained(p, a, b) for _, p in run.polygons) if c is not None]
    out["ground_cone_contained_min"] = min(fr) if fr else None

    contacts: dict[str, dict[str, Any]] = {}
    hand_sel = (rows["hand_mode"].to_numpy().astype(str) != "none") & (
        est["hand_mode"].to_numpy().astype(str) != "none"
    )
    contacts["hand"] = _mode_scores(
        est["hand_mode"].to_numpy().astype(str)[hand_sel],
        rows["hand_mode"].to_numpy().astype(str)[hand_sel],
    )
    g_sel = rows["ground_mode"].to_numpy().astype(str) != "none"
    contacts["ground"] = _mode_scores(
        est["ground_mode"].to_numpy().astype(str)[g_sel],
        rows["ground_mode"].to_numpy().astype(str)[g_sel],
    )
    for key in ("stick_precision", "stick_recall", "slide_called_stick_rate",
                "slide_given_stick_rate"):
        out[key] = {c: contacts[c][key] for c in contacts}
    out["mode_counts"] = {
        c: {k: v for k, v in contacts[c].items() if k.startswith("n_")} for c in contacts
    }

    true_w, touch_w, est_w = [], [], []
    for side in ("left", "right"):
        col = f"wall_{side}_mode"
        if col in rows.columns:
            touch = rows[col].to_numpy().astype(str) != "none"
            touch_w.append(touch)
            fcol = f"wall_{side}_f_normal"
            if fcol in rows.columns:
                touch = touch & (rows[fcol].to_numpy(dtype=float) > wall_force_min)
            true_w.append(touch)
            est_w.append(est[f"wall_{side}"].to_numpy(dtype=bool))
    out["wall_touching"] = int(sum(int(t.sum()) for t in touch_w))
    out["wall_detection"] = out["wall_detection_touching"] = None
    if true_w:
        ew = np.concatenate(est_w)
        for key, truth in (("wall_detection", true_w), ("wall_detection_touching", touch_w)):
            tw = np.concatenate(truth)
            if tw.any() or ew.any():
                tp = int(np.sum(tw & ew))
                out[key] = {
                    "precision": _rate(tp, int(ew.sum())),
                    "recall": _rate(tp, int(tw.sum())),
                    "n_true": int(tw.sum()),
                    "n_estimated": int(ew.sum()),
                }
    return out


def friction_summary(run: FrictionRun, oracle: pd.DataFrame | None = None) -> dict[str, Any]:
    """The JSON result of `ccr-replay friction`: the final estimate and, with an oracle, the
    scores of `score_against_oracle` (their keys are present, as None, without one)."""
    final = run.final
    g = final.ground
    ts = run.timeseries
    out: dict[str, Any] = {
        "samples": len(ts),
        "duration": float(ts["t"].iloc[-1] - ts["t"].iloc[0]) if len(ts) else 0.0,
        "mu_hand_final": final.mu_hand,
        "mu_hand_estimate_final": math.tan(final.theta_hand),
        "mu_hand_trusted": bool(final.hand_trusted),
        "ground_polygon": None if g.polygon is None else g.polygon.tolist(),
        "ground_rows": {
            "slides_positive": {"A": g.a_pos.tolist(), "b": g.b_pos.tolist()},
            "slides_negative": {"A": g.a_neg.tolist(), "b": g.b_neg.tolist()},
            "liftoff": {"A": g.a_lift.tolist(), "b": g.b_lift.tolist()},
            "from_prior": list(g.from_prior),
        },
        "ground_rebuilds": len(run.polygons),
        "ground_setup_discarded": bool(run.setup_discarded),
        "mode_fractions": {
            c: {k: float(v) for k, v in ts[f"{c}_mode"].value_counts(normalize=True).items()}
            for c in ("hand", "ground")
        },
        "wall_samples": int((ts["wall_left"] | ts["wall_right"]).sum()),
        "scored": oracle is not None and len(oracle) > 0,
    }
    keys = ("mu_hand_true", "ground_cone_contained", "stick_precision", "stick_recall",
            "slide_called_stick_rate", "wall_detection", "wall_detection_touching")
    if out["scored"]:
        out.update(score_against_oracle(run, oracle))
    else:
        out.update(dict.fromkeys(keys))
    return out
