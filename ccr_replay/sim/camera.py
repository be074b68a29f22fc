"""The simulated scene camera: a fixed pinhole camera looking at the plane P (DESIGN §3.3, §4).

Frames (DESIGN §2, §3.3):
- `base`: the MuJoCo worldbody frame (REP-103, z up). The plane P is the base x–z plane:
  x_P = x_base, y_P = z_base, z_P = −y_base (towards the camera). The camera therefore sits at
  y_base < 0 and looks towards +y_base.
- MuJoCo camera frame: x right, y up, the view along −z.
- Optical frame `camera_optical` (ROS / OpenCV): x right, y down, z forward
  (= MuJoCo camera frame rotated by 180° about its x axis).

Intrinsics: MuJoCo renders a symmetric OpenGL frustum whose *vertical* field of view is `fovy`, so
f_x = f_y = (height / 2) / tan(fovy / 2) [px]. OpenGL pixel i covers [i, i + 1) with its centre at
i + 0.5, while OpenCV / ROS put pixel centres at integers: the principal point in the published
`CameraInfo` is therefore c = ((width − 1) / 2, (height − 1) / 2). `tests/unit/sim/test_camera.py`
checks this against renders of known points.

Optional plumb-bob lens distortion (D = k1, k2, p1, p2, k3) is applied to the render by a remap,
so a consumer has to undistort to recover the pinhole projection.
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from ccr_replay.sim.errors import CameraError

# MuJoCo picks its GL backend when it is first imported: default to headless EGL (DESIGN §4).
os.environ.setdefault("MUJOCO_GL", "egl")

__all__ = [
    "CAMERA_NAME",
    "CameraError",
    "CameraParams",
    "CameraSensor",
    "camera_mjcf",
    "optical_pose_in_base",
    "plane_to_base",
]

#: Name of the MJCF camera element that `camera_mjcf` emits and `CameraSensor` renders from.
CAMERA_NAME = "scene_camera"

_GL_PACKAGES = "libegl1 libgl1-mesa-dri libegl-mesa0"

# Rotation taking plane-frame P components to base components: base = R_BP · P.
# x_base = x_P, y_base = −z_P, z_base = y_P.
_R_BASE_FROM_PLANE = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def plane_to_base(p: Any) -> np.ndarray:
    """Map a point or vector from the plane frame P to `base` [m]: (x, y, z)_P → (x, −z, y)."""
    return _R_BASE_FROM_PLANE @ np.asarray(p, dtype=float)


@dataclass(frozen=True)
class CameraParams:
    """Parameters of the scene camera, parsed from a scenario's `[camera]` table.

    Geometry is given in the plane frame P (m). All fields have defaults; `from_table` refuses
    unknown keys.
    """

    #: Render and publish camera frames at all.
    enabled: bool = True
    #: Frame rate [Hz] (DESIGN §3.3: 30 Hz).
    rate_hz: float = 30.0
    #: Image size [px].
    width: int = 640
    height: int = 480
    #: Vertical field of view [deg] (MuJoCo `fovy`).
    fovy_deg: float = 45.0
    #: Camera centre in P [m]; z_P > 0 is in front of the plane (towards the camera).
    position: tuple[float, float, float] = (0.0, 0.10, 0.55)
    #: A point in P [m] that the optical axis passes through.
    look_at: tuple[float, float, float] = (0.0, 0.10, 0.0)
    #: JPEG quality of the published `CompressedImage` (1–100).
    jpeg_quality: int = 80
    #: Standard deviation of the additive Gaussian image noise [grey levels, 0–255].
    noise_std: float = 2.5
    #: Headlight (light at the camera) ambient and diffuse intensity (0–1).
    ambient: float = 0.30
    diffuse: float = 0.45
    #: Extra point light, position in P [m] and diffuse intensity (0 disables it); it makes the
    #: shading vary across the image (frames are not flat).
    key_light_position: tuple[float, float, float] = (-0.35, 0.60, 0.50)
    key_light_diffuse: float = 0.45
    #: Radial fall-off of brightness at the image corners (0 = none, 0.2 = corners 20% darker).
    vignetting: float = 0.15
    #: Plumb-bob distortion (k1, k2, p1, p2, k3) applied to the render and published as D.
    distortion: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)
    #: Extrinsics calibration error: the `/tf_static` pose is the true one displaced by this
    #: distance [m] in a random direction and rotated by this angle [deg] about a random axis.
    extrinsics_error_m: float = 0.001
    extrinsics_error_deg: float = 0.2
    #: Probability that a frame is dropped (not published).
    drop_rate: float = 0.0
    #: Render shadows / reflections (off by default: ~2× faster with Mesa, DESIGN §12).
    shadows: bool = False
    reflections: bool = False
    #: Shadow-map size [px] when shadows are on.
    shadow_size: int = 1024
    #: Multisample anti-aliasing samples of the offscreen buffer (MuJoCo's default is 4; with
    #: Mesa's software rasteriser 0 is ~4× faster, measured in benchmarks/bench_camera.py).
    samples: int = 0
    #: Seed of the camera's own random stream; None = use the generator the simulator passes.
    seed: int | None = None

    @classmethod
    def from_table(cls, table: Mapping[str, Any]) -> CameraParams:
        """Parse and validate a `[camera]` TOML table; raises `CameraError` naming the field."""
        if not isinstance(table, Mapping):
            raise CameraError(f"[camera] must be a table, got {type(table).__name__}")
        known = {f.name: f for f in fields(cls)}
        unknown = sorted(set(table) - set(known))
        if unknown:
            raise CameraError(
                f"[camera]: unknown key(s) {', '.join(unknown)}; known: {', '.join(known)}"
            )
        kwargs: dict[str, Any] = {}
        for key, value in table.items():
            kwargs[key] = _convert(key, value, getattr(cls, key))
        params = cls(**kwargs)
        params.validate()
        return params

    def validate(self) -> None:
        """Raise `CameraError` if a value is out of range."""
        if self.rate_hz <= 0 or not math.isfinite(self.rate_hz):
            raise CameraError(f"[camera].rate_hz must be > 0, got {self.rate_hz}")
        if not (16 <= self.width <= 8192 and 16 <= self.height <= 8192):
            raise CameraError(f"[camera].width/height out of range: {self.width}×{self.height}")
        if not 1.0 <= self.fovy_deg <= 170.0:
            raise CameraError(f"[camera].fovy_deg must be in [1, 170], got {self.fovy_deg}")
        if not 1 <= self.jpeg_quality <= 100:
            raise CameraError(f"[camera].jpeg_quality must be in [1, 100], got {self.jpeg_quality}")
        if self.noise_std < 0:
            raise CameraError(f"[camera].noise_std must be >= 0, got {self.noise_std}")
        if not 0.0 <= self.drop_rate < 1.0:
            raise CameraError(f"[camera].drop_rate must be in [0, 1), got {self.drop_rate}")
        if not 0.0 <= self.vignetting < 1.0:
            raise CameraError(f"[camera].vignetting must be in [0, 1), got {self.vignetting}")
        if self.extrinsics_error_m < 0 or self.extrinsics_error_deg < 0:
            raise CameraError("[camera].extrinsics_error_m/_deg must be >= 0")
        axis = np.subtract(self.look_at, self.position)
        if np.linalg.norm(axis) < 1e-6:
            raise CameraError("[camera].look_at must differ from [camera].position")
        if abs(axis[1]) > 0.999 * np.linalg.norm(axis):
            raise CameraError("[camera]: the optical axis must not be vertical (y_P)")
        if not 0 <= self.samples <= 16:
            raise CameraError(f"[camera].samples must be in [0, 16], got {self.samples}")
        if self.shadow_size < 16:
            raise CameraError(f"[camera].shadow_size must be >= 16, got {self.shadow_size}")

    # Derived quantities -------------------------------------------------------------------

    @property
    def focal_px(self) -> float:
        """Focal length f_x = f_y [px] of MuJoCo's projection (fovy is the vertical FOV)."""
        return 0.5 * self.height / math.tan(math.radians(self.fovy_deg) / 2.0)

    def intrinsic_matrix(self) -> np.ndarray:
        """Intrinsic matrix (3×3) in the OpenCV pixel convention (pixel centres at integers)."""
        f = self.focal_px
        return np.array(
            [[f, 0.0, (self.width - 1) / 2.0], [0.0, f, (self.height - 1) / 2.0], [0.0, 0.0, 1.0]]
        )

    def distortion_coefficients(self) -> np.ndarray:
        """Plumb-bob distortion coefficients (k1, k2, p1, p2, k3)."""
        return np.asarray(self.distortion, dtype=float)

    @property
    def has_distortion(self) -> bool:
        """True when any distortion coefficient is non-zero."""
        return bool(np.any(self.distortion_coefficients() != 0.0))


