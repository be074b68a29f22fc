"""Replay orchestration (DESIGN §1, §9): log → stages → metrics → results archive → report.

One pass over the log's planar stream in log-time order feeds every enabled stage; the
pipeline is the only place where files are read (stages never read files) and written. Each
stage's `update` is timed. The configuration is the defaults of every dataclass, overridden by a
TOML file (one table per stage plus `[pipeline]`) and then by command-line overrides; the
resolved configuration and its hash go into the archive.

Stages plug in through a registry: `register_stage(StageSpec(...))` maps a name to its default
parameters and a factory; `PipelineParams.stages` lists the enabled ones. A stage whose module is
not available (or that needs a camera the log lacks) is skipped and the report says why.

The time series is built at estimator times (the wrench samples): hand pose, stage outputs and
the simulator oracle are associated there with `ccr_replay.metrics` (interpolation, SE(2)-aware
angles, no values across gaps). Column prefixes: `gt` ground truth, `fr` friction, `vis` vision,
`kin` kinematics, `oracle` simulator truth (validation only).
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import hashlib
import importlib
import importlib.metadata
import math
import multiprocessing
import os
import platform
import re
import sys
import time
import tomllib
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, Literal, Protocol

import cv2
import numpy as np
import pandas as pd

from ccr_replay import __version__
from ccr_replay.config import ConfigError, config_hash, load_toml, override, to_dict
from ccr_replay.errors import CcrReplayError
from ccr_replay.metrics import (
    CONTACTS,
    TABLE51_TRIALS,
    associate_angle,
    associate_labels,
    associate_scalar,
    associate_se2,
    commanded_motions,
    error_stats,
    nearest_vertex_error,
    score_source,
    summarise_motions,
    table51_errors,
)
from ccr_replay.report import ARCHIVE_SCHEMA, Archive, atomic_directory, build_report, jsonable

__all__ = [
    "PipelineError",
    "PipelineParams",
    "RunConfig",
    "RunResult",
    "Stage",
    "StageContext",
    "StageOutput",
    "StageSpec",
    "available_stages",
    "parse_override",
    "register_stage",
    "resolve_config",
    "run_pipeline",
]


class PipelineError(CcrReplayError):
    """A replay that cannot run as configured (unknown stage, unusable output folder, ...)."""


class _StageSkipped(Exception):  # noqa: N818 - a reason, not an error
    """Raised by a stage factory when the log lacks what the stage needs (the run goes on)."""


# --------------------------------------------------------------------------------------------
# Parameters and configuration


@dataclasses.dataclass(frozen=True)
class PipelineParams:
    """Parameters of the replay itself (TOML table `[pipeline]`).

    profile: topic profile of the log (`ccr_replay.io`), e.g. "sim" or "pbal".
    clock: "header" (header stamps) or "log" (receive time).
    shape: shape library name of the object (for the ground truth); "" = from the log/profile.
    stages: enabled stages, in feeding order (see `available_stages()`).
    max_gap_camera: camera-rate sources (GT, vision) are not interpolated across gaps longer
        than this [s] (30 Hz frames: 0.2 s bridges up to five dropped frames, not a lost tag).
    max_gap_estimator: estimator-rate sources (friction, kinematics, oracle, hand pose) [s].
    clock_offset: constant offset added to camera-rate times to put them on the robot clock [s].
    report_frames: number of camera frames shown in the report (evenly spaced in time).
    progress_every: call the progress callback every this many samples [-].
    detection_cache: reuse tag detections cached by log content (ground truth stage).
    cache_dir: the cache folder; "" = `$CCR_REPLAY_CACHE` or `~/.cache/ccr-replay`.
    report: build report.html, report.pdf and figures/ (false: a metrics-only archive, for
        regression suites and batches; `ccr-replay report` can add the report later).
    vision_every: run the vision heuristic on every n-th camera frame only [-].
    table51: the Table 5.1 trial of this log ("wall_pivot", "triangle_pivot", "object_corner");
        "" = from the fixture's scenario description, "none" = not a Table 5.1 trial.
    workers: processes for the camera work [-]; 0 = auto (min(2, CPU count)), 1 = serial.
        With ≥ 2, a cold tag-detection pass runs in a separate process (it decodes its own
        frames, in the same order and with the same ROI-tracking history as the serial pass,
        so the detections are identical) while the main process runs the other stages.
    """

    profile: str = "sim"
    clock: Literal["header", "log"] = "header"
    shape: str = ""
    stages: tuple[str, ...] = ("groundtruth", "friction", "vision", "kinematics")
    max_gap_camera: float = 0.2
    max_gap_estimator: float = 0.05
    clock_offset: float = 0.0
    report_frames: int = 6
    progress_every: int = 500
    detection_cache: bool = True
    cache_dir: str = ""
    report: bool = True
    vision_every: int = 1
    table51: str = ""
    workers: int = 0


def resolved_workers(pp: PipelineParams) -> int:
    """`pp.workers`, with 0 (auto) resolved to min(2, CPU count); never below 1."""
    if pp.workers > 0:
        return int(pp.workers)
    return max(1, min(2, os.cpu_count() or 1))


@dataclasses.dataclass(frozen=True)
class RunConfig:
    """Resolved configuration: the pipeline's parameters and one params object per stage."""

    pipeline: PipelineParams
    stages: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON data: {"pipeline": {...}, "<stage>": {...}, ...}."""
        out: dict[str, Any] = {"pipeline": to_dict(self.pipeline)}
        for name, params in self.stages.items():
            out[name] = to_dict(params) if dataclasses.is_dataclass(params) else {}
        return out

    @property
    def hash(self) -> str:
        """`config_hash` of `to_dict()`."""
        return config_hash(self.to_dict())


def parse_override(item: str) -> dict[str, Any]:
    """`"friction.mode.margin=2.0"` → {"friction": {"mode": {"margin": 2.0}}}.

    The value is parsed as a TOML value (numbers, true/false, "strings", [arrays]); a bare word
    that is not valid TOML is taken as a string.
    """
    if "=" not in item:
        raise ConfigError(f"override {item!r}: expected KEY=VALUE (e.g. friction.mode.margin=2)")
    key, raw = item.split("=", 1)
    key = key.strip()
    if not key or any(not p for p in key.split(".")):
        raise ConfigError(f"override {item!r}: empty key")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    out: dict[str, Any] = {}
    node = out
    parts = key.split(".")
    for p in parts[:-1]:
        node = node.setdefault(p, {})
    node[parts[-1]] = value
    return out


def _merge(a: dict[str, Any], b: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(a)
    for k, v in b.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), Mapping):
            out[k] = _merge(dict(out[k]), v)
        else:
            out[k] = v
    return out


def resolve_config(
    toml: Mapping[str, Any] | str | Path | None = None,
    overrides: Iterable[Mapping[str, Any]] = (),
) -> RunConfig:
    """Defaults, then the TOML tables (a mapping or a file path), then each override in turn.

    Unknown tables or keys raise `ConfigError` naming them. Every registered stage gets its
    resolved params (enabled or not), so the recorded config is complete.
    """
    table: dict[str, Any] = {}
    if isinstance(toml, str | Path):
        table = load_toml(toml)
    elif toml is not None:
        table = dict(toml)
    for o in overrides:
        table = _merge(table, o)
    known = {"pipeline", *_REGISTRY}
    unknown = sorted(set(table) - known)
    if unknown:
        raise ConfigError(
            f"unknown config table(s) {', '.join(unknown)} (known: {', '.join(sorted(known))})"
        )
    pipe = override(PipelineParams(), table.get("pipeline", {}), prefix="pipeline.")
    bad = [s for s in pipe.stages if s not in _REGISTRY]
    if bad:
        raise ConfigError(
            f"config key 'pipeline.stages': unknown stage(s) {', '.join(bad)} "
            f"(known: {', '.join(_REGISTRY)})"
        )
    stages: dict[str, Any] = {}
    for name, spec in _REGISTRY.items():
        try:
            params = spec.params()
        except ImportError:
            params = None
        if params is None:
            if table.get(name):
                raise ConfigError(f"config table '{name}': stage {name} is not available")
            stages[name] = None
            continue
        stages[name] = override(params, table.get(name, {}), prefix=f"{name}.")
    return RunConfig(pipeline=pipe, stages=stages)


# --------------------------------------------------------------------------------------------
# Stage protocol and registry


@dataclasses.dataclass(frozen=True)
class StageContext:
    """What a stage may know about the log (never the file itself, never the oracle).

    camera_info: `ccr_replay.io` CameraInfo or None; camera_in_plane: 4×4 T_P←camera_optical or
    None; shape: shape name ("" if unknown); duration: log duration [s]; profile: profile name;
    detection_cache: a cache view of this log's tag detections (or None), opened by the caller.
    detection_prepass: a pre-pass (`result()` → the cold tag detections of every frame by
        index, and the detector calls; computed in another process), or None: serial detection.
    """

    camera_info: Any
    camera_in_plane: np.ndarray | None
    shape: str
    duration: float
    profile: str
    detection_cache: Any = None
    vision_every: int = 1
    detection_prepass: Any = None


@dataclasses.dataclass
class StageOutput:
    """What a finished stage hands back.

    table: time series at the stage's own times, column `t` [s] plus unprefixed quantity
        columns (the registry prefix is added); object columns are labels, columns named
        `theta*` are angles, the rest scalars.
    summary: small JSON-ready facts for `results.json` (counts, rates).
    report: JSON-ready data the report needs (e.g. the final friction cones).
    frame_overlays: per camera-frame index, extra keys for the frame records (e.g. vertices).
    """

    table: pd.DataFrame
    summary: dict[str, Any] = dataclasses.field(default_factory=dict)
    report: dict[str, Any] = dataclasses.field(default_factory=dict)
    frame_overlays: dict[int, dict[str, Any]] = dataclasses.field(default_factory=dict)


class Stage(Protocol):
    """A streaming stage: `update` with each sample of the kinds it wants, then `finish`."""

    kinds: frozenset[str]

    def update(self, sample: Any) -> None:
        """Consume one sample (kinds: "wrench", "pose", "frame", "command")."""

    def finish(self) -> StageOutput:
        """Everything the stage produced."""


@dataclasses.dataclass(frozen=True)
class StageSpec:
    """A registry entry.

    name: config table and stage name; prefix: time-series column prefix; rate: "camera" or
    "estimator" (which association gap applies); params: default params factory (may raise
    ImportError when the stage's package is not available); build: factory (params, context)
    → Stage; needs_camera: skip (with a note) when the log has no camera.
    """

    name: str
    prefix: str
    rate: Literal["camera", "estimator"]
    params: Callable[[], Any]
    build: Callable[[Any, StageContext], Stage]
    needs_camera: bool = False
    description: str = ""


_REGISTRY: dict[str, StageSpec] = {}


def register_stage(spec: StageSpec) -> None:
    """Add (or replace) a stage in the registry."""
    _REGISTRY[spec.name] = spec


def available_stages() -> dict[str, StageSpec]:
    """The registered stages by name (registration order)."""
    return dict(_REGISTRY)


# ---- friction (DESIGN §6) ------------------------------------------------------------------


def _friction_params() -> Any:
    from ccr_replay.friction.params import FrictionParams

    return FrictionParams()


class _FrictionStage:
    kinds = frozenset({"wrench", "command"})

    def __init__(self, params: Any, ctx: StageContext) -> None:
        from ccr_replay.friction.stage import FrictionEstimator

        self._est = FrictionEstimator(params)
        self._rows: list[tuple[Any, ...]] = []
        self._last: Any = None

    def update(self, sample: Any) -> None:
        e = self._est.update(sample)
        if hasattr(sample, "f_normal"):
            self._last = e
            self._rows.append((e.t, e.mu_hand, e.theta_hand, e.hand_mode, e.ground_mode,
                               e.wall_left, e.wall_right))

    def finish(self) -> StageOutput:
        table = pd.DataFrame(self._rows, columns=["t", "mu_hand", "theta_hand", "hand_mode",
                                                  "ground_mode", "wall_left", "wall_right"])
        table[["wall_left", "wall_right"]] = table[["wall_left", "wall_right"]].astype(float)
        report: dict[str, Any] = {}
        e = self._last
        if e is not None:
            g = e.ground
            report = {
                "mu_hand": e.mu_hand,
                "theta_hand": e.theta_hand,
                "hand_trusted": e.hand_trusted,
                "hand_rows": e.hand_rows,
                "hand_offsets": e.hand_offsets,
                "ground_polygon": None if g.polygon is None else g.polygon,
                "ground_rows": {"a_pos": g.a_pos, "b_pos": g.b_pos, "a_neg": g.a_neg,
                                "b_neg": g.b_neg, "a_lift": g.a_lift, "b_lift": g.b_lift},
                "ground_from_prior": list(g.from_prior),
                "ground_samples": g.n_samples,
                "mu_ground": _mu_ground_from_rows(g.a_pos, g.a_neg),
            }
        summary = {"samples": len(self._rows)}
        return StageOutput(table=table, summary=summary, report=jsonable(report))


def _mu_ground_from_rows(a_pos: np.ndarray, a_neg: np.ndarray) -> float | None:
    """μ_g implied by the ground rows: the steepest row of each side is (±1, μ)/‖·‖ (eq. 2.46)."""
    mus = []
    for a in (np.asarray(a_pos).reshape(-1, 3), np.asarray(a_neg).reshape(-1, 3)):
        for r in a:
            if abs(r[0]) > 1e-9:
                mus.append(abs(r[1] / r[0]))
    return float(np.median(mus)) if mus else None


register_stage(StageSpec(
    name="friction", prefix="fr", rate="estimator", params=_friction_params,
    build=_FrictionStage, description="hand/ground friction cones, stick/slip (§3.1, App. A)",
))


# ---- stages that come in later issues or are being written now --------------------------------


def _unavailable(module: str, attr: str) -> Callable[[], Any]:
    def params() -> Any:
        mod = importlib.import_module(module)
        if not hasattr(mod, attr):
            raise ImportError(f"{module} has no {attr} yet")
        return getattr(mod, attr)()

    return params


def _missing_build(name: str) -> Callable[[Any, StageContext], Stage]:
    def build(params: Any, ctx: StageContext) -> Stage:
        raise ImportError(f"the {name} stage has no pipeline adapter yet")

    return build


# ---- ground truth (DESIGN §5) --------------------------------------------------------------

_GT_SCALARS = ("x_o", "y_o", "theta_o", "s_hand", "s_ground", "h_ground", "omega_o")


def _gt_params() -> Any:
    from ccr_replay.groundtruth import GroundTruthParams

    return GroundTruthParams()


class _GroundTruthStage:
    kinds = frozenset({"frame", "pose"})

    def __init__(self, params: Any, ctx: StageContext) -> None:
        from ccr_replay.groundtruth import CameraModel, GroundTruthStage
        from ccr_replay.shapes import load_shape

        if not ctx.shape:
            raise _StageSkipped("no object shape known: pass --shape NAME (see `ccr-replay "
                                "shapes`) or run a fixture listed in datasets/manifest.toml")
        shape = load_shape(ctx.shape)
        camera = CameraModel.from_camera_info(ctx.camera_info)
        if ctx.camera_in_plane is None:
            raise _StageSkipped("no camera pose (T_P←camera) in /tf_static or the profile")
        self._params = params
        self._gt = GroundTruthStage(shape, camera, ctx.camera_in_plane, params,
                                    cache=ctx.detection_cache)
        self._cache = ctx.detection_cache
        self._poses: list[tuple[float, float, float, float]] = []
        self._prepass = (ctx.detection_prepass if self._gt.camera is not None
                         and self._gt.T_P_cam is not None else None)
        self._pending: list[tuple[int, float]] = []

    def update(self, sample: Any) -> None:
        if hasattr(sample, "image"):
            if self._prepass is not None:
                # detected in the pre-pass process: only the frame's place is kept here
                self._pending.append((int(sample.index), float(sample.t)))
            else:
                self._gt.update_frame(sample)
        else:
            self._poses.append((sample.t, sample.x_h, sample.y_h, sample.theta_h))

    def _apply_prepass(self) -> None:
        """Feed the pre-pass detections in the order the frames were streamed (as the serial
        path would have, detection by detection, including the cache puts and counters)."""
        dets_list, calls = self._prepass.result(self._pending)
        for (index, t), dets in zip(self._pending, dets_list, strict=True):
            if self._cache is not None:
                self._cache.get(index)  # the miss the serial path counts
            if dets is None:  # undecodable frame (or missing from the pre-pass)
                self._gt.update_no_image(index, t)
                continue
            if self._cache is not None:
                self._cache.put(index, dets)
            self._gt.update_detections(index, t, dets)
        self._gt.detection_calls += calls
        self._pending = []

    def finish(self) -> StageOutput:
        if self._prepass is not None:
            self._apply_prepass()
        hp = np.asarray(self._poses, dtype=float).reshape(-1, 4)
        res = self._gt.finish(hp[:, 0], hp[:, 1:]) if len(hp) >= 2 else self._gt.finish()
        if self._cache is not None and hasattr(self._cache, "flush"):
            self._cache.flush()
        tab = res.table
        cols: dict[str, Any] = {"t": tab["t"].to_numpy(float)}
        for c in _GT_SCALARS:
            if c in tab.columns:
                cols[c] = tab[c].to_numpy(float)
        for c in CONTACTS:
            for kind in ("mode", "geometry"):
                k = f"{c}_{kind}"
                if k in tab.columns:
                    cols[k] = np.array([None if v in (None, "unknown", "") else str(v)
                                        for v in tab[k]], dtype=object)
        overlays: dict[int, dict[str, Any]] = {}
        if {"vertices_x", "vertices_y", "frame_index"} <= set(tab.columns):
            for fi, vx, vy in zip(tab["frame_index"], tab["vertices_x"], tab["vertices_y"],
                                  strict=True):
                v = np.column_stack([np.asarray(vx, float), np.asarray(vy, float)])
                if v.size and np.all(np.isfinite(v)):
                    overlays[int(fi)] = {"gt_vertices": v.tolist(),
                                         "z_face": float(self._params.tag_plane_z)}
        counts = dict(res.counts)
        if counts.get("frames"):
            counts["detection_rate"] = counts.get("ok", 0) / counts["frames"]
        counts["detector_calls"] = self._gt.detection_calls
        return StageOutput(table=pd.DataFrame(cols), summary=counts, report=counts,
                           frame_overlays=overlays)


register_stage(StageSpec(
    name="groundtruth", prefix="gt", rate="camera", params=_gt_params,
    build=_GroundTruthStage, needs_camera=True,
    description="AprilTag ground truth: θ_o, s_h, s_g, contacts, stick/slip (DESIGN §5)",
))


# ---- vision heuristic, "V only" (DESIGN §7) -------------------------------------------------


def _vision_params() -> Any:
    from ccr_replay.vision import VisionParams

    return VisionParams()


def _vision_build(params: Any, ctx: StageContext) -> Stage:
    from ccr_replay.vision.stage import VisionStage

    if ctx.camera_in_plane is None:
        raise _StageSkipped("no camera pose (T_P←camera) in /tf_static or the profile")
    stage: Stage = VisionStage(params, ctx.camera_info, ctx.camera_in_plane,
                               every=ctx.vision_every)
    return stage


register_stage(StageSpec(
    name="vision", prefix="vis", rate="camera", params=_vision_params, build=_vision_build,
    needs_camera=True, description="vision heuristic, V only (App. B)",
))


register_stage(StageSpec(
    name="kinematics", prefix="kin", rate="estimator",
    params=_unavailable("ccr_replay.kinematics", "KinematicsParams"),
    build=_missing_build("kinematics"),
    description="kinematic estimator, K+V / K only (§3.2–3.4)",
))


# --------------------------------------------------------------------------------------------
# The run


@dataclasses.dataclass(frozen=True)
class RunResult:
    """Where the archive went and its headline numbers."""

    out_dir: Path
    results: dict[str, Any]
    html: Path
    pdf: Path

    @property
    def summary_line(self) -> str:
        """One line for the terminal: duration, real-time factor, stages, key metrics."""
        tim = self.results.get("timings") or {}
        ran = [k for k, v in (self.results.get("stages") or {}).items() if v["status"] == "ok"]
        parts = [f"{tim.get('log_duration_s') or 0:.1f} s of log in {tim.get('total_s', 0):.1f} s"
                 f" ({tim.get('realtime_factor') or 0:.1f}× real time)",
                 f"stages: {', '.join(ran) or 'none'}"]
        fr = ((self.results.get("metrics") or {}).get("friction") or {})
        if fr.get("mu_hand_estimate") is not None:
            parts.append(f"μ_h {fr['mu_hand_estimate']:.3f}")
        return "; ".join(parts) + f" → {self.html}"


def _sample_kind(sample: Any) -> str:
    name = type(sample).__name__
    return {
        "WrenchSample": "wrench",
        "PoseSample": "pose",
        "CameraFrame": "frame",
        "CommandSample": "command",
        "OracleSample": "oracle",
    }.get(name, "other")


def file_sha256(path: Path) -> str:
    """SHA-256 of a file, or of a directory's files (sorted relative paths and contents)."""
    h = hashlib.sha256()
    files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
    for f in files:
        if path.is_dir():
            h.update(str(f.relative_to(path)).encode() + b"\0")
        with f.open("rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                h.update(block)
    return h.hexdigest()


_DEPENDENCIES = ("numpy", "scipy", "pandas", "pyarrow", "rosbags", "mcap", "gtsam", "filterpy",
                 "opencv-python-headless", "pupil-apriltags", "matplotlib", "jinja2", "mujoco",
                 "osqp")


def _provenance(log_path: Path, command_line: Sequence[str] | None) -> dict[str, Any]:
    deps = {}
    for d in _DEPENDENCIES:
        try:
            deps[d] = importlib.metadata.version(d)
        except importlib.metadata.PackageNotFoundError:
            deps[d] = None
    size = (sum(p.stat().st_size for p in log_path.rglob("*") if p.is_file())
            if log_path.is_dir() else log_path.stat().st_size)
    return {
        "input": {"path": str(log_path), "sha256": file_sha256(log_path), "size_bytes": size},
        "tool": {"ccr-replay": __version__},
        "dependencies": deps,
        "python": platform.python_version(),
        "platform": platform.platform(),
        "command_line": list(command_line) if command_line is not None else list(sys.argv),
        "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }


def _info_dict(log: Any, log_path: Path) -> dict[str, Any]:
    """The log's `info()` as JSON data, with `path`, `format`, `duration_s`, `topics`."""
    info = log.info()
    raw = jsonable(info)
    raw = raw if isinstance(raw, dict) else {"info": raw}
    out: dict[str, Any] = {"path": str(log_path)}
    out["format"] = raw.get("format") or raw.get("fmt")
    out["duration_s"] = raw.get("duration_s", raw.get("duration"))
    topics = raw.get("topics") or []
    if isinstance(topics, dict):
        topics = [{"topic": k, **(v if isinstance(v, dict) else {"count": v})}
                  for k, v in topics.items()]
    norm = []
    for tp in topics if isinstance(topics, list) else []:
        if isinstance(tp, dict):
            norm.append({"topic": tp.get("topic") or tp.get("name"),
                         "msgtype": tp.get("msgtype") or tp.get("type"),
                         "count": tp.get("count") or tp.get("message_count"),
                         "rate_hz": tp.get("rate_hz") or tp.get("rate")})
    out["topics"] = norm
    out["raw"] = raw
    return out


class _FramePicker:
    """Keep the camera frames nearest to `n` evenly spaced target times (bounded memory)."""

    def __init__(self, n: int, t0: float, t1: float) -> None:
        self.targets = (np.linspace(t0, t1, n + 2)[1:-1] if n > 0 else np.zeros(0))
        self.best: list[tuple[float, Any] | None] = [None] * len(self.targets)

    def offer(self, frame: Any) -> None:
        """Remember `frame` (undecoded) if it is the nearest to a target time so far."""
        if not len(self.targets):
            return
        k = int(np.argmin(np.abs(self.targets - frame.t)))
        d = abs(self.targets[k] - frame.t)
        cur = self.best[k]
        if cur is None or d < cur[0]:
            self.best[k] = (d, frame)

    def picked(self) -> list[tuple[Any, np.ndarray]]:
        """The chosen frames, decoded (BGR)."""
        return [(b[1], b[1].image()) for b in self.best if b is not None]


def _associate(
    table: pd.DataFrame, t_base: np.ndarray, max_gap: float, offset: float = 0.0
) -> dict[str, np.ndarray]:
    """Every column of a stage/oracle table at the base times (labels, angles, scalars)."""
    out: dict[str, np.ndarray] = {}
    if table is None or len(table) == 0 or "t" not in table.columns:
        return out
    table = table.sort_values("t", kind="stable").drop_duplicates("t", keep="first")
    t = table["t"].to_numpy(float)
    pose_cols = ("x_o", "y_o", "theta_o")
    if set(pose_cols) <= set(table.columns):
        # The object pose is interpolated as a whole on the SE(2) geodesic (DESIGN §9).
        pose = associate_se2(t, table[list(pose_cols)].to_numpy(float), t_base, max_gap, offset)
        for k, c in enumerate(pose_cols):
            out[c] = pose[:, k]
    for col in table.columns:
        if col == "t" or col in out:
            continue
        s = table[col]
        if s.dtype == object or isinstance(s.dtype, pd.StringDtype) or s.dtype == bool:
            out[col] = associate_labels(t, s.to_numpy(object), t_base, max_gap, offset)
        elif col.startswith("theta"):
            out[col] = associate_angle(t, s.to_numpy(float), t_base, max_gap, offset)
        elif np.issubdtype(s.dtype, np.number):
            out[col] = associate_scalar(t, s.to_numpy(float), t_base, max_gap, offset)
    return out


_ORACLE_SCALARS = ("x_o", "y_o", "theta_o", "s_hand", "s_ground", "mu_hand", "mu_ground",
                   "mass")


def _oracle_table(rows: list[tuple[float, dict[str, Any]]]) -> pd.DataFrame | None:
    if not rows:
        return None
    cols: dict[str, list[Any]] = {"t": [r[0] for r in rows]}
    keys = [k for k in _ORACLE_SCALARS if k in rows[0][1]]
    keys += [f"{c}_{k}" for c in CONTACTS for k in ("mode", "geometry")
             if f"{c}_{k}" in rows[0][1]]
    for k in keys:
        cols[k] = [r[1].get(k) for r in rows]
    df = pd.DataFrame(cols)
    for k in keys:
        if k.endswith("_mode") or k.endswith("_geometry"):
            df[k] = df[k].astype(object)
    return df


# Thickness of the tag box on the simulated object's front face [m] (ccr_replay/sim/scene.py:
# a 0.0004 m half-size box centred 0.0004 m in front of the face).
_SIM_TAG_BOX = 0.0008


def scene_from_manifest(log_path: Path) -> dict[str, Any] | None:
    """Scene facts of a log listed in a `datasets/manifest.toml` above it, or None.

    Returns {"manifest", "scenario", "shape", "thickness", "tag_plane_z", "wall_left",
    "wall_right"}: the scenario's `[object] shape` and extrusion `thickness` [m] (default
    0.06), the z_P of the tagged front face (thickness/2 plus the tag box) for the ground truth,
    and the `[environment]` wall positions x [m] (None = no such wall).
    """
    target = log_path.resolve()
    for folder in list(target.parents)[:4]:
        manifest = folder / "manifest.toml"
        if not manifest.is_file():
            continue
        try:
            rows = tomllib.loads(manifest.read_text(encoding="utf-8")).get("fixtures") or []
        except (tomllib.TOMLDecodeError, UnicodeDecodeError, OSError):
            return None
        for row in rows:
            if not isinstance(row, dict) or "file" not in row or "scenario" not in row:
                continue
            if (folder / str(row["file"])).resolve() != target:
                continue
            scen = folder / str(row["scenario"])
            try:
                doc = tomllib.loads(scen.read_text(encoding="utf-8"))
            except (tomllib.TOMLDecodeError, UnicodeDecodeError, OSError):
                return None
            obj = doc.get("object") or {}
            env = doc.get("environment") or {}
            thickness = float(obj.get("thickness", 0.06))
            return {"manifest": str(manifest), "scenario": str(scen),
                    "shape": str(obj.get("shape", "")), "thickness": thickness,
                    "tag_plane_z": 0.5 * thickness + _SIM_TAG_BOX,
                    "wall_left": env.get("wall_left"), "wall_right": env.get("wall_right"),
                    "ground_height": float(env.get("ground_height", 0.0)),
                    "table51": _table51_from_text(
                        str((doc.get("scenario") or {}).get("description", "")))}
    return None


def _table51_from_text(text: str) -> str:
    """"… Table 5.1 'wall pivot' …" → "wall_pivot" (the scenario's own statement), else ""."""
    m = re.search(r"Table 5\.1 '([a-z ]+)'", text)
    name = m.group(1).replace(" ", "_") if m else ""
    return name if name in TABLE51_TRIALS else ""


def _apply_scene(cfg: RunConfig, scene: dict[str, Any] | None) -> RunConfig:
    """Fill the shape, the GT tag plane and the GT wall positions from the scene when the user
    left the defaults."""
    if scene is None:
        return cfg
    pipe = cfg.pipeline
    if not pipe.shape and scene.get("shape"):
        pipe = dataclasses.replace(pipe, shape=scene["shape"])
    stages = dict(cfg.stages)
    gt = stages.get("groundtruth")
    if gt is not None and hasattr(gt, "tag_plane_z"):
        default = _REGISTRY["groundtruth"].params()
        if gt.tag_plane_z == default.tag_plane_z:
            gt = dataclasses.replace(gt, tag_plane_z=scene["tag_plane_z"])
        labels = getattr(gt, "labels", None)
        for side in ("wall_left", "wall_right"):  # wall positions: needed for wall labels
            key = f"{side}_x"
            if (labels is not None and scene.get(side) is not None
                    and getattr(labels, key, 0.0) is None):
                labels = dataclasses.replace(labels, **{key: float(scene[side])})
        if labels is not None:
            gt = dataclasses.replace(gt, labels=labels)
        stages["groundtruth"] = gt
    return RunConfig(pipeline=pipe, stages=stages)


def _open_detection_cache(pp: PipelineParams, gt_params: Any, log_path: Path) -> Any:
    if not pp.detection_cache or gt_params is None:
        return None
    try:
        from ccr_replay.groundtruth import DetectionCache
    except ImportError:
        return None
    return DetectionCache(pp.cache_dir or None).for_log(log_path, gt_params.detector)


def _prepass_detections(log_path: str, profile: str, clock: str, detector_params: Any,
                        order: str = "storage") -> tuple[list[tuple[int, float, Any]], int]:
    """Tag detections of every camera frame of a log with one detector (so the ROI tracker sees
    one history), for the serial ground-truth pass to replay. Reads the log itself; runs in a
    worker process (or inline as the fallback).

    order: "storage" — `PlanarLog.frames()` (only the image topic is read: cheap), or
    "stream" — the frames of `PlanarLog.stream()` (the serial pass's exact order and indices).
    Returns ([(frame index in that order, t [s], detections or None if the image could not be
    decoded)], detector calls).
    """
    from ccr_replay.groundtruth.detection import make_detector
    from ccr_replay.io import open_log

    if multiprocessing.parent_process() is not None:
        cv2.setNumThreads(1)  # one core for this process: the main process has the other
    detector = make_detector(detector_params)
    out: list[tuple[int, float, Any]] = []
    calls = 0
    log = open_log(log_path, profile=profile, clock=clock)
    try:
        frames = (log.frames() if order == "storage" else
                  (s for s in log.stream(include_oracle=False) if _sample_kind(s) == "frame"))
        for frame in frames:
            try:
                image = frame.image()
            except Exception:  # same rule as GroundTruthStage.detect: counted, never fatal
                image = None
            dets = None
            if image is not None:
                dets = detector.detect(image)
                calls += 1
            out.append((int(frame.index), float(frame.t), dets))
    finally:
        log.close()
    return out, calls


class _Prepass:
    """A running detection pre-pass; `result()` waits for it. Should the worker process die
    (or never start, e.g. a `spawn` child that cannot import the caller's main module), the
    same pre-pass runs here instead, so the result never depends on the process pool."""

    def __init__(self, future: concurrent.futures.Future | None, args: tuple[Any, ...]) -> None:
        self._future = future
        self._args = args
        self.ran_inline = False

    def result(self, seen: Sequence[tuple[int, float]]) -> tuple[list[Any], int]:
        """Detections of the frames `seen` (index, t) by the serial pass, in that order."""
        got: tuple[list[tuple[int, float, Any]], int] | None = None
        if self._future is not None:
            try:
                got = self._future.result()
            except concurrent.futures.process.BrokenProcessPool:
                got = None
        if got is not None:
            # storage order is the stream's order unless frames were reordered by time:
            # then (and only then) the times differ and the exact stream-order pass runs
            times = [t for _, t, _ in got[0]]
            if times == [t for _, t in seen]:
                return [d for _, _, d in got[0]], got[1]
        self.ran_inline = True
        dets, calls = _prepass_detections(*self._args, order="stream")
        by_index = {i: d for i, _, d in dets}
        return [by_index.get(i) for i, _ in seen], calls


def _start_prepass(pp: PipelineParams, gt_params: Any, log_path: Path, det_cache: Any,
                   ) -> tuple[concurrent.futures.Executor | None, _Prepass | None]:
    """Start the detection pre-pass in a worker process when it can help: ≥ 2 workers and a
    cold (empty or disabled) detection cache. A partly filled cache keeps the serial path."""
    if resolved_workers(pp) < 2 or gt_params is None:
        return None, None
    if det_cache is not None and len(det_cache) > 0:
        return None, None
    # "spawn": a forked child would inherit the parent's OpenCV/BLAS thread pools half-dead.
    args = (str(log_path), pp.profile, pp.clock, gt_params.detector)
    ex = concurrent.futures.ProcessPoolExecutor(
        max_workers=1, mp_context=multiprocessing.get_context("spawn"))
    try:
        fut = ex.submit(_prepass_detections, *args)
    except (RuntimeError, OSError):  # no process could be started: detect in this process
        ex.shutdown(wait=False, cancel_futures=True)
        return None, _Prepass(None, args)
    return ex, _Prepass(fut, args)


def _feed(log: Any, stages: list[tuple[StageSpec, Stage]], picker: _FramePicker,
          base_rows: list[Any], pose_rows: list[Any], oracle_rows: list[Any],
          cmd_events: list[Any], _clock: Callable[..., None],
          progress: Callable[[float], None] | None, pp: PipelineParams,
          duration: float) -> tuple[float, int, float | None]:
    """The one pass over the stream: collect base signals, dispatch samples to the stages.

    Returns (seconds spent reading the log, samples read, time of the first sample).
    """
    it: Iterator[Any] = iter(log.stream(include_oracle=True))
    read_s = 0.0
    t_first: float | None = None
    n = 0
    while True:
        tr = time.perf_counter()
        try:
            sample = next(it)
        except StopIteration:
            read_s += time.perf_counter() - tr
            break
        read_s += time.perf_counter() - tr
        kind = _sample_kind(sample)
        t_s = float(getattr(sample, "t", math.nan))
        if t_first is None and math.isfinite(t_s):
            t_first = t_s
        if kind == "wrench":
            base_rows.append((t_s, sample.f_x, sample.f_y, sample.tau, sample.f_normal,
                              sample.f_tangent))
        elif kind == "pose":
            pose_rows.append((t_s, sample.x_h, sample.y_h, sample.theta_h))
        elif kind == "oracle":
            oracle_rows.append((t_s, sample.values))
            continue  # validation only: never fed to a stage
        elif kind == "command":
            cmd_events.append(sample)
        elif kind == "frame":
            tr = time.perf_counter()
            picker.offer(_ShiftedFrame(sample, t_first or 0.0))
            sample = _SharedFrame(sample)  # decoded at most once for all stages
            _clock("report frames", time.perf_counter() - tr)
        for spec, stage in stages:
            if kind in stage.kinds:
                ts0 = time.perf_counter()
                stage.update(sample)
                _clock(spec.name, time.perf_counter() - ts0)
        n += 1
        if progress is not None and n % max(1, pp.progress_every) == 0 and duration > 0:
            progress(min(1.0, max(0.0, (t_s - (t_first or 0.0)) / duration)))
    return read_s, n, t_first


def run_pipeline(
    log_path: str | Path,
    out_dir: str | Path | None = None,
    config: RunConfig | None = None,
    progress: Callable[[float], None] | None = None,
    command_line: Sequence[str] | None = None,
) -> RunResult:
    """Replay `log_path` and write its results archive (with report) to `out_dir`.

    `out_dir` defaults to `reports/<log stem>/`. The archive is assembled in a temporary folder
    beside it and renamed into place at the end; on any error or Ctrl-C nothing is left behind
    (a previous archive at `out_dir` is kept). `progress` gets the fraction of the log
    processed (0..1) now and then.
    """
    from ccr_replay.io import open_log

    t_start = time.perf_counter()
    log_path = Path(log_path)
    if not log_path.exists():
        raise PipelineError(f"{log_path}: no such file or directory")
    cfg = config or resolve_config()
    scene = scene_from_manifest(log_path)
    cfg = _apply_scene(cfg, scene)
    pp = cfg.pipeline
    out = Path(out_dir) if out_dir is not None else Path("reports") / log_path.stem
    if out.exists() and not out.is_dir():
        raise PipelineError(f"{out}: exists and is not a folder")
    if out.is_dir() and any(out.iterdir()) and not (out / "results.json").is_file():
        # A rerun replaces an archive; it must never wipe an unrelated folder.
        raise PipelineError(f"{out}: exists and is not a results archive (no results.json); "
                            "choose another --out")
    if out.resolve() == log_path.resolve() or log_path.resolve() in out.resolve().parents:
        raise PipelineError(f"{out}: the output folder must not be inside the input log")

    timings: dict[str, dict[str, float]] = {}

    def _clock(name: str, dt: float, calls: int = 1) -> None:
        rec = timings.setdefault(name, {"seconds": 0.0, "calls": 0})
        rec["seconds"] += dt
        rec["calls"] += calls

    t0 = time.perf_counter()
    log = open_log(log_path, profile=pp.profile, clock=pp.clock)
    log_info = _info_dict(log, log_path)
    cam_info = log.camera_info()
    cam_T = log.camera_in_plane() if cam_info is not None else None
    has_camera = cam_info is not None
    _clock("open log", time.perf_counter() - t0)
    duration = float(log_info.get("duration_s") or 0.0)

    det_cache = None
    executor: concurrent.futures.Executor | None = None
    prepass: _Prepass | None = None
    if has_camera and "groundtruth" in pp.stages:
        det_cache = _open_detection_cache(pp, cfg.stages.get("groundtruth"), log_path)
        if pp.shape and cam_T is not None:
            executor, prepass = _start_prepass(pp, cfg.stages.get("groundtruth"), log_path,
                                               det_cache)
    cv_threads = cv2.getNumThreads()
    if executor is not None:
        # the pre-pass process has a core of its own: OpenCV here leaves it alone
        cv2.setNumThreads(max(1, cv_threads - 1))
    try:
        return _run_with(log, log_path, out, cfg, pp, scene, det_cache, prepass, cam_info,
                         cam_T, has_camera, duration, log_info, timings, _clock, t_start,
                         progress, command_line)
    finally:
        if executor is not None:
            cv2.setNumThreads(cv_threads)
            executor.shutdown(wait=True, cancel_futures=True)


def _run_with(log: Any, log_path: Path, out: Path, cfg: RunConfig, pp: PipelineParams,
              scene: dict[str, Any] | None, det_cache: Any, prepass: Any, cam_info: Any,
              cam_T: Any, has_camera: bool, duration: float, log_info: dict[str, Any],
              timings: dict[str, dict[str, float]], _clock: Callable[..., None],
              t_start: float, progress: Callable[[float], None] | None,
              command_line: Sequence[str] | None) -> RunResult:
    """The rest of `run_pipeline` once the log is open (and the pre-pass, if any, started)."""
    workers = resolved_workers(pp)
    ctx = StageContext(camera_info=cam_info,
                       camera_in_plane=None if cam_T is None else np.asarray(cam_T, float),
                       shape=pp.shape, duration=duration, profile=pp.profile,
                       detection_cache=det_cache, vision_every=pp.vision_every,
                       detection_prepass=prepass)
    stage_status: dict[str, dict[str, Any]] = {}
    stages: list[tuple[StageSpec, Stage]] = []
    notes: list[str] = []
    for name in pp.stages:
        spec = _REGISTRY[name]
        params = cfg.stages.get(name)
        if spec.needs_camera and not has_camera:
            stage_status[name] = {"status": "skipped",
                                  "reason": "the log has no camera (no camera_info)"}
            continue
        if params is None:
            stage_status[name] = {"status": "unavailable",
                                  "reason": f"ccr_replay.{name} is not available yet"}
            continue
        try:
            stage = spec.build(params, ctx)
        except ImportError as exc:
            stage_status[name] = {"status": "unavailable", "reason": str(exc)}
            continue
        except _StageSkipped as exc:
            stage_status[name] = {"status": "skipped", "reason": str(exc)}
            continue
        stages.append((spec, stage))
        stage_status[name] = {"status": "ok", "reason": None}
    if not has_camera:
        notes.append("the log has no camera: no camera ground truth, vision or frame overlays; "
                     "the friction part is complete")

    picker = _FramePicker(pp.report_frames if has_camera else 0, 0.0, max(duration, 1e-9))
    base_rows: list[tuple[float, float, float, float, float, float]] = []
    pose_rows: list[tuple[float, float, float, float]] = []
    oracle_rows: list[tuple[float, dict[str, Any]]] = []
    cmd_events: list[Any] = []
    try:
        read_s, n, t_first = _feed(log, stages, picker, base_rows, pose_rows, oracle_rows,
                                   cmd_events, _clock, progress, pp, duration)
    except BaseException:
        log.close()  # an interrupted or failed replay must not leak the open log
        raise
    _clock("read log", read_s, n)
    notes.extend(str(w) for w in getattr(log, "warnings", []) or [])
    if hasattr(log, "close"):
        log.close()
    if progress is not None:
        progress(1.0)
    if not base_rows:
        raise PipelineError(f"{log_path}: no wrench samples in the log (profile {pp.profile})")

    # ---- finish stages, build the time series at estimator (wrench) times -------------------
    t_ref = t_first or 0.0
    base = pd.DataFrame(base_rows, columns=["t", "f_x", "f_y", "tau", "f_normal", "f_tangent"])
    t_abs = base["t"].to_numpy(float)
    cols: dict[str, Any] = {"t": t_abs - t_ref}
    for c in ("f_x", "f_y", "tau", "f_normal", "f_tangent"):
        cols[c] = base[c].to_numpy(float)
    if pose_rows:
        pose = pd.DataFrame(pose_rows, columns=["t", "x_h", "y_h", "theta_h"])
        cols.update(_associate(pose, t_abs, pp.max_gap_estimator))
    outputs: dict[str, StageOutput] = {}
    for spec, stage in stages:
        ts0 = time.perf_counter()
        out_s = stage.finish()
        _clock(spec.name, time.perf_counter() - ts0, 0)
        outputs[spec.name] = out_s
        gap = pp.max_gap_camera if spec.rate == "camera" else pp.max_gap_estimator
        offset = pp.clock_offset if spec.rate == "camera" else 0.0
        for k, v in _associate(out_s.table, t_abs, gap, offset).items():
            cols[f"{spec.prefix}_{k}"] = v
        stage_status[spec.name]["summary"] = jsonable(out_s.summary)
        if spec.name == "groundtruth" and not out_s.summary.get("gt_frames"):
            notes.append(f"ground truth: the object's tag was never detected in "
                         f"{out_s.summary.get('frames', 0)} frames (is the shape "
                         f"'{pp.shape}' right?); the simulator oracle, when logged, is the truth")
    oracle = _oracle_table(oracle_rows)
    if oracle is not None:
        for k, v in _associate(oracle, t_abs, pp.max_gap_estimator).items():
            cols[f"oracle_{k}"] = v
    ts = pd.DataFrame(cols)

    # ---- metrics ----------------------------------------------------------------------------
    tm = time.perf_counter()
    metrics = _metrics(ts, outputs, oracle, t_ref)
    metrics["control"] = _control_metrics(ts, metrics.get("truth"), cmd_events, t_ref)
    trial = pp.table51 or ((scene or {}).get("table51") or "")
    if trial and trial != "none":
        metrics["table51"] = _table51_metrics(ts, outputs, t_ref, trial, scene or {})
    _clock("metrics", time.perf_counter() - tm)

    commands = _command_intervals(cmd_events, t_ref, float(ts["t"].iloc[-1]))
    friction_report = outputs["friction"].report if "friction" in outputs else {}
    log_duration = duration or float(ts["t"].iloc[-1] - ts["t"].iloc[0])

    with atomic_directory(out) as tmp:
        frame_records = []
        (tmp / "frames").mkdir()
        for k, (frame, img) in enumerate(picker.picked()):
            rel = f"frames/frame_{k:02d}.jpg"
            ok, enc = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, 90])
            if not ok:
                continue
            (tmp / rel).write_bytes(enc.tobytes())
            rec: dict[str, Any] = {"file": rel, "t": frame.t, "index": frame.index}
            row = int(np.clip(np.searchsorted(ts["t"].to_numpy(), frame.t), 0, len(ts) - 1))
            r = ts.iloc[row]
            if {"x_h", "y_h", "theta_h"} <= set(ts.columns):
                rec["hand"] = [r["x_h"], r["y_h"], r["theta_h"]]
            rec["wrench"] = [r["f_x"], r["f_y"], r["tau"]]
            for o in outputs.values():
                rec.update(o.frame_overlays.get(frame.index, {}))
            frame_records.append(rec)
        camera = None
        if cam_info is not None and cam_T is not None:
            camera = {"K": np.asarray(cam_info.K, float), "width": cam_info.width,
                      "height": cam_info.height, "T_plane_camera": np.asarray(cam_T, float)}
        total_so_far = time.perf_counter() - t_start
        results: dict[str, Any] = {
            "schema": ARCHIVE_SCHEMA,
            "metrics": metrics,
            "config": cfg.to_dict(),
            "config_hash": cfg.hash,
            "provenance": _provenance(log_path, command_line),
            "timings": {},
            "log": log_info,
            "commands": commands,
            "stages": stage_status,
            "notes": notes,
            "frames": frame_records,
            "camera": camera,
            "friction": friction_report,
            "scene": scene,
        }
        arc = Archive(root=tmp, results=results, timeseries=ts)
        _finalise_timings(results, timings, total_so_far, log_duration, workers,
                          prepass is not None)
        arc.write()
        tr = time.perf_counter()
        if pp.report:
            build_report(arc)
        # The report shows the timings up to its own start; results.json gets the final ones.
        _clock("report", time.perf_counter() - tr)
        _finalise_timings(results, timings, time.perf_counter() - t_start, log_duration,
                          workers, prepass is not None)
        arc.write()
    return RunResult(out_dir=out, results=jsonable(results), html=out / "report.html",
                     pdf=out / "report.pdf")


class _SharedFrame:
    """A camera frame whose pixels are decoded at most once, however many stages ask.

    Same attributes as `ccr_replay.io.CameraFrame` (index, t, encoding, frame_id, image());
    the decoded image lives as long as this sample is being dispatched.
    """

    def __init__(self, frame: Any) -> None:
        self.index = frame.index
        self.t = frame.t
        self.encoding = getattr(frame, "encoding", "")
        self.frame_id = getattr(frame, "frame_id", "")
        self._frame = frame
        self._image: np.ndarray | None = None

    def image(self) -> np.ndarray:
        if self._image is None:
            img = self._frame.image()
            img.setflags(write=False)  # shared by the stages: nobody may draw on it
            self._image = img
        return self._image


class _ShiftedFrame:
    """A camera frame with its time made relative to the first sample of the log."""

    def __init__(self, frame: Any, t0: float) -> None:
        self.index = frame.index
        self.t = float(frame.t) - t0
        self._frame = frame

    def image(self) -> np.ndarray:
        return self._frame.image()


def _finalise_timings(results: dict[str, Any], timings: dict[str, dict[str, float]],
                      total: float, log_duration: float, workers: int = 1,
                      prepass: bool = False) -> None:
    stages = {}
    for k, v in timings.items():
        calls = int(v["calls"])
        stages[k] = {"seconds": v["seconds"], "calls": calls,
                     "ms_per_call": 1e3 * v["seconds"] / calls if calls else None}
    results["timings"] = {
        "stages": stages,
        "total_s": total,
        "log_duration_s": log_duration,
        "realtime_factor": log_duration / total if total > 0 else None,
        "workers": workers,
        "detection_prepass": prepass,
    }


def _command_intervals(events: list[Any], t_ref: float, t_end: float) -> list[dict[str, Any]]:
    """Pair start/stop PrimitiveCommand events into intervals (times relative to the log start)."""
    out: list[dict[str, Any]] = []
    open_: dict[int, dict[str, Any]] = {}
    for e in events:
        if e.event == "start":
            rec = {"index": int(e.index), "primitive": str(e.primitive),
                   "t_start": float(e.t) - t_ref, "t_stop": None,
                   "delta_theta_o": float(e.delta_theta_o),
                   "delta_s_ground": float(e.delta_s_ground),
                   "delta_s_hand": float(e.delta_s_hand), "duration": float(e.duration)}
            open_[int(e.index)] = rec
            out.append(rec)
        elif e.event == "stop" and int(e.index) in open_:
            open_.pop(int(e.index))["t_stop"] = float(e.t) - t_ref
    for rec in open_.values():  # still running when the log ends
        rec["t_stop"] = t_end
        rec["truncated"] = True
    for rec in out:  # stopped by the end of the recording before its planned duration
        ran = rec["t_stop"] - rec["t_start"]
        if rec["t_stop"] >= t_end - 0.05 and ran < rec["duration"] - 0.05:
            rec["truncated"] = True
    return out


def _control_metrics(ts: pd.DataFrame, truth: str | None, events: list[Any],
                     t_ref: float) -> dict[str, Any]:
    """Fig. 5-5 summary: realised/commanded ratios of the commanded motions on the truth."""
    if truth is None or not events or not len(ts):
        return {}
    commands = _command_intervals(events, t_ref, float(ts["t"].iloc[-1]))
    traces = {q: ts[f"{truth}_{q}"].to_numpy(float) for q in ("theta_o", "s_hand", "s_ground")
              if f"{truth}_{q}" in ts.columns}
    return jsonable(summarise_motions(commanded_motions(ts["t"].to_numpy(float), traces,
                                                        commands)))


def _table51_metrics(ts: pd.DataFrame, outputs: dict[str, StageOutput], t_ref: float,
                     trial: str, scene: dict[str, Any]) -> dict[str, Any]:
    """Table 5.1 errors of each polygon estimate (`vis` → "V only", later `kin`) over the camera
    frames in wall contact according to the truth (GT, else oracle)."""
    if trial not in TABLE51_TRIALS:
        raise PipelineError(f"config key 'pipeline.table51': unknown trial {trial!r} "
                            f"(known: {', '.join(TABLE51_TRIALS)}, none)")
    walls = [(side, scene.get(f"wall_{side}")) for side in ("left", "right")
             if scene.get(f"wall_{side}") is not None]
    out: dict[str, Any] = {"trial": trial}
    if not walls:
        out["note"] = "no wall position known (scenario [environment]): not computed"
        return out
    t_rel = ts["t"].to_numpy(float)
    gt_ov = outputs["groundtruth"].frame_overlays if "groundtruth" in outputs else {}
    h = ts["gt_h_ground"].to_numpy(float) if "gt_h_ground" in ts.columns else np.array([])
    ground_y = float(np.nanmedian(h)) if np.isfinite(h).any() else float(
        scene.get("ground_height", 0.0))
    for cand in ("vis", "kin"):
        est = next((o for o in outputs.values()
                    if any(f"{cand}_vertices" in v for v in o.frame_overlays.values())), None)
        if est is None or "index" not in est.table.columns:
            continue
        t_of = dict(zip(est.table["index"].astype(int), est.table["t"].astype(float),
                        strict=True))
        best: dict[str, Any] | None = None
        for side, wx in walls:
            cols = [f"{src}_wall_{side}_geometry" for src in ("gt", "oracle")
                    if f"{src}_wall_{side}_geometry" in ts.columns]
            if not cols:
                continue
            contact = ts[cols[0]].isin(["point", "flush"]).to_numpy()
            polys, gts = [], []
            for idx, ov in sorted(est.frame_overlays.items()):
                v = ov.get(f"{cand}_vertices")
                if not v or idx not in t_of:
                    continue
                k = int(np.clip(np.searchsorted(t_rel, t_of[idx] - t_ref), 0, len(t_rel) - 1))
                if contact[k]:
                    polys.append(np.asarray(v, float))
                    g = gt_ov.get(idx, {}).get("gt_vertices")
                    gts.append(None if g is None else np.asarray(g, float))
            r = table51_errors(trial, polys, ground_y, float(wx), side, gts)
            r["wall"] = side
            if best is None or r["n"] > best["n"]:
                best = r
        if best is not None:
            out[cand] = best
    return jsonable(out)


# Polygon vertex errors count only while the hand presses on the object (DESIGN §9).
_VERTEX_MIN_FN = 2.0


def _vertex_errors(ts: pd.DataFrame, outputs: dict[str, StageOutput], t_ref: float,
                   cand: str) -> dict[str, Any] | None:
    """|nearest-vertex error| [m] of `cand` polygons (frame overlays `<cand>_vertices`) against
    the GT polygons of the same camera frames, on frames where F_n > 2 N."""
    gt = outputs.get("groundtruth")
    est = next((o for o in outputs.values()
                if any(f"{cand}_vertices" in v for v in o.frame_overlays.values())), None)
    if gt is None or est is None or "index" not in est.table.columns:
        return None
    t_of = dict(zip(est.table["index"].astype(int), est.table["t"].astype(float), strict=True))
    t_rel = ts["t"].to_numpy(float)
    fn = ts["f_normal"].to_numpy(float)
    errs = []
    for idx, ov in est.frame_overlays.items():
        g = gt.frame_overlays.get(idx, {}).get("gt_vertices")
        v = ov.get(f"{cand}_vertices")
        if not g or not v or idx not in t_of:
            continue
        k = int(np.clip(np.searchsorted(t_rel, t_of[idx] - t_ref), 0, len(t_rel) - 1))
        if fn[k] > _VERTEX_MIN_FN:
            errs.append(nearest_vertex_error(np.asarray(g, float), np.asarray(v, float)))
    return error_stats(errs).to_dict()


def _sources_with_data(ts: pd.DataFrame) -> set[str]:
    """Column prefixes (gt, oracle, fr, ...) with at least one value (an empty GT — tag never
    seen — does not count as a truth)."""
    out = set()
    for c in ts.columns:
        if "_" not in c:
            continue
        s = ts[c]
        if s.dtype == object:
            if s.notna().any():
                out.add(c.split("_", 1)[0])
        elif np.isfinite(pd.to_numeric(s, errors="coerce").to_numpy(float)).any():
            out.add(c.split("_", 1)[0])
    return out


def _metrics(ts: pd.DataFrame, outputs: dict[str, StageOutput],
             oracle: pd.DataFrame | None, t_ref: float = 0.0) -> dict[str, Any]:
    """All metrics of a run (DESIGN §9): scores of each estimate against the best truth."""
    sources = _sources_with_data(ts)
    truth = "gt" if "gt" in sources else ("oracle" if "oracle" in sources else None)
    scores: dict[str, Any] = {}
    if "gt" in sources and "oracle" in sources:
        scores["gt_vs_oracle"] = score_source(ts, "gt", "oracle")
    for cand in ("fr", "vis", "kin"):
        if cand in sources and truth is not None:
            scores[f"{cand}_vs_{truth}"] = score_source(ts, cand, truth)
            if truth == "gt" and "oracle" in sources:
                scores[f"{cand}_vs_oracle"] = score_source(ts, cand, "oracle")
    for cand in ("vis", "kin"):
        ve = _vertex_errors(ts, outputs, t_ref, cand)
        if ve is not None and ve["n"]:
            scores.setdefault(f"{cand}_vs_gt", {"rows": 0, "errors": {}, "modes": {},
                                                "geometries": {}})["errors"]["vertices"] = ve
    metrics: dict[str, Any] = {"truth": truth, "scores": scores}
    if "friction" in outputs:
        rep = outputs["friction"].report
        fr: dict[str, Any] = {"samples": len(outputs["friction"].table),
                              "mu_hand_estimate": rep.get("mu_hand"),
                              "mu_ground_estimate": rep.get("mu_ground")}
        if oracle is not None and "mu_hand" in oracle.columns and len(oracle):
            true_mu = float(np.nanmedian(oracle["mu_hand"].to_numpy(float)))
            fr["mu_hand_true"] = true_mu
            if rep.get("mu_hand") is not None:
                fr["mu_hand_error"] = float(rep["mu_hand"]) - true_mu
        if oracle is not None and "mu_ground" in oracle.columns and len(oracle):
            fr["mu_ground_true"] = float(np.nanmedian(oracle["mu_ground"].to_numpy(float)))
            if rep.get("mu_ground") is not None:
                fr["mu_ground_error"] = float(rep["mu_ground"]) - fr["mu_ground_true"]
        metrics["friction"] = fr
    if "groundtruth" in outputs:
        metrics["ground_truth"] = jsonable(outputs["groundtruth"].summary)
    return jsonable(metrics)
