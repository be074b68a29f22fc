"""Topic profiles (DESIGN §3.2): which topics, frames and conventions turn a log into the
planar stream. Bundled: `sim` (our simulator, the default) and `pbal` (MIT MCube's PBAL
logs); users pass their own TOML file (same keys; unknown keys are refused).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Literal

from ccr_replay.config import ConfigError, load_toml, override
from ccr_replay.io.errors import ProfileError

__all__ = [
    "BUNDLED_PROFILES",
    "ROLE_TYPES",
    "CameraConfig",
    "HandConfig",
    "PlaneConfig",
    "Profile",
    "StaticTransform",
    "TopicsConfig",
    "Transform",
    "WrenchConfig",
    "load_profile",
]

BUNDLED_PROFILES = ("sim", "pbal")

#: Accepted message types per topic role.
ROLE_TYPES: dict[str, tuple[str, ...]] = {
    "hand_pose": ("geometry_msgs/msg/PoseStamped",),
    "wrench": ("geometry_msgs/msg/WrenchStamped",),
    "image": ("sensor_msgs/msg/CompressedImage", "sensor_msgs/msg/Image"),
    "camera_info": ("sensor_msgs/msg/CameraInfo",),
    "commands": ("ccr_msgs/msg/PrimitiveCommand",),
    "oracle": ("ccr_msgs/msg/SimState",),
    "tf_static": ("tf2_msgs/msg/TFMessage",),
    "tag_detections": ("apriltag_ros/msg/AprilTagDetectionArray",),
}

_S45 = math.sqrt(0.5)


@dataclass(frozen=True)
class Transform:
    """A rigid transform `T_parent←child`: `translation` [m], `rotation` quaternion xyzw."""

    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True)
class StaticTransform:
    """A static TF edge given by the profile, used where `/tf_static` lacks it."""

    parent: str = ""
    child: str = ""
    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True)
class TopicsConfig:
    """Topic names per role ("" = absent); `required` lists the roles a replay needs."""

    hand_pose: str = "/ccr/ee_pose"
    wrench: str = "/ccr/ft_wrench"
    image: str = "/ccr/camera/image/compressed"
    camera_info: str = "/ccr/camera/camera_info"
    commands: str = "/ccr/command"
    oracle: str = "/ccr/sim/state"
    tf_static: str = "/tf_static"
    tag_detections: str = ""
    required: tuple[str, ...] = ("hand_pose", "wrench")


@dataclass(frozen=True)
class PlaneConfig:
    """Where the plane P is.

    `pose_frame`: the frame the hand pose is expressed in. `frame`: P's name in `/tf_static`.
    `pose_frame_to_plane`: `T_pose_frame←P`, used when `/tf_static` has no chain
    `pose_frame`→`frame`. Default (sim): P is `base` rotated +90° about x_base.
    """

    pose_frame: str = "base"
    frame: str = "plane"
    pose_frame_to_plane: Transform = Transform(rotation=(_S45, 0.0, 0.0, _S45))


@dataclass(frozen=True)
class HandConfig:
    """The hand (TCP) frame: `tcp_in_pose` is `T_pose_child←TCP` (identity when the pose is
    the TCP's); `normal_axis` / `tangent_axis` name the TCP-frame axes that are n̂_h and t̂_h
    (``x``, ``y``, ``z``, optionally negated: ``-y``)."""

    tcp_in_pose: Transform = Transform()
    normal_axis: str = "x"
    tangent_axis: str = "y"


@dataclass(frozen=True)
class WrenchConfig:
    """How the wrench topic is read.

    `frame`: the frame the wrench is expressed in (and its torque taken about its origin);
    `tcp_frame`: the TCP frame's name in `/tf_static`. `sensor_in_tcp`: `T_TCP←wrench frame`,
    used when `/tf_static` has no chain between the two (its translation is the sensor
    origin in the TCP frame: the torque shift). `sign`: ``on_hand`` (environment on hand, the
    usual F/T convention) or ``on_object``. `bias_samples`: subtract the mean of the first N
    samples (taken out of contact; 0 = off). `hand_mass` [kg] and `hand_com` [m] (centre of
    mass of the part below the sensor, in the palm's (n̂_h, t̂_h) coordinates from the TCP):
    remove the hand's weight, which an on-hand sensor reads as an external force.
    `gravity` [m/s²] along −y_P.
    """

    frame: str = "ee"
    tcp_frame: str = "ee"
    sensor_in_tcp: Transform = Transform()
    sign: Literal["on_hand", "on_object"] = "on_hand"
    bias_samples: int = 0
    hand_mass: float = 0.0
    hand_com: tuple[float, float] = (0.0, 0.0)
    gravity: float = 9.81


@dataclass(frozen=True)
class CameraConfig:
    """Camera extrinsics: `optical_frame` in `/tf_static`; `plane_to_camera` (`T_P←optical`)
    replaces the log's `/tf_static` camera when `use_profile_extrinsics` is true (a calibration
    override such as the profile `ccr-replay calibrate` writes)."""

    optical_frame: str = "camera_optical"
    use_profile_extrinsics: bool = False
    plane_to_camera: Transform = Transform()


@dataclass(frozen=True)
class Profile:
    """A complete profile; see the bundled `profiles/*.toml` for commented examples."""

    name: str = "sim"
    description: str = ""
    clock: Literal["header", "log"] = "header"
    topics: TopicsConfig = TopicsConfig()
    plane: PlaneConfig = PlaneConfig()
    hand: HandConfig = HandConfig()
    wrench: WrenchConfig = WrenchConfig()
    camera: CameraConfig = CameraConfig()
    static_transforms: tuple[StaticTransform, ...] = field(default=())

    def topic(self, role: str) -> str:
        """The topic name of `role` ("" when the profile has none)."""
        return getattr(self.topics, role)


_AXES = {"x", "y", "z", "-x", "-y", "-z", "+x", "+y", "+z"}


def _validate(p: Profile, origin: str) -> Profile:
    for role in p.topics.required:
        if role not in ROLE_TYPES:
            raise ProfileError(f"{origin}: topics.required: unknown role '{role}'")
        if not p.topic(role):
            raise ProfileError(f"{origin}: topics.{role} is required but empty")
    for key in ("normal_axis", "tangent_axis"):
        if getattr(p.hand, key) not in _AXES:
            raise ProfileError(f"{origin}: hand.{key} must be one of x, y, z, -x, -y, -z")
    if p.hand.normal_axis.strip("+-") == p.hand.tangent_axis.strip("+-"):
        raise ProfileError(f"{origin}: hand.normal_axis and hand.tangent_axis are the same axis")
    if p.wrench.bias_samples < 0 or p.wrench.hand_mass < 0:
        raise ProfileError(f"{origin}: wrench.bias_samples and wrench.hand_mass must be >= 0")
    return p


def profile_from_table(table: dict[str, Any], origin: str) -> Profile:
    """Build a profile from a TOML table (unknown keys refused, `origin` names the source)."""
    table = dict(table)
    statics = table.pop("static_transforms", [])
    try:
        if not isinstance(statics, list):
            raise ConfigError("config key 'static_transforms': expected an array of tables")
        st = tuple(
            override(StaticTransform(), s, prefix=f"static_transforms[{k}].")
            for k, s in enumerate(statics)
        )
        prof = override(Profile(), table)
    except ConfigError as exc:
        raise ProfileError(f"{origin}: {exc}") from None
    return _validate(dataclasses.replace(prof, static_transforms=st), origin)


def load_profile(profile: str | Path | Profile) -> Profile:
    """A bundled profile by name (``sim``, ``pbal``), or a user TOML file by path."""
    if isinstance(profile, Profile):
        return profile
    name = str(profile)
    if name in BUNDLED_PROFILES:
        text = resources.files("ccr_replay.io").joinpath("profiles", f"{name}.toml")
        import tomllib

        return profile_from_table(tomllib.loads(text.read_text("utf-8")), f"profile '{name}'")
    path = Path(name)
    if not path.is_file():
        raise ProfileError(
            f"{name}: no such profile (bundled: {', '.join(BUNDLED_PROFILES)}; or a TOML file)"
        )
    try:
        table = load_toml(path)
    except ConfigError as exc:
        raise ProfileError(str(exc)) from None
    return profile_from_table(table, str(path))
