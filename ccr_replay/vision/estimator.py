"""The "V only" streaming stage: camera frames (+ hand pose and wrench for the seed) → object
vertices in the plane frame P, one estimate per frame (thesis App. B, §3.4; DESIGN §7).

Feed it in log-time order:
- `update_hand_pose(t, x_h, y_h, theta_h)` — TCP pose in P [s, m, m, rad];
- `update_wrench(t, f_x, f_y, tau)` — hand-on-object wrench in P [s, N, N, N·m]; only
  F_n = F·n̂_h (with the latest θ_h) is used, to decide whether the palm seed applies
  (or `update_normal_force(t, f_normal)` when F_n is known);
- `update(frame)` — a camera frame (anything with `.t` [s], `.image()` → BGR uint8, and
  optionally `.index`); returns a `VisionEstimate` or None ("no estimate" for that frame,
  counted in `failures` by kind, see `FAILURE_KINDS`).

The seed (App. B): the palm centre + `seed_offset_m` along n̂_h = (sin θ_h, −cos θ_h) while
F_n > `seed_contact_force_n`; else the mean of the previous estimate's vertices. Fall-back seeds
follow (`fallback_seed_offsets_m`, `fallback_vertex_fraction`; the largest blob wins), because a
tag at the object's centroid often covers the App. B seed. All are points of the object's face
plane z_P = `face_offset_m`, projected into the image. The stage reads no
files and never raises for a bad frame; it raises `VisionError` only for an unusable camera model
or parameters.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from ccr_replay.vision.camera import PlaneCamera
from ccr_replay.vision.errors import VisionError
from ccr_replay.vision.heuristic import FAILURE_KINDS, HeuristicResult, run_heuristic
from ccr_replay.vision.params import VisionParams

__all__ = ["FrameLike", "VisionEstimate", "VisionEstimator"]


class FrameLike(Protocol):
    """A camera frame: time [s] and a lazily decoded BGR uint8 image."""

    t: float

    def image(self) -> np.ndarray:  # pragma: no cover - protocol
        """The decoded BGR uint8 image."""
        ...


@dataclass(frozen=True)
class VisionEstimate:
    """The object's vertices seen in one camera frame.

    Attributes:
        t: frame time [s].
        index: frame index in the log (−1 when unknown).
        vertices: (V, 2) vertices in P [m], CCW in P.
        vertices_px: (V, 2) the same vertices in the image [px].
        seed_source: "palm" or "previous".
        seed_px: the seed pixel (u, v).
        n_lattice: accepted flood-fill lattice points; n_boundary: boundary lattice points;
        n_tests_accepted: accepted random tests.
    """

    t: float
    index: int
    vertices: np.ndarray
    vertices_px: np.ndarray
    seed_source: str
    seed_px: tuple[float, float]
    n_lattice: int
    n_boundary: int
    n_tests_accepted: int

    @property
    def centroid(self) -> np.ndarray:
        """Mean of the vertices in P [m] (the next frame's seed when the palm is off)."""
        return self.vertices.mean(axis=0)


@dataclass
class VisionEstimator:
    """Streaming App. B estimator (see the module docstring).

    Args:
        params: heuristic parameters (frozen).
        camera: the camera model; may be given later with `set_camera` (before the first frame).
    """

    params: VisionParams = field(default_factory=VisionParams)
    camera: PlaneCamera | None = None
    failures: dict[str, int] = field(init=False)
    frames: int = field(init=False, default=0)
    estimated: int = field(init=False, default=0)
    last_failure: str | None = field(init=False, default=None)
    last_result: HeuristicResult | None = field(init=False, default=None)
    previous: VisionEstimate | None = field(init=False, default=None)
    _pose: tuple[float, float, float] | None = field(init=False, default=None)
    _f_normal: float = field(init=False, default=0.0)

    def __post_init__(self) -> None:
        self.params.validate()
        self.failures = dict.fromkeys(FAILURE_KINDS, 0)

    def set_camera(self, camera_info: Any, T_plane_camera: np.ndarray) -> None:
        """Set the camera from a `CameraInfo`-like object and T_P←camera_optical (4×4)."""
        self.camera = PlaneCamera.from_camera_info(
            camera_info, T_plane_camera, self.params.face_offset_m
        )

    def update_hand_pose(self, t: float, x_h: float, y_h: float, theta_h: float) -> None:
        """Latest TCP pose in P [m, m, rad]; non-finite samples are ignored."""
        if math.isfinite(x_h) and math.isfinite(y_h) and math.isfinite(theta_h):
            self._pose = (float(x_h), float(y_h), float(theta_h))

    def update_wrench(self, t: float, f_x: float, f_y: float, tau: float) -> None:
        """Latest hand-on-object wrench in P [N, N, N·m]; F_n from the latest θ_h."""
        if not (math.isfinite(f_x) and math.isfinite(f_y)) or self._pose is None:
            return
        th = self._pose[2]
        self._f_normal = f_x * math.sin(th) - f_y * math.cos(th)

    @property
    def hand_pose(self) -> tuple[float, float, float] | None:
        """Latest TCP pose (x_h, y_h, θ_h) in P [m, m, rad], None before the first."""
        return self._pose

    @property
    def f_normal(self) -> float:
        """Latest palm normal force F_n [N] (0 before the first wrench)."""
        return self._f_normal

    def update_normal_force(self, t: float, f_normal: float) -> None:
        """Latest palm normal force F_n = F·n̂_h [N] (as `WrenchSample.f_normal`)."""
        if math.isfinite(f_normal):
            self._f_normal = float(f_normal)

    def seed_points(self) -> tuple[np.ndarray, str] | None:
        """Candidate seeds (C, 2) in P [m], App. B seed first, and their source
        ("palm" | "previous"); None when there is no seed."""
        p = self.params
        if self._pose is not None and self._f_normal > p.seed_contact_force_n:
            x, y, th = self._pose
            n_hat = np.array([math.sin(th), -math.cos(th)])
            t_hat = np.array([math.cos(th), math.sin(th)])
            depths = (p.seed_offset_m, *p.fallback_seed_offsets_m)
            pts = [np.array([x, y]) + d * n_hat for d in depths]
            for lat in p.fallback_seed_lateral_m:
                for d in depths:
                    for sgn in (-1.0, 1.0):
                        pts.append(np.array([x, y]) + d * n_hat + sgn * lat * t_hat)
            return np.array(pts), "palm"
        if self.previous is not None:
            c = self.previous.centroid
            pts = [c]
            if p.fallback_vertex_fraction > 0:
                pts += list(c + p.fallback_vertex_fraction * (self.previous.vertices - c))
            return np.array(pts), "previous"
        return None

    def _fail(self, kind: str) -> None:
        self.failures[kind] += 1
        self.last_failure = kind
        return None

    def update(self, frame: FrameLike) -> VisionEstimate | None:
        """Process one camera frame; None (counted by kind) when nothing is found."""
        if self.camera is None:
            raise VisionError("vision: no camera model set (camera_info / camera_in_plane)")
        self.frames += 1
        self.last_result = None
        seed = self.seed_points()
        if seed is None:
            return self._fail("no_seed")
        seed_xy, source = seed
        seeds_px = self.camera.project(seed_xy)
        image = frame.image()
        if image.shape[0] != self.camera.height or image.shape[1] != self.camera.width:
            raise VisionError(
                f"vision: frame {getattr(frame, 'index', '?')} is {image.shape[1]}×"
                f"{image.shape[0]}, camera_info says {self.camera.width}×{self.camera.height}"
            )
        hint: dict[str, Any] = {}
        if source == "palm" and self._pose is not None:
            x, y, th = self._pose
            half = self.params.palm_half_length_m
            ends = np.array([[x, y]]) + np.array([[-half], [half]]) * [math.cos(th), math.sin(th)]
            hint["palm_px"] = self.camera.project(ends)
        elif source == "previous" and self.previous is not None:
            v = self.previous.vertices_px
            area = 0.5 * abs(
                float(np.dot(v[:, 0], np.roll(v[:, 1], -1)) - np.dot(np.roll(v[:, 0], -1), v[:, 1]))
            )
            hint["min_area_px"] = self.params.previous_area_fraction * area
        result = run_heuristic(image, seeds_px, self.params, **hint)
        self.last_result = result
        if result.failure is not None:
            return self._fail(result.failure)
        verts = self.camera.backproject(result.polygon_px)
        if not np.all(np.isfinite(verts)):
            return self._fail("degenerate_hull")
        order_px = result.polygon_px
        if float(
            np.dot(verts[:, 0], np.roll(verts[:, 1], -1))
            - np.dot(np.roll(verts[:, 0], -1), verts[:, 1])
        ) < 0:
            verts = verts[::-1].copy()
            order_px = order_px[::-1].copy()
        est = VisionEstimate(
            t=float(frame.t),
            index=int(getattr(frame, "index", -1)),
            vertices=verts,
            vertices_px=order_px,
            seed_source=source,
            seed_px=(float(result.seed_px[0]), float(result.seed_px[1])),
            n_lattice=len(result.lattice_points),
            n_boundary=len(result.boundary_points),
            n_tests_accepted=int(result.test_accepted.sum()),
        )
        self.previous = est
        self.estimated += 1
        self.last_failure = None
        return est

    def summary(self) -> dict[str, Any]:
        """Frames processed, estimated, and failures by kind."""
        return {
            "frames": self.frames,
            "estimated": self.estimated,
            "failures": dict(self.failures),
        }
