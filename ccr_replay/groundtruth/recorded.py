"""Recorded tag detections (apriltag_ros `AprilTagDetectionArray`) as `TagDetection`s.

apriltag_ros publishes, per tag, `id[]`, `size[]` and a `PoseWithCovarianceStamped` of the tag
frame in the camera optical frame — no corners. Its tag frame is the official AprilTag one
with x right, y up and z out of the tag towards the camera (it solves PnP with corner k at the
normalised layout corner k, see `detection`). To feed the same planar pipeline as re-detected
frames, the four corners of the recorded pose are projected through the camera model
(distortion included), giving corners in our normalised order and pixel convention; the
`backend` field says "recorded".
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ccr_replay.groundtruth.camera import CameraModel
from ccr_replay.groundtruth.detection import TagDetection
from ccr_replay.groundtruth.planar_pose import tag_corner_layout
from ccr_replay.model.rotation import quat_to_matrix

__all__ = ["RecordedTag", "detections_from_recorded", "quaternion_to_rotation"]


@dataclass(frozen=True)
class RecordedTag:
    """One recorded tag: id, black-square size [m], pose of the tag in the camera optical frame
    (position [m], quaternion x, y, z, w)."""

    tag_id: int
    size: float
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]


def quaternion_to_rotation(q: Sequence[float]) -> np.ndarray:
    """Unit quaternion (x, y, z, w) → 3x3 rotation matrix (zero quaternion → identity);
    `ccr_replay.model.quat_to_matrix`."""
    return quat_to_matrix(np.asarray(q, dtype=float))


def detections_from_recorded(tags: Sequence[RecordedTag], camera: CameraModel,
                             corner_frame: str = "official") -> list[TagDetection]:
    """Project recorded tag poses to corner detections (tags behind the camera are dropped).

    The recorded poses are in the official tag frame; with `corner_frame="opencv-texture"`
    the corners are re-indexed to that frame (see `detection`), like the detectors do.
    """
    from ccr_replay.groundtruth.detection import opencv_rotation_steps

    roll = 0 if corner_frame == "official" else -opencv_rotation_steps()
    out = []
    for tag in tags:
        R = quaternion_to_rotation(tag.orientation)
        layout = tag_corner_layout(float(tag.size))
        pts = np.column_stack([layout, np.zeros(4)]) @ R.T + np.asarray(tag.position, float)
        if np.any(pts[:, 2] <= 0) or not np.all(np.isfinite(pts)):
            continue
        corners = np.roll(camera.project(pts), roll, axis=0)
        out.append(TagDetection(int(tag.tag_id), corners, "recorded"))
    return out