def _convert(key: str, value: Any, default: Any) -> Any:
    """Convert one TOML value to the type of the field's default, or raise `CameraError`."""
    where = f"[camera].{key}"
    try:
        if key == "seed":
            if value is None:
                return None
            if isinstance(value, bool) or not isinstance(value, int):
                raise TypeError
            return int(value)
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise TypeError
            return value
        if isinstance(default, int):
            if isinstance(value, bool) or not isinstance(value, int):
                raise TypeError
            return int(value)
        if isinstance(default, float):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise TypeError
            out = float(value)
            if not math.isfinite(out):
                raise ValueError
            return out
        if isinstance(default, tuple):
            seq = list(value)
            if len(seq) != len(default) or any(
                isinstance(v, bool) or not isinstance(v, (int, float)) for v in seq
            ):
                raise TypeError
            out_t = tuple(float(v) for v in seq)
            if not all(math.isfinite(v) for v in out_t):
                raise ValueError
            return out_t
    except (TypeError, ValueError):
        expected = (
            f"{len(default)} numbers" if isinstance(default, tuple) else type(default).__name__
        )
        raise CameraError(f"{where}: expected {expected}, got {value!r}") from None
    raise CameraError(f"{where}: unsupported value {value!r}")  # pragma: no cover


def optical_pose_in_base(params: CameraParams) -> tuple[np.ndarray, np.ndarray]:
    """True pose of the optical frame in `base`: position (3,) [m] and rotation matrix (3×3).

    Columns of the rotation are the optical axes in base: x right (= +x_P as seen), y down,
    z forward (towards `look_at`).
    """
    c = plane_to_base(params.position)
    z = plane_to_base(params.look_at) - c
    z /= np.linalg.norm(z)
    up = plane_to_base((0.0, 1.0, 0.0))
    y = -(up - np.dot(up, z) * z)
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    return c, np.column_stack([x, y, z])


