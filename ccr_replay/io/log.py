"""`open_log` and `PlanarLog`: a log seen through a profile as the planar stream (DESIGN §2).

Everything is read lazily from the storage: DataFrames are built on request (one pass over
their topic), camera frames are iterated one at a time and decoded only on `image()`, and
`stream()` merges all samples in the order of the chosen clock with a bounded reorder buffer.
Problems that do not prevent reading (truncation recovered, duplicated messages dropped,
stamps going backwards, index counts that disagree, non-finite samples dropped) are collected
as one-line strings in `PlanarLog.warnings`; the library never prints.
"""

from __future__ import annotations

import dataclasses
import heapq
import itertools
import math
import zlib
from collections import deque
from collections.abc import Callable, Collection, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ccr_replay.io.errors import (
    BadSampleError,
    EmptyLogError,
    LogError,
    MissingTopicError,
    UnknownMessageTypeError,
)
from ccr_replay.io.images import image_decoder
from ccr_replay.io.msgaccess import array, field, quat, stamp_seconds, vec3
from ccr_replay.io.planar import (
    PlanarProjector,
    WrenchChain,
    hand_components_to_plane,
    project_poses,
    remove_hand_weight,
    sensor_to_hand_components,
)
from ccr_replay.io.profile import BUNDLED_PROFILES, ROLE_TYPES, Profile, load_profile
from ccr_replay.io.samples import (
    CameraFrame,
    CameraInfo,
    CommandSample,
    OracleSample,
    PoseSample,
    WrenchSample,
)
from ccr_replay.io.source import RawSource, open_source
from ccr_replay.io.tf import StaticTF, make_transform
from ccr_replay.model.rotation import invert_transform  # noqa: F401  (old import path)

__all__ = ["CONTACT_NAMES", "PlanarLog", "open_log"]

#: Contact names of the SimState oracle, in column order.
CONTACT_NAMES = ("hand", "ground", "wall_left", "wall_right")

_ORACLE_SCALARS = (
    "x_h", "y_h", "theta_h", "x_o", "y_o", "theta_o", "s_hand", "s_ground", "h_ground",
    "mu_hand", "mu_ground", "mu_wall", "mass", "com_x", "com_y", "f_x", "f_y", "tau",
)  # fmt: skip
_CONTACT_FIELDS = ("geometry", "mode", "f_normal", "f_tangent", "slip_velocity")
_COMMAND_FIELDS = ("index", "primitive", "event", "delta_theta_o", "delta_s_ground",
                   "delta_s_hand", "duration")  # fmt: skip


def open_log(
    path: str | Path,
    profile: str | Path | Profile | None = "sim",
    clock: str | None = "header",
    *,
    strict: bool = True,
    reorder_window_s: float = 0.5,
) -> PlanarLog:
    """Open the log at `path` (bag file, rosbag2 directory, MCAP file; format from content).

    `profile`: a bundled name (``sim``, ``pbal``), a TOML path, a `Profile`, or None to pick
    the first bundled profile whose required topics the log has. `clock`: ``header`` (stamps)
    or ``log`` (receive time); None takes the profile's. With `strict`, the profile's required
    topics must exist with accepted types (else `MissingTopicError` /
    `UnknownMessageTypeError`, naming what exists and which profile would match).
    """
    source = open_source(path)
    try:
        if not source.topics:
            raise EmptyLogError(f"{path}: empty log (no topics, no messages)")
        prof = _auto_profile(source) if profile is None else load_profile(profile)
        log = PlanarLog(source, prof, clock or prof.clock, reorder_window_s=reorder_window_s)
        if all(m.index_count == 0 for m in source.topics.values()):
            raise EmptyLogError(f"{path}: empty log (topics declared but no messages)")
        if strict:
            log.check_profile()
        return log
    except BaseException:
        source.close()
        raise


def _auto_profile(source: RawSource) -> Profile:
    for name in BUNDLED_PROFILES:
        prof = load_profile(name)
        if not _profile_problems(prof, source.topics)[0]:
            return prof
    return load_profile("sim")


