"""Projection of 3D hand poses and sensor wrenches to the plane P (DESIGN §2, §3.2).

Pure numpy, vectorised over samples. Conventions: tangent t̂_h = (cos θ_h, sin θ_h), normal
n̂_h = (sin θ_h, −cos θ_h) (from the palm into the object); the wrench out is the one the hand
exerts on the object, torque about the TCP, about z_P.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ccr_replay.io.profile import Profile
from ccr_replay.io.tf import make_transform, quat_to_matrix

__all__ = [
    "PlanarProjector",
    "WrenchChain",
    "axis_vector",
    "hand_components_to_plane",
    "project_poses",
    "sensor_to_hand_components",
    "wrap_angle",
]


def wrap_angle(a):
    """Wrap angles [rad] to (−π, π]."""
    a = np.asarray(a, dtype=float)
    w = np.mod(a + np.pi, 2 * np.pi) - np.pi
    return np.where(w == -np.pi, np.pi, w)


def axis_vector(name: str) -> np.ndarray:
    """Unit vector of an axis name ``x``, ``-y``, ``+z`` …"""
    sign = -1.0 if name.startswith("-") else 1.0
    v = np.zeros(3)
    v["xyz".index(name.strip("+-"))] = sign
    return v


def project_poses(
    positions: np.ndarray,
    quaternions: np.ndarray,
    T_plane_poseframe: np.ndarray,
    profile: Profile,
) -> np.ndarray:
    """Hand poses in P from poses of the pose child frame in `pose_frame`.

    `positions` (N, 3) [m], `quaternions` (N, 4) xyzw, `T_plane_poseframe` = `T_P←pose_frame`
    (4×4). Returns (N, 3): x_h [m], y_h [m], θ_h [rad] of the TCP, with θ_h from the profile's
    normal and tangent axes of the TCP frame (their least-squares angle in P).
    """
    positions = np.asarray(positions, dtype=float).reshape(-1, 3)
    R_pose = quat_to_matrix(np.asarray(quaternions, dtype=float).reshape(-1, 4))
    T_tcp = make_transform(profile.hand.tcp_in_pose.translation, profile.hand.tcp_in_pose.rotation)
    R_pp = T_plane_poseframe[:3, :3]
    # TCP position in pose frame, then in P
    tcp_pos = positions + np.einsum("nij,j->ni", R_pose, T_tcp[:3, 3])
    p_plane = tcp_pos @ R_pp.T + T_plane_poseframe[:3, 3]
    R_plane_tcp = np.einsum("ij,njk,kl->nil", R_pp, R_pose, T_tcp[:3, :3])
    n = R_plane_tcp @ axis_vector(profile.hand.normal_axis)
    t = R_plane_tcp @ axis_vector(profile.hand.tangent_axis)
    # sin θ = n_x = t_y, cos θ = −n_y = t_x
    theta = np.arctan2(n[:, 0] + t[:, 1], t[:, 0] - n[:, 1])
    return np.column_stack([p_plane[:, 0], p_plane[:, 1], wrap_angle(theta)])


@dataclass(frozen=True)
class WrenchChain:
    """The fixed part of the wrench pipeline: `R` and `p` of `T_TCP←wrench frame`, the axes
    n̂, t̂ in the TCP frame, and the sign of the input (+1 on hand, −1 on object)."""

    R: np.ndarray
    p: np.ndarray
    n_axis: np.ndarray
    t_axis: np.ndarray
    sign: float

    @classmethod
    def from_profile(cls, profile: Profile, T_tcp_sensor: np.ndarray) -> WrenchChain:
        """Build from the profile and the resolved `T_TCP←wrench frame`."""
        return cls(
            R=T_tcp_sensor[:3, :3].copy(),
            p=T_tcp_sensor[:3, 3].copy(),
            n_axis=axis_vector(profile.hand.normal_axis),
            t_axis=axis_vector(profile.hand.tangent_axis),
            sign=1.0 if profile.wrench.sign == "on_hand" else -1.0,
        )


def sensor_to_hand_components(forces, torques, chain: WrenchChain) -> np.ndarray:
    """Environment-on-hand wrench in hand components (F_n, F_t, τ) about the TCP.

    `forces`, `torques` (N, 3) in the wrench frame, torque about its origin [N, N m]. The
    torque is moved to the TCP: m_TCP = R m + p × (R f), p the wrench-frame origin in the TCP
    frame. τ is about n̂ × t̂ (= +z_P for a right-handed palm frame).
    """
    f = chain.sign * np.asarray(forces, dtype=float).reshape(-1, 3)
    m = chain.sign * np.asarray(torques, dtype=float).reshape(-1, 3)
    f_tcp = f @ chain.R.T
    m_tcp = m @ chain.R.T + np.cross(chain.p, f_tcp)
    z = np.cross(chain.n_axis, chain.t_axis)
    return np.column_stack([f_tcp @ chain.n_axis, f_tcp @ chain.t_axis, m_tcp @ z])


def remove_hand_weight(hand: np.ndarray, theta_h, mass: float, com, g: float) -> np.ndarray:
    """Subtract the hand's own weight from on-hand components (F_n, F_t, τ).

    The weight (0, −m g) in P has hand components W_n = m g cos θ_h, W_t = −m g sin θ_h and
    torque c_n W_t − c_t W_n about the TCP, with the COM at (c_n, c_t) [m] in the (n̂, t̂) basis.
    """
    if mass == 0.0:
        return hand
    th = np.asarray(theta_h, dtype=float)
    wn, wt = mass * g * np.cos(th), -mass * g * np.sin(th)
    cn, ct = com
    out = hand.copy()
    out[:, 0] -= wn
    out[:, 1] -= wt
    out[:, 2] -= cn * wt - ct * wn
    return out


def hand_components_to_plane(on_hand: np.ndarray, theta_h) -> np.ndarray:
    """From on-hand (F_n, F_t, τ) to the hand-on-object wrench in P.

    Returns (N, 5): f_x, f_y, tau, f_normal, f_tangent (DESIGN §2), where the on-object wrench
    is the negated on-hand one and F = F_n n̂_h + F_t t̂_h.
    """
    th = np.asarray(theta_h, dtype=float)
    fn, ft, tau = -on_hand[:, 0], -on_hand[:, 1], -on_hand[:, 2]
    s, c = np.sin(th), np.cos(th)
    fx = fn * s + ft * c
    fy = -fn * c + ft * s
    return np.column_stack([fx, fy, tau, fn, ft])


def _quat_rows(x: float, y: float, z: float, w: float) -> tuple[tuple[float, ...], ...]:
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if n == 0.0:
        return ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    x, y, z, w = x / n, y / n, z / n, w / n
    return (
        (1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)),
        (2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)),
        (2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)),
    )


class PlanarProjector:
    """Per-sample (scalar, pure Python) twin of `project_poses` and the wrench pipeline, for
    the streaming path where numpy's per-call overhead would dominate. Same conventions and
    results (to rounding) as the vectorised functions."""

    def __init__(
        self, profile: Profile, T_plane_poseframe: np.ndarray, chain: WrenchChain, bias
    ) -> None:
        T_tcp = make_transform(
            profile.hand.tcp_in_pose.translation, profile.hand.tcp_in_pose.rotation
        )
        self._Rpp = T_plane_poseframe[:2, :3].tolist()  # only the x, y rows of P are needed
        self._tpp = T_plane_poseframe[:2, 3].tolist()
        self._ptcp = T_tcp[:3, 3].tolist()
        n_tcp = T_tcp[:3, :3] @ axis_vector(profile.hand.normal_axis)
        t_tcp = T_tcp[:3, :3] @ axis_vector(profile.hand.tangent_axis)
        self._n, self._t = n_tcp.tolist(), t_tcp.tolist()
        z = np.cross(chain.n_axis, chain.t_axis)
        # on-hand components as linear maps of (f, m) in the sensor frame:
        # F_n = s n·R f, F_t = s t·R f, tau = s z·(R m + p × R f) = s (R^T z)·m + s (z × p)·R f
        s = chain.sign
        self._fn = (s * (chain.n_axis @ chain.R)).tolist()
        self._ft = (s * (chain.t_axis @ chain.R)).tolist()
        self._tm = (s * (z @ chain.R)).tolist()
        self._tf = (s * (np.cross(z, chain.p) @ chain.R)).tolist()
        w = profile.wrench
        self._mg, self._com = w.hand_mass * w.gravity, w.hand_com
        self._bias = [float(b) for b in bias]

    def pose(self, pos, q) -> tuple[float, float, float]:
        """(x_h, y_h, θ_h) in P of one pose (position [m], quaternion xyzw)."""
        R = _quat_rows(*q)
        p = [pos[i] + sum(R[i][j] * self._ptcp[j] for j in range(3)) for i in range(3)]
        A = self._Rpp
        x = A[0][0] * p[0] + A[0][1] * p[1] + A[0][2] * p[2] + self._tpp[0]
        y = A[1][0] * p[0] + A[1][1] * p[1] + A[1][2] * p[2] + self._tpp[1]
        rn = [sum(R[i][j] * self._n[j] for j in range(3)) for i in range(3)]
        rt = [sum(R[i][j] * self._t[j] for j in range(3)) for i in range(3)]
        nx = sum(A[0][i] * rn[i] for i in range(3))
        ny = sum(A[1][i] * rn[i] for i in range(3))
        tx = sum(A[0][i] * rt[i] for i in range(3))
        ty = sum(A[1][i] * rt[i] for i in range(3))
        th = math.atan2(nx + ty, tx - ny)
        return x, y, (math.pi if th == -math.pi else th)

    def wrench(self, f, m, theta: float) -> tuple[float, float, float, float, float]:
        """(f_x, f_y, tau, f_normal, f_tangent) of one sensor sample at hand angle θ_h."""
        hn = sum(a * b for a, b in zip(self._fn, f, strict=True))
        ht = sum(a * b for a, b in zip(self._ft, f, strict=True))
        tau = sum(a * b for a, b in zip(self._tm, m, strict=True)) + sum(
            a * b for a, b in zip(self._tf, f, strict=True)
        )
        s, c = math.sin(theta), math.cos(theta)
        if self._mg:
            wn, wt = self._mg * c, -self._mg * s
            hn, ht = hn - wn, ht - wt
            tau -= self._com[0] * wt - self._com[1] * wn
        fn = -(hn - self._bias[0])
        ft = -(ht - self._bias[1])
        tq = -(tau - self._bias[2])
        return fn * s + ft * c, -fn * c + ft * s, tq, fn, ft