def camera_mjcf(params: CameraParams) -> str:
    """The MJCF `<camera name="scene_camera" .../>` element, to place in `<worldbody>`.

    Pose in `base` (the worldbody): MuJoCo's camera x axis is the optical x, its y axis the
    negated optical y (MuJoCo looks along −z).
    """
    c, R = optical_pose_in_base(params)
    x_axis, y_axis = R[:, 0], -R[:, 1]
    nums = " ".join(f"{v:.9g}" for v in (*x_axis, *y_axis))
    pos = " ".join(f"{v:.9g}" for v in c)
    return (
        f'<camera name="{CAMERA_NAME}" mode="fixed" pos="{pos}" xyaxes="{nums}" '
        f'fovy="{params.fovy_deg:.9g}"/>'
    )


def _quat_xyzw(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (x, y, z, w) of a rotation matrix, w ≥ 0."""
    from scipy.spatial.transform import Rotation

    q = Rotation.from_matrix(R).as_quat()
    return -q if q[3] < 0 else q


class CameraSensor:
    """Renders, distorts, adds noise to and JPEG-encodes frames of the scene camera.

    `model` must contain the element of `camera_mjcf(params)`. The generator `rng` (or
    `params.seed` when set) drives, in this order: the extrinsics calibration error (drawn once
    here), then per captured frame the drop decision and the image noise. Same seed, same frames.
    """

    def __init__(
        self, model: Any, params: CameraParams, rng: np.random.Generator
    ) -> None:
        import mujoco

        self.params = params
        self.rate_hz: float = params.rate_hz
        self._rng = np.random.default_rng(params.seed) if params.seed is not None else rng
        self._model = model
        self._cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, CAMERA_NAME)
        if self._cam_id < 0:
            raise CameraError(
                f"the MuJoCo model has no camera named {CAMERA_NAME!r} (insert camera_mjcf())"
            )
        self._true_pos, self._true_R = self._pose_from_model()
        self._cal_pos, self._cal_R = self._perturb(self._true_pos, self._true_R)

        # Renderer settings: the offscreen buffer must hold the image; shadow map size.
        model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), params.width)
        model.vis.global_.offheight = max(int(model.vis.global_.offheight), params.height)
        model.vis.quality.shadowsize = int(params.shadow_size)
        model.vis.quality.offsamples = int(params.samples)
        model.vis.headlight.ambient[:] = params.ambient
        model.vis.headlight.diffuse[:] = params.diffuse
        model.vis.headlight.specular[:] = 0.1
        self._renderer = _make_renderer(model, params.width, params.height)
        self._option = mujoco.MjvOption()
        self._scene_flags = {
            mujoco.mjtRndFlag.mjRND_SHADOW: params.shadows,
            mujoco.mjtRndFlag.mjRND_REFLECTION: params.reflections,
            mujoco.mjtRndFlag.mjRND_SKYBOX: False,
        }

        self._K = params.intrinsic_matrix()
        self._maps = self._distortion_maps() if params.has_distortion else None
        self._gain = self._vignette() if params.vignetting > 0 else None
        self._noise_bank = self._make_noise_bank() if params.noise_std > 0 else None

    # Poses -----------------------------------------------------------------------------------

    def _pose_from_model(self) -> tuple[np.ndarray, np.ndarray]:
        """Optical-frame pose in base from the compiled model (the camera is in the worldbody)."""
        import mujoco

        if self._model.cam_bodyid[self._cam_id] != 0:
            raise CameraError(f"camera {CAMERA_NAME!r} must be a child of <worldbody>")
        pos = np.array(self._model.cam_pos[self._cam_id], dtype=float)
        R_mj = np.zeros(9)
        mujoco.mju_quat2Mat(R_mj, np.array(self._model.cam_quat[self._cam_id], dtype=float))
        R = R_mj.reshape(3, 3) @ np.diag([1.0, -1.0, -1.0])
        return pos, R

    def _perturb(self, pos: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The "as calibrated" pose: displaced and rotated by the configured error magnitudes."""
        from scipy.spatial.transform import Rotation

        d = self._rng.normal(size=3)
        d *= self.params.extrinsics_error_m / max(np.linalg.norm(d), 1e-12)
        a = self._rng.normal(size=3)
        a *= math.radians(self.params.extrinsics_error_deg) / max(np.linalg.norm(a), 1e-12)
        return pos + d, Rotation.from_rotvec(a).as_matrix() @ R

    def true_pose_in_base(self) -> tuple[np.ndarray, np.ndarray]:
        """True optical-frame pose in `base`: position (3,) [m], quaternion xyzw (4,)."""
        return self._true_pos.copy(), _quat_xyzw(self._true_R)

    def calibrated_pose_in_base(self) -> tuple[np.ndarray, np.ndarray]:
        """Perturbed ("as calibrated") optical-frame pose in `base`, for `/tf_static`."""
        return self._cal_pos.copy(), _quat_xyzw(self._cal_R)

    # Camera info -----------------------------------------------------------------------------

    def camera_info_fields(self) -> dict:
        """Keyword arguments for `sensor_msgs/CameraInfo` (ROS 2 field names, no header).

        `k` (9,), `d` (5,), `r` (9,), `p` (12,) as float64 arrays, `width`, `height`,
        `distortion_model` ("plumb_bob"), plus the upper-case aliases `K`, `D`, `P`.
        """
        K = self._K
        P = np.hstack([K, np.zeros((3, 1))])
        D = self.params.distortion_coefficients()
        out = {
            "height": int(self.params.height),
            "width": int(self.params.width),
            "distortion_model": "plumb_bob",
            "d": D.copy(),
            "k": K.reshape(-1).copy(),
            "r": np.eye(3).reshape(-1),
            "p": P.reshape(-1).copy(),
            "binning_x": 0,
            "binning_y": 0,
        }
        out["K"], out["D"], out["P"] = out["k"], out["d"], out["p"]
        return out

    # Image formation -------------------------------------------------------------------------

    def _distortion_maps(self) -> tuple[np.ndarray, np.ndarray]:
        """Remap tables: for each distorted output pixel, where to sample the pinhole render."""
        import cv2

        W, H = self.params.width, self.params.height
        u, v = np.meshgrid(np.arange(W, dtype=np.float64), np.arange(H, dtype=np.float64))
        pts = np.stack([u.ravel(), v.ravel()], axis=1).reshape(-1, 1, 2)
        crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 40, 1e-6)
        D = self.params.distortion_coefficients()
        und = cv2.undistortPoints(pts, self._K, D, None, None, self._K, crit)
        map_xy = und.reshape(H, W, 2).astype(np.float32)
        return cv2.convertMaps(map_xy, None, cv2.CV_16SC2)

    def _vignette(self) -> np.ndarray:
        """Per-pixel brightness gain (H×W×1, float32): 1 at the centre, 1 − v at the corners."""
        W, H = self.params.width, self.params.height
        u, v = np.meshgrid(np.arange(W), np.arange(H))
        cx, cy = (W - 1) / 2, (H - 1) / 2
        r2 = ((u - cx) ** 2 + (v - cy) ** 2) / (cx**2 + cy**2)
        return (1.0 - self.params.vignetting * r2).astype(np.float32)[..., None]

    def _make_noise_bank(self) -> np.ndarray:
        """A block of Gaussian noise larger than a frame; each frame uses a random crop of it."""
        H, W = self.params.height + 61, self.params.width + 67
        bank = self._rng.normal(0.0, self.params.noise_std, size=(H, W, 3))
        return bank.astype(np.float32)

    def _add_key_light(self) -> None:
        """Append the key point light (in P) to the scene after `update_scene`."""
        p = self.params
        scene = self._renderer.scene
        if p.key_light_diffuse <= 0 or scene.nlight >= len(scene.lights):
            return
        light = scene.lights[scene.nlight]
        import mujoco

        light.pos[:] = plane_to_base(p.key_light_position)
        target = plane_to_base(p.look_at)
        d = target - light.pos
        light.dir[:] = d / np.linalg.norm(d)
        light.type = mujoco.mjtLightType.mjLIGHT_POINT
        light.headlight = 0
        light.castshadow = 1 if p.shadows else 0
        light.ambient[:] = 0.0
        light.diffuse[:] = p.key_light_diffuse
        light.specular[:] = 0.15
        light.attenuation[:] = (0.2, 1.5, 0.0)  # 1/(0.2 + 1.5 d): ~20% fall-off over 0.2 m
        light.cutoff = 180.0
        light.exponent = 0.0
        light.intensity = 0.0
        light.range = 10.0
        scene.nlight += 1

    def render_rgb(self, data: Any) -> np.ndarray:
        """Render the pinhole (undistorted, noise-free) RGB frame, H×W×3 uint8."""
        self._renderer.update_scene(data, camera=CAMERA_NAME, scene_option=self._option)
        for flag, on in self._scene_flags.items():
            self._renderer.scene.flags[flag] = on
        self._add_key_light()
        return self._renderer.render()

    def capture_bgr(self, data: Any) -> np.ndarray | None:
        """One frame as the sensor sees it: BGR uint8 H×W×3, or None when the frame is dropped."""
        import cv2

        if self.params.drop_rate > 0 and self._rng.random() < self.params.drop_rate:
            return None
        rgb = self.render_rgb(data)
        img = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
        if self._maps is not None:
            img = cv2.remap(img, self._maps[0], self._maps[1], cv2.INTER_LINEAR,
                            borderMode=cv2.BORDER_REPLICATE)
        if self._gain is not None or self._noise_bank is not None:
            f = img.astype(np.float32)
            if self._gain is not None:
                f *= self._gain
            if self._noise_bank is not None:
                H, W = self.params.height, self.params.width
                bh, bw = self._noise_bank.shape[:2]
                i = int(self._rng.integers(0, bh - H + 1))
                j = int(self._rng.integers(0, bw - W + 1))
                f += self._noise_bank[i : i + H, j : j + W]
            img = np.clip(f + 0.5, 0, 255).astype(np.uint8)
        return img

    def encode(self, bgr: np.ndarray) -> bytes:
        """JPEG-encode a BGR frame with the configured quality."""
        import cv2

        quality = [cv2.IMWRITE_JPEG_QUALITY, int(self.params.jpeg_quality)]
        ok, buf = cv2.imencode(".jpg", bgr, quality)
        if not ok:  # pragma: no cover - OpenCV always encodes uint8 BGR
            raise CameraError("JPEG encoding of a camera frame failed")
        return buf.tobytes()

    def capture(self, data: Any) -> bytes | None:
        """JPEG bytes of the current frame (BGR, width×height), or None for a dropped frame."""
        img = self.capture_bgr(data)
        return None if img is None else self.encode(img)

    def close(self) -> None:
        """Release the GL context."""
        r = getattr(self, "_renderer", None)
        if r is not None:
            r.close()
            self._renderer = None

    def __del__(self) -> None:  # pragma: no cover - best effort
        with contextlib.suppress(Exception):
            self.close()


def _make_renderer(model: Any, width: int, height: int) -> Any:
    """Create `mujoco.Renderer`, turning a missing GL stack into a one-line `CameraError`.

    MuJoCo chooses its GL backend when it is first imported. If that happened before this
    module set `MUJOCO_GL=egl` and the user chose no backend, switch the renderer to EGL here.
    """
    import mujoco

    _prefer_egl()
    try:
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:
        backend = os.environ.get("MUJOCO_GL", "egl")
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise CameraError(
            f"cannot create the MuJoCo offscreen renderer (MUJOCO_GL={backend}): {first}; "
            f"install the Debian packages {_GL_PACKAGES} (make system-deps)"
        ) from None


def _prefer_egl() -> None:
    """Use EGL when MuJoCo was imported without any `MUJOCO_GL` choice (it would pick GLFW)."""
    try:
        from mujoco.rendering.classic import gl_context
    except ImportError:  # pragma: no cover - other MuJoCo layouts keep their own choice
        return
    if getattr(gl_context, "_MUJOCO_GL", None) != "" or os.environ.get("MUJOCO_GL") != "egl":
        return
    try:
        from mujoco.egl import GLContext
    except Exception:  # the EGL error surfaces when the renderer is created
        return
    gl_context.GLContext = GLContext
