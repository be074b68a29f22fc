"""Standalone MCAP source on the `mcap` library (ros2msg/ros2idl + cdr, ros1msg + ros1, json).

Messages are streamed record by record (constant memory). The summary, when the file has one,
gives the channel list and the per-channel message counts used for the cross-check; without a
summary (or when the file is truncated) one pre-scan pass collects channels and counts. A
truncated file yields what was completely written, with one warning line.
"""

from __future__ import annotations

import json
import struct
from collections.abc import Collection, Iterator
from pathlib import Path
from types import SimpleNamespace
from typing import Any

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Footer, Message, Schema
from mcap.stream_reader import StreamReader

from ccr_replay.io.detect import MCAP_MAGIC, DetectedLog
from ccr_replay.io.errors import LogError, TruncatedLogError, UnknownMessageTypeError
from ccr_replay.io.msgdefs import normalize_msgtype, typestore_from_definitions
from ccr_replay.io.source import TopicMeta

__all__ = ["McapSource", "plain_ros2_mcap"]

_READ_ERRORS = (McapError, struct.error, EOFError, ValueError, OSError)


def _namespace(obj: Any) -> Any:
    if isinstance(obj, dict):
        return SimpleNamespace(**{k: _namespace(v) for k, v in obj.items()})
    if isinstance(obj, list):
        return [_namespace(v) for v in obj]
    return obj


def _ends_with_magic(path: Path) -> bool:
    size = path.stat().st_size
    if size < 2 * len(MCAP_MAGIC):
        return False
    with path.open("rb") as fh:
        fh.seek(size - len(MCAP_MAGIC))
        return fh.read() == MCAP_MAGIC


def plain_ros2_mcap(path: Path) -> bool:
    """Whether `path` is a complete MCAP with a summary (statistics, chunk indexes) whose
    channels are all cdr with ros2msg/ros2idl schemas (what rosbags' reader handles)."""
    if not _ends_with_magic(path):
        return False
    try:
        with path.open("rb") as fh:
            summary = make_reader(fh).get_summary()
    except _READ_ERRORS:
        return False
    if summary is None or summary.statistics is None or not summary.chunk_indexes:
        return False
    if not summary.channels:
        return False
    for ch in summary.channels.values():
        sc = summary.schemas.get(ch.schema_id)
        if ch.message_encoding != "cdr" or sc is None or sc.encoding not in ("ros2msg", "ros2idl"):
            return False
    return True


