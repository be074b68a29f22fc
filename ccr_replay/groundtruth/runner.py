"""Ground truth of a whole log: detections (cached) → shape → stage → labels → oracle accuracy.

`run_groundtruth` takes an opened `ccr_replay.io.PlanarLog` (it only calls its reader methods)
and an optional `DetectionCache` (the only file access, owned by the caller). Two passes:
1. every camera frame: detections of the chosen backend (cache, else detect) and, every
   `cross_check_every` frames, of the other backend (for `backend_corner_disagreement_px`);
   or the log's recorded apriltag_ros detections (`detections="recorded"`);
2. the object shape (given, or the library shape whose tag id is seen most often), the stage,
   the smoother and the labels; then the accuracy against the oracle when the log has one.
"""

from __future__ import annotations

import dataclasses
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from ccr_replay.groundtruth.accuracy import (
    extrinsics_error,
    gt_accuracy,
    stats,
    true_extrinsics,
)
from ccr_replay.groundtruth.cache import DetectionCache, LogDetectionCache
from ccr_replay.groundtruth.camera import CameraModel
from ccr_replay.groundtruth.detection import DetectorParams, TagDetection, make_detector
from ccr_replay.groundtruth.errors import GroundTruthError
from ccr_replay.groundtruth.recorded import RecordedTag, detections_from_recorded
from ccr_replay.groundtruth.stage import GroundTruthParams, GroundTruthResult, GroundTruthStage

__all__ = ["FrameDetections", "GroundTruthRun", "collect_detections", "pick_shape",
           "run_groundtruth"]

DetectionsSource = Literal["redetect", "recorded"]


@dataclass
class FrameDetections:
    """Detections of one frame (None = the image could not be decoded)."""

    index: int
    t: float
    detections: list[TagDetection] | None
    cross_check: list[TagDetection] | None = None


@dataclass
class GroundTruthRun:
    """Everything `ccr-replay groundtruth` reports.

    Attributes:
        result: the stage output (table + counts).
        shape: name of the object shape used.
        detections_source: "redetect" or "recorded"; backend: the detector used.
        accuracy: `accuracy.gt_accuracy` vs the oracle (None without an oracle).
        backend_corner_disagreement_px: {median, max} over frames where both backends saw a tag.
        extrinsics: 4x4 T_P←camera used (None without a camera).
        detection_calls, cache_hits: detection work done / saved.
        timings: seconds per phase.
    """

    result: GroundTruthResult
    shape: str | None
    detections_source: str
    backend: str
    accuracy: dict[str, Any] | None
    backend_corner_disagreement_px: dict[str, float | None]
    extrinsics: np.ndarray | None
    detection_calls: int = 0
    cache_hits: int = 0
    timings: dict[str, float] = field(default_factory=dict)
    extrinsics_error: dict[str, float] | None = None

    def summary(self) -> dict[str, Any]:
        """The JSON report (keys of issue 6 plus provenance)."""
        c = self.result.counts
        acc = self.accuracy or {}
        return {
            "frames": c["frames"],
            "detected_fraction": (c["ok"] / c["frames"]) if c["frames"] else 0.0,
            "counts": c,
            "shape": self.shape,
            "backend": self.backend,
            "detections": self.detections_source,
            "position_error_mm": acc.get("position_error_mm"),
            "angle_error_deg": acc.get("angle_error_deg"),
            "s_hand_error_mm": acc.get("s_hand_error_mm"),
            "s_ground_error_mm": acc.get("s_ground_error_mm"),
            "label_agreement": acc.get("label_agreement"),
            "label_frames": acc.get("label_frames"),
            "transition_window_s": acc.get("transition_window_s"),
            "backend_corner_disagreement_px": self.backend_corner_disagreement_px,
            "extrinsics_error": self.extrinsics_error,
            "detection_calls": self.detection_calls,
            "cache_hits": self.cache_hits,
            "timings_s": self.timings,
        }


class _MemoFrame:
    """Decode a frame's image at most once."""

    def __init__(self, frame: Any) -> None:
        self.index = int(frame.index)
        self.t = float(frame.t)
        self._frame = frame
        self._img: np.ndarray | None = None
        self.failed = False

    def image(self) -> np.ndarray | None:
        if self._img is None and not self.failed:
            try:
                self._img = self._frame.image()
            except Exception:  # an undecodable frame is counted, never fatal
                self.failed = True
        return self._img


