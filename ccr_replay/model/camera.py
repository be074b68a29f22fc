"""Pinhole camera with plumb-bob distortion, and the intersection of its rays with a plane.

One camera model for every stage that looks at the plane P (ground truth, vision).

Pixel convention: OpenCV's and ROS's — integer pixel coordinates are pixel *centres*; (0, 0) is
the centre of the top-left pixel; u to the right, v down. Camera optical frame (REP-103
`_optical`): z forward, x right, y down.

Extrinsics are a 4×4 homogeneous `T_P_cam` (= T_P←camera_optical, as
`PlanarLog.camera_in_plane()` returns it): a point X_cam in the optical frame has coordinates
`T_P_cam @ [X_cam, 1]` in the plane frame P [m].
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ccr_replay.model.errors import ModelError

__all__ = ["PinholeCamera", "intersect_rays_with_plane"]

#: cv2.undistortPoints stopping rule: at most 40 iterations, or a step below 1e-10 (normalised
#: units, ≈ 1e-7 px at f ≈ 600 px) — far below any detector's corner noise. (OpenCV is imported
#: only when a distorted camera needs it: `ccr_replay.model` is imported by every stage.)
_UNDISTORT_MAX_ITER, _UNDISTORT_EPS = 40, 1e-10


@dataclass(frozen=True)
class PinholeCamera:
    """Intrinsics of a pinhole camera.

    Attributes:
        width, height: image size [px].
        K: 3×3 intrinsic matrix [px] (fx, fy, cx, cy, skew; OpenCV pixel-centre convention).
        D: plumb-bob distortion (k1, k2, p1, p2[, k3, ...]), unitless; empty or zeros = none.
    """

    width: int
    height: int
    K: np.ndarray
    D: np.ndarray
    _distorted: bool = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        K = np.asarray(self.K, dtype=float).reshape(3, 3)
        D = np.asarray(self.D if self.D is not None else [], dtype=float).ravel()
        if not np.all(np.isfinite(K)) or K[0, 0] <= 0 or K[1, 1] <= 0:
            raise ModelError(f"camera: K must be finite with positive focal lengths, got "
                             f"{K.tolist()}")
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "D", D)
        object.__setattr__(self, "_distorted", bool(D.size and np.any(D != 0.0)))

    @property
    def has_distortion(self) -> bool:
        """True when any distortion coefficient is non-zero."""
        return self._distorted

    @property
    def dist_coeffs(self) -> np.ndarray:
        """D for OpenCV calls: the coefficients, or five zeros when D is empty."""
        return self.D if self.D.size else np.zeros(5)

    def in_image(self, u: float, v: float) -> bool:
        """Whether pixel (u, v) lies in the image (centres at integers: −0.5 ≤ u < width − 0.5)."""
        return bool(-0.5 <= u < self.width - 0.5 and -0.5 <= v < self.height - 0.5)

    def undistort_pixels(self, pixels: np.ndarray) -> np.ndarray:
        """Distorted pixel coordinates (N, 2) → ideal pinhole pixel coordinates (N, 2) [px]."""
        pts = np.asarray(pixels, dtype=np.float64).reshape(-1, 1, 2)
        if not self._distorted:
            return pts.reshape(-1, 2).copy()
        import cv2

        criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, _UNDISTORT_MAX_ITER,
                    _UNDISTORT_EPS)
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
        """Points (N, 3) in the camera optical frame [m] → distorted pixels (N, 2) [px].

        Rows of points at or behind the camera (z ≤ 1e-9 m) are NaN.
        """
        cam = np.asarray(points_cam, dtype=np.float64).reshape(-1, 3)
        out = np.full((len(cam), 2), np.nan)
        front = cam[:, 2] > 1e-9
        if not np.any(front):
            return out
        if self._distorted:
            import cv2

            px, _ = cv2.projectPoints(
                cam[front].reshape(-1, 1, 3), np.zeros(3), np.zeros(3), self.K, self.D
            )
            out[front] = px.reshape(-1, 2)
        else:
            uvw = cam[front] @ self.K.T
            out[front] = uvw[:, :2] / uvw[:, 2:3]
        return out

    def project_from_plane(self, points_P: np.ndarray, T_P_cam: np.ndarray) -> np.ndarray:
        """Points (N, 3) in P [m] → distorted pixels (N, 2), given extrinsics T_P←cam.

        NaN rows for points at or behind the camera.
        """
        T = np.asarray(T_P_cam, dtype=float)
        R, t = T[:3, :3], T[:3, 3]
        pts = np.asarray(points_P, dtype=float).reshape(-1, 3)
        return self.project((pts - t) @ R)  # Rᵀ (X_P − t), row-wise

    def intersect_plane(self, T_P_cam: np.ndarray, pixels: np.ndarray, z: float) -> np.ndarray:
        """Points (N, 2) (x, y) in P [m] where the rays of (distorted) pixels meet z_P = z.

        NaN rows where a ray is parallel to the plane or meets it behind the camera.
        """
        return intersect_rays_with_plane(self.rays(pixels), T_P_cam, z)


def intersect_rays_with_plane(rays_cam: np.ndarray, T_P_cam: np.ndarray, z: float) -> np.ndarray:
    """Intersect rays from the camera centre with the plane z_P = z.

    Args:
        rays_cam: (N, 3) ray directions in the camera optical frame (any positive length).
        T_P_cam: 4×4 T_P←camera_optical [m].
        z: the plane's z_P [m].

    Returns (N, 2) points (x, y) in P [m]; rows are NaN when a ray is parallel to the plane
    or the intersection lies behind the camera.
    """
    T = np.asarray(T_P_cam, dtype=float)
    R, o = T[:3, :3], T[:3, 3]
    d = np.asarray(rays_cam, dtype=float).reshape(-1, 3) @ R.T
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = (z - o[2]) / d[:, 2]
        pts = o[None, :2] + lam[:, None] * d[:, :2]
    bad = ~np.isfinite(lam) | (lam <= 0)
    pts[bad] = np.nan
    return pts
