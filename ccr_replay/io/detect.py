"""Format detection from content (magic bytes, directory layout), not from the file suffix."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ccr_replay.io.errors import EmptyLogError, LogError, UnknownFormatError

__all__ = ["DetectedLog", "detect_format"]

ROS1_MAGIC = b"#ROSBAG V2.0\n"
MCAP_MAGIC = b"\x89MCAP0\r\n"
SQLITE_MAGIC = b"SQLite format 3\x00"
ZSTD_MAGIC = b"\x28\xb5\x2f\xfd"


@dataclass(frozen=True)
class DetectedLog:
    """What a path holds.

    `fmt` is one of ``"bag"``, ``"mcap"``, ``"rosbag2-sqlite3"``, ``"rosbag2-mcap"``;
    `storage_files` lists the data files (for rosbag2 in storage order); `has_metadata` tells
    whether a rosbag2 directory has its ``metadata.yaml``.
    """

    path: Path
    fmt: str
    storage_files: tuple[Path, ...]
    has_metadata: bool = False


def _magic(path: Path, n: int = 16) -> bytes:
    try:
        with path.open("rb") as fh:
            return fh.read(n)
    except OSError as exc:
        raise LogError(f"{path}: cannot read ({exc.strerror})") from None


def _storage_kind(path: Path) -> str | None:
    head = _magic(path)
    if head.startswith(MCAP_MAGIC):
        return "mcap"
    if head.startswith(SQLITE_MAGIC):
        return "sqlite3"
    if head.startswith(ZSTD_MAGIC):
        # file-compressed rosbag2 storage: the suffix before .zstd tells what is inside
        inner = Path(path.stem).suffix
        return {".mcap": "mcap", ".db3": "sqlite3"}.get(inner)
    return None


def _detect_dir(path: Path) -> DetectedLog:
    meta = path / "metadata.yaml"
    files = sorted(p for p in path.iterdir() if p.is_file() and p.name != "metadata.yaml")
    kinds = {p: _storage_kind(p) for p in files if p.stat().st_size > 0}
    storage = [p for p, k in kinds.items() if k is not None]
    if not storage:
        bags = [p for p in files if _magic(p, len(ROS1_MAGIC)) == ROS1_MAGIC]
        if len(bags) == 1:
            return DetectedLog(bags[0], "bag", (bags[0],))
        names = ", ".join(p.name for p in files[:5]) or "nothing"
        raise UnknownFormatError(
            f"{path}: directory without a bag (no .db3/.mcap storage file or ROS 1 bag; "
            f"found {names})"
        )
    found = {kinds[p] for p in storage}
    if len(found) > 1:
        raise UnknownFormatError(f"{path}: rosbag2 directory mixes sqlite3 and mcap storage")
    kind = found.pop()
    return DetectedLog(path, f"rosbag2-{kind}", tuple(storage), meta.is_file())


def detect_format(path: str | Path) -> DetectedLog:
    """Detect the log format at `path`; raise a `LogError` subclass naming the path if none."""
    path = Path(path)
    if not path.exists():
        raise LogError(f"{path}: no such file or directory")
    if path.is_dir():
        return _detect_dir(path)
    if path.name == "metadata.yaml":
        return _detect_dir(path.parent)
    size = path.stat().st_size
    if size == 0:
        raise EmptyLogError(f"{path}: empty file (0 bytes), not a log")
    head = _magic(path)
    if head.startswith(ROS1_MAGIC):
        return DetectedLog(path, "bag", (path,))
    if head.startswith(b"#ROSBAG V"):
        version = head[9:12].decode("ascii", "replace")
        raise UnknownFormatError(f"{path}: ROS 1 bag version {version} is not supported (2.0)")
    if head.startswith(MCAP_MAGIC):
        return DetectedLog(path, "mcap", (path,))
    kind = _storage_kind(path)
    if kind == "sqlite3":
        # a lone rosbag2 storage file; its directory may carry the metadata
        if (path.parent / "metadata.yaml").is_file():
            return _detect_dir(path.parent)
        return DetectedLog(path, "rosbag2-sqlite3", (path,))
    if kind == "mcap":
        return DetectedLog(path, "rosbag2-mcap", (path,))
    raise UnknownFormatError(
        f"{path}: unknown log format (not a ROS 1 bag, rosbag2 storage or MCAP file; "
        f"starts with {head[:8]!r})"
    )
