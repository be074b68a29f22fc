"""Recovering reader for ROS 1 bags (v2.0) whose index is missing or damaged.

A crashed `rosbag record` leaves chunks but no index (index_pos 0) or a file cut short. This
scanner walks the records from the start: chunk records are decompressed (none, bz2, lz4) and
their connection and message records collected; a chunk cut short is kept only when it is
uncompressed (up to its last complete message). Record layout (ROS wiki, "Bags/Format/2.0"):
``header_len:u32, header (fields: len:u32 'name=value'), data_len:u32, data``.
"""

from __future__ import annotations

import bz2
import struct
from collections.abc import Collection, Iterator
from typing import BinaryIO

import lz4.frame

from ccr_replay.io.detect import ROS1_MAGIC, DetectedLog
from ccr_replay.io.errors import LogError, TruncatedLogError, UnknownMessageTypeError
from ccr_replay.io.msgdefs import normalize_msgtype, typestore_from_definitions
from ccr_replay.io.source import TopicMeta

__all__ = ["Ros1ScanSource"]

_OP_MSG, _OP_CHUNK, _OP_CONN = 0x02, 0x05, 0x07


def _fields(buf: bytes) -> dict[str, bytes]:
    out: dict[str, bytes] = {}
    pos = 0
    while pos + 4 <= len(buf):
        (n,) = struct.unpack_from("<I", buf, pos)
        pos += 4
        field = buf[pos : pos + n]
        pos += n
        name, _, value = field.partition(b"=")
        out[name.decode("ascii", "replace")] = value
    return out


def _records(buf: bytes | memoryview) -> Iterator[tuple[int, dict[str, bytes], bytes]]:
    """Complete records of an in-memory (decompressed chunk) buffer; stops at a cut."""
    pos, size = 0, len(buf)
    while pos + 4 <= size:
        (hlen,) = struct.unpack_from("<I", buf, pos)
        if pos + 4 + hlen + 4 > size:
            return
        head = _fields(bytes(buf[pos + 4 : pos + 4 + hlen]))
        (dlen,) = struct.unpack_from("<I", buf, pos + 4 + hlen)
        start = pos + 8 + hlen
        if start + dlen > size:
            return
        yield head.get("op", b"\x00")[0], head, bytes(buf[start : start + dlen])
        pos = start + dlen


def _file_records(fh: BinaryIO) -> Iterator[tuple[int, dict[str, bytes], bytes, bool]]:
    """Top-level records of the file: (op, header, data, complete)."""
    fh.seek(len(ROS1_MAGIC))
    while True:
        raw = fh.read(4)
        if len(raw) < 4:
            return
        (hlen,) = struct.unpack("<I", raw)
        head_bytes = fh.read(hlen)
        if len(head_bytes) < hlen:
            return
        head = _fields(head_bytes)
        raw = fh.read(4)
        if len(raw) < 4:
            return
        (dlen,) = struct.unpack("<I", raw)
        data = fh.read(dlen)
        op = head.get("op", b"\x00")[0]
        yield op, head, data, len(data) == dlen
        if len(data) < dlen:
            return


class Ros1ScanSource:
    """A `RawSource` that scans a ROS 1 bag's records (no index needed)."""

    def __init__(self, detected: DetectedLog) -> None:
        self.detected = detected
        self.path = detected.storage_files[0]
        self.warnings: list[str] = []
        self._conn_topic: dict[int, str] = {}
        defs: dict[str, tuple[str, str]] = {}
        types: dict[str, str] = {}
        counts: dict[str, int] = {}
        self._n = 0
        self._last = 0
        self._lost_chunks = 0
        for op, head, data in self._walk(count_lost=True):
            if op == _OP_CONN:
                self._add_conn(head, data, defs, types)
            elif op == _OP_MSG:
                topic = self._conn_topic.get(struct.unpack("<I", head["conn"])[0])
                if topic is not None:
                    counts[topic] = counts.get(topic, 0) + 1
                    self._n += 1
                    sec, nsec = struct.unpack("<II", head["time"])
                    self._last = max(self._last, sec * 10**9 + nsec)
        if self._n == 0:
            raise TruncatedLogError(f"{self.path}: truncated bag with no complete message")
        self._ts, self._bad = typestore_from_definitions(defs, ros1=True)
        self.topics = {
            t: TopicMeta(t, types[t], "ros1", None)
            for t in dict.fromkeys(self._conn_topic.values())
        }
        lost = f", {self._lost_chunks} incomplete chunk(s) dropped" if self._lost_chunks else ""
        self.recovery_note = (
            f"recovered {self._n} messages on {len(counts)} topics by scanning, up to log time "
            f"{self._last / 1e9:.3f} s{lost}"
        )

    def _add_conn(self, head, data, defs, types) -> None:
        cid = struct.unpack("<I", head["conn"])[0]
        info = _fields(data)
        topic = (info.get("topic") or head.get("topic", b"")).decode()
        msgtype = normalize_msgtype(info.get("type", b"").decode())
        self._conn_topic[cid] = topic
        types.setdefault(topic, msgtype)
        defs.setdefault(msgtype, ("msg", info.get("message_definition", b"").decode()))

    def _walk(self, count_lost: bool = False) -> Iterator[tuple[int, dict[str, bytes], bytes]]:
        with self.path.open("rb") as fh:
            for op, head, data, complete in _file_records(fh):
                if op == _OP_CHUNK:
                    comp = head.get("compression", b"none").decode()
                    if not complete and comp != "none":
                        if count_lost:
                            self._lost_chunks += 1
                        return
                    try:
                        if comp == "bz2":
                            data = bz2.decompress(data)
                        elif comp == "lz4":
                            data = lz4.frame.decompress(data)
                        elif comp != "none":
                            raise LogError(f"{self.path}: unknown chunk compression '{comp}'")
                    except (OSError, RuntimeError, ValueError):
                        if count_lost:
                            self._lost_chunks += 1
                        continue
                    yield from _records(data)
                elif complete and op in (_OP_CONN, _OP_MSG):
                    yield op, head, data

    def iter_raw(self, topics: Collection[str] | None = None) -> Iterator[tuple[str, int, bytes]]:
        """Yield `(topic, log_time_ns, rawdata)` in file order."""
        want = None if topics is None else set(topics)
        for op, head, data in self._walk():
            if op == _OP_MSG:
                topic = self._conn_topic.get(struct.unpack("<I", head["conn"])[0])
                if topic is not None and (want is None or topic in want):
                    sec, nsec = struct.unpack("<II", head["time"])
                    yield topic, sec * 10**9 + nsec, data

    def decode(self, topic: str, rawdata: bytes) -> object:
        """Deserialize one ROS 1 message of `topic` with the bag's embedded definition."""
        msgtype = self.topics[topic].msgtype
        if msgtype in self._bad or msgtype not in self._ts.fielddefs:
            why = self._bad.get(msgtype, "no definition")
            raise UnknownMessageTypeError(f"{self.path}: topic '{topic}': {msgtype} ({why})")
        try:
            return self._ts.deserialize_ros1(rawdata, msgtype)
        except Exception as exc:
            raise LogError(f"{self.path}: topic '{topic}': corrupt {msgtype} ({exc})") from None

    def close(self) -> None:
        """Nothing held open."""
