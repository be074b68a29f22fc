"""Accuracy of the ground truth itself against the simulator oracle (validation only).

Association: the oracle (200 Hz) is interpolated (SE(2)) to each camera frame's time, never
across an oracle gap longer than `max_gap`; categorical labels take the nearest oracle sample.

Transition window (label agreement): a frame is compared only when the oracle's label did not
change within ±`transition_window` seconds of it. Near a change, the truth itself is ambiguous
at camera rate (33 ms per frame) and any velocity-based label lags by the smoother's response
(the RTS smoother's velocity step response spans ~3 frames at the default noise model), so
0.15 s — 4.5 frames, 2 % of a 7 s primitive pair — is excluded on each side of every change.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from ccr_replay.groundtruth.labels import CONTACTS
from ccr_replay.model import interpolate_poses, wrap_angle
from ccr_replay.model.rotation import make_transform

__all__ = ["LABEL_NAMES", "gt_accuracy", "stats"]

#: Label columns compared with the oracle (per contact: geometry and mode).
LABEL_NAMES = tuple(f"{c}_{f}" for c in CONTACTS for f in ("geometry", "mode"))


def stats(x: np.ndarray) -> dict[str, float | None]:
    """{median, p95, max} of the finite values (None when there are none)."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return {"median": None, "p95": None, "max": None}
    return {"median": float(np.median(x)), "p95": float(np.percentile(x, 95)),
            "max": float(np.max(x))}


def _change_times(t: np.ndarray, labels: np.ndarray) -> np.ndarray:
    if len(labels) < 2:
        return np.zeros(0)
    ch = np.flatnonzero(labels[1:] != labels[:-1])
    return 0.5 * (t[ch] + t[ch + 1])


def gt_accuracy(
    table: pd.DataFrame,
    oracle: pd.DataFrame,
    transition_window: float = 0.15,
    max_gap: float = 0.05,
) -> dict[str, Any]:
    """Compare a GT table (`GroundTruthResult.table`) with an oracle DataFrame (`io.oracle()`).

    Returns a JSON-ready dict: `compared_frames`, `position_error_mm`, `angle_error_deg`,
    `s_hand_error_mm`, `s_ground_error_mm` ({median, p95, max}; s_g aligned at the first
    compared frame since both are relative to their own start), `label_agreement` (label →
    fraction), `label_frames` (label → frames compared), `transition_window_s`.
    """
    o = oracle.sort_values("t", kind="stable")
    o = o[~o["t"].duplicated()]
    ot = o["t"].to_numpy(float)
    t = table["t"].to_numpy(float)
    truth = interpolate_poses(ot, o[["x_o", "y_o", "theta_o"]].to_numpy(float), t, max_gap)
    gt = table[["x_o", "y_o", "theta_o"]].to_numpy(float)
    both = np.all(np.isfinite(gt), axis=1) & np.all(np.isfinite(truth), axis=1)
    pos = 1000.0 * np.hypot(gt[both, 0] - truth[both, 0], gt[both, 1] - truth[both, 1])
    ang = np.degrees(np.abs(wrap_angle(gt[both, 2] - truth[both, 2])))
    out: dict[str, Any] = {
        "compared_frames": int(both.sum()),
        "position_error_mm": stats(pos),
        "angle_error_deg": stats(ang),
        "transition_window_s": float(transition_window),
    }
    for name in ("s_hand", "s_ground"):
        if name in o and name in table:
            ov = np.interp(t, ot, o[name].to_numpy(float), left=np.nan, right=np.nan)
            gv = table[name].to_numpy(float)
            ok = both & np.isfinite(ov) & np.isfinite(gv)
            if name == "s_ground" and ok.any():
                k = np.flatnonzero(ok)[0]
                gv = gv - gv[k] + ov[k]
            out[f"{name}_error_mm"] = stats(1000.0 * np.abs(gv[ok] - ov[ok]))
    near = np.clip(np.searchsorted(ot, t), 0, len(ot) - 1)
    prev = np.clip(near - 1, 0, len(ot) - 1)
    near = np.where(np.abs(ot[prev] - t) < np.abs(ot[near] - t), prev, near)
    close = np.abs(ot[near] - t) <= max_gap
    agreement: dict[str, float | None] = {}
    counted: dict[str, int] = {}
    for name in LABEL_NAMES:
        if name not in o or name not in table:
            continue
        olab = o[name].to_numpy(str)
        glab = table[name].to_numpy(str)
        changes = _change_times(ot, olab)
        if changes.size:
            idx = np.searchsorted(changes, t)
            lo = np.abs(t - changes[np.clip(idx - 1, 0, changes.size - 1)])
            hi = np.abs(changes[np.clip(idx, 0, changes.size - 1)] - t)
            steady = np.minimum(lo, hi) > transition_window
        else:
            steady = np.ones(len(t), bool)
        use = close & steady & (glab != "unknown")
        counted[name] = int(use.sum())
        agreement[name] = float(np.mean(glab[use] == olab[near][use])) if use.any() else None
    out["label_agreement"] = agreement
    out["label_frames"] = counted
    return out


def true_extrinsics(oracle: pd.DataFrame, T_P_pose_frame: np.ndarray) -> np.ndarray | None:
    """The oracle's true T_P←camera_optical (columns `camera_in_base_{x,y,z,qx,qy,qz,qw}`,
    the camera pose in the pose frame `base`), or None when absent / the scene has no camera."""
    cols = [f"camera_in_base_{k}" for k in ("x", "y", "z", "qx", "qy", "qz", "qw")]
    if oracle is None or len(oracle) == 0 or not set(cols) <= set(oracle.columns):
        return None
    v = oracle[cols].iloc[0].to_numpy(float)
    if not np.all(np.isfinite(v)) or (np.allclose(v[:3], 0) and np.allclose(v[3:6], 0)):
        return None
    return np.asarray(T_P_pose_frame, float) @ make_transform(v[:3], v[3:])


def extrinsics_error(T: np.ndarray, T_true: np.ndarray, camera: Any, z: float
                     ) -> dict[str, float]:
    """How far extrinsics T are from the truth: translation [mm], rotation [deg], and the mean
    displacement [mm] on the plane z_P = z of a 7x5 grid of image points back-projected with
    T vs T_true (what matters for the GT)."""
    from ccr_replay.groundtruth.planar_pose import intersect_plane

    dR = T[:3, :3].T @ T_true[:3, :3]
    ang = float(np.degrees(np.arccos(np.clip((np.trace(dR) - 1) / 2, -1.0, 1.0))))
    u, v = np.meshgrid(np.linspace(0.1, 0.9, 7) * camera.width,
                       np.linspace(0.1, 0.9, 5) * camera.height)
    px = np.column_stack([u.ravel(), v.ravel()])
    d = intersect_plane(camera, T, px, z) - intersect_plane(camera, T_true, px, z)
    return {"translation_mm": float(1000 * np.linalg.norm(T[:3, 3] - T_true[:3, 3])),
            "rotation_deg": ang,
            "plane_mm": float(1000 * np.nanmean(np.linalg.norm(d, axis=1)))}
