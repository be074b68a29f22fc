"""Log I/O: readers, writers, profiles and the projection of a log to the plane P (DESIGN §3)."""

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
from ccr_replay.io.types import ros1_typestore, typestore
from ccr_replay.io.writer import FORMATS, LogWriter

__all__ = [
    "FORMATS",
    "BadSampleError",
    "EmptyLogError",
    "LogError",
    "LogWriteError",
    "LogWriter",
    "MissingTopicError",
    "ProfileError",
    "TruncatedLogError",
    "UnknownFormatError",
    "UnknownMessageTypeError",
    "ros1_typestore",
    "typestore",
]
