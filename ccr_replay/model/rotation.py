"""3D rotations and rigid transforms: quaternion ↔ matrix, 4×4 homogeneous transforms.

Quaternions are (x, y, z, w) as in ROS `geometry_msgs/Quaternion`. `T_a←b` maps coordinates in
frame b to frame a; a pose (translation t [m], rotation q) of frame b in frame a is `T_a←b`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["invert_transform", "make_transform", "quat_to_matrix", "rotation_to_quaternion"]


def quat_to_matrix(q: ArrayLike) -> np.ndarray:
    """Rotation matrices from quaternions xyzw, shape (..., 4) → (..., 3, 3); normalised.

    A zero quaternion (unset) is read as the identity.
    """
    q = np.asarray(q, dtype=float)
    flat = q.reshape(-1, 4).copy()
    norm = np.linalg.norm(flat, axis=1)
    flat[norm == 0] = (0.0, 0.0, 0.0, 1.0)
    x, y, z, w = (flat / np.linalg.norm(flat, axis=1, keepdims=True)).T
    out = np.empty((flat.shape[0], 3, 3))
    out[:, 0, 0] = 1 - 2 * (y * y + z * z)
    out[:, 0, 1] = 2 * (x * y - z * w)
    out[:, 0, 2] = 2 * (x * z + y * w)
    out[:, 1, 0] = 2 * (x * y + z * w)
    out[:, 1, 1] = 1 - 2 * (x * x + z * z)
    out[:, 1, 2] = 2 * (y * z - x * w)
    out[:, 2, 0] = 2 * (x * z - y * w)
    out[:, 2, 1] = 2 * (y * z + x * w)
    out[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return out.reshape(*q.shape[:-1], 3, 3)


def rotation_to_quaternion(R: ArrayLike) -> tuple[float, float, float, float]:
    """3×3 rotation matrix → unit quaternion (x, y, z, w) with w ≥ 0 (Shepperd's method:
    divide by the largest of 4w², 4x², 4y², 4z² for accuracy)."""
    R = np.asarray(R, dtype=float)
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0:
        s = np.sqrt(tr + 1.0) * 2
        w, x = 0.25 * s, (R[2, 1] - R[1, 2]) / s
        y, z = (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = np.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2]) * 2
        w, x = (R[2, 1] - R[1, 2]) / s, 0.25 * s
        y, z = (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s
    elif R[1, 1] > R[2, 2]:
        s = np.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2]) * 2
        w, x = (R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s
        y, z = 0.25 * s, (R[1, 2] + R[2, 1]) / s
    else:
        s = np.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1]) * 2
        w, x = (R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s
        y, z = (R[1, 2] + R[2, 1]) / s, 0.25 * s
    quat = np.array([x, y, z, w])
    quat /= np.linalg.norm(quat)
    if quat[3] < 0:
        quat = -quat
    return (float(quat[0]), float(quat[1]), float(quat[2]), float(quat[3]))


def make_transform(
    translation: Sequence[float] = (0.0, 0.0, 0.0),
    rotation: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
) -> np.ndarray:
    """4×4 `T_parent←child` from a translation [m] and a quaternion xyzw."""
    T = np.eye(4)
    T[:3, :3] = quat_to_matrix(rotation)
    T[:3, 3] = np.asarray(translation, dtype=float)
    return T


def invert_transform(T: ArrayLike) -> np.ndarray:
    """Inverse of a rigid 4×4 transform: (R, t) → (Rᵀ, −Rᵀ t)."""
    T = np.asarray(T, dtype=float)
    R = T[:3, :3]
    out = np.eye(4)
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ T[:3, 3]
    return out
