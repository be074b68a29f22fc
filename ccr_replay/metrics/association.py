"""Time association of ground truth with estimates (DESIGN §9).

Ground truth (GT) comes at camera rate with gaps (lost tag, dropped frames); estimates come at
estimator rate. Everything is scored at *estimate* times: GT is interpolated there, linearly for
positions, along the shortest arc for angles, and along the SE(2) geodesic for whole planar
poses. An estimate time whose two bracketing GT samples are more than `max_gap` seconds apart, or
that lies outside the GT time range, gets no GT (NaN): we never interpolate across a gap.

Clock offset convention: `clock_offset` [s] is added to the GT times to bring them onto the
estimate clock, i.e. a GT sample stamped t_gt happened at estimate-clock time t_gt + clock_offset.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ccr_replay.metrics.errors import MetricsError
from ccr_replay.model import se2

__all__ = [
    "associate_angle",
    "associate_labels",
    "associate_scalar",
    "associate_se2",
    "estimate_clock_offset",
    "wrap_angle",
]


def wrap_angle(a: np.ndarray | float) -> np.ndarray:
    """Wrap angles [rad] to (−π, π] (DESIGN §2); always an array."""
    return np.asarray(se2.wrap_angle(a), dtype=float)


def _check_times(t: np.ndarray, name: str) -> None:
    if t.ndim != 1:
        raise MetricsError(f"{name}: times must be a 1-D array")
    if t.size > 1 and np.any(np.diff(t) < 0):
        raise MetricsError(f"{name}: times must be sorted (non-decreasing)")


def _brackets(
    t_gt: np.ndarray, t_est: np.ndarray, max_gap: float, clock_offset: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Indices i0, i1 of the bracketing GT samples, the fraction u in [0, 1] and a validity mask."""
    t_gt = np.asarray(t_gt, dtype=float) + float(clock_offset)
    t_est = np.asarray(t_est, dtype=float)
    _check_times(t_gt, "ground truth")
    if t_est.ndim != 1:
        raise MetricsError("estimate: times must be a 1-D array")
    n = t_gt.size
    if n == 0:
        z = np.zeros(t_est.size, dtype=int)
        return z, z, np.zeros(t_est.size), np.zeros(t_est.size, dtype=bool)
    i1 = np.searchsorted(t_gt, t_est, side="left")
    i1 = np.clip(i1, 0, n - 1)
    i0 = np.clip(i1 - 1, 0, n - 1)
    # An estimate exactly on a GT sample takes that sample alone.
    exact = t_gt[i1] == t_est
    i0 = np.where(exact, i1, i0)
    span = t_gt[i1] - t_gt[i0]
    inside = (t_est >= t_gt[0]) & (t_est <= t_gt[-1])
    valid = inside & (span <= max_gap)
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.where(span > 0, (t_est - t_gt[i0]) / np.where(span > 0, span, 1.0), 0.0)
    return i0, i1, np.clip(u, 0.0, 1.0), valid


def associate_scalar(
    t_gt: Sequence[float] | np.ndarray,
    v_gt: Sequence[float] | np.ndarray,
    t_est: Sequence[float] | np.ndarray,
    max_gap: float,
    clock_offset: float = 0.0,
) -> np.ndarray:
    """GT scalar (e.g. s_hand [m]) linearly interpolated to `t_est`; NaN where there is no GT."""
    v = np.asarray(v_gt, dtype=float)
    if v.shape != np.shape(t_gt):
        raise MetricsError("ground truth: values and times differ in length")
    i0, i1, u, valid = _brackets(np.asarray(t_gt), np.asarray(t_est), max_gap, clock_offset)
    if v.size == 0:
        return np.full(np.size(t_est), np.nan)
    out = (1.0 - u) * v[i0] + u * v[i1]
    return np.where(valid, out, np.nan)


def associate_angle(
    t_gt: Sequence[float] | np.ndarray,
    a_gt: Sequence[float] | np.ndarray,
    t_est: Sequence[float] | np.ndarray,
    max_gap: float,
    clock_offset: float = 0.0,
) -> np.ndarray:
    """GT angle [rad] interpolated along the shortest arc, result wrapped to (−π, π]."""
    a = np.asarray(a_gt, dtype=float)
    if a.shape != np.shape(t_gt):
        raise MetricsError("ground truth: angles and times differ in length")
    i0, i1, u, valid = _brackets(np.asarray(t_gt), np.asarray(t_est), max_gap, clock_offset)
    if a.size == 0:
        return np.full(np.size(t_est), np.nan)
    d = wrap_angle(a[i1] - a[i0])
    out = wrap_angle(a[i0] + u * d)
    return np.where(valid, out, np.nan)


