"""Ground truth's camera model: the shared pinhole model built from a ROS CameraInfo.

The model itself (undistortion, rays, projection, plane intersection) is
`ccr_replay.model.camera.PinholeCamera`; this module adds the CameraInfo reading rules of the
ground-truth stage and keeps the names other code imports (`CameraModel`, `invert_transform`).

Pixel convention (used everywhere in this package): OpenCV's and ROS's — integer pixel
coordinates are pixel *centres*; (0, 0) is the centre of the top-left pixel; u to the right,
v down. Camera optical frame: z forward, x right, y down (REP-103 `_optical`).

Extrinsics are a 4x4 homogeneous `T_P_cam` (= T_P←camera_optical): a point X_cam in the
camera optical frame has coordinates T_P_cam @ [X_cam, 1] in the plane frame P [m].
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ccr_replay.groundtruth.errors import GroundTruthError
from ccr_replay.model.camera import PinholeCamera
from ccr_replay.model.rotation import invert_transform

__all__ = ["CameraModel", "invert_transform"]


class CameraModel(PinholeCamera):
    """Intrinsics of a pinhole camera (`PinholeCamera`) with ground truth's CameraInfo reader.

    Attributes:
        width, height: image size [px].
        K: 3x3 intrinsic matrix [px] (fx, fy, cx, cy; OpenCV pixel-centre convention).
        D: plumb-bob distortion (k1, k2, p1, p2[, k3, ...]), unitless; empty or zeros = none.
    """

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
