"""AprilTag ground truth (DESIGN §5): detection, camera model, calibration, planar object pose,
smoothing and GT labels.

Conventions: plane frame P (DESIGN §2); pixels with integer coordinates at pixel centres; tag
corners in the official AprilTag order (see `detection`); SI units.
"""

from ccr_replay.groundtruth.cache import DetectionCache, LogDetectionCache, content_hash
from ccr_replay.groundtruth.calibration import (
    CalibrationParams,
    CalibrationResult,
    calibrate_extrinsics,
)
from ccr_replay.groundtruth.camera import CameraModel, invert_transform
from ccr_replay.groundtruth.detection import (
    DetectorParams,
    TagDetection,
    TagDetector,
    make_detector,
    official_tag_bits,
    opencv_rotation_steps,
)
from ccr_replay.groundtruth.errors import CalibrationError, GroundTruthError
from ccr_replay.groundtruth.labels import CONTACTS, LabelParams, compute_labels
from ccr_replay.groundtruth.planar_pose import (
    TagPose,
    fit_rigid_2d,
    intersect_plane,
    tag_pose_planar,
    tag_pose_pnp,
)
from ccr_replay.groundtruth.smoothing import SmoothedTrajectory, SmootherParams, smooth_poses
from ccr_replay.groundtruth.stage import (
    FrameResult,
    GroundTruthParams,
    GroundTruthResult,
    GroundTruthStage,
)

__all__ = [
    "CONTACTS",
    "CalibrationError",
    "CalibrationParams",
    "CalibrationResult",
    "CameraModel",
    "DetectionCache",
    "DetectorParams",
    "FrameResult",
    "GroundTruthError",
    "GroundTruthParams",
    "GroundTruthResult",
    "GroundTruthStage",
    "LabelParams",
    "LogDetectionCache",
    "SmoothedTrajectory",
    "SmootherParams",
    "TagDetection",
    "TagDetector",
    "TagPose",
    "calibrate_extrinsics",
    "compute_labels",
    "content_hash",
    "fit_rigid_2d",
    "intersect_plane",
    "invert_transform",
    "make_detector",
    "official_tag_bits",
    "opencv_rotation_steps",
    "smooth_poses",
    "tag_pose_planar",
    "tag_pose_pnp",
]
