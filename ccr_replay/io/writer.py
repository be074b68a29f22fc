"""`LogWriter`: streaming writer for ROS 1 bags, rosbag2 (sqlite3, mcap) and plain MCAP.

Messages are ROS 2-flavoured instances from `ccr_replay.io.typestore()`. A connection (channel)
is created the first time a topic is written. `__exit__` always finishes the file (index,
metadata, summary), also while an exception propagates, so the part written so far stays a
valid, readable log.

Formats and compression (`compression=`):

- ``"bag"``: ROS 1 bag v2.0; chunks ``None`` | ``"bz2"`` | ``"lz4"``. Messages are converted to
  ROS 1 (Noetic) serialization; definitions and MD5 sums are embedded in the connections.
- ``"rosbag2-sqlite3"``: rosbag2 directory (version 9) with one ``.db3``; ``None`` | ``"zstd"``
  (file mode: the closed database is zstd-compressed) | ``"zstd-message"`` (each message).
- ``"rosbag2-mcap"``: rosbag2 directory with one ``.mcap``; ``None`` | ``"zstd"`` (MCAP chunk
  compression) | ``"zstd-file"`` | ``"zstd-message"``.
- ``"mcap"``: standalone MCAP, profile ``ros2``, schemas ``ros2msg``, messages ``cdr``, chunked,
  with summary and indexes; ``None`` | ``"zstd"`` | ``"lz4"`` chunk compression.
"""

from __future__ import annotations

from pathlib import Path
from types import TracebackType
from typing import Any, Literal, Self

from rosbags.rosbag1 import Writer as Ros1Writer
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin
from rosbags.rosbag2 import Writer as Ros2Writer

from ccr_replay.io.errors import LogWriteError
from ccr_replay.io.types import ros1_typestore, to_ros1, typestore

__all__ = ["FORMATS", "LogFormat", "LogWriter"]

LogFormat = Literal["bag", "rosbag2-sqlite3", "rosbag2-mcap", "mcap"]

#: Writable (and readable) log formats.
FORMATS: tuple[str, ...] = ("bag", "rosbag2-sqlite3", "rosbag2-mcap", "mcap")

_COMPRESSIONS: dict[str, tuple[str | None, ...]] = {
    "bag": (None, "none", "bz2", "lz4"),
    "rosbag2-sqlite3": (None, "none", "zstd", "zstd-file", "zstd-message"),
    "rosbag2-mcap": (None, "none", "zstd", "zstd-file", "zstd-message"),
    "mcap": (None, "none", "zstd", "lz4"),
}