def _detect(frame: _MemoFrame, detector_factory: Callable[[], Any],
            cache: LogDetectionCache | None, counter: list[int]) -> list[TagDetection] | None:
    if cache is not None:
        hit = cache.get(frame.index)
        if hit is not None:
            return hit
    img = frame.image()
    if img is None:
        return None
    dets = detector_factory().detect(img)
    counter[0] += 1
    if cache is not None:
        cache.put(frame.index, dets)
    return dets


def collect_detections(
    frames: Any,
    params: DetectorParams,
    cache: LogDetectionCache | None = None,
    cross_params: DetectorParams | None = None,
    cross_cache: LogDetectionCache | None = None,
    cross_check_every: int = 0,
    progress: Callable[[int], None] | None = None,
) -> tuple[list[FrameDetections], int]:
    """Detections for every frame of an iterable of io `CameraFrame`s; returns (list, calls)."""
    dets_all: list[FrameDetections] = []
    calls = [0]
    primary: list[Any] = []
    secondary: list[Any] = []

    def prim() -> Any:
        if not primary:
            primary.append(make_detector(params))
        return primary[0]

    def sec() -> Any:
        if not secondary:
            secondary.append(make_detector(cross_params))
        return secondary[0]

    for k, f in enumerate(frames):
        mf = _MemoFrame(f)
        d = _detect(mf, prim, cache, calls)
        cc = None
        if cross_params is not None and cross_check_every > 0 and k % cross_check_every == 0:
            cc = _detect(mf, sec, cross_cache, calls)
        dets_all.append(FrameDetections(mf.index, mf.t, d, cc))
        if progress is not None:
            progress(k + 1)
    return dets_all, calls[0]


def corner_disagreement(frames: list[FrameDetections]) -> dict[str, float | None]:
    """Median / max corner distance [px] between the two backends on the same tags."""
    d = []
    for f in frames:
        if not f.detections or not f.cross_check:
            continue
        other = {x.tag_id: x for x in f.cross_check}
        for a in f.detections:
            b = other.get(a.tag_id)
            if b is not None:
                d.extend(np.linalg.norm(a.corners - b.corners, axis=1))
    s = stats(np.asarray(d))
    return {"median": s["median"], "max": s["max"], "corners": len(d)}


def pick_shape(frames: list[FrameDetections], exclude_ids: tuple[int, ...] = (10,)) -> str | None:
    """The library shape whose tag id is detected most often (ids in `exclude_ids` skipped)."""
    from ccr_replay.shapes import list_shapes, load_shape

    by_id: dict[int, str] = {}
    for name in list_shapes():
        s = load_shape(name)
        by_id.setdefault(int(s.tag_id), name)
    seen = Counter(d.tag_id for f in frames for d in (f.detections or []))
    for tag_id, _ in seen.most_common():
        if tag_id not in exclude_ids and tag_id in by_id:
            return by_id[tag_id]
    return None


def _recorded_frames(log: Any, camera: CameraModel, corner_frame: str) -> list[FrameDetections]:
    reader = getattr(log, "tag_detections", None)
    if reader is None:
        raise GroundTruthError(
            f"{getattr(log, 'path', 'log')}: recorded tag detections are not readable "
            "(ccr_replay.io has no apriltag_ros AprilTagDetectionArray support yet); "
            "use --detections redetect"
        )
    if log.topic("tag_detections") is None:
        raise GroundTruthError(
            f"{getattr(log, 'path', 'log')}: no recorded tag detections (profile "
            f"'{log.profile.name}' topic '{log.profile.topic('tag_detections')}' absent); "
            "use --detections redetect"
        )
    out = []
    for k, (t, tags) in enumerate(reader()):
        rec = [RecordedTag(int(g[0]), float(g[1]), tuple(g[2]), tuple(g[3])) for g in tags]
        out.append(FrameDetections(k, float(t),
                                   detections_from_recorded(rec, camera, corner_frame)))
    return out


