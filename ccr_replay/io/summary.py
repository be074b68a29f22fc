"""`describe(log) -> LogInfo`: format, duration, per-topic counts, rates, gaps, clock problems,
and which bundled profile matches (and why the others do not)."""

from __future__ import annotations

import struct
from array import array
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ccr_replay.io.profile import BUNDLED_PROFILES, load_profile

if TYPE_CHECKING:
    from ccr_replay.io.log import PlanarLog

__all__ = ["GAP_FACTOR", "LogInfo", "ProfileMatch", "TopicSummary", "describe"]

#: An interval longer than GAP_FACTOR × the topic's median interval counts as a gap.
GAP_FACTOR = 2.5


@dataclass(frozen=True)
class TopicSummary:
    """One topic: `count` messages read (`index_count`: what the storage claims, or None),
    `rate_hz` (count − 1 over the span of log times; None under 2 messages), `gaps` (intervals
    > GAP_FACTOR × median), `max_gap_s`, and header stamps going backwards (`backwards`,
    `worst_backwards_s`; None when the type has no header)."""

    name: str
    type: str
    count: int
    rate_hz: float | None
    gaps: int
    max_gap_s: float | None
    index_count: int | None
    first_s: float | None
    last_s: float | None
    backwards: int | None
    worst_backwards_s: float | None


@dataclass(frozen=True)
class ProfileMatch:
    """Whether a bundled profile fits the log; `missing` required topics, `wrong_type`,
    `missing_optional` (fine, but that signal will be absent)."""

    name: str
    matches: bool
    missing: list[str] = field(default_factory=list)
    wrong_type: list[str] = field(default_factory=list)
    missing_optional: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class LogInfo:
    """Summary of a log; `to_dict()` is the `ccr-replay info --json` object."""

    path: str
    format: str
    storage_files: list[str]
    duration_s: float
    start_s: float | None
    end_s: float | None
    message_count: int
    topics: list[TopicSummary]
    profile: str | None
    profiles: list[ProfileMatch]
    warnings: list[str]

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-compatible data."""
        return asdict(self)


def _header_stamp(raw: bytes, encoding: str) -> float | None:
    """Stamp [s] of a message whose first field is std_msgs/Header, read from raw bytes.

    CDR: 4-byte encapsulation, then int32 sec, uint32 nanosec. ROS 1: uint32 seq, uint32 sec,
    uint32 nsec.
    """
    if len(raw) < 12:
        return None
    if encoding == "cdr":
        little = raw[1] == 1
        sec, nsec = struct.unpack_from("<iI" if little else ">iI", raw, 4)
    elif encoding == "ros1":
        sec, nsec = struct.unpack_from("<II", raw, 4)
    else:
        return None
    return sec + nsec * 1e-9


def _has_header(msgtype: str) -> bool:
    name = msgtype.rsplit("/", 1)[-1]
    return name.endswith("Stamped") or name in {
        "Image",
        "CompressedImage",
        "CameraInfo",
        "PrimitiveCommand",
        "SimState",
        "Imu",
        "JointState",
    }


def _profile_match(name: str, topics: dict) -> ProfileMatch:
    from ccr_replay.io.log import _profile_problems

    missing, wrong, optional = _profile_problems(load_profile(name), topics)
    return ProfileMatch(name, not missing and not wrong, missing, wrong, optional)


def describe(log: PlanarLog) -> LogInfo:
    """Read every message's log time (and raw header stamp) once; decode nothing else."""
    src = log.source
    # compact per-topic columns (8 bytes per message) rather than lists of Python objects
    times: dict[str, array] = {t: array("q") for t in src.topics}
    stamps: dict[str, array] = {t: array("d") for t in src.topics}
    header = {t: _has_header(m.msgtype) for t, m in src.topics.items()}
    for topic, t_ns, raw in src.iter_raw():
        times[topic].append(t_ns)
        if header[topic]:
            st = _header_stamp(bytes(raw[:16]), src.topics[topic].encoding)
            if st is not None:
                stamps[topic].append(st)
    out: list[TopicSummary] = []
    warnings = list(log.warnings)
    t_min, t_max, total = None, None, 0
    for topic, meta in src.topics.items():
        t = np.frombuffer(times[topic], dtype=np.int64)
        n = int(t.size)
        total += n
        rate = gaps = max_gap = None
        first = last = None
        if n:
            t_sorted = np.sort(t)
            first, last = t_sorted[0] * 1e-9, t_sorted[-1] * 1e-9
            t_min = first if t_min is None else min(t_min, first)
            t_max = last if t_max is None else max(t_max, last)
        gaps = 0
        if n >= 2:
            d = np.diff(np.sort(t)) * 1e-9
            span = (t.max() - t.min()) * 1e-9
            rate = (n - 1) / span if span > 0 else None
            med = float(np.median(d))
            gaps = int((d > GAP_FACTOR * med).sum()) if med > 0 else 0
            max_gap = float(d.max())
        back = worst = None
        if header[topic] and stamps[topic]:
            s = np.frombuffer(stamps[topic], dtype=np.float64)
            ds = np.diff(s)
            back = int((ds < 0).sum())
            run_max = np.maximum.accumulate(s)
            worst = float((run_max - s).max()) if s.size else 0.0
            if back:
                warnings.append(
                    f"{log.path}: topic '{topic}': header stamps go backwards {back} times "
                    f"(worst {worst:.6f} s)"
                )
        if meta.index_count is not None and meta.index_count != n:
            warnings.append(
                f"{log.path}: topic '{topic}': read {n} messages but the storage index says "
                f"{meta.index_count}"
            )
        out.append(
            TopicSummary(
                topic,
                meta.msgtype,
                n,
                rate,
                gaps,
                max_gap,
                meta.index_count,
                first,
                last,
                back,
                worst,
            )
        )
    if total == 0:
        from ccr_replay.io.errors import EmptyLogError

        raise EmptyLogError(f"{log.path}: empty log (no messages)")
    matches = [_profile_match(name, src.topics) for name in BUNDLED_PROFILES]
    chosen = next((m.name for m in matches if m.matches), None)
    files = [str(Path(p)) for p in src.detected.storage_files]
    return LogInfo(
        path=str(log.path),
        format=log.format,
        storage_files=files,
        duration_s=float((t_max - t_min) if t_min is not None else 0.0),
        start_s=t_min,
        end_s=t_max,
        message_count=total,
        topics=sorted(out, key=lambda s: s.name),
        profile=chosen,
        profiles=matches,
        warnings=list(dict.fromkeys(warnings)),
    )
