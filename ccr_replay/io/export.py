"""Export the planar signals of a log as files, one per signal (Parquet or CSV).

Written into a temporary folder beside `out`, then renamed, so `out` is either complete or
absent. Files: `hand_pose`, `wrench`, `commands`, `camera_frames` (index, t, encoding),
`camera_info.json`, `static_tf.json`, `oracle` (when logged), and `export.json`
(provenance: log, format, profile, clock, warnings).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from ccr_replay.io.errors import LogError
from ccr_replay.io.log import PlanarLog

__all__ = ["export_log"]


def _write(df: pd.DataFrame, path: Path, fmt: str) -> Path:
    if fmt == "parquet":
        target = path.with_suffix(".parquet")
        df.to_parquet(target, index=False)
    else:
        target = path.with_suffix(".csv")
        df = df.copy()
        for col in df.columns:
            if df[col].dtype == object and len(df) and isinstance(df[col].iloc[0], np.ndarray):
                df[col] = [json.dumps(v.tolist()) for v in df[col]]
        df.to_csv(target, index=False, float_format="%.9g")
    return target


def export_log(log: PlanarLog, out: str | Path, fmt: str = "parquet") -> list[Path]:
    """Write the planar signals of `log` into the new folder `out`; return the file paths."""
    if fmt not in ("parquet", "csv"):
        raise LogError(f"export: unknown format '{fmt}' (parquet or csv)")
    out = Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise LogError(f"{out}: output exists and is not an empty folder")
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        raise LogError(f"{out}: parent folder does not exist")
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=parent))
    try:
        written = [
            _write(log.hand_pose(), tmp / "hand_pose", fmt),
            _write(log.wrench(), tmp / "wrench", fmt),
            _write(log.commands(), tmp / "commands", fmt),
        ]
        frames = [(f.index, f.t, f.encoding) for f in log.frames()]
        written.append(
            _write(
                pd.DataFrame(frames, columns=["index", "t", "encoding"]), tmp / "camera_frames", fmt
            )
        )
        oracle = log.oracle()
        if oracle is not None:
            written.append(_write(oracle, tmp / "oracle", fmt))
        info = log.camera_info()
        cam = None
        if info is not None:
            cam = {
                "width": info.width,
                "height": info.height,
                "K": info.K.tolist(),
                "D": info.D.tolist(),
                "P": info.P.tolist(),
                "frame_id": info.frame_id,
                "distortion_model": info.distortion_model,
            }
        T_cam = log.camera_in_plane()
        (tmp / "camera_info.json").write_text(
            json.dumps(
                {"camera_info": cam, "T_plane_camera": None if T_cam is None else T_cam.tolist()},
                indent=1,
            )
        )
        tf = log.static_tf()
        (tmp / "static_tf.json").write_text(
            json.dumps(
                [{"parent": a, "child": b, "T": T.tolist()} for a, b, T in tf.edges()], indent=1
            )
        )
        written += [tmp / "camera_info.json", tmp / "static_tf.json"]
        (tmp / "export.json").write_text(
            json.dumps(
                {
                    "log": str(log.path),
                    "format": log.format,
                    "profile": log.profile.name,
                    "clock": log.clock,
                    "warnings": log.warnings,
                },
                indent=1,
            )
        )
        written.append(tmp / "export.json")
        if out.exists():
            out.rmdir()
        os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return [out / p.name for p in written]
