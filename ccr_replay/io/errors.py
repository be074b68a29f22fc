"""Error types of the log I/O package (all `CcrReplayError`, hence exit code 2 in the CLI).

Every message names the file, topic or field concerned, in one line.
"""

from __future__ import annotations

from ccr_replay.errors import CcrReplayError

__all__ = [
    "BadSampleError",
    "EmptyLogError",
    "LogError",
    "LogWriteError",
    "MissingTopicError",
    "ProfileError",
    "TruncatedLogError",
    "UnknownFormatError",
    "UnknownMessageTypeError",
]


class LogError(CcrReplayError):
    """A log that cannot be read (or written) as asked."""


class UnknownFormatError(LogError):
    """The path is not a ROS 1 bag, a rosbag2 directory or an MCAP file."""


class EmptyLogError(LogError):
    """The log holds no message at all."""


class TruncatedLogError(LogError):
    """The log is cut short and nothing useful could be recovered from it."""


class UnknownMessageTypeError(LogError):
    """A topic the profile needs has a message type we cannot decode or do not expect."""


class MissingTopicError(LogError):
    """A topic the profile requires is absent from the log."""


class ProfileError(LogError):
    """A profile (bundled or user TOML) that is malformed or does not fit the log."""


class BadSampleError(LogError):
    """A sample with non-finite values where a finite one is required."""


class LogWriteError(LogError):
    """A log that cannot be written (existing target, unknown format, bad message)."""
