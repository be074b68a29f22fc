"""The results archive of one run (DESIGN §9) and atomic writing of folders and files.

Layout of an archive folder::

    results.json         metrics, resolved config, provenance, timings, and what the report needs
    timeseries.parquet   one row per estimator step: t [s] and `<source>_<quantity>` columns
    frames/              a few raw camera frames (JPEG) chosen for the report overlays
    figures/             the report's figures as PNG (rebuilt by the report)
    report.html          self-contained report (figures embedded)
    report.pdf           the same content, one figure per page

`results.json` top-level keys: `schema`, `metrics`, `config`, `config_hash`, `provenance`,
`timings`, and the report inputs `log`, `commands`, `stages`, `notes`, `frames`, `camera`,
`friction`. NaN is stored as null.

An archive is built in a hidden temporary folder next to the target and renamed into place in
one step (`atomic_directory`), so an interrupted run (Ctrl-C included) never leaves a half
archive; a previous archive at the target survives an interrupted rerun.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import os
import shutil
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ccr_replay.report.errors import ArchiveError

__all__ = [
    "ARCHIVE_SCHEMA",
    "Archive",
    "atomic_directory",
    "atomic_write_bytes",
    "jsonable",
    "load_archive",
]

#: Value of `results.json`'s `schema` key.
ARCHIVE_SCHEMA = "ccr-replay-results/1"
_REQUIRED_KEYS = ("metrics", "config", "provenance", "timings")


def jsonable(obj: Any) -> Any:
    """Plain JSON data: NumPy scalars/arrays → numbers/lists, NaN/inf → None, tuples → lists."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return jsonable(obj.item())
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, Path):
        return str(obj)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return jsonable(dataclasses.asdict(obj))
    return obj


@contextlib.contextmanager
def atomic_directory(target: str | Path) -> Iterator[Path]:
    """Yield a fresh temporary folder beside `target`; on success rename it to `target`.

    On any exception (KeyboardInterrupt included) the temporary folder is removed and the
    exception propagates; an existing `target` is left untouched. On success an existing
    `target` is replaced (moved aside, then deleted after the rename).
    """
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.parent / f".{target.name}.tmp-{uuid.uuid4().hex[:8]}"
    tmp.mkdir()
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old: Path | None = None
    try:
        if target.exists():
            old = target.parent / f".{target.name}.old-{uuid.uuid4().hex[:8]}"
            os.replace(target, old)
        os.replace(tmp, target)
    except BaseException:
        if old is not None and not target.exists():
            os.replace(old, target)
            old = None
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    finally:
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write `data` to a temporary file beside `path`, then rename it over `path`."""
    path = Path(path)
    tmp = path.parent / f".{path.name}.tmp-{uuid.uuid4().hex[:8]}"
    try:
        tmp.write_bytes(data)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


@dataclasses.dataclass
class Archive:
    """An archive in memory: `results` (the JSON dict), `timeseries`, and its folder `root`."""

    root: Path
    results: dict[str, Any]
    timeseries: pd.DataFrame

    def frame_path(self, record: dict[str, Any]) -> Path:
        """Absolute path of a frame record's image file (record from `results['frames']`)."""
        return self.root / str(record["file"])

    def write(self) -> None:
        """Write `results.json` and `timeseries.parquet` into `root` (each atomically)."""
        self.root.mkdir(parents=True, exist_ok=True)
        blob = json.dumps(jsonable(self.results), indent=1, sort_keys=False, allow_nan=False)
        atomic_write_bytes(self.root / "results.json", blob.encode("utf-8"))
        tmp = self.root / f".timeseries.parquet.tmp-{uuid.uuid4().hex[:8]}"
        try:
            self.timeseries.to_parquet(tmp, index=False)
            os.replace(tmp, self.root / "timeseries.parquet")
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise


def load_archive(path: str | Path) -> Archive:
    """Read an archive folder; `ArchiveError` names the missing or malformed file."""
    root = Path(path)
    if not root.is_dir():
        raise ArchiveError(f"{root}: not a results archive folder")
    rj = root / "results.json"
    if not rj.is_file():
        raise ArchiveError(f"{rj}: missing (not a results archive)")
    try:
        results = json.loads(rj.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ArchiveError(f"{rj}: not valid JSON ({exc})") from None
    if not isinstance(results, dict):
        raise ArchiveError(f"{rj}: top level is not an object")
    missing = [k for k in _REQUIRED_KEYS if k not in results]
    if missing:
        raise ArchiveError(f"{rj}: missing key(s) {', '.join(missing)}")
    tp = root / "timeseries.parquet"
    if not tp.is_file():
        raise ArchiveError(f"{tp}: missing")
    try:
        ts = pd.read_parquet(tp)
    except Exception as exc:  # pyarrow raises several unrelated types for bad files
        raise ArchiveError(f"{tp}: unreadable parquet ({type(exc).__name__}: {exc})") from None
    if "t" not in ts.columns:
        raise ArchiveError(f"{tp}: no column 't'")
    return Archive(root=root, results=results, timeseries=ts)