def run_groundtruth(
    log: Any,
    *,
    shape: Any = None,
    params: GroundTruthParams | None = None,
    cache: DetectionCache | None = None,
    detections: DetectionsSource = "redetect",
    T_P_cam: np.ndarray | None = None,
    cross_check_every: int = 5,
    progress: Callable[[int], None] | None = None,
) -> GroundTruthRun:
    """Ground truth of an opened log (see the module docstring).

    Args:
        log: a `ccr_replay.io.PlanarLog`.
        shape: a `Shape`, a library name, or None (pick by the most frequent tag id).
        params: stage parameters (backend in `params.detector.backend`).
        cache: detection cache (None: no caching).
        detections: "redetect" (run the detector) or "recorded" (the log's apriltag_ros
            detections).
        T_P_cam: extrinsics override (e.g. from `ccr-replay calibrate`); default: the log's.
        cross_check_every: run the other backend on every N-th frame (0: never).
    """
    from ccr_replay.shapes import Shape, load_shape

    p = params or GroundTruthParams()
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    info = log.camera_info()
    camera = CameraModel.from_camera_info(info) if info is not None else None
    T = np.asarray(T_P_cam, float) if T_P_cam is not None else log.camera_in_plane()
    if camera is not None and T is None:
        camera = None  # no extrinsics: the frames cannot be placed in P
    frames: list[FrameDetections] = []
    calls = hits = 0
    if camera is not None:
        if detections == "recorded":
            frames = _recorded_frames(log, camera, p.detector.corner_frame)
        else:
            view = cross_view = None
            other = "pupil" if p.detector.backend == "opencv" else "opencv"
            cross = dataclasses.replace(p.detector, backend=other)
            if cache is not None:
                view = cache.for_log(log.path, p.detector)
                cross_view = cache.for_log(log.path, cross)
            try:
                frames, calls = collect_detections(
                    log.frames(), p.detector, view, cross, cross_view, cross_check_every,
                    progress)
            finally:
                for v in (view, cross_view):
                    if v is not None:
                        v.flush()
            hits = sum(v.hits for v in (view, cross_view) if v is not None)
    timings["detection"] = time.perf_counter() - t0

    t1 = time.perf_counter()
    if shape is None:
        name = pick_shape(frames)
        if name is None and camera is not None and frames:
            seen = sorted({d.tag_id for f in frames for d in (f.detections or [])})
            raise GroundTruthError(
                f"{getattr(log, 'path', 'log')}: no object tag of the shape library was "
                f"detected (tag ids seen: {seen or 'none'}); give the shape explicitly"
            )
        shape_obj = load_shape(name) if name is not None else None
    elif isinstance(shape, Shape):
        shape_obj = shape
    else:
        shape_obj = load_shape(str(shape))
    hp = log.hand_pose()
    hand_t = hp["t"].to_numpy(float)
    hand_poses = hp[["x_h", "y_h", "theta_h"]].to_numpy(float)
    if shape_obj is None:
        # no camera / no frames: an empty GT with every frame counted
        from ccr_replay.shapes import list_shapes

        shape_obj = load_shape(list_shapes()[0])
        camera = None
    stage = GroundTruthStage(shape_obj, camera, T, p)
    for f in frames:
        if camera is None or f.detections is None:
            stage.update_no_image(f.index, f.t)
        else:
            stage.update_detections(f.index, f.t, f.detections)
    result = stage.finish(hand_t, hand_poses)
    if camera is None:
        result.counts["no_image"] = result.counts["frames"]
    timings["pose_and_labels"] = time.perf_counter() - t1

    t2 = time.perf_counter()
    oracle = log.oracle()
    accuracy = None
    ext_err = None
    if oracle is not None and len(oracle) and len(result.table):
        accuracy = gt_accuracy(result.table, oracle)
    if oracle is not None and camera is not None and T is not None:
        T_true = true_extrinsics(oracle, log.plane_from_pose_frame())
        if T_true is not None:
            ext_err = extrinsics_error(T, T_true, camera, p.tag_plane_z)
    timings["accuracy"] = time.perf_counter() - t2
    return GroundTruthRun(
        result=result,
        shape=shape_obj.name if camera is not None else None,
        detections_source=detections,
        backend=p.detector.backend if detections == "redetect" else "recorded",
        accuracy=accuracy,
        backend_corner_disagreement_px=corner_disagreement(frames),
        extrinsics=T if camera is not None else None,
        detection_calls=calls,
        cache_hits=hits,
        timings=timings,
        extrinsics_error=ext_err,
    )



