"""Run the vision stage over an opened log, and score it against the simulator oracle.

`replay_log(log, params, every)` takes an already opened `PlanarLog` (it does not open files),
streams its samples in log-time order through a `VisionStage`, times the JPEG decode and the
heuristic separately, and keeps the heuristic's intermediates of one frame for the App. B
debug figure. `score_frames` compares the estimates with the oracle's true vertices.

Scoring (used by `ccr-replay vision --json`):
- a processed frame is matched to the oracle sample nearest in time (within `max_dt`);
- the object is "in view" when all true vertices, on the face plane, project into the image;
- per estimated frame, the nearest-vertex error of each true vertex is its distance to the
  nearest estimated vertex [mm]; `vertex_error_mm` has the median and 95th percentile over all
  true vertices of all estimated in-view frames;
- `vertex_count_correct`: fraction of estimated in-view frames with the true vertex count;
- `estimated_fraction`: estimated frames / processed frames; `estimated_fraction_in_view`: the
  same over frames with the object in view.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from ccr_replay.vision.camera import PlaneCamera
from ccr_replay.vision.errors import VisionError
from ccr_replay.vision.estimator import VisionEstimate
from ccr_replay.vision.heuristic import HeuristicResult
from ccr_replay.vision.params import VisionParams
from ccr_replay.vision.stage import VisionStage

__all__ = ["DebugFrame", "VisionReplay", "replay_log", "score_frames"]


@dataclass(frozen=True)
class DebugFrame:
    """One frame's image and the heuristic's intermediates (for the App. B figure)."""

    index: int
    t: float
    image: np.ndarray
    result: HeuristicResult


@dataclass
class VisionReplay:
    """The outcome of `replay_log`.

    table: one row per processed frame (see `VisionStage`); estimates: the estimates;
    summary: frames, estimated, failures by kind, `ms_per_frame` (heuristic only) and
    `decode_ms_per_frame` (JPEG/raw decode); camera: the camera model used; debug: one frame's
    intermediates (the requested index, else the first estimated frame) or None.
    """

    table: pd.DataFrame
    estimates: list[VisionEstimate]
    summary: dict[str, Any]
    camera: PlaneCamera
    debug: DebugFrame | None = None
    frame_times: list[float] = field(default_factory=list)


class _Decoded:
    """A frame whose pixels were decoded already (so decode and heuristic are timed apart)."""

    def __init__(self, frame: Any, image: np.ndarray) -> None:
        self.t = frame.t
        self.index = frame.index
        self._image = image

    def image(self) -> np.ndarray:
        return self._image


def replay_log(
    log: Any,
    params: VisionParams | None = None,
    every: int = 1,
    debug_index: int | None = None,
    max_frames: int | None = None,
) -> VisionReplay:
    """Run the vision heuristic on every `every`-th camera frame of an opened `PlanarLog`.

    Raises `VisionError` (naming the log) when the log has no camera model.
    """
    params = params or VisionParams()
    name = getattr(log, "path", "log")
    info = log.camera_info()
    T = log.camera_in_plane()
    if info is None or T is None:
        what = "camera_info" if info is None else "camera pose (tf base→camera / profile)"
        raise VisionError(f"{name}: no {what}: the vision heuristic needs a calibrated camera")
    stage = VisionStage(params, info, T, every=every)
    decode_ms: list[float] = []
    debug: DebugFrame | None = None
    times: list[float] = []
    n_done = 0
    for sample in log.stream(include_camera=True):
        if hasattr(sample, "image") and hasattr(sample, "index"):
            if int(sample.index) % stage.every:
                continue
            if max_frames is not None and n_done >= max_frames:
                break
            t0 = time.perf_counter()
            img = sample.image()
            decode_ms.append(1e3 * (time.perf_counter() - t0))
            est = stage.update(_Decoded(sample, img))
            times.append(float(sample.t))
            n_done += 1
            res = stage.estimator.last_result
            want = sample.index == debug_index if debug_index is not None else est is not None
            if debug is None and want and res is not None:
                debug = DebugFrame(int(sample.index), float(sample.t), img, res)
        else:
            stage.update(sample)
    out = stage.finish()
    summary = dict(out.summary)
    summary["decode_ms_per_frame"] = float(np.mean(decode_ms)) if decode_ms else None
    assert stage.estimator.camera is not None
    return VisionReplay(
        table=out.table,
        estimates=list(stage.estimates),
        summary=summary,
        camera=stage.estimator.camera,
        debug=debug,
        frame_times=times,
    )


def _in_view(camera: PlaneCamera, vertices: np.ndarray) -> bool:
    px = camera.project(vertices)
    return bool(
        np.all(np.isfinite(px))
        and np.all(px[:, 0] >= 0)
        and np.all(px[:, 0] <= camera.width - 1)
        and np.all(px[:, 1] >= 0)
        and np.all(px[:, 1] <= camera.height - 1)
    )


def score_frames(
    replay: VisionReplay, oracle: pd.DataFrame | None, max_dt: float = 0.02
) -> dict[str, Any]:
    """The `--json` metrics of a replay (see the module docstring); oracle None → no errors."""
    frames = len(replay.table)
    est_ok = int(replay.table["ok"].sum()) if frames else 0
    out: dict[str, Any] = {
        "frames": frames,
        "estimated": est_ok,
        "estimated_fraction": est_ok / frames if frames else None,
        "failures": dict(replay.summary.get("failures", {})),
        "ms_per_frame": replay.summary.get("ms_per_frame"),
        "decode_ms_per_frame": replay.summary.get("decode_ms_per_frame"),
        "vertex_error_mm": {"median": None, "p95": None, "max": None, "n": 0},
        "vertex_count_correct": None,
        "frames_in_view": None,
        "estimated_fraction_in_view": None,
        "scored": oracle is not None and len(oracle) > 0,
    }
    if oracle is None or len(oracle) == 0 or frames == 0:
        return out
    ot = oracle["t"].to_numpy(dtype=float)
    by_index = {e.index: e for e in replay.estimates}
    errors: list[float] = []
    in_view = 0
    est_in_view = 0
    count_ok = 0
    for row in replay.table.itertuples(index=False):
        k = int(np.clip(np.searchsorted(ot, row.t), 1, len(ot) - 1)) if len(ot) > 1 else 0
        if len(ot) > 1 and abs(ot[k - 1] - row.t) <= abs(ot[k] - row.t):
            k -= 1
        if abs(ot[k] - row.t) > max_dt:
            continue
        true = np.column_stack(
            [np.asarray(oracle["vertices_x"].iloc[k]), np.asarray(oracle["vertices_y"].iloc[k])]
        ).astype(float)
        if len(true) < 3 or not _in_view(replay.camera, true):
            continue
        in_view += 1
        est = by_index.get(int(row.index)) if row.ok else None
        if est is None:
            continue
        est_in_view += 1
        d = np.linalg.norm(true[:, None, :] - est.vertices[None, :, :], axis=2).min(axis=1)
        errors.extend((1e3 * d).tolist())
        count_ok += int(len(est.vertices) == len(true))
    out["frames_in_view"] = in_view
    out["estimated_fraction_in_view"] = est_in_view / in_view if in_view else None
    if errors:
        e = np.asarray(errors)
        out["vertex_error_mm"] = {
            "median": float(np.median(e)),
            "p95": float(np.percentile(e, 95)),
            "max": float(e.max()),
            "n": len(e),
        }
    out["vertex_count_correct"] = count_ok / est_in_view if est_in_view else None
    return out
