"""Pinhole camera looking at the plane P: projection of plane points, back-projection of pixels.

A thin binding of the shared `ccr_replay.model.camera.PinholeCamera` to one plane z_P = face_z
and one extrinsic transform, with vision's own input checks and `VisionError`s.

Pixel convention: OpenCV / ROS, pixel centres at integer coordinates (u right, v down).
Optical frame: x right, y down, z forward. `T_plane_camera` is the 4×4 homogeneous transform
T_P←camera_optical (as `PlanarLog.camera_in_plane()` returns it). Points of the object's
camera-facing face lie on the plane z_P = `face_z` [m].
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ccr_replay.model.camera import PinholeCamera
from ccr_replay.vision.errors import VisionError

__all__ = ["PlaneCamera"]


@dataclass(frozen=True)
class PlaneCamera:
    """A calibrated camera and the plane z_P = `face_z` it looks at.

    Attributes:
        width, height: image size [px].
        K: 3×3 intrinsic matrix [px].
        D: distortion coefficients (plumb bob, OpenCV order); empty or zeros for none.
        T_plane_camera: 4×4 T_P←camera_optical [m].
        face_z: z_P of the plane the rays are intersected with [m].
    """

    width: int
    height: int
    K: np.ndarray
    D: np.ndarray
    T_plane_camera: np.ndarray
    face_z: float = 0.0
    _pinhole: PinholeCamera = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        K = np.asarray(self.K, dtype=float).reshape(3, 3)
        D = np.asarray(self.D if self.D is not None else [], dtype=float).ravel()
        T = np.asarray(self.T_plane_camera, dtype=float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise VisionError(f"vision: camera_in_plane must be a finite 4×4 matrix, got {T!r}")
        if not np.all(np.isfinite(K)) or K[0, 0] <= 0 or K[1, 1] <= 0:
            raise VisionError(f"vision: camera_info K must have positive focal lengths, got {K}")
        if self.width <= 0 or self.height <= 0:
            raise VisionError(f"vision: camera_info size must be positive, got "
                              f"{self.width}×{self.height}")
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "D", D)
        object.__setattr__(self, "T_plane_camera", T)
        object.__setattr__(self, "_pinhole", PinholeCamera(self.width, self.height, K, D))

    @classmethod
    def from_camera_info(
        cls, info: object, T_plane_camera: np.ndarray, face_z: float
    ) -> PlaneCamera:
        """Build from a `CameraInfo`-like object (`width`, `height`, `K`, `D`)."""
        try:
            return cls(
                width=int(info.width),  # type: ignore[attr-defined]
                height=int(info.height),  # type: ignore[attr-defined]
                K=np.asarray(info.K, dtype=float),  # type: ignore[attr-defined]
                D=np.asarray(info.D if info.D is not None else [], dtype=float),  # type: ignore[attr-defined]
                T_plane_camera=np.asarray(T_plane_camera, dtype=float),
                face_z=float(face_z),
            )
        except (AttributeError, ValueError, TypeError) as exc:
            raise VisionError(f"vision: unusable camera_info ({exc})") from None

    def project(self, points_xy: np.ndarray) -> np.ndarray:
        """Pixels (N, 2) of plane points (N, 2) [m] at z_P = face_z (NaN behind the camera)."""
        pts = np.atleast_2d(np.asarray(points_xy, dtype=float))
        P = np.column_stack([pts[:, 0], pts[:, 1], np.full(len(pts), self.face_z)])
        return self._pinhole.project_from_plane(P, self.T_plane_camera)

    def backproject(self, pixels: np.ndarray) -> np.ndarray:
        """Plane points (N, 2) [m] where the rays of pixels (N, 2) meet z_P = face_z.

        Rows whose ray is parallel to the plane or meets it behind the camera are NaN.
        """
        px = np.atleast_2d(np.asarray(pixels, dtype=float))
        return self._pinhole.intersect_plane(self.T_plane_camera, px, self.face_z)

    def in_image(self, u: float, v: float) -> bool:
        """Whether pixel (u, v) lies in the image (centres at integers: −0.5 ≤ u < width − 0.5)."""
        return self._pinhole.in_image(u, v)