def associate_se2(
    t_gt: Sequence[float] | np.ndarray,
    pose_gt: np.ndarray,
    t_est: Sequence[float] | np.ndarray,
    max_gap: float,
    clock_offset: float = 0.0,
) -> np.ndarray:
    """GT planar poses (N×3: x [m], y [m], θ [rad]) interpolated on the SE(2) geodesic.

    Between two samples T0, T1 the pose is T0·exp(u·log(T0⁻¹T1)): a body moving at constant
    twist, so a rotating object's point traces an arc rather than a chord. Rows without GT are NaN.
    """
    p = np.asarray(pose_gt, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] != np.size(t_gt):
        raise MetricsError("ground truth: poses must be N×3 (x, y, theta) with N times")
    i0, i1, u, valid = _brackets(np.asarray(t_gt), np.asarray(t_est), max_gap, clock_offset)
    if p.shape[0] == 0:
        return np.full((np.size(t_est), 3), np.nan)
    out = np.asarray(se2.interpolate(p[i0], p[i1], u), dtype=float)
    out[~valid] = np.nan
    return out


def associate_labels(
    t_gt: Sequence[float] | np.ndarray,
    labels_gt: Sequence[object],
    t_est: Sequence[float] | np.ndarray,
    max_gap: float,
    clock_offset: float = 0.0,
) -> np.ndarray:
    """Categorical GT (contact modes, geometries) at `t_est`: the nearer bracketing sample.

    Returns an object array with None where there is no GT (outside the range or across a gap).
    """
    lab = np.asarray(list(labels_gt), dtype=object)
    if lab.shape[0] != np.size(t_gt):
        raise MetricsError("ground truth: labels and times differ in length")
    i0, i1, u, valid = _brackets(np.asarray(t_gt), np.asarray(t_est), max_gap, clock_offset)
    out = np.full(np.size(t_est), None, dtype=object)
    if lab.size == 0:
        return out
    pick = np.where(u <= 0.5, i0, i1)
    out[valid] = lab[pick[valid]]
    return out


def estimate_clock_offset(
    t_ref: Sequence[float] | np.ndarray,
    v_ref: Sequence[float] | np.ndarray,
    t_other: Sequence[float] | np.ndarray,
    v_other: Sequence[float] | np.ndarray,
    max_offset: float = 0.2,
    step: float = 0.002,
    max_gap: float = 0.2,
) -> float:
    """The constant offset [s] (convention above, `other` playing GT) that best aligns two signals.

    Grid search over [−max_offset, max_offset] in `step` increments of the mean squared
    difference between `v_ref` at `t_ref` and `v_other` interpolated there, refined by a parabola
    through the best grid point and its neighbours. Needs a signal that actually moves.
    """
    t_ref = np.asarray(t_ref, dtype=float)
    v_ref = np.asarray(v_ref, dtype=float)
    offsets = np.arange(-max_offset, max_offset + 0.5 * step, step)
    cost = np.full(offsets.size, np.inf)
    for k, off in enumerate(offsets):
        o = associate_scalar(t_other, v_other, t_ref, max_gap, clock_offset=off)
        m = np.isfinite(o) & np.isfinite(v_ref)
        if m.sum() >= 10:
            cost[k] = float(np.mean((o[m] - v_ref[m]) ** 2))
    if not np.any(np.isfinite(cost)):
        raise MetricsError("clock offset: the two signals do not overlap in time")
    k = int(np.argmin(cost))
    best = float(offsets[k])
    if 0 < k < offsets.size - 1 and np.all(np.isfinite(cost[k - 1 : k + 2])):
        c_m, c_0, c_p = cost[k - 1], cost[k], cost[k + 1]
        denom = c_m - 2.0 * c_0 + c_p
        if denom > 0:
            best += 0.5 * step * (c_m - c_p) / denom
    return best
