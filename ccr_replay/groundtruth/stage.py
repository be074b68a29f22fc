"""The ground-truth stage: camera frames → tag detections → object pose → smoothed GT + labels.

Streaming part (`update_frame`, `update_detections`): one camera frame at a time, returns the raw
per-frame result. Batch part (`finish`): the RTS smoother is non-causal, so the smoothed
trajectory and the labels are computed once all frames are in. The stage reads no files: images
come from the frame objects it is given (decoded only on a cache miss), cached detections from a
cache view passed in by the caller.

Object pose = tag pose ∘ (tag pose in the object frame)⁻¹ (SE(2) in P); vertices from the shape.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

import numpy as np
import pandas as pd

from ccr_replay.groundtruth.camera import CameraModel
from ccr_replay.groundtruth.detection import (
    DetectorParams,
    TagDetection,
    TagDetector,
    make_detector,
)
from ccr_replay.groundtruth.labels import LabelParams, compute_labels
from ccr_replay.groundtruth.planar_pose import TagPose, tag_pose_planar, tag_pose_pnp
from ccr_replay.groundtruth.smoothing import SmootherParams, smooth_poses
from ccr_replay.model import compose, interpolate_poses, invert

__all__ = ["FrameResult", "GroundTruthParams", "GroundTruthResult", "GroundTruthStage"]

FrameStatus = Literal["ok", "no_tag", "rejected", "no_image"]


@dataclass(frozen=True)
class GroundTruthParams:
    """Parameters of the ground-truth stage (nested tables in TOML: detector, smoother, labels).

    Attributes:
        method: "planar" (ray–plane intersection + 2D rigid fit; default) or "pnp" (IPPE).
        tag_plane_z: z_P of the object's tagged front face [m] (the plane the object tag lies
            in). Default: our simulator's, half the 0.06 m object thickness plus the 0.8 mm
            tag plate (ccr_replay/sim/scene.py); override it for other set-ups.
        max_fit_residual: reject a planar detection whose corners do not fit the tag layout
            within this RMS [m] (a tag partly hidden by the palm, a mis-decoded corner). The
            residual of a clean detection is ~0.1 mm (per-corner noise ≈ 0.1 px ≈ 0.09 mm at
            f = 620 px, 0.55 m); 1.5 mm is 15× that and still catches a corner off by 2 px.
        max_pnp_tilt: reject a PnP pose whose tag normal is further than this from z_P [rad].
        hand_max_gap: longest hand-pose interval interpolated over [s].
        hand_velocity: "kalman" (default): the hand pose at the frame times through the same
            smoother as the object, so both velocities lag alike — on the wall_a fixture this
            lifts the hand stick/slip agreement with the oracle from 80 % to the table in
            docs/groundtruth.md; "local-fit": least-squares slope of the 200 Hz hand poses.
        hand_velocity_dt: half-window of the local linear fit ("local-fit") [s].
            The hand pose is logged at 200 Hz with ~0.1 mm noise: a central difference over
            ±20 ms is ±3.5 mm/s of noise, a least-squares slope over ±0.1 s (40 samples)
            ~0.3 mm/s — below the 2 mm/s slip threshold — while still following the ~0.2 s
            starts and stops of the primitives.
    """

    detector: DetectorParams = field(default_factory=DetectorParams)
    smoother: SmootherParams = field(default_factory=SmootherParams)
    labels: LabelParams = field(default_factory=LabelParams)
    method: Literal["planar", "pnp"] = "planar"
    tag_plane_z: float = 0.0308
    max_fit_residual: float = 0.0015
    max_pnp_tilt: float = 0.35
    hand_max_gap: float = 0.05
    hand_velocity_dt: float = 0.1
    hand_velocity: Literal["kalman", "local-fit"] = "kalman"


@dataclass(frozen=True)
class FrameResult:
    """Raw per-frame result: status, tag pose and object pose in P (NaN when not "ok")."""

    index: int
    t: float
    status: FrameStatus
    tag_pose: np.ndarray
    object_pose: np.ndarray
    residual: float = float("nan")
    detections: tuple[TagDetection, ...] = ()


@dataclass
class GroundTruthResult:
    """Output of `GroundTruthStage.finish`.

    Attributes:
        table: one row per camera frame (see `labels.compute_labels` for columns) plus
            `frame_index`, `status`, `raw_x_o`, `raw_y_o`, `raw_theta_o`, `vx_o`, `vy_o`,
            `omega_o`, `interpolated`, `segment`, `x_h`, `y_h`, `theta_h`.
        counts: frames, ok, no_tag, rejected, no_image, gt_frames (with a smoothed pose).
    """

    table: pd.DataFrame
    counts: dict[str, int]


class Frame(Protocol):
    """A camera frame as given by `ccr_replay.io` (index, time [s], lazy image)."""

    index: int
    t: float

    def image(self) -> np.ndarray: ...


class DetectionStore(Protocol):
    """A per-log detection cache (see `cache.LogDetectionCache`)."""

    def get(self, frame_index: int) -> list[TagDetection] | None: ...

    def put(self, frame_index: int, detections: list[TagDetection]) -> None: ...


_NAN3 = np.full(3, np.nan)


class GroundTruthStage:
    """Object ground truth from an AprilTag on the object's front face.

    Args:
        shape: a `ccr_replay.shapes.Shape` (polygon, tag id, tag size, tag pose in the object).
        camera: intrinsics (None: the log has no camera; every frame is "no_image").
        T_P_cam: 4x4 extrinsics T_P←camera_optical.
        params: stage parameters.
        detector: a detector (default: `make_detector(params.detector)`).
        cache: optional detection store (frame index → detections).
    """

    def __init__(
        self,
        shape: Any,
        camera: CameraModel | None,
        T_P_cam: np.ndarray | None,
        params: GroundTruthParams | None = None,
        detector: TagDetector | None = None,
        cache: DetectionStore | None = None,
    ) -> None:
        self.shape = shape
        self.camera = camera
        self.T_P_cam = None if T_P_cam is None else np.asarray(T_P_cam, dtype=float)
        self.params = params or GroundTruthParams()
        self._detector = detector
        self.cache = cache
        self._tag_in_object = np.asarray(shape.tag_pose, dtype=float)
        self.frames: list[FrameResult] = []
        self.detection_calls = 0

    @property
    def detector(self) -> TagDetector:
        """The detector, built on first use (so that a fully cached run builds none)."""
        if self._detector is None:
            self._detector = make_detector(self.params.detector)
        return self._detector

    # ------------------------------------------------------------------ streaming
    def detect(self, frame: Frame) -> list[TagDetection] | None:
        """Detections of one frame (from the cache, else by running the detector)."""
        if self.cache is not None:
            hit = self.cache.get(int(frame.index))
            if hit is not None:
                return hit
        try:
            image = frame.image()
        except Exception:  # a frame that cannot be decoded is counted, never fatal
            return None
        if image is None:
            return None
        dets = self.detector.detect(image)
        self.detection_calls += 1
        if self.cache is not None:
            self.cache.put(int(frame.index), dets)
        return dets

    def update_frame(self, frame: Frame) -> FrameResult:
        """Process one camera frame (detect, or use cached detections)."""
        if self.camera is None or self.T_P_cam is None:
            return self._record(FrameResult(int(frame.index), float(frame.t), "no_image",
                                            _NAN3, _NAN3))
        dets = self.detect(frame)
        if dets is None:
            return self._record(FrameResult(int(frame.index), float(frame.t), "no_image",
                                            _NAN3, _NAN3))
        return self.update_detections(int(frame.index), float(frame.t), dets)

    def update_no_image(self, index: int, t: float) -> FrameResult:
        """Count a frame whose image could not be decoded (or that has no camera)."""
        return self._record(FrameResult(int(index), float(t), "no_image", _NAN3, _NAN3))

    def update_detections(
        self, index: int, t: float, detections: list[TagDetection]
    ) -> FrameResult:
        """Process one frame's detections (re-detected or recorded in the log)."""
        mine = [d for d in detections if d.tag_id == self.shape.tag_id]
        if not mine or self.camera is None or self.T_P_cam is None:
            return self._record(FrameResult(index, t, "no_tag", _NAN3, _NAN3,
                                            detections=tuple(detections)))
        best: TagPose | None = None
        for d in mine:
            tp = self._tag_pose(d.corners)
            if tp is not None and (best is None or tp.residual < best.residual):
                best = tp
        if best is None or not self._acceptable(best):
            return self._record(FrameResult(index, t, "rejected", _NAN3, _NAN3,
                                            np.nan if best is None else best.residual,
                                            tuple(detections)))
        obj = compose(best.pose, invert(self._tag_in_object))
        return self._record(FrameResult(index, t, "ok", best.pose, obj, best.residual,
                                        tuple(detections)))

    def _tag_pose(self, corners: np.ndarray) -> TagPose | None:
        assert self.camera is not None and self.T_P_cam is not None
        size = float(self.shape.tag_size)
        if self.params.method == "pnp":
            return tag_pose_pnp(corners, self.camera, self.T_P_cam, size)
        return tag_pose_planar(corners, self.camera, self.T_P_cam, size, self.params.tag_plane_z)

    def _acceptable(self, tp: TagPose) -> bool:
        if tp.method == "pnp":
            return tp.tilt <= self.params.max_pnp_tilt
        return tp.residual <= self.params.max_fit_residual

    def _record(self, r: FrameResult) -> FrameResult:
        self.frames.append(r)
        return r

    # ------------------------------------------------------------------ batch
    def finish(self, hand_t: np.ndarray | None = None,
               hand_poses: np.ndarray | None = None) -> GroundTruthResult:
        """Smooth the per-frame poses and compute the labels.

        `hand_t` (M,) [s] and `hand_poses` (M, 3) (x_h, y_h, θ_h) in P: the logged hand
        trajectory (for s_h and the hand contact); None → hand labels "none".
        """
        frames = sorted(self.frames, key=lambda f: f.t)
        # drop duplicated frame times (keep the first)
        keep, seen = [], set()
        for f in frames:
            if f.t not in seen:
                seen.add(f.t)
                keep.append(f)
        frames = keep
        n = len(frames)
        t = np.array([f.t for f in frames], dtype=float)
        raw = np.array([f.object_pose for f in frames], dtype=float).reshape(n, 3)
        sm = smooth_poses(t, raw, self.params.smoother)
        hp, hv = self._hand_at(t, hand_t, hand_poses)
        table = compute_labels(t, sm.pose, sm.velocity, hp, hv, self.shape.polygon,
                               self.params.labels)
        table.insert(1, "frame_index", [f.index for f in frames])
        table.insert(2, "status", [f.status for f in frames])
        table["raw_x_o"] = raw[:, 0]
        table["raw_y_o"] = raw[:, 1]
        table["raw_theta_o"] = raw[:, 2]
        table["vx_o"] = sm.velocity[:, 0]
        table["vy_o"] = sm.velocity[:, 1]
        table["omega_o"] = sm.velocity[:, 2]
        table["interpolated"] = sm.interpolated
        table["segment"] = sm.segment
        table["x_h"] = hp[:, 0]
        table["y_h"] = hp[:, 1]
        table["theta_h"] = hp[:, 2]
        status = [f.status for f in frames]
        counts = {
            "frames": n,
            "ok": status.count("ok"),
            "no_tag": status.count("no_tag"),
            "rejected": status.count("rejected"),
            "no_image": status.count("no_image"),
            "gt_frames": int(np.sum(np.isfinite(sm.pose[:, 0]))),
        }
        return GroundTruthResult(table, counts)

    def _hand_at(self, t: np.ndarray, hand_t: np.ndarray | None,
                 hand_poses: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        n = len(t)
        if hand_t is None or hand_poses is None or len(hand_t) < 2:
            return np.full((n, 3), np.nan), np.full((n, 3), np.nan)
        ht = np.asarray(hand_t, dtype=float)
        hp = np.asarray(hand_poses, dtype=float)
        order = np.argsort(ht, kind="stable")
        ht, hp = ht[order], hp[order]
        uniq = np.concatenate([[True], np.diff(ht) > 0])
        ht, hp = ht[uniq], hp[uniq]
        gap = self.params.hand_max_gap
        def at(q: np.ndarray) -> np.ndarray:
            return interpolate_poses(ht, hp, q, gap)
        pose = at(t)
        if self.params.hand_velocity == "kalman":
            # the same filter as the object's: equal lag, so that co-moving hand and object
            # (sticking) give no spurious relative velocity at the starts and stops of motions
            vel = smooth_poses(t, pose, self.params.smoother).velocity
        else:
            vel = _local_slopes(ht, hp, t, self.params.hand_velocity_dt)
        return pose, vel


def _local_slopes(ht: np.ndarray, hp: np.ndarray, t: np.ndarray, half: float) -> np.ndarray:
    """Least-squares slope of (x, y, unwrapped θ) over [t − half, t + half] at each t."""
    out = np.full((len(t), 3), np.nan)
    th = np.unwrap(hp[:, 2])
    lo = np.searchsorted(ht, t - half, side="left")
    hi = np.searchsorted(ht, t + half, side="right")
    for k in range(len(t)):
        a, b = lo[k], hi[k]
        if b - a < 3:
            continue
        tt = ht[a:b] - t[k]
        tc = tt - tt.mean()
        den = float(tc @ tc)
        if den <= 0:
            continue
        out[k, 0] = tc @ hp[a:b, 0] / den
        out[k, 1] = tc @ hp[a:b, 1] / den
        out[k, 2] = tc @ th[a:b] / den
    return out