class McapSource:
    """A `RawSource` over one or several MCAP files (several: rosbag2 storage order)."""

    def __init__(self, detected: DetectedLog, files: Collection[Path]) -> None:
        self.detected = detected
        self.files = list(files)
        self.warnings: list[str] = []
        self.topics: dict[str, TopicMeta] = {}
        self._channels: dict[tuple[int, int], tuple[str, str, str]] = {}  # (file, id) → ...
        self._schemas: dict[tuple[int, int], Schema] = {}
        self._recoverable_end: dict[int, int] = {}
        defs: dict[str, tuple[str, str]] = {}
        ros1_defs: dict[str, tuple[str, str]] = {}
        counts: dict[str, int | None] = {}
        for k, path in enumerate(self.files):
            summary = None
            if _ends_with_magic(path):
                try:
                    with path.open("rb") as fh:
                        summary = make_reader(fh).get_summary()
                except _READ_ERRORS:
                    summary = None
            if summary is not None and summary.channels and summary.statistics is not None:
                for cid, ch in summary.channels.items():
                    sc = summary.schemas.get(ch.schema_id)
                    self._add_channel(k, ch, sc, defs, ros1_defs)
                    n = summary.statistics.channel_message_counts.get(cid, 0)
                    prev = counts.get(ch.topic, 0)
                    counts[ch.topic] = None if prev is None else prev + n
            else:
                self._prescan(k, path, defs, ros1_defs, counts)
        self._ts2, bad2 = typestore_from_definitions(defs, ros1=False)
        self._ts1, bad1 = typestore_from_definitions(ros1_defs, ros1=True)
        self._bad = {**bad2, **bad1}
        for topic, meta in list(self.topics.items()):
            self.topics[topic] = TopicMeta(meta.name, meta.msgtype, meta.encoding, counts[topic])

    # -- set-up ----------------------------------------------------------------------------
    def _add_channel(self, k, ch: Channel, sc: Schema | None, defs, ros1_defs) -> None:
        enc = ch.message_encoding
        if enc == "cdr":
            encoding = "cdr"
        elif enc == "ros1":
            encoding = "ros1"
        elif enc == "json":
            encoding = "json"
        else:
            encoding = enc or "unknown"
        msgtype = normalize_msgtype(sc.name) if sc is not None and sc.name else "(no schema)"
        if sc is not None and encoding in ("cdr", "ros1"):
            text = sc.data.decode("utf-8", "replace")
            fmt = "idl" if sc.encoding == "ros2idl" else "msg"
            (ros1_defs if encoding == "ros1" else defs).setdefault(msgtype, (fmt, text))
        self._channels[(k, ch.id)] = (ch.topic, msgtype, encoding)
        if ch.topic not in self.topics:
            self.topics[ch.topic] = TopicMeta(ch.topic, msgtype, encoding, None)

    def _prescan(self, k, path: Path, defs, ros1_defs, counts) -> None:
        n_msgs = 0
        per_topic: dict[str, int] = {}
        last_t = None
        complete = False
        with path.open("rb") as fh:
            reader = StreamReader(fh, skip_magic=False)
            try:
                for rec in reader.records:
                    if isinstance(rec, Schema):
                        self._schemas[(k, rec.id)] = rec
                    elif isinstance(rec, Channel):
                        self._add_channel(
                            k, rec, self._schemas.get((k, rec.schema_id)), defs, ros1_defs
                        )
                    elif isinstance(rec, Message):
                        topic = self._channels[(k, rec.channel_id)][0]
                        per_topic[topic] = per_topic.get(topic, 0) + 1
                        n_msgs += 1
                        last_t = rec.log_time
                    elif isinstance(rec, Footer):
                        complete = True
            except _READ_ERRORS:
                complete = False
            except KeyError:
                raise LogError(f"{path}: message on an undeclared MCAP channel") from None
        for topic in per_topic:
            counts.setdefault(topic, None)
        for topic in self.topics:
            counts.setdefault(topic, None)
        if not complete:
            if n_msgs == 0:
                raise TruncatedLogError(
                    f"{path}: truncated MCAP with no complete message to recover"
                )
            self.warnings.append(
                f"{path}: truncated MCAP (no footer/summary); recovered {n_msgs} complete "
                f"messages on {len(per_topic)} topics, up to log time {last_t / 1e9:.3f} s"
            )
        self._recoverable_end[k] = n_msgs

    # -- reading ---------------------------------------------------------------------------
    def iter_raw(self, topics: Collection[str] | None = None) -> Iterator[tuple[str, int, bytes]]:
        """Yield `(topic, log_time_ns, rawdata)` in file order."""
        want = None if topics is None else set(topics)
        for k, path in enumerate(self.files):
            with path.open("rb") as fh:
                reader = StreamReader(fh, skip_magic=False)
                try:
                    for rec in reader.records:
                        if isinstance(rec, Message):
                            topic = self._channels[(k, rec.channel_id)][0]
                            if want is None or topic in want:
                                yield topic, rec.log_time, rec.data
                        elif isinstance(rec, Channel) and (k, rec.id) not in self._channels:
                            self._channels[(k, rec.id)] = (rec.topic, "(no schema)", "unknown")
                except _READ_ERRORS:
                    if k not in self._recoverable_end:
                        raise LogError(f"{path}: MCAP became unreadable while reading") from None

    def decode(self, topic: str, rawdata: bytes) -> object:
        """Deserialize one message of `topic` by its channel encoding."""
        meta = self.topics[topic]
        if meta.msgtype in self._bad:
            raise UnknownMessageTypeError(
                f"{self.detected.path}: topic '{topic}': cannot decode {meta.msgtype} "
                f"({self._bad[meta.msgtype]})"
            )
        try:
            if meta.encoding == "cdr":
                return self._ts2.deserialize_cdr(rawdata, meta.msgtype)
            if meta.encoding == "ros1":
                return self._ts1.deserialize_ros1(rawdata, meta.msgtype)
            if meta.encoding == "json":
                return _namespace(json.loads(rawdata))
        except (KeyError, ValueError) as exc:
            raise UnknownMessageTypeError(
                f"{self.detected.path}: topic '{topic}': cannot decode {meta.msgtype} "
                f"with encoding {meta.encoding} ({str(exc)[:80]})"
            ) from None
        except Exception as exc:
            raise LogError(
                f"{self.detected.path}: topic '{topic}': corrupt {meta.msgtype} message "
                f"({str(exc)[:80]})"
            ) from None
        raise UnknownMessageTypeError(
            f"{self.detected.path}: topic '{topic}': unsupported message encoding '{meta.encoding}'"
        )

    def close(self) -> None:
        """Nothing held open between iterations."""
