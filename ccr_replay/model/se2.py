"""SE(2) helpers: planar poses (x, y, θ) in metres and radians.

A pose ``T = (x, y, θ)`` maps points of a child frame into its parent frame:
``p_parent = R(θ) p_child + (x, y)``. Angles are CCW-positive and wrapped to (−π, π]
(DESIGN §2). All functions accept plain sequences or NumPy arrays; batched variants take
arrays of shape (N, 3).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ccr_replay.model.errors import ModelError

__all__ = [
    "compose",
    "cross2",
    "interpolate",
    "interpolate_poses",
    "invert",
    "rot",
    "se2_exp",
    "se2_log",
    "transform_points",
    "wrap_angle",
]

_TWO_PI = 2.0 * np.pi


def wrap_angle(angle: ArrayLike) -> NDArray[np.float64] | float:
    """Wrap angle(s) [rad] to the half-open interval (−π, π].

    ``wrap_angle(-π)`` is ``+π``. Scalars give a float, arrays an array of the same shape.
    """
    a = np.asarray(angle, dtype=float)
    w = np.pi - np.mod(np.pi - a, _TWO_PI)
    if w.ndim == 0:
        return float(w)
    return w


def rot(theta: float) -> NDArray[np.float64]:
    """The 2×2 rotation matrix R(θ) = [[cos θ, −sin θ], [sin θ, cos θ]] (θ in rad, CCW)."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def cross2(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64] | float:
    """The z component of the planar cross product a × b = a_x b_y − a_y b_x (broadcasts)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    out = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return float(out) if np.ndim(out) == 0 else out


def _pose(p: ArrayLike, name: str = "pose") -> NDArray[np.float64]:
    arr = np.asarray(p, dtype=float)
    if arr.shape[-1:] != (3,):
        raise ModelError(f"{name}: expected (x, y, theta), got shape {arr.shape}")
    return arr


def compose(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """Pose composition a ∘ b (b expressed in a's frame → b in a's parent frame). Broadcasts."""
    a = _pose(a, "a")
    b = _pose(b, "b")
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    x = a[..., 0] + c * b[..., 0] - s * b[..., 1]
    y = a[..., 1] + s * b[..., 0] + c * b[..., 1]
    th = wrap_angle(a[..., 2] + b[..., 2])
    return np.stack([x, y, np.asarray(th)], axis=-1)


def invert(a: ArrayLike) -> NDArray[np.float64]:
    """The inverse pose a⁻¹, such that compose(a, invert(a)) is the identity. Broadcasts."""
    a = _pose(a, "a")
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    x = -(c * a[..., 0] + s * a[..., 1])
    y = -(-s * a[..., 0] + c * a[..., 1])
    th = wrap_angle(-a[..., 2])
    return np.stack([x, y, np.asarray(th)], axis=-1)


def transform_points(pose: ArrayLike, points: ArrayLike) -> NDArray[np.float64]:
    """Map points (…, 2) from the child frame of ``pose`` to its parent frame [m]."""
    pose = _pose(pose)
    pts = np.asarray(points, dtype=float)
    if pts.shape[-1:] != (2,):
        raise ModelError(f"points: expected (..., 2), got shape {pts.shape}")
    return pts @ rot(float(pose[2])).T + pose[:2]


def se2_log(pose: ArrayLike) -> NDArray[np.float64]:
    """Logarithm of SE(2): the twist (v_x, v_y, ω) whose exponential is ``pose``. Broadcasts."""
    p = _pose(pose)
    th = np.asarray(wrap_angle(p[..., 2]), dtype=float)
    half = 0.5 * th
    # V⁻¹ = [[a, b], [-b, a]] with a = (θ/2) cot(θ/2), b = θ/2; a → 1 as θ → 0.
    small = np.abs(th) < 1e-6  # (θ/2) cot(θ/2) = 1 − θ²/12 + O(θ⁴): exact to 1e-26 here
    a = np.where(small, 1.0 - th**2 / 12.0, half / np.tan(np.where(small, 1.0, half)))
    vx = a * p[..., 0] + half * p[..., 1]
    vy = -half * p[..., 0] + a * p[..., 1]
    return np.stack([vx, vy, th], axis=-1)


def se2_exp(xi: ArrayLike) -> NDArray[np.float64]:
    """Exponential of SE(2): the pose reached by following the twist (v_x, v_y, ω) for 1 s."""
    xi = _pose(xi, "twist")
    th = xi[..., 2]
    # sin θ / θ and (1 − cos θ)/θ = 2 sin²(θ/2)/θ, both without cancellation near θ = 0
    small = np.abs(th) < 1e-12
    ths = np.where(small, 1.0, th)
    sa = np.sinc(th / np.pi)
    cb = np.where(small, th / 2.0, 2.0 * np.sin(0.5 * ths) ** 2 / ths)
    x = sa * xi[..., 0] - cb * xi[..., 1]
    y = cb * xi[..., 0] + sa * xi[..., 1]
    return np.stack([x, y, np.asarray(wrap_angle(th))], axis=-1)


def interpolate(a: ArrayLike, b: ArrayLike, alpha: ArrayLike) -> NDArray[np.float64]:
    """Geodesic SE(2) interpolation a ∘ exp(α · log(a⁻¹ ∘ b)); α = 0 → a, α = 1 → b.

    The rotation takes the short way round (|Δθ| ≤ π). Broadcasts over leading dimensions.
    """
    a = _pose(a, "a")
    b = _pose(b, "b")
    alpha = np.asarray(alpha, dtype=float)[..., None]
    delta = se2_log(compose(invert(a), b))
    return compose(a, se2_exp(alpha * delta))


def interpolate_poses(
    t: Sequence[float] | NDArray[np.float64],
    poses: ArrayLike,
    t_query: ArrayLike,
    max_gap: float | None = None,
) -> NDArray[np.float64]:
    """Associate a pose trajectory to query times by SE(2) interpolation.

    ``t`` [s] must be strictly increasing, ``poses`` has shape (N, 3). Query times outside
    [t₀, t_N−1], or inside an interval longer than ``max_gap`` [s], give NaN rows (a gap is a
    gap, never bridged). Returns an array (M, 3).
    """
    t = np.asarray(t, dtype=float)
    poses = np.asarray(poses, dtype=float)
    tq = np.atleast_1d(np.asarray(t_query, dtype=float))
    if t.ndim != 1 or poses.shape != (t.size, 3):
        raise ModelError(f"interpolate_poses: need t (N,) and poses (N, 3), got {t.shape}, "
                         f"{poses.shape}")
    out = np.full((tq.size, 3), np.nan)
    if t.size == 0:
        return out
    if np.any(np.diff(t) <= 0):
        raise ModelError("interpolate_poses: times must be strictly increasing")
    if t.size == 1:
        out[tq == t[0]] = poses[0]
        return out
    inside = (tq >= t[0]) & (tq <= t[-1])
    idx = np.clip(np.searchsorted(t, tq, side="right") - 1, 0, t.size - 2)
    t0, t1 = t[idx], t[idx + 1]
    if max_gap is not None:  # a query exactly at a sample keeps that sample
        inside &= ((t1 - t0) <= max_gap) | (tq == t0) | (tq == t1)
    alpha = (tq - t0) / (t1 - t0)
    res = interpolate(poses[idx], poses[idx + 1], alpha)
    out[inside] = res[inside]
    return out
