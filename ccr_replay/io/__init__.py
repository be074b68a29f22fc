"""Log I/O: readers, writers, profiles and the projection of a log to the plane P (DESIGN §3).

Typical use::

    from ccr_replay.io import open_log
    with open_log("trial.mcap", profile="sim") as log:
        pose = log.hand_pose()      # t, x_h, y_h, theta_h
        wrench = log.wrench()       # t, f_x, f_y, tau, f_normal, f_tangent
        for frame in log.frames():  # lazy
            img = frame.image()     # BGR uint8
"""

from ccr_replay.io.detect import DetectedLog, detect_format
from ccr_replay.io.errors import (
    BadSampleError,
    EmptyLogError,
    LogError,
    LogWriteError,
    MissingTopicError,
    ProfileError,
    TruncatedLogError,
    UnknownFormatError,
    UnknownMessageTypeError,
)
from ccr_replay.io.export import export_log
from ccr_replay.io.log import CONTACT_NAMES, PlanarLog, open_log
from ccr_replay.io.profile import BUNDLED_PROFILES, Profile, load_profile
from ccr_replay.io.samples import (
    CameraFrame,
    CameraInfo,
    CommandSample,
    OracleSample,
    PoseSample,
    WrenchSample,
)
from ccr_replay.io.summary import LogInfo, ProfileMatch, TopicSummary
from ccr_replay.io.tf import StaticTF
from ccr_replay.io.types import ros1_typestore, typestore
from ccr_replay.io.writer import FORMATS, LogWriter

__all__ = [
    "BUNDLED_PROFILES",
    "CONTACT_NAMES",
    "FORMATS",
    "BadSampleError",
    "CameraFrame",
    "CameraInfo",
    "CommandSample",
    "DetectedLog",
    "EmptyLogError",
    "LogError",
    "LogInfo",
    "LogWriteError",
    "LogWriter",
    "MissingTopicError",
    "OracleSample",
    "PlanarLog",
    "PoseSample",
    "Profile",
    "ProfileError",
    "ProfileMatch",
    "StaticTF",
    "TopicSummary",
    "TruncatedLogError",
    "UnknownFormatError",
    "UnknownMessageTypeError",
    "WrenchSample",
    "detect_format",
    "export_log",
    "load_profile",
    "open_log",
    "ros1_typestore",
    "typestore",
]
