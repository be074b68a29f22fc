"""On-disk cache of tag detections, keyed by (log content hash, frame index, backend, params).

All file access of the ground-truth stage lives here; the CLI / pipeline creates a
`DetectionCache` and passes the per-log view (`LogDetectionCache`) to the stage.

Layout under the cache root (env `CCR_REPLAY_CACHE`, default `~/.cache/ccr-replay`):
``detections/<content hash>/<backend>-<params hash>.json`` — one JSON file per log and detector
configuration, mapping frame index → detections (normalised corners, see `detection`). The
params hash covers every `DetectorParams` field, the backend library's version and the
corner-convention schema, so a change of any of them is a miss. Files are written to a temporary
name and renamed (never half-written). ``hashes.json`` memoises content hashes by
(absolute path, size, mtime) so that an unchanged multi-GB log is hashed once.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from ccr_replay.config import config_hash, to_dict
from ccr_replay.groundtruth.detection import DetectorParams, TagDetection
from ccr_replay.groundtruth.errors import GroundTruthError

__all__ = ["DetectionCache", "LogDetectionCache", "content_hash", "default_cache_dir"]

#: Bumped whenever the normalised corner convention or the file format changes.
_SCHEMA = 1


def default_cache_dir() -> Path:
    """`$CCR_REPLAY_CACHE`, else `~/.cache/ccr-replay`."""
    env = os.environ.get("CCR_REPLAY_CACHE")
    return Path(env).expanduser() if env else Path.home() / ".cache" / "ccr-replay"


def _files_of(path: Path) -> list[Path]:
    if path.is_dir():
        return sorted(p for p in path.rglob("*") if p.is_file())
    return [path]


def content_hash(path: str | Path) -> str:
    """SHA-256 (hex, 32 chars) of a file's bytes, or of a directory's files (names + bytes)."""
    path = Path(path)
    if not path.exists():
        raise GroundTruthError(f"{path}: no such file or directory")
    h = hashlib.sha256()
    for f in _files_of(path):
        if path.is_dir():
            h.update(str(f.relative_to(path)).encode() + b"\0")
        with f.open("rb") as fh:
            for block in iter(lambda fh=fh: fh.read(1 << 20), b""):
                h.update(block)
    return h.hexdigest()[:32]


def _atomic_write_text(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _backend_version(backend: str) -> str:
    if backend == "opencv":
        import cv2

        return f"opencv-{cv2.__version__}"
    if backend == "pupil":
        from importlib.metadata import version

        return f"pupil-apriltags-{version('pupil-apriltags')}"
    return backend


def detector_key(params: DetectorParams) -> str:
    """File stem for a detector configuration: `<backend>-<hash of params, version, schema>`."""
    blob: dict[str, Any] = {"params": to_dict(params), "version": _backend_version(params.backend),
                            "schema": _SCHEMA}
    return f"{params.backend}-{config_hash(blob)}"


def _from_json(d: dict[str, Any]) -> TagDetection:
    q = d.get("quality")
    corners = np.asarray(d["corners"], dtype=float).reshape(4, 2)
    return TagDetection(int(d["id"]), corners, str(d["backend"]),
                        float("nan") if q is None else float(q))


class LogDetectionCache:
    """Detections of one log under one detector configuration (frame index → detections).

    `get` / `put` work in memory; `flush` writes the file atomically (also on `__exit__`).
    Counters `hits` and `misses` tell how much detection work a run did.
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        self._frames: dict[int, list[TagDetection]] = {}
        self._dirty = False
        self.hits = 0
        self.misses = 0
        if path.is_file():
            try:
                data = json.loads(path.read_text("utf-8"))
                if data.get("schema") == _SCHEMA:
                    for k, dets in data["frames"].items():
                        self._frames[int(k)] = [_from_json(d) for d in dets]
            except (ValueError, KeyError, TypeError):
                self._frames = {}  # a corrupt cache file is a miss, rewritten on flush

    def __len__(self) -> int:
        return len(self._frames)

    def get(self, frame_index: int) -> list[TagDetection] | None:
        """Cached detections of a frame (an empty list = "detected nothing"), None = miss."""
        hit = self._frames.get(int(frame_index))
        if hit is None:
            self.misses += 1
        else:
            self.hits += 1
        return hit

    def put(self, frame_index: int, detections: list[TagDetection]) -> None:
        """Store a frame's detections (in memory until `flush`)."""
        self._frames[int(frame_index)] = list(detections)
        self._dirty = True

    def flush(self) -> None:
        """Write the cache file (temporary file + rename) if anything changed."""
        if not self._dirty:
            return
        frames = {
            str(k): [
                {"id": d.tag_id, "corners": np.asarray(d.corners).round(6).tolist(),
                 "backend": d.backend,
                 "quality": None if not np.isfinite(d.quality) else float(d.quality)}
                for d in v
            ]
            for k, v in sorted(self._frames.items())
        }
        _atomic_write_text(self.path, json.dumps({"schema": _SCHEMA, "frames": frames}))
        self._dirty = False

    def __enter__(self) -> LogDetectionCache:
        return self

    def __exit__(self, *exc: object) -> None:
        self.flush()


class DetectionCache:
    """The detection cache directory (see the module docstring)."""

    def __init__(self, root: str | Path | None = None) -> None:
        self.root = Path(root).expanduser() if root is not None else default_cache_dir()

    def log_hash(self, log_path: str | Path) -> str:
        """Content hash of a log, memoised by (absolute path, total size, newest mtime)."""
        path = Path(log_path).resolve()
        files = _files_of(path) if path.exists() else []
        if not files:
            raise GroundTruthError(f"{log_path}: no such file or directory")
        stats = [f.stat() for f in files]
        key = f"{path}|{sum(s.st_size for s in stats)}|{max(s.st_mtime_ns for s in stats)}"
        index_path = self.root / "hashes.json"
        try:
            index = json.loads(index_path.read_text("utf-8")) if index_path.is_file() else {}
        except ValueError:
            index = {}
        if key in index:
            return str(index[key])
        digest = content_hash(path)
        index[key] = digest
        with contextlib.suppress(OSError):  # an unwritable cache only costs a re-hash
            _atomic_write_text(index_path, json.dumps(index))
        return digest

    def for_log(self, log_path: str | Path, params: DetectorParams) -> LogDetectionCache:
        """The cache view of one log and one detector configuration."""
        digest = self.log_hash(log_path)
        return LogDetectionCache(self.root / "detections" / digest / f"{detector_key(params)}.json")