@dataclass
class CalibrationRun:
    """Output of `run_calibration`: the fit, and the GT accuracy before / after (with oracle).

    Attributes:
        calibration: the `CalibrationResult`.
        initial_extrinsics: the log's T_P←camera (e.g. /tf_static), None when absent.
        accuracy_initial, accuracy_calibrated: `gt_accuracy` with each extrinsics (None
            without an oracle or an object tag).
    """

    calibration: Any
    initial_extrinsics: np.ndarray | None
    accuracy_initial: dict[str, Any] | None
    accuracy_calibrated: dict[str, Any] | None
    extrinsics_error_initial: dict[str, float] | None = None
    extrinsics_error_calibrated: dict[str, float] | None = None

    def summary(self) -> dict[str, Any]:
        """JSON-ready summary (residuals in px and mm; extrinsics as translation/quaternion)."""
        from ccr_replay.groundtruth.calibration import rotation_to_quaternion

        c = self.calibration
        T = c.T_P_cam

        def pick(acc: dict[str, Any] | None) -> dict[str, Any] | None:
            if acc is None:
                return None
            return {k: acc.get(k) for k in ("position_error_mm", "angle_error_deg")}

        return {
            "frames": c.frames,
            "corners": c.corners,
            "inlier_corners": c.inlier_corners,
            "corner_shift_quarter_turns": c.corner_shift,
            "residual_px": c.residual_px,
            "residual_mm": c.residual_mm,
            "initial_residual_px": c.initial_residual_px,
            "initial_residual_mm": c.initial_residual_mm,
            "plane_to_camera": {"translation": [float(v) for v in T[:3, 3]],
                                "rotation": list(rotation_to_quaternion(T[:3, :3]))},
            "gt_error_initial": pick(self.accuracy_initial),
            "gt_error_calibrated": pick(self.accuracy_calibrated),
            "extrinsics_error_initial": self.extrinsics_error_initial,
            "extrinsics_error_calibrated": self.extrinsics_error_calibrated,
        }


def run_calibration(
    log: Any,
    *,
    params: GroundTruthParams | None = None,
    calibration: Any = None,
    cache: DetectionCache | None = None,
    evaluate: bool = True,
) -> CalibrationRun:
    """Estimate T_P←camera from the palm tag against the logged hand poses (see `calibration`).

    With `evaluate`, the object GT is also computed with the initial and the calibrated
    extrinsics and compared with the oracle when the log has one (detections come from the
    cache, so this costs no second detection pass).
    """
    from ccr_replay.groundtruth.calibration import CalibrationParams, calibrate_extrinsics

    p = params or GroundTruthParams()
    cp = calibration or CalibrationParams()
    info = log.camera_info()
    if info is None:
        raise GroundTruthError(f"{getattr(log, 'path', 'log')}: no camera_info: the log has no "
                               "camera to calibrate")
    camera = CameraModel.from_camera_info(info)
    T0 = log.camera_in_plane()
    view = cache.for_log(log.path, p.detector) if cache is not None else None
    try:
        frames, _ = collect_detections(log.frames(), p.detector, view)
    finally:
        if view is not None:
            view.flush()
    dets = [(f.t, d) for f in frames for d in (f.detections or [])]
    hp = log.hand_pose()
    result = calibrate_extrinsics(dets, hp["t"].to_numpy(float),
                                  hp[["x_h", "y_h", "theta_h"]].to_numpy(float), camera,
                                  T0, cp)
    acc0 = acc1 = None
    e0 = e1 = None
    oracle = log.oracle() if evaluate else None
    if oracle is not None:
        T_true = true_extrinsics(oracle, log.plane_from_pose_frame())
        if T_true is not None:
            e1 = extrinsics_error(result.T_P_cam, T_true, camera, cp.tag_z)
            if T0 is not None:
                e0 = extrinsics_error(T0, T_true, camera, cp.tag_z)
    if oracle is not None:
        try:
            if T0 is not None:
                acc0 = run_groundtruth(log, params=p, cache=cache, T_P_cam=T0,
                                       cross_check_every=0).accuracy
            acc1 = run_groundtruth(log, params=p, cache=cache, T_P_cam=result.T_P_cam,
                                   cross_check_every=0).accuracy
        except GroundTruthError:
            pass  # no object tag: the calibration itself is still valid
    return CalibrationRun(result, T0, acc0, acc1, e0, e1)
