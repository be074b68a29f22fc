"""Pinhole camera model with plumb-bob distortion, built from a ROS CameraInfo.

Pixel convention (used everywhere in this package): OpenCV's and ROS's — integer pixel
coordinates are pixel *centres*; (0, 0) is the centre of the top-left pixel; u to the right,
v down. Camera optical frame: z forward, x right, y down (REP-103 `_optical`).

Extrinsics are a 4x4 homogeneous `T_P_cam` (= T_P←camera_optical): a point X_cam in the
camera optical frame has coordinates T_P_cam @ [X_cam, 1] in the plane frame P [m].
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from ccr_replay.groundtruth.errors import GroundTruthError

__all__ = ["CameraModel", "invert_transform"]


def invert_transform(T: np.ndarray) -> np.ndarray:
    """Inverse of a 4x4 rigid transform."""
    T = np.asarray(T, dtype=float)
    R = T[:3, :3]
    out = np.eye(4)
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ T[:3, 3]
    return out


@dataclass(frozen=True)
class CameraModel:
    """Intrinsics of a pinhole camera.

    Attributes:
        width, height: image size [px].
        K: 3x3 intrinsic matrix [px] (fx, fy, cx, cy; OpenCV pixel-centre convention).
        D: plumb-bob distortion (k1, k2, p1, p2[, k3, ...]), unitless; empty or zeros = none.
    """

    width: int
    height: int
    K: np.ndarray
    D: np.ndarray

    @staticmethod
    def from_camera_info(info: Any, use_distortion: bool = True) -> CameraModel:
        """Build from an io `CameraInfo` (fields width, height, K 3x3, D, P 3x4).

        When `K` is all zeros (some drivers fill only P, DESIGN §3.2 pbal) the left 3x3 of P is
        used. `use_distortion=False` ignores D (profiles whose D is unreliable).
        """
        K = np.asarray(info.K, dtype=float).reshape(3, 3)
        if not np.any(K) and getattr(info, "P", None) is not None:
            K = np.asarray(info.P, dtype=float).reshape(3, 4)[:, :3]
        if K[0, 0] <= 0 or K[1, 1] <= 0:
            raise GroundTruthError(
                f"camera_info: focal length must be positive, got K={K.tolist()}"
            )
        D = np.asarray(info.D if info.D is not None else [], dtype=float).ravel()
        if not use_distortion:
            D = np.zeros(0)
        return CameraModel(int(info.width), int(info.height), K, D)

    @property
    def has_distortion(self) -> bool:
        """True when any distortion coefficient is non-zero."""
        return bool(self.D.size and np.any(self.D != 0.0))

    def _dist(self) -> np.ndarray:
        return self.D if self.D.size else np.zeros(5)

    def undistort_pixels(self, pixels: np.ndarray) -> np.ndarray:
        """Distorted pixel coordinates (N, 2) → ideal pinhole pixel coordinates (N, 2) [px]."""
        pts = np.asarray(pixels, dtype=np.float64).reshape(-1, 1, 2)
        if not self.has_distortion:
            return pts.reshape(-1, 2).copy()
        criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 40, 1e-10)
        und = cv2.undistortPoints(pts, self.K, self.D, None, self.K, criteria=criteria)
        return und.reshape(-1, 2)

    def normalized(self, pixels: np.ndarray) -> np.ndarray:
        """Distorted pixel coordinates (N, 2) → normalised image coordinates (x/z, y/z)."""
        ideal = self.undistort_pixels(pixels)
        fx, fy, cx, cy = self.K[0, 0], self.K[1, 1], self.K[0, 2], self.K[1, 2]
        skew = self.K[0, 1]
        y = (ideal[:, 1] - cy) / fy
        x = (ideal[:, 0] - cx - skew * y) / fx
        return np.column_stack([x, y])

    def rays(self, pixels: np.ndarray) -> np.ndarray:
        """Unit ray directions (N, 3) in the camera optical frame through the given pixels."""
        xy = self.normalized(pixels)
        d = np.column_stack([xy, np.ones(len(xy))])
        return d / np.linalg.norm(d, axis=1, keepdims=True)

    def project(self, points_cam: np.ndarray) -> np.ndarray:
        """Points (N, 3) in the camera optical frame [m] → distorted pixels (N, 2) [px]."""
        pts = np.asarray(points_cam, dtype=np.float64).reshape(-1, 3)
        px, _ = cv2.projectPoints(pts, np.zeros(3), np.zeros(3), self.K, self._dist())
        return px.reshape(-1, 2)

    def project_from_plane(self, points_P: np.ndarray, T_P_cam: np.ndarray) -> np.ndarray:
        """Points (N, 3) in P [m] → distorted pixels (N, 2), given extrinsics T_P←cam."""
        T_cam_P = invert_transform(T_P_cam)
        pts = np.asarray(points_P, dtype=float).reshape(-1, 3)
        cam = pts @ T_cam_P[:3, :3].T + T_cam_P[:3, 3]
        return self.project(cam)
