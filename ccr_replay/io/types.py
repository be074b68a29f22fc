"""Typestores: ROS 2 Humble (plus our `ccr_msgs`) and its ROS 1 Noetic twin.

Message instances handed to `LogWriter` are always of the ROS 2 flavour (`typestore()`). ROS 1
bags are written through `ros1_typestore()` (Noetic types, where `std_msgs/Header` has `seq` and
`sensor_msgs/CameraInfo` has upper-case `D, K, R, P`), converting each ROS 2 instance field by
field (`to_ros1`).
"""

from __future__ import annotations

import functools
from importlib import resources
from typing import Any

from rosbags.convert.converter import migrate_message
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

__all__ = [
    "APRILTAG_MSGS",
    "CCR_MSG_TYPES",
    "ccr_msg_definitions",
    "ros1_typestore",
    "to_ros1",
    "typestore",
]

#: The custom message types bundled as `.msg` files, in dependency order.
CCR_MSG_TYPES = (
    "ccr_msgs/msg/ContactState",
    "ccr_msgs/msg/PrimitiveCommand",
    "ccr_msgs/msg/SimState",
)


@functools.cache
def ccr_msg_definitions() -> dict[str, str]:
    """The bundled `.msg` texts, keyed by full type name (`ccr_msgs/msg/SimState`)."""
    base = resources.files("ccr_replay.io").joinpath("msg", "ccr_msgs", "msg")
    out: dict[str, str] = {}
    for name in CCR_MSG_TYPES:
        out[name] = base.joinpath(name.rsplit("/", 1)[1] + ".msg").read_text(encoding="utf-8")
    return out


#: apriltag_ros (ROS 1, as recorded by PBAL) detection types, from their public .msg files:
#: a detection carries the tag id(s), the black-square size(s) and the tag pose in the camera
#: optical frame.
APRILTAG_MSGS = {
    "apriltag_ros/msg/AprilTagDetection": (
        "int32[] id\nfloat64[] size\ngeometry_msgs/PoseWithCovarianceStamped pose\n"
    ),
    "apriltag_ros/msg/AprilTagDetectionArray": (
        "std_msgs/Header header\napriltag_ros/AprilTagDetection[] detections\n"
    ),
}


def _register_ccr(ts: Typestore) -> Typestore:
    types: dict[str, Any] = {}
    for name, text in ccr_msg_definitions().items():
        types.update(get_types_from_msg(text, name))
    for name, text in APRILTAG_MSGS.items():
        if name not in ts.fielddefs:
            types.update(get_types_from_msg(text, name))
    ts.register(types)
    return ts


@functools.cache
def typestore() -> Typestore:
    """ROS 2 Humble types with `ccr_msgs/msg/*` (and apriltag_ros' ROS 1 detection types)
    registered (shared, do not mutate)."""
    return _register_ccr(get_typestore(Stores.ROS2_HUMBLE))


#: ROS 1 types missing from rosbags' Noetic store, as their ROS 1 `.msg` text.
_ROS1_EXTRA = {
    "tf2_msgs/msg/TFMessage": "geometry_msgs/TransformStamped[] transforms\n",
}


@functools.cache
def ros1_typestore() -> Typestore:
    """ROS 1 Noetic types with `ccr_msgs/msg/*` (and `tf2_msgs/TFMessage`) registered."""
    ts = get_typestore(Stores.ROS1_NOETIC)
    extra: dict[str, Any] = {}
    for name, text in _ROS1_EXTRA.items():
        if name not in ts.fielddefs:
            extra.update(get_types_from_msg(text, name))
    ts.register(extra)
    return _register_ccr(ts)


def to_ros1(msg: object, msgtype: str, cache: dict[str, object] | None = None) -> object:
    """Convert a ROS 2 message instance of `msgtype` to the ROS 1 flavour (Header.seq = 0)."""
    return migrate_message(
        typestore(), ros1_typestore(), msgtype, msgtype, {} if cache is None else cache, msg
    )
