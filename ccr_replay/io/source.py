"""Raw message sources: one interface over every log format, choosing a backend per format.

A `RawSource` lists its topics (`TopicMeta`) and iterates `(topic, log_time_ns, rawdata)` in
storage order (for our writers and for recorders: log-time order), decoding only on request.
Backends: rosbags' AnyReader (ROS 1 bags, rosbag2), the `mcap` stream reader (standalone MCAP,
also json channels and truncated files), and a record scanner that recovers truncated ROS 1 bags.
Recovery from a truncated file adds one line to `warnings` naming what was recovered.
"""

from __future__ import annotations

from collections.abc import Collection, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

from ccr_replay.io.detect import DetectedLog, detect_format

__all__ = ["RawSource", "TopicMeta", "open_source"]


@dataclass(frozen=True)
class TopicMeta:
    """One topic of a log.

    `msgtype` is normalised to ``pkg/msg/Type``; `encoding` is ``"cdr"``, ``"ros1"`` or
    ``"json"``; `index_count` is the message count the storage's own index/metadata/summary
    claims (None when the storage has none, e.g. a truncated file or an MCAP without summary).
    """

    name: str
    msgtype: str
    encoding: str
    index_count: int | None


class RawSource(Protocol):
    """What every backend provides."""

    detected: DetectedLog
    topics: dict[str, TopicMeta]
    warnings: list[str]

    def iter_raw(self, topics: Collection[str] | None = None) -> Iterator[tuple[str, int, bytes]]:
        """Yield `(topic, log_time_ns, rawdata)` in storage order, only of `topics` if given."""
        ...

    def decode(self, topic: str, rawdata: bytes) -> object:
        """Deserialize one message of `topic`."""
        ...

    def close(self) -> None:
        """Release files."""
        ...


def open_source(path: str | Path) -> RawSource:
    """Detect the format at `path` and open the matching backend (a `LogError` if none)."""
    detected = detect_format(path)
    if detected.fmt == "mcap":
        from ccr_replay.io.source_mcap import McapSource, plain_ros2_mcap

        if plain_ros2_mcap(detected.storage_files[0]):
            # complete, indexed, cdr-only: rosbags' reader is the faster one
            from ccr_replay.io.source_rosbags import open_rosbags_source

            return open_rosbags_source(detected)
        return McapSource(detected, detected.storage_files)
    from ccr_replay.io.source_rosbags import open_rosbags_source

    return open_rosbags_source(detected)
