"""Palm geometry, hand-frame wrench components and centres of pressure (DESIGN §2, §2.2–2.3).

Conventions (binding, DESIGN §2): the palm is a segment of length 2l centred on the TCP at
r_h = (x_h, y_h) with angle θ_h; tangent t̂_h = (cos θ_h, sin θ_h), normal
n̂_h = (sin θ_h, −cos θ_h) pointing from the palm into the object (θ_h = 0: palm faces down).
The wrench w_h = (F_x, F_y, τ) is exerted **by the hand on the object**, in the plane frame P,
torque about the TCP [N, N, N·m]. Hand components: F_n = F·n̂_h (≥ 0 when pressing),
F_t = F·t̂_h. Torques are z components (CCW positive); a × b = a_x b_y − a_y b_x.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ccr_replay.model.se2 import cross2

__all__ = [
    "PALM_HALF_LENGTH",
    "hand_normal",
    "hand_tangent",
    "hand_to_world_wrench",
    "line_cop",
    "palm_cop",
    "palm_cop_point",
    "palm_endpoints",
    "transport_torque",
    "world_to_hand_wrench",
]

#: Palm half-length l [m] (the palm is 2l = 0.10 m long, thesis App. D and DESIGN §2).
PALM_HALF_LENGTH = 0.05


def hand_tangent(theta_h: ArrayLike) -> NDArray[np.float64]:
    """Palm tangent t̂_h = (cos θ_h, sin θ_h); shape (…, 2)."""
    th = np.asarray(theta_h, dtype=float)
    return np.stack([np.cos(th), np.sin(th)], axis=-1)


def hand_normal(theta_h: ArrayLike) -> NDArray[np.float64]:
    """Palm normal n̂_h = (sin θ_h, −cos θ_h), pointing into the object; shape (…, 2)."""
    th = np.asarray(theta_h, dtype=float)
    return np.stack([np.sin(th), -np.cos(th)], axis=-1)


def world_to_hand_wrench(wrench: ArrayLike, theta_h: ArrayLike) -> NDArray[np.float64]:
    """(F_x, F_y, τ) in P → (F_n, F_t, τ) hand components (torque unchanged, about the TCP).

    Broadcasts: ``wrench`` (…, 3), ``theta_h`` (…) [rad].
    """
    w = np.asarray(wrench, dtype=float)
    c, s = np.cos(theta_h), np.sin(theta_h)
    f_n = s * w[..., 0] - c * w[..., 1]
    f_t = c * w[..., 0] + s * w[..., 1]
    return np.stack([f_n, f_t, w[..., 2]], axis=-1)


def hand_to_world_wrench(wrench_hand: ArrayLike, theta_h: ArrayLike) -> NDArray[np.float64]:
    """(F_n, F_t, τ) hand components → (F_x, F_y, τ) in P. Inverse of `world_to_hand_wrench`."""
    w = np.asarray(wrench_hand, dtype=float)
    c, s = np.cos(theta_h), np.sin(theta_h)
    f_x = s * w[..., 0] + c * w[..., 1]
    f_y = -c * w[..., 0] + s * w[..., 1]
    return np.stack([f_x, f_y, w[..., 2]], axis=-1)


def palm_cop(f_normal: ArrayLike, tau: ArrayLike, min_normal: float = 0.0
             ) -> NDArray[np.float64] | float:
    """Palm centre of pressure c = −τ / F_n [m] along t̂_h from the TCP (eq. 2.52).

    Where F_n ≤ ``min_normal`` [N] (no or too little contact) the result is NaN.
    """
    fn = np.asarray(f_normal, dtype=float)
    tq = np.asarray(tau, dtype=float)
    ok = fn > max(min_normal, 0.0)
    c = np.where(ok, -tq / np.where(ok, fn, 1.0), np.nan)
    return float(c) if c.ndim == 0 else c


def palm_cop_point(hand_pose: ArrayLike, f_normal: ArrayLike, tau: ArrayLike,
                   min_normal: float = 0.0) -> NDArray[np.float64]:
    """The palm COP as a point in P [m]: r_h + c t̂_h (NaN where there is no contact)."""
    hp = np.asarray(hand_pose, dtype=float)
    c = np.asarray(palm_cop(f_normal, tau, min_normal))
    return hp[..., :2] + c[..., None] * hand_tangent(hp[..., 2])


def palm_endpoints(hand_pose: ArrayLike, half_length: float = PALM_HALF_LENGTH
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The palm's two ends in P [m]: (r_h − l t̂_h, r_h + l t̂_h)."""
    hp = np.asarray(hand_pose, dtype=float)
    t = hand_tangent(hp[..., 2])
    return hp[..., :2] - half_length * t, hp[..., :2] + half_length * t


def transport_torque(tau: ArrayLike, force: ArrayLike, from_point: ArrayLike,
                     to_point: ArrayLike) -> NDArray[np.float64] | float:
    """Resultant torque about ``to_point`` of a wrench (F, τ) given about ``from_point``.

    τ_to = τ_from + (r_from − r_to) × F (eq. 2.29 / 2.34). Points in m, F in N, τ in N·m.
    """
    r = np.asarray(from_point, dtype=float) - np.asarray(to_point, dtype=float)
    out = np.asarray(tau, dtype=float) + np.asarray(cross2(r, force))
    return float(out) if out.ndim == 0 else out


def line_cop(force: ArrayLike, tau: ArrayLike, ref_point: ArrayLike, point_g: ArrayLike,
             point_h: ArrayLike) -> float:
    """γ of the centre of pressure Q = γ r_G + (1 − γ) r_H on the line GH (eq. 2.37).

    (F, τ) is the contact wrench with torque about ``ref_point``; Q is the point of the line
    where the resultant torque vanishes. Q lies on the segment iff 0 ≤ γ ≤ 1. Returns NaN when
    the force is parallel to the line (no unique COP).
    """
    g = np.asarray(point_g, dtype=float)
    h = np.asarray(point_h, dtype=float)
    f = np.asarray(force, dtype=float)
    tau_h = transport_torque(tau, f, ref_point, h)  # torque about H
    den = float(cross2(g - h, f))
    if abs(den) < 1e-12 * max(1.0, float(np.linalg.norm(f))):
        return float("nan")
    # τ_Q = τ_H + (H − Q) × F = τ_H − γ (G − H) × F = 0
    return float(tau_h) / den
