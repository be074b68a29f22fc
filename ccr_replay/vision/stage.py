"""The vision stage in the pipeline's streaming shape (`kinds`, `update(sample)`, `finish()`).

`VisionStage(params, camera_info, camera_in_plane)` consumes `PoseSample`, `WrenchSample` and
`CameraFrame` samples of `ccr_replay.io` (recognised by their fields, so this module does not
import io) in log-time order and collects one row per processed frame. `finish()` returns a
`VisionStageOutput` with the same four fields as the pipeline's `StageOutput`:

- `table`: `t` [s], `index`, `ok` (1/0), `n_vertices`, `x_c`, `y_c` (vertex mean in P [m]),
  `failure` and `seed_source` (labels), `ms` (heuristic time [ms]);
- `summary`: frames, estimated, failures by kind, ms per frame;
- `report`: the same numbers;
- `frame_overlays`: per frame index {"vis_vertices": [[x, y], ...] in P [m], "z_face": m}.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from ccr_replay.vision.estimator import VisionEstimate, VisionEstimator
from ccr_replay.vision.params import VisionParams

__all__ = ["VisionStage", "VisionStageOutput", "build_stage"]


@dataclass
class VisionStageOutput:
    """What the stage hands back (fields as the pipeline's `StageOutput`)."""

    table: pd.DataFrame
    summary: dict[str, Any] = field(default_factory=dict)
    report: dict[str, Any] = field(default_factory=dict)
    frame_overlays: dict[int, dict[str, Any]] = field(default_factory=dict)


_COLUMNS = ["t", "index", "ok", "n_vertices", "x_c", "y_c", "failure", "seed_source", "ms"]


class VisionStage:
    """Streaming App. B stage: feed pose, wrench and frame samples; `finish()` at the end.

    Args:
        params: `VisionParams`.
        camera_info: `CameraInfo`-like (width, height, K, D).
        camera_in_plane: 4×4 T_P←camera_optical [m].
        every: process every `every`-th camera frame (by frame index), skip the rest undecoded.
    """

    kinds = frozenset({"pose", "wrench", "frame"})

    def __init__(
        self,
        params: VisionParams | None,
        camera_info: Any,
        camera_in_plane: np.ndarray,
        every: int = 1,
    ) -> None:
        self.estimator = VisionEstimator(params or VisionParams())
        self.estimator.set_camera(camera_info, camera_in_plane)
        self.every = max(1, int(every))
        self.estimates: list[VisionEstimate] = []
        self._rows: list[tuple[Any, ...]] = []
        self._overlays: dict[int, dict[str, Any]] = {}
        self._ms: list[float] = []

    def update(self, sample: Any) -> VisionEstimate | None:
        """Consume one sample; returns the frame's estimate (None for other samples, skipped
        frames and frames without an estimate)."""
        if hasattr(sample, "image") and hasattr(sample, "index"):
            if int(sample.index) % self.every:
                return None
            t0 = time.perf_counter()
            est = self.estimator.update(sample)
            ms = 1e3 * (time.perf_counter() - t0)
            self._ms.append(ms)
            if est is None:
                self._rows.append(
                    (float(sample.t), int(sample.index), 0, 0, np.nan, np.nan,
                     self.estimator.last_failure or "", "", ms)
                )
                return None
            c = est.centroid
            self._rows.append(
                (est.t, est.index, 1, len(est.vertices), float(c[0]), float(c[1]), "",
                 est.seed_source, ms)
            )
            self._overlays[est.index] = {
                "vis_vertices": est.vertices.tolist(),
                "z_face": self.estimator.params.face_offset_m,
            }
            self.estimates.append(est)
            return est
        if hasattr(sample, "f_normal"):
            self.estimator.update_normal_force(float(sample.t), float(sample.f_normal))
        elif hasattr(sample, "theta_h"):
            self.estimator.update_hand_pose(
                float(sample.t), float(sample.x_h), float(sample.y_h), float(sample.theta_h)
            )
        return None

    def finish(self) -> VisionStageOutput:
        """The per-frame table, summary and overlays."""
        table = pd.DataFrame(self._rows, columns=_COLUMNS)
        summary = self.estimator.summary()
        summary["ms_per_frame"] = float(np.mean(self._ms)) if self._ms else None
        return VisionStageOutput(
            table=table, summary=summary, report=dict(summary), frame_overlays=self._overlays
        )


def build_stage(params: VisionParams | None, ctx: Any) -> VisionStage:
    """Factory in the pipeline's `StageSpec.build` shape: `ctx` has `camera_info` and
    `camera_in_plane` (the pipeline's `StageContext`)."""
    return VisionStage(params, ctx.camera_info, ctx.camera_in_plane)