def _profile_problems(prof: Profile, topics: dict) -> tuple[list[str], list[str], list[str]]:
    """(missing required topics, wrong-typed topics, missing optional topics) as text."""
    missing, wrong, optional = [], [], []
    for role in ROLE_TYPES:
        name = prof.topic(role)
        if not name:
            continue
        meta = topics.get(name)
        if meta is None:
            (missing if role in prof.topics.required else optional).append(f"{name} ({role})")
        elif meta.msgtype not in ROLE_TYPES[role]:
            wrong.append(f"{name} is {meta.msgtype}, {role} needs {' or '.join(ROLE_TYPES[role])}")
    return missing, wrong, optional


def _finite(*vals: float) -> bool:
    return all(math.isfinite(v) for v in vals)


class PlanarLog:
    """A log and a profile: planar signals as DataFrames, frames, camera info, TF, commands.

    All times are float seconds of the chosen clock (`clock`); all quantities SI, in P.
    """

    def __init__(
        self, source: RawSource, profile: Profile, clock: str, *, reorder_window_s: float = 0.5
    ) -> None:
        if clock not in ("header", "log"):
            raise LogError(
                f"{source.detected.path}: clock must be 'header' or 'log', not {clock!r}"
            )
        self.source = source
        self.profile = profile
        self.clock = clock
        self.reorder_window_s = float(reorder_window_s)
        self.path = source.detected.path
        self.format = source.detected.fmt
        self._warnings: list[str] = list(source.warnings)
        self._tf: StaticTF | None = None
        self._tf_sources: dict[str, str] = {}
        self._bias: np.ndarray | None = None
        self.clock_stats: dict[str, dict[str, float]] = {}

    # -- basics ----------------------------------------------------------------------------
    @property
    def warnings(self) -> list[str]:
        """One-line warnings collected so far (recovery, duplicates, clock, NaN, counts)."""
        return list(self._warnings)

    def _warn(self, text: str) -> None:
        if text not in self._warnings:
            self._warnings.append(text)

    def close(self) -> None:
        """Release the storage."""
        self.source.close()

    def __enter__(self) -> PlanarLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def topic(self, role: str) -> str | None:
        """The profile's topic for `role` if the log has it, else None."""
        name = self.profile.topic(role)
        return name if name and name in self.source.topics else None

    def check_profile(self) -> None:
        """Raise if the profile's required topics are missing or of the wrong type."""
        missing, wrong, _ = _profile_problems(self.profile, self.source.topics)
        if wrong:
            raise UnknownMessageTypeError(f"{self.path}: profile '{self.profile.name}': {wrong[0]}")
        if missing:
            have = ", ".join(sorted(self.source.topics)[:12])
            others = [
                n for n in BUNDLED_PROFILES
                if n != self.profile.name
                and not _profile_problems(load_profile(n), self.source.topics)[0]
            ]  # fmt: skip
            hint = f"; try --profile {others[0]}" if others else ""
            raise MissingTopicError(
                f"{self.path}: profile '{self.profile.name}' needs missing topic "
                f"{', '.join(missing)}; the log has: {have}{hint}"
            )

    def info(self):
        """A `LogInfo` summary (one pass over the log's timestamps; see `summary.describe`)."""
        from ccr_replay.io.summary import describe

        return describe(self)

    # -- message iteration -----------------------------------------------------------------
    def _iter_topics(self, topics: Collection[str]) -> Iterator[tuple[str, float, float, Any]]:
        """(topic, t chosen clock [s], t log [s], message) in storage order, duplicates
        dropped; per-topic clock statistics are recorded when the pass completes."""
        topics = [t for t in topics if t]
        recent: dict[str, deque] = {t: deque(maxlen=4) for t in topics}
        counts = dict.fromkeys(topics, 0)
        dups = dict.fromkeys(topics, 0)
        last = dict.fromkeys(topics, -math.inf)
        back = dict.fromkeys(topics, 0)
        worst = dict.fromkeys(topics, 0.0)
        zero_stamp = dict.fromkeys(topics, 0)
        for topic, t_ns, raw in self.source.iter_raw(topics):
            counts[topic] += 1
            key = (t_ns, len(raw), zlib.crc32(raw))
            if key in recent[topic]:
                dups[topic] += 1
                continue
            recent[topic].append(key)
            msg = self.source.decode(topic, raw)
            t_log = t_ns * 1e-9
            t = t_log
            if self.clock == "header":
                st = stamp_seconds(msg)
                if st is not None and st > 0.0:
                    t = st
                elif st is not None:
                    zero_stamp[topic] += 1
            if t < last[topic]:
                back[topic] += 1
                worst[topic] = max(worst[topic], last[topic] - t)
            last[topic] = max(last[topic], t)
            yield topic, t, t_log, msg
        for topic in topics:
            self.clock_stats[topic] = {"backwards": back[topic], "worst_backwards_s": worst[topic]}
            if dups[topic]:
                self._warn(
                    f"{self.path}: topic '{topic}': dropped {dups[topic]} duplicated messages"
                )
            if back[topic]:
                self._warn(
                    f"{self.path}: topic '{topic}': {self.clock} stamps go backwards "
                    f"{back[topic]} times (worst {worst[topic]:.6f} s); samples re-sorted"
                )
            if zero_stamp[topic]:
                self._warn(
                    f"{self.path}: topic '{topic}': {zero_stamp[topic]} messages with a zero "
                    "header stamp use the log time"
                )
            meta = self.source.topics.get(topic)
            if (
                meta is not None
                and meta.index_count is not None
                and meta.index_count != counts[topic]
            ):
                self._warn(
                    f"{self.path}: topic '{topic}': read {counts[topic]} messages but the "
                    f"storage index says {meta.index_count}"
                )

    # -- static transforms -----------------------------------------------------------------
    def static_tf(self) -> StaticTF:
        """Static transforms: `/tf_static` of the log, then the profile's where missing, then
        the profile's plane fallback (`pose_frame`→P) when the log does not connect them."""
        if self._tf is not None:
            return self._tf
        tf = StaticTF()
        topic = self.topic("tf_static")
        if topic:
            for _, _, _, msg in self._iter_topics([topic]):
                for tr in msg.transforms:
                    T = make_transform(vec3(tr.transform.translation), quat(tr.transform.rotation))
                    tf.add(tr.header.frame_id, tr.child_frame_id, T)
                    self._tf_sources[f"{tr.header.frame_id}->{tr.child_frame_id}"] = "tf_static"
        for st in self.profile.static_transforms:
            if not tf.has_edge(st.parent, st.child):
                tf.add(st.parent, st.child, make_transform(st.translation, st.rotation))
                self._tf_sources[f"{st.parent}->{st.child}"] = "profile"
        pl = self.profile.plane
        if tf.lookup(pl.frame, pl.pose_frame) is None:
            fb = pl.pose_frame_to_plane
            tf.add(pl.pose_frame, pl.frame, make_transform(fb.translation, fb.rotation))
            self._tf_sources[f"{pl.pose_frame}->{pl.frame}"] = "profile"
        self._tf = tf
        return tf

    def plane_from_pose_frame(self) -> np.ndarray:
        """`T_P←pose_frame` (4×4)."""
        pl = self.profile.plane
        T = self.static_tf().lookup(pl.frame, pl.pose_frame)
        assert T is not None  # the fallback edge guarantees a chain
        return T

    def tcp_from_sensor(self) -> np.ndarray:
        """`T_TCP←wrench frame` (4×4): from TF when connected, else the profile's."""
        w = self.profile.wrench
        if w.frame == w.tcp_frame:
            return np.eye(4)
        T = self.static_tf().lookup(w.tcp_frame, w.frame)
        if T is not None:
            return T
        return make_transform(w.sensor_in_tcp.translation, w.sensor_in_tcp.rotation)

    def camera_in_plane(self) -> np.ndarray | None:
        """`T_P←camera_optical` (4×4): the profile's `camera.plane_to_camera` when the profile
        sets `camera.use_profile_extrinsics` (a calibration override, e.g. written by
        `ccr-replay calibrate`, takes precedence over the log), else the static TF chain, else
        None."""
        cam = self.profile.camera
        if cam.use_profile_extrinsics:
            return make_transform(cam.plane_to_camera.translation, cam.plane_to_camera.rotation)
        return self.static_tf().lookup(self.profile.plane.frame, cam.optical_frame)

    # -- signals ---------------------------------------------------------------------------
    def _require(self, role: str) -> str:
        topic = self.topic(role)
        if topic is None:
            raise MissingTopicError(
                f"{self.path}: no {role} topic '{self.profile.topic(role)}' "
                f"(profile '{self.profile.name}')"
            )
        meta = self.source.topics[topic]
        if meta.msgtype not in ROLE_TYPES[role]:
            raise UnknownMessageTypeError(
                f"{self.path}: topic '{topic}' is {meta.msgtype}, {role} needs "
                f"{' or '.join(ROLE_TYPES[role])}"
            )
        return topic

    def _pose_row(self, msg: Any) -> tuple[float, ...]:
        p, q = msg.pose.position, msg.pose.orientation
        return (*vec3(p), *quat(q))

    def _finite_rows(self, topic: str, t: np.ndarray, rows: np.ndarray, what: str):
        ok = np.isfinite(rows).all(axis=1) & np.isfinite(t)
        if not ok.all():
            bad = int((~ok).sum())
            if not ok.any():
                raise BadSampleError(
                    f"{self.path}: topic '{topic}': all {bad} {what} samples are NaN/inf"
                )
            self._warn(
                f"{self.path}: topic '{topic}': dropped {bad} of {len(t)} {what} "
                "samples with NaN/inf values"
            )
        return t[ok], rows[ok]

    def _sorted_rows(
        self, topic: str, row_of: Callable[[Any], tuple[float, ...]], what: str
    ) -> tuple[np.ndarray, np.ndarray]:
        """Times [s] and float rows `row_of(msg)` of every message on `topic`, NaN/inf rows
        dropped (`_finite_rows`), stably sorted by time; EmptyLogError when there are none."""
        ts, rows = [], []
        for _, t, _, msg in self._iter_topics([topic]):
            ts.append(t)
            rows.append(row_of(msg))
        if not ts:
            raise EmptyLogError(f"{self.path}: topic '{topic}' has no messages")
        t_a, rows_a = self._finite_rows(topic, np.asarray(ts), np.asarray(rows, dtype=float), what)
        order = np.argsort(t_a, kind="stable")
        return t_a[order], rows_a[order]

    def _pose_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        topic = self._require("hand_pose")
        t, rows_a = self._sorted_rows(topic, self._pose_row, "pose")
        planar = project_poses(
            rows_a[:, :3], rows_a[:, 3:], self.plane_from_pose_frame(), self.profile
        )
        return t, planar

    def hand_pose(self) -> pd.DataFrame:
        """Hand pose at native rate: columns `t` [s], `x_h`, `y_h` [m], `theta_h` [rad] in P."""
        t, planar = self._pose_arrays()
        return pd.DataFrame(
            {"t": t, "x_h": planar[:, 0], "y_h": planar[:, 1], "theta_h": planar[:, 2]}
        )

    def _chain(self) -> WrenchChain:
        return WrenchChain.from_profile(self.profile, self.tcp_from_sensor())

    def _wrench_bias(self) -> np.ndarray:
        """Mean on-hand (F_n, F_t, τ) of the first `bias_samples` samples (weight removed)."""
        if self._bias is not None:
            return self._bias
        n = self.profile.wrench.bias_samples
        if n == 0:
            self._bias = np.zeros(3)
            return self._bias
        pose_t, wrench_t = self._require("hand_pose"), self._require("wrench")
        theta = None
        rows, thetas = [], []
        for topic, _, _, msg in self._iter_topics([pose_t, wrench_t]):
            if topic == pose_t:
                row = self._pose_row(msg)
                if _finite(*row):
                    theta = project_poses(
                        np.array([row[:3]]),
                        np.array([row[3:]]),
                        self.plane_from_pose_frame(),
                        self.profile,
                    )[0, 2]
            else:
                f, m = vec3(msg.wrench.force), vec3(msg.wrench.torque)
                if _finite(*f, *m):
                    rows.append((*f, *m))
                    thetas.append(theta)
                if len(rows) >= n:
                    break
        if not rows:
            raise BadSampleError(f"{self.path}: topic '{wrench_t}': no finite sample for the bias")
        first = next((th for th in thetas if th is not None), 0.0)
        th = np.array([first if x is None else x for x in thetas])
        arr = np.asarray(rows)
        hand = sensor_to_hand_components(arr[:, :3], arr[:, 3:], self._chain())
        w = self.profile.wrench
        hand = remove_hand_weight(hand, th, w.hand_mass, w.hand_com, w.gravity)
        self._bias = hand.mean(axis=0)
        return self._bias

    def wrench(self) -> pd.DataFrame:
        """Wrench of the hand on the object at native rate, torque about the TCP.

        Columns `t` [s], `f_x`, `f_y` [N] in P, `tau` [N m], `f_normal`, `f_tangent` [N]. The
        hand angle at a wrench time is that of the latest pose sample at or before it (the
        first pose for earlier wrenches).
        """
        topic = self._require("wrench")
        t, arr = self._sorted_rows(
            topic, lambda msg: (*vec3(msg.wrench.force), *vec3(msg.wrench.torque)), "wrench"
        )
        pt, planar = self._pose_arrays()
        k = np.clip(np.searchsorted(pt, t, side="right") - 1, 0, len(pt) - 1)
        theta = planar[k, 2]
        out = self._wrench_to_plane(arr, theta)
        return pd.DataFrame(
            {
                "t": t,
                "f_x": out[:, 0],
                "f_y": out[:, 1],
                "tau": out[:, 2],
                "f_normal": out[:, 3],
                "f_tangent": out[:, 4],
            }
        )

    def _wrench_to_plane(self, arr: np.ndarray, theta: np.ndarray) -> np.ndarray:
        w = self.profile.wrench
        hand = sensor_to_hand_components(arr[:, :3], arr[:, 3:], self._chain())
        hand = remove_hand_weight(hand, theta, w.hand_mass, w.hand_com, w.gravity)
        hand = hand - self._wrench_bias()
        return hand_components_to_plane(hand, theta)

    def camera_info(self) -> CameraInfo | None:
        """Intrinsics from the first CameraInfo message, or None if the log has none."""
        topic = self.topic("camera_info")
        if topic is None:
            return None
        for _, _, _, msg in self._iter_topics([topic]):
            K = array(field(msg, "k")).reshape(3, 3)
            P = array(field(msg, "p"))
            return CameraInfo(
                width=int(msg.width),
                height=int(msg.height),
                K=K,
                D=array(field(msg, "d")),
                P=P.reshape(3, 4) if P.size == 12 else np.zeros((3, 4)),
                frame_id=str(msg.header.frame_id),
                distortion_model=str(getattr(msg, "distortion_model", "")),
            )
        return None

    def _frame(self, index: int, t: float, msg: Any, topic: str) -> CameraFrame:
        msgtype = self.source.topics[topic].msgtype
        enc, decode = image_decoder(msg, msgtype, topic)
        return CameraFrame(
            index=index,
            t=t,
            encoding=enc,
            frame_id=str(getattr(msg.header, "frame_id", "")),
            _decode=decode,
        )

    def frames(self) -> Iterator[CameraFrame]:
        """Camera frames one at a time in storage order (pixels decoded on `image()`)."""
        topic = self.topic("image")
        if topic is None:
            return
        self._require("image")
        for k, (_, t, _, msg) in enumerate(self._iter_topics([topic])):
            yield self._frame(k, t, msg, topic)

    def commands(self) -> pd.DataFrame:
        """Primitive commands: `t` [s], `index`, `primitive`, `event`, `delta_theta_o` [rad],
        `delta_s_ground`, `delta_s_hand` [m], `duration` [s]; empty when not logged."""
        topic = self.topic("commands")
        cols: dict[str, list] = {"t": [], **{f: [] for f in _COMMAND_FIELDS}}
        if topic is not None:
            for _, t, _, msg in self._iter_topics([topic]):
                cols["t"].append(t)
                for f in _COMMAND_FIELDS:
                    cols[f].append(getattr(msg, f))
        df = pd.DataFrame(cols)
        df = df.astype(
            {
                "t": float,
                "index": int,
                "primitive": str,
                "event": str,
                "delta_theta_o": float,
                "delta_s_ground": float,
                "delta_s_hand": float,
                "duration": float,
            }
        )
        return df.sort_values("t", kind="stable").reset_index(drop=True)

    def _oracle_row(self, t: float, msg: Any) -> dict[str, Any]:
        row: dict[str, Any] = {"t": t}
        for f in _ORACLE_SCALARS:
            row[f] = float(getattr(msg, f))
        row["primitive"] = str(msg.primitive)
        row["vertices_x"] = array(msg.vertices_x)
        row["vertices_y"] = array(msg.vertices_y)
        cam = msg.camera_in_base
        for key, value in (
            ("x", cam.position.x), ("y", cam.position.y), ("z", cam.position.z),
            ("qx", cam.orientation.x), ("qy", cam.orientation.y),
            ("qz", cam.orientation.z), ("qw", cam.orientation.w),
        ):
            row[f"camera_in_base_{key}"] = float(value)
        byname = {str(c.name): c for c in msg.contacts}
        for name in CONTACT_NAMES:
            c = byname.get(name)
            row[f"{name}_geometry"] = str(c.geometry) if c is not None else "none"
            row[f"{name}_mode"] = str(c.mode) if c is not None else "none"
            for f in ("f_normal", "f_tangent", "slip_velocity"):
                row[f"{name}_{f}"] = float(getattr(c, f)) if c is not None else 0.0
        return row

    def oracle(self) -> pd.DataFrame | None:
        """The simulator oracle (`SimState`), or None when the log has none (validation only).

        Scalar fields as columns, `vertices_x`/`vertices_y` array-valued, the true camera
        optical frame in `base` as `camera_in_base_{x,y,z}` [m] and `camera_in_base_{qx,qy,qz,qw}`
        (identity when the scene has no camera), and per contact c in
        `CONTACT_NAMES`: `c_geometry`, `c_mode`, `c_f_normal`, `c_f_tangent`,
        `c_slip_velocity` (contacts absent from a message read as "none" / 0).
        """
        topic = self.topic("oracle")
        if topic is None:
            return None
        self._require("oracle")
        rows = [self._oracle_row(t, msg) for _, t, _, msg in self._iter_topics([topic])]
        df = pd.DataFrame(rows)
        if df.empty:
            return df
        return df.sort_values("t", kind="stable").reset_index(drop=True)

    def tag_detections(self) -> Iterator[tuple[float, list[tuple]]]:
        """Recorded AprilTag detections (apriltag_ros AprilTagDetectionArray), one item per
        message: `(t, [(tag_id, size [m], (x, y, z) [m], (qx, qy, qz, qw)), ...])`, the tag
        pose in the camera optical frame. Nothing when the profile/log has no such topic."""
        topic = self.topic("tag_detections")
        if topic is None:
            return
        self._require("tag_detections")
        for _, t, _, msg in self._iter_topics([topic]):
            tags = []
            for det in msg.detections:
                ids, sizes = array(det.id, int), array(det.size)
                if ids.size == 0:
                    continue
                pose = det.pose.pose.pose
                tags.append(
                    (
                        int(ids[0]),
                        float(sizes[0]) if sizes.size else float("nan"),
                        vec3(pose.position),
                        quat(pose.orientation),
                    )
                )
            yield t, tags

    # -- merged stream ---------------------------------------------------------------------
    def stream(self, *, include_camera: bool = True, include_oracle: bool = False) -> Iterator[Any]:
        """All samples merged in the chosen clock's order: `PoseSample`, `WrenchSample`,
        `CameraFrame` (lazy pixels), `CommandSample`, and `OracleSample` if asked for.

        Constant memory: a reorder buffer holds `reorder_window_s` of samples; a sample that
        arrives later than that behind the newest one is emitted late (counted in warnings).
        Non-finite pose/wrench samples are skipped (counted in warnings).
        """
        pose_t, wrench_t = self._require("hand_pose"), self._require("wrench")
        roles = {pose_t: "pose", wrench_t: "wrench"}
        if include_camera and self.topic("image"):
            roles[self._require("image")] = "image"
        if self.topic("commands"):
            roles[self._require("commands")] = "commands"
        if include_oracle and self.topic("oracle"):
            roles[self._require("oracle")] = "oracle"
        T_pp = self.plane_from_pose_frame()
        self._wrench_bias()
        heap: list = []
        seq = itertools.count()
        recent_poses: deque = deque(maxlen=512)
        pending: list = []
        n_bad = {"pose": 0, "wrench": 0}
        late = 0
        newest = -math.inf
        emitted_t = -math.inf
        frame_k = 0

        proj = PlanarProjector(self.profile, T_pp, self._chain(), self._wrench_bias())

        def wrench_sample(t, arr, theta):
            return WrenchSample(t, *proj.wrench(arr[:3], arr[3:], theta))

        def theta_at(t):
            th = recent_poses[0][1]
            for tp, thp in reversed(recent_poses):
                if tp <= t:
                    return thp
            return th

        for topic, t, _, msg in self._iter_topics(list(roles)):
            role = roles[topic]
            items: list = []
            if role == "pose":
                row = self._pose_row(msg)
                if not _finite(t, *row):
                    n_bad["pose"] += 1
                    continue
                x, y, th = proj.pose(row[:3], row[3:])
                recent_poses.append((t, th))
                items.append(PoseSample(t, float(x), float(y), float(th)))
                for tw, arr in pending:
                    items.append(wrench_sample(tw, arr, th))
                pending.clear()
            elif role == "wrench":
                arr = (*vec3(msg.wrench.force), *vec3(msg.wrench.torque))
                if not _finite(t, *arr):
                    n_bad["wrench"] += 1
                    continue
                if recent_poses:
                    items.append(wrench_sample(t, arr, theta_at(t)))
                else:
                    pending.append((t, arr))
            elif role == "image":
                items.append(self._frame(0, t, msg, topic))
            elif role == "commands":
                items.append(CommandSample(t, *(getattr(msg, f) for f in _COMMAND_FIELDS)))
            else:
                items.append(OracleSample(t, self._oracle_row(t, msg)))
            for it in items:
                heapq.heappush(heap, (it.t, next(seq), it))
                newest = max(newest, it.t)
            while heap and heap[0][0] < newest - self.reorder_window_s:
                t0, _, it = heapq.heappop(heap)
                if t0 < emitted_t:
                    late += 1
                emitted_t = max(emitted_t, t0)
                if isinstance(it, CameraFrame):
                    it = dataclasses.replace(it, index=frame_k)
                    frame_k += 1
                yield it
        if pending:
            raise MissingTopicError(f"{self.path}: no valid hand pose on '{pose_t}'")
        while heap:
            t0, _, it = heapq.heappop(heap)
            if t0 < emitted_t:
                late += 1
            if isinstance(it, CameraFrame):
                it = dataclasses.replace(it, index=frame_k)
                frame_k += 1
            yield it
        for role, n in n_bad.items():
            if n:
                self._warn(f"{self.path}: stream: skipped {n} {role} samples with NaN/inf values")
        if late:
            self._warn(
                f"{self.path}: stream: {late} samples arrived more than "
                f"{self.reorder_window_s} s late and were emitted out of order"
            )
