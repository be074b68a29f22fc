"""ROS 1 bag and rosbag2 source on rosbags' `AnyReader`, with recovery fall-backs.

- A file detected by content but named otherwise is linked under the suffix rosbags expects.
- A ROS 1 bag with a damaged or missing index (a crashed recorder) is read by the record
  scanner (`source_ros1scan`), with one warning line.
- A rosbag2 directory with mcap storage but no `metadata.yaml`, or whose storage AnyReader
  cannot open (truncated), is read file by file with the MCAP source.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Collection, Iterator
from pathlib import Path

from rosbags.highlevel import AnyReader
from rosbags.highlevel.anyreader import AnyReaderError

from ccr_replay.io.detect import DetectedLog
from ccr_replay.io.errors import LogError, UnknownMessageTypeError
from ccr_replay.io.source import RawSource, TopicMeta
from ccr_replay.io.types import typestore

__all__ = ["RosbagsSource", "open_rosbags_source"]


def _linked(
    paths: tuple[Path, ...], suffix: str
) -> tuple[list[Path], tempfile.TemporaryDirectory | None]:
    if all(p.suffix == suffix for p in paths):
        return list(paths), None
    tmp = tempfile.TemporaryDirectory(prefix="ccr-io-")
    out = []
    for k, p in enumerate(paths):
        link = Path(tmp.name) / f"{k:04d}_{p.stem}{suffix}"
        os.symlink(p.resolve(), link)
        out.append(link)
    return out, tmp


class RosbagsSource:
    """A `RawSource` over rosbags' AnyReader (opened once, kept open until `close`)."""

    def __init__(self, detected: DetectedLog, paths: list[Path], tmp=None) -> None:
        self.detected = detected
        self.warnings: list[str] = []
        self._tmp = tmp
        self._reader = AnyReader(paths, default_typestore=typestore())
        self._reader.open()
        self._conns: dict[str, list] = {}
        self.topics: dict[str, TopicMeta] = {}
        enc = "cdr" if self._reader.is2 else "ros1"
        for c in self._reader.connections:
            self._conns.setdefault(c.topic, []).append(c)
        for topic, conns in self._conns.items():
            counts = [c.msgcount for c in conns]
            index = None if any(n is None or n < 0 for n in counts) else sum(counts)
            self.topics[topic] = TopicMeta(topic, conns[0].msgtype, enc, index)

    def iter_raw(self, topics: Collection[str] | None = None) -> Iterator[tuple[str, int, bytes]]:
        """Yield `(topic, log_time_ns, rawdata)` in log-time order."""
        if topics is None:
            conns = None
        else:
            conns = [c for t in topics for c in self._conns.get(t, [])]
            if not conns:
                return
        try:
            for c, t, raw in self._reader.messages(connections=conns):
                yield c.topic, t, raw
        except AnyReaderError as exc:
            raise LogError(f"{self.detected.path}: unreadable while reading ({exc})") from None
        except Exception as exc:  # storage-level corruption (sqlite, decompression)
            raise LogError(
                f"{self.detected.path}: unreadable while reading ({type(exc).__name__}: "
                f"{str(exc)[:100]})"
            ) from None

    def decode(self, topic: str, rawdata: bytes) -> object:
        """Deserialize one message of `topic` with the log's own definitions."""
        msgtype = self.topics[topic].msgtype
        if msgtype not in self._reader.typestore.fielddefs:
            raise UnknownMessageTypeError(
                f"{self.detected.path}: topic '{topic}': unknown message type {msgtype} "
                "(no definition in the log or in the bundled typestore)"
            )
        try:
            return self._reader.deserialize(rawdata, msgtype)
        except Exception as exc:
            raise LogError(
                f"{self.detected.path}: topic '{topic}': corrupt {msgtype} message ({exc})"
            ) from None

    def close(self) -> None:
        """Close the reader and any temporary links."""
        self._reader.close()
        if self._tmp is not None:
            self._tmp.cleanup()


def open_rosbags_source(detected: DetectedLog) -> RawSource:
    """Open a ROS 1 bag or rosbag2 log, falling back to the recovering readers."""
    from ccr_replay.io.source_mcap import McapSource

    if detected.fmt == "bag":
        paths, tmp = _linked(detected.storage_files, ".bag")
        try:
            return RosbagsSource(detected, paths, tmp)
        except AnyReaderError:
            if tmp is not None:
                tmp.cleanup()
            from ccr_replay.io.source_ros1scan import Ros1ScanSource

            src = Ros1ScanSource(detected)
            src.warnings.insert(
                0, f"{detected.path}: truncated bag (index unreadable); {src.recovery_note}"
            )
            return src
    if detected.fmt == "mcap":
        paths, tmp = _linked(detected.storage_files, ".mcap")
        try:
            return RosbagsSource(detected, paths, tmp)
        except (AnyReaderError, OSError, KeyError, ValueError):
            if tmp is not None:
                tmp.cleanup()
            return McapSource(detected, detected.storage_files)
    plain = all(not p.name.endswith(".zstd") for p in detected.storage_files)
    if detected.fmt == "rosbag2-mcap" and (not detected.has_metadata) and plain:
        return McapSource(detected, detected.storage_files)
    try:
        if detected.has_metadata:
            return RosbagsSource(detected, [detected.path])
        suffix = ".db3" if detected.fmt == "rosbag2-sqlite3" else ".mcap"
        paths, tmp = _linked(detected.storage_files, suffix)
        return RosbagsSource(detected, paths, tmp)
    except (AnyReaderError, FileNotFoundError, OSError, KeyError, ValueError) as exc:
        if detected.fmt == "rosbag2-mcap" and plain:
            src = McapSource(detected, detected.storage_files)
            src.warnings.insert(
                0,
                f"{detected.path}: rosbags cannot open it ({exc}); read "
                "the mcap storage files directly",
            )
            return src
        raise LogError(f"{detected.path}: cannot open {detected.fmt} log ({exc})") from None
