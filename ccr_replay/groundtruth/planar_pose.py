"""Planar tag pose from one detection: ray–plane intersection + 2D rigid fit, or IPPE PnP.

The object moves in a known plane, so each detected corner's viewing ray is intersected with
the tag's plane z_P = z_tag (the object's front face) and a 2D rigid transform (Kabsch /
Umeyama without scale, in 2D) is fitted from the tag's corner layout (tag frame) to those
points. That has 3 degrees of freedom instead of the 6 of a free PnP, and is the default.
`tag_pose_pnp` (`cv2.SOLVEPNP_IPPE_SQUARE`) gives the free 6-DoF pose for cross-checks
(its out-of-plane tilt and z offset tell how well the plane assumption holds).

Frames: P (DESIGN §2); the tag frame as in `detection` (official AprilTag, x right, y up);
poses (x, y, θ) are SE(2) in P [m, m, rad].
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ccr_replay.groundtruth.camera import CameraModel
from ccr_replay.groundtruth.errors import GroundTruthError
from ccr_replay.model import wrap_angle

__all__ = [
    "TagPose",
    "fit_rigid_2d",
    "intersect_plane",
    "tag_corner_layout",
    "tag_pose_planar",
    "tag_pose_pnp",
]


@dataclass(frozen=True)
class TagPose:
    """A tag's planar pose in P.

    Attributes:
        pose: (x, y, θ) of the tag centre and x axis in P [m, m, rad].
        residual: RMS distance between the fitted layout and the plane points [m] (planar),
            or RMS reprojection error [px] (PnP).
        z: tag-centre z_P [m] (the given plane for the planar method; PnP's estimate).
        tilt: angle between the tag normal and z_P [rad] (0 for the planar method).
        method: "planar" or "pnp".
    """

    pose: np.ndarray
    residual: float
    z: float
    tilt: float
    method: str


def tag_corner_layout(size: float) -> np.ndarray:
    """Black-square corners (4, 2) in the tag frame [m], normalised order (BL, BR, TR, TL)."""
    h = size / 2.0
    return np.array([[-h, -h], [h, -h], [h, h], [-h, h]])


def intersect_plane(
    camera: CameraModel, T_P_cam: np.ndarray, pixels: np.ndarray, z: float
) -> np.ndarray:
    """Intersect the viewing rays of (distorted) pixels with the plane z_P = z.

    Returns (N, 2) points (x, y) in P [m]; rows are NaN when a ray is parallel to the plane
    or the intersection lies behind the camera. (`PinholeCamera.intersect_plane`.)
    """
    return camera.intersect_plane(T_P_cam, pixels, z)


def fit_rigid_2d(
    src: np.ndarray, dst: np.ndarray, weights: np.ndarray | None = None
) -> tuple[np.ndarray, float]:
    """Least-squares rigid transform T = (x, y, θ) with dst ≈ R(θ) src + (x, y).

    2D Kabsch: centre both point sets, θ = atan2(Σ w (s × d), Σ w (s · d)). Returns the pose
    and the weighted RMS residual [same unit as the points]. Needs ≥ 2 distinct points.
    """
    src = np.asarray(src, dtype=float)
    dst = np.asarray(dst, dtype=float)
    if src.shape != dst.shape or src.ndim != 2 or src.shape[1] != 2 or len(src) < 2:
        raise GroundTruthError(f"fit_rigid_2d: need matching (N>=2, 2) arrays, got "
                               f"{src.shape} and {dst.shape}")
    w = np.ones(len(src)) if weights is None else np.asarray(weights, dtype=float)
    w = w / w.sum()
    cs = w @ src
    cd = w @ dst
    s = src - cs
    d = dst - cd
    cross = np.sum(w * (s[:, 0] * d[:, 1] - s[:, 1] * d[:, 0]))
    dot = np.sum(w * (s[:, 0] * d[:, 0] + s[:, 1] * d[:, 1]))
    theta = float(np.arctan2(cross, dot))
    c, sn = np.cos(theta), np.sin(theta)
    R = np.array([[c, -sn], [sn, c]])
    t = cd - R @ cs
    res = dst - (src @ R.T + t)
    rms = float(np.sqrt(np.sum(w * np.sum(res**2, axis=1))))
    return np.array([t[0], t[1], theta]), rms


def tag_pose_planar(
    corners_px: np.ndarray,
    camera: CameraModel,
    T_P_cam: np.ndarray,
    tag_size: float,
    z: float,
) -> TagPose | None:
    """Tag pose from its 4 normalised corners by ray–plane intersection and 2D rigid fit.

    Returns None when a corner ray misses the plane.
    """
    pts = intersect_plane(camera, T_P_cam, corners_px, z)
    if not np.all(np.isfinite(pts)):
        return None
    pose, rms = fit_rigid_2d(tag_corner_layout(tag_size), pts)
    return TagPose(pose, rms, float(z), 0.0, "planar")


def tag_pose_pnp(
    corners_px: np.ndarray, camera: CameraModel, T_P_cam: np.ndarray, tag_size: float
) -> TagPose | None:
    """Free 6-DoF tag pose by `cv2.SOLVEPNP_IPPE_SQUARE`, expressed as a planar pose in P.

    θ is the direction of the tag's x axis projected on the plane; `tilt` and `z` report how far
    the solution is from the plane assumption. Returns None when PnP fails.
    """
    h = tag_size / 2.0
    # IPPE_SQUARE's required object-point order: (-h, h), (h, h), (h, -h), (-h, -h) = TL, TR,
    # BR, BL of our normalised order (BL, BR, TR, TL) reversed.
    obj = np.array([[-h, h, 0], [h, h, 0], [h, -h, 0], [-h, -h, 0]], dtype=np.float64)
    img = np.asarray(corners_px, dtype=np.float64)[::-1].reshape(4, 1, 2)
    dist = camera.dist_coeffs
    ok, rvec, tvec = cv2.solvePnP(obj, img, camera.K, dist, flags=cv2.SOLVEPNP_IPPE_SQUARE)
    if not ok:
        return None
    R_ct, _ = cv2.Rodrigues(rvec)
    T_ct = np.eye(4)
    T_ct[:3, :3] = R_ct
    T_ct[:3, 3] = tvec.ravel()
    T_pt = T_P_cam @ T_ct
    proj, _ = cv2.projectPoints(obj, rvec, tvec, camera.K, dist)
    rms = float(np.sqrt(np.mean(np.sum((proj.reshape(4, 2) - img.reshape(4, 2)) ** 2, axis=1))))
    x_axis = T_pt[:3, 0]
    theta = float(wrap_angle(np.arctan2(x_axis[1], x_axis[0])))
    tilt = float(np.arccos(np.clip(T_pt[2, 2], -1.0, 1.0)))
    return TagPose(np.array([T_pt[0, 3], T_pt[1, 3], theta]), rms, float(T_pt[2, 3]), tilt,
                   "pnp")

