"""Projection of 3D hand poses and sensor wrenches to the plane P (DESIGN §2, §3.2).

Pure numpy, vectorised over samples. Conventions: tangent t̂_h = (cos θ_h, sin θ_h), normal
n̂_h = (sin θ_h, −cos θ_h) (from the palm into the object); the wrench out is the one the hand
exerts on the object, torque about the TCP, about z_P.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ccr_replay.io.profile import Profile
from ccr_replay.io.tf import make_transform, quat_to_matrix

__all__ = [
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
