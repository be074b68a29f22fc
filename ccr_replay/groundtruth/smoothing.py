"""Constant-velocity Kalman filter + RTS smoother of the object pose (x_o, y_o, θ_o).

filterpy's `KalmanFilter.batch_filter` / `rts_smoother` over the state
(x, y, θ, ẋ, ẏ, θ̇) [m, m, rad, m/s, m/s, rad/s] with the white-noise-acceleration model
(piecewise constant acceleration of standard deviation `accel_sigma_*` per step). θ is
unwrapped inside a segment and wrapped back on output.

Gaps: the time axis is split where consecutive *measured* frames are more than `max_gap` apart;
each segment is smoothed on its own and nothing is output between segments (a lost tag is a
gap, not an interpolation). Frames without a measurement inside a segment (a shorter gap) get
the smoother's prediction and are flagged `interpolated`.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from filterpy.kalman import KalmanFilter

from ccr_replay.model import wrap_angle

__all__ = ["SmoothedTrajectory", "SmootherParams", "smooth_poses"]


@dataclass(frozen=True)
class SmootherParams:
    """Parameters of the pose smoother.

    Defaults: the measurement noise is the per-frame GT noise measured on synthetic frames of a
    30-40 mm tag at 0.55 m (640x480, f = 620 px; tests/unit/groundtruth/test_smoothing.py and
    the module `planar_pose`): ~0.1 mm and ~0.1° median, ~0.5° worst → σ 0.2 mm, 0.25°. The
    accelerations are those of slow quasi-static manipulation (commanded 10 mm / 7.2° moves
    over ~1-3 s, started and stopped within ~0.2 s: 4-5 mm/s / 0.2 s ≈ 0.025 m/s²;
    0.05 rad/s / 0.2 s = 0.25 rad/s²). Lower values smooth more but lag at the starts and
    stops; tests/unit/groundtruth/test_gt_labels.py checks both sides of that trade-off.

    Attributes:
        sigma_xy: position measurement noise [m].
        sigma_theta: angle measurement noise [rad].
        accel_sigma_xy: process acceleration noise [m/s²].
        accel_sigma_theta: process angular acceleration noise [rad/s²].
        max_gap: longest interval without a measurement that is bridged [s] (≈ 5 frames at
            30 Hz: a short occlusion by the palm); longer intervals are gaps.
    """

    sigma_xy: float = 0.0002
    sigma_theta: float = 0.0044
    accel_sigma_xy: float = 0.03
    accel_sigma_theta: float = 0.2
    max_gap: float = 0.17


@dataclass(frozen=True)
class SmoothedTrajectory:
    """Smoother output at the input times (NaN outside segments).

    Attributes:
        t: times [s] (as given).
        pose: (N, 3) smoothed (x_o, y_o, θ_o) [m, m, rad], θ wrapped.
        velocity: (N, 3) (ẋ, ẏ, θ̇) [m/s, m/s, rad/s].
        segment: (N,) segment index, −1 outside any segment.
        interpolated: (N,) True where there was no measurement but a bridged short gap.
    """

    t: np.ndarray
    pose: np.ndarray
    velocity: np.ndarray
    segment: np.ndarray
    interpolated: np.ndarray


def _segments(t: np.ndarray, valid: np.ndarray, max_gap: float) -> list[tuple[int, int]]:
    idx = np.flatnonzero(valid)
    if idx.size == 0:
        return []
    out = []
    start = idx[0]
    for a, b in itertools.pairwise(idx):
        if t[b] - t[a] > max_gap:
            out.append((start, a))
            start = b
    out.append((start, idx[-1]))
    return out


def _smooth_segment(
    t: np.ndarray, z: np.ndarray, valid: np.ndarray, p: SmootherParams
) -> tuple[np.ndarray, np.ndarray]:
    n = len(t)
    kf = KalmanFilter(dim_x=6, dim_z=3)
    kf.H = np.hstack([np.eye(3), np.zeros((3, 3))])
    kf.R = np.diag([p.sigma_xy**2, p.sigma_xy**2, p.sigma_theta**2])
    first = np.flatnonzero(valid)[0]
    kf.x = np.concatenate([z[first], np.zeros(3)])
    kf.P = np.diag([p.sigma_xy**2, p.sigma_xy**2, p.sigma_theta**2, 0.05**2, 0.05**2, 0.5**2])
    acc = np.array([p.accel_sigma_xy, p.accel_sigma_xy, p.accel_sigma_theta]) ** 2
    Fs, Qs = [], []
    for k in range(n):
        dt = 0.0 if k == 0 else float(t[k] - t[k - 1])
        F = np.eye(6)
        F[:3, 3:] = np.eye(3) * dt
        Q = np.zeros((6, 6))
        Q[:3, :3] = np.diag(acc) * dt**4 / 4
        Q[:3, 3:] = np.diag(acc) * dt**3 / 2
        Q[3:, :3] = np.diag(acc) * dt**3 / 2
        Q[3:, 3:] = np.diag(acc) * dt**2
        Fs.append(F)
        Qs.append(Q)
    zs = [z[k] if valid[k] else None for k in range(n)]
    xs, Ps, _, _ = kf.batch_filter(zs, Fs=Fs, Qs=Qs)
    xs_s, _, _, _ = kf.rts_smoother(xs, Ps, Fs=Fs, Qs=Qs)
    xs_s = np.asarray(xs_s).reshape(n, 6)
    return xs_s[:, :3], xs_s[:, 3:]


def smooth_poses(
    t: np.ndarray, poses: np.ndarray, params: SmootherParams | None = None
) -> SmoothedTrajectory:
    """Smooth raw per-frame poses (N, 3) at increasing times t (N,) [s]; NaN rows = no tag."""
    p = params or SmootherParams()
    t = np.asarray(t, dtype=float)
    poses = np.asarray(poses, dtype=float)
    n = len(t)
    out_pose = np.full((n, 3), np.nan)
    out_vel = np.full((n, 3), np.nan)
    seg = np.full(n, -1, dtype=int)
    interp = np.zeros(n, dtype=bool)
    valid = np.all(np.isfinite(poses), axis=1)
    for s, (a, b) in enumerate(_segments(t, valid, p.max_gap)):
        sl = slice(a, b + 1)
        z = poses[sl].copy()
        v = valid[sl]
        th = z[v, 2]
        z[v, 2] = np.unwrap(th)
        pos, vel = _smooth_segment(t[sl], z, v, p)
        pos[:, 2] = wrap_angle(pos[:, 2])
        out_pose[sl] = pos
        out_vel[sl] = vel
        seg[sl] = s
        interp[sl] = ~v
    return SmoothedTrajectory(t, out_pose, out_vel, seg, interp)