class LogWriter:
    """Write a log of format `fmt` at `path` (a file, or a directory for rosbag2).

    Use as a context manager; ``write(topic, msgtype, timestamp_ns, msg)`` appends one message
    with log (receive) time `timestamp_ns` [ns since the epoch]. The target must not exist.
    """

    def __init__(
        self,
        path: str | Path,
        fmt: LogFormat | str,
        *,
        compression: str | None = None,
        chunk_size: int = 1 << 20,
    ) -> None:
        self.path = Path(path)
        if fmt not in FORMATS:
            raise LogWriteError(
                f"{self.path}: unknown log format '{fmt}' (known: {', '.join(FORMATS)})"
            )
        if compression not in _COMPRESSIONS[fmt]:
            allowed = ", ".join(str(c) for c in _COMPRESSIONS[fmt] if c)
            raise LogWriteError(
                f"{self.path}: compression '{compression}' not available for {fmt} "
                f"(choose from: {allowed})"
            )
        if compression == "none":
            compression = None
        self.fmt: str = fmt
        self.compression = compression
        self.chunk_size = int(chunk_size)
        self._writer: Any = None
        self._connections: dict[str, tuple[str, Any]] = {}
        self._ros1_cache: dict[str, object] = {}
        self._count = 0
        self._open = False

    # -- lifecycle -------------------------------------------------------------------------
    def open(self) -> Self:
        """Create the target and start writing (called by ``__enter__``)."""
        if self.path.exists():
            raise LogWriteError(f"{self.path}: exists already, not overwriting")
        if not self.path.parent.is_dir():
            raise LogWriteError(f"{self.path}: parent directory does not exist")
        if self.fmt == "bag":
            w = Ros1Writer(self.path)
            if self.compression:
                w.set_compression(Ros1Writer.CompressionFormat[self.compression.upper()])
            w.chunk_threshold = self.chunk_size
            w.open()
        elif self.fmt.startswith("rosbag2-"):
            plugin = StoragePlugin.MCAP if self.fmt == "rosbag2-mcap" else StoragePlugin.SQLITE3
            w = Ros2Writer(self.path, version=9, storage_plugin=plugin)
            if self.compression:
                mode = {
                    "zstd": CompressionMode.STORAGE
                    if plugin == StoragePlugin.MCAP
                    else CompressionMode.FILE,
                    "zstd-file": CompressionMode.FILE,
                    "zstd-message": CompressionMode.MESSAGE,
                }[self.compression]
                w.set_compression(mode, CompressionFormat.ZSTD)
            w.open()
        else:
            from mcap.writer import CompressionType
            from mcap.writer import Writer as McapWriter

            stream = self.path.open("xb")
            comp = {
                None: CompressionType.NONE,
                "zstd": CompressionType.ZSTD,
                "lz4": CompressionType.LZ4,
            }[self.compression]
            w = McapWriter(stream, chunk_size=self.chunk_size, compression=comp)
            w.start(profile="ros2", library="ccr-replay")
            self._stream = stream
        self._writer = w
        self._open = True
        return self

    def close(self) -> None:
        """Finish the file: index, metadata, summary. Idempotent."""
        if not self._open:
            return
        self._open = False
        w, self._writer = self._writer, None
        if self.fmt == "mcap":
            try:
                w.finish()
            finally:
                self._stream.close()
        else:
            w.close()

    def __enter__(self) -> Self:
        return self.open()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        # Always finish the file so that what was written so far is a valid log.
        self.close()

    # -- writing ---------------------------------------------------------------------------
    @property
    def message_count(self) -> int:
        """Messages written so far."""
        return self._count

    def _connection(self, topic: str, msgtype: str) -> Any:
        known = self._connections.get(topic)
        if known is not None:
            if known[0] != msgtype:
                raise LogWriteError(
                    f"{self.path}: topic '{topic}' was written as {known[0]}, not {msgtype}"
                )
            return known[1]
        ts = typestore()
        if msgtype not in ts.fielddefs:
            raise LogWriteError(f"{self.path}: topic '{topic}': unknown message type {msgtype}")
        w = self._writer
        if self.fmt == "bag":
            latching = 1 if topic == "/tf_static" else None
            conn = w.add_connection(topic, msgtype, typestore=ros1_typestore(), latching=latching)
        elif self.fmt.startswith("rosbag2-"):
            conn = w.add_connection(topic, msgtype, typestore=ts)
        else:
            msgdef, _ = ts.generate_msgdef(msgtype, ros_version=2)
            schema_id = w.register_schema(
                name=msgtype, encoding="ros2msg", data=msgdef.encode("utf-8")
            )
            conn = w.register_channel(topic=topic, message_encoding="cdr", schema_id=schema_id)
        self._connections[topic] = (msgtype, conn)
        return conn

    def write(self, topic: str, msgtype: str, timestamp_ns: int, msg: object) -> None:
        """Append `msg` (a ROS 2 instance of `msgtype`) on `topic` at log time `timestamp_ns`."""
        if not self._open:
            raise LogWriteError(f"{self.path}: writer is not open (use it as a context manager)")
        conn = self._connection(topic, msgtype)
        t = int(timestamp_ns)
        try:
            if self.fmt == "bag":
                ros1 = to_ros1(msg, msgtype, self._ros1_cache)
                data = ros1_typestore().serialize_ros1(ros1, msgtype)
            else:
                data = typestore().serialize_cdr(msg, msgtype)
        except Exception as exc:  # a malformed instance: name topic and type
            raise LogWriteError(
                f"{self.path}: topic '{topic}': cannot serialize {msgtype} ({exc})"
            ) from None
        if self.fmt == "mcap":
            self._writer.add_message(
                channel_id=conn, log_time=t, publish_time=t, data=bytes(data), sequence=self._count
            )
        else:
            self._writer.write(conn, t, data)
        self._count += 1
