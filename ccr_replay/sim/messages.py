"""ROS 2 message instances of what the simulator publishes (DESIGN §3.3, profile `sim`).

Frames: `base` (REP-103, z up) is the world; the plane P has x_P = x_base, y_P = z_base,
z_P = −y_base (TF base→plane: +90° about x_base). The `ee` frame sits at the TCP with
x_ee = n̂_h, y_ee = t̂_h, z_ee = z_P. `/ccr/ft_wrench` is the environment-on-hand wrench in `ee`
about the TCP, so F_n = −force.x, F_t = −force.y, τ = −torque.z.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from ccr_replay.io import typestore
from ccr_replay.model.rotation import rotation_to_quaternion
from ccr_replay.sim.oracle import CONTACT_NAMES, OracleSample

__all__ = [
    "T_BASE_PLANE_QUAT",
    "camera_info_msg",
    "command_msg",
    "compressed_image_msg",
    "ee_quaternion",
    "pose_msg",
    "sim_state_msg",
    "tf_static_msg",
    "wrench_msg",
]

#: base→plane rotation (+90° about x_base), quaternion x, y, z, w.
T_BASE_PLANE_QUAT = (float(np.sin(np.pi / 4)), 0.0, 0.0, float(np.cos(np.pi / 4)))


_TYPES: dict | None = None


def _types():
    """The typestore's message classes (looked up once: `typestore()` costs ~80 µs a call)."""
    global _TYPES
    if _TYPES is None:
        _TYPES = typestore().types
    return _TYPES


def _header(stamp_ns: int, frame_id: str):
    T = _types()
    stamp = T["builtin_interfaces/msg/Time"](sec=int(stamp_ns // 1_000_000_000),
                                              nanosec=int(stamp_ns % 1_000_000_000))
    return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame_id)


def ee_quaternion(theta_h: float) -> tuple[float, float, float, float]:
    """Orientation (x, y, z, w) of `ee` in `base` for hand angle θ_h [rad].

    Columns of R_base←ee: n̂_h = (sin θ, 0, −cos θ), t̂_h = (cos θ, 0, sin θ), z_P = (0, −1, 0).
    """
    s, c = np.sin(theta_h), np.cos(theta_h)
    R = np.array([[s, c, 0.0], [0.0, 0.0, -1.0], [-c, s, 0.0]])
    return rotation_to_quaternion(R)


def _pose(T, position: Sequence[float], quat: Sequence[float]):
    return T["geometry_msgs/msg/Pose"](
        position=T["geometry_msgs/msg/Point"](x=float(position[0]), y=float(position[1]),
                                              z=float(position[2])),
        orientation=T["geometry_msgs/msg/Quaternion"](x=float(quat[0]), y=float(quat[1]),
                                                      z=float(quat[2]), w=float(quat[3])),
    )


def pose_msg(stamp_ns: int, hand_pose: Sequence[float]):
    """`/ccr/ee_pose`: the TCP pose (x_h, y_h, θ_h in P) as a PoseStamped in `base`."""
    T = _types()
    x, y, th = (float(v) for v in hand_pose)
    return T["geometry_msgs/msg/PoseStamped"](
        header=_header(stamp_ns, "base"), pose=_pose(T, (x, 0.0, y), ee_quaternion(th)))


def wrench_msg(stamp_ns: int, force: Sequence[float], torque: Sequence[float]):
    """`/ccr/ft_wrench`: environment-on-hand wrench in `ee` about the TCP."""
    T = _types()
    V3 = T["geometry_msgs/msg/Vector3"]
    return T["geometry_msgs/msg/WrenchStamped"](
        header=_header(stamp_ns, "ee"),
        wrench=T["geometry_msgs/msg/Wrench"](
            force=V3(x=float(force[0]), y=float(force[1]), z=float(force[2])),
            torque=V3(x=float(torque[0]), y=float(torque[1]), z=float(torque[2]))),
    )


def _transform(T, stamp_ns: int, parent: str, child: str, pos: Sequence[float],
               quat: Sequence[float]):
    return T["geometry_msgs/msg/TransformStamped"](
        header=_header(stamp_ns, parent), child_frame_id=child,
        transform=T["geometry_msgs/msg/Transform"](
            translation=T["geometry_msgs/msg/Vector3"](x=float(pos[0]), y=float(pos[1]),
                                                       z=float(pos[2])),
            rotation=T["geometry_msgs/msg/Quaternion"](x=float(quat[0]), y=float(quat[1]),
                                                       z=float(quat[2]), w=float(quat[3]))))


def tf_static_msg(stamp_ns: int, camera_pose: tuple[NDArray, NDArray] | None,
                  ft_offset: float = 0.04):
    """`/tf_static`: base→plane, ee→ft_sensor (`ft_offset` behind the palm face along −x_ee,
    informative only: the wrench is already about the TCP) and, with a camera,
    base→camera_optical as calibrated (position, quaternion xyzw)."""
    T = _types()
    tfs = [_transform(T, stamp_ns, "base", "plane", (0.0, 0.0, 0.0), T_BASE_PLANE_QUAT),
           _transform(T, stamp_ns, "ee", "ft_sensor", (-ft_offset, 0.0, 0.0), (0, 0, 0, 1))]
    if camera_pose is not None:
        pos, quat = camera_pose
        tfs.append(_transform(T, stamp_ns, "base", "camera_optical", pos, quat))
    return T["tf2_msgs/msg/TFMessage"](transforms=tfs)


def command_msg(stamp_ns: int, index: int, primitive: str, event: str, delta_theta_o: float,
                delta_s_ground: float, delta_s_hand: float, duration: float):
    """`/ccr/command`: one start/stop event of a primitive."""
    T = _types()
    return T["ccr_msgs/msg/PrimitiveCommand"](
        header=_header(stamp_ns, "plane"), index=int(index), primitive=primitive, event=event,
        delta_theta_o=float(delta_theta_o), delta_s_ground=float(delta_s_ground),
        delta_s_hand=float(delta_s_hand), duration=float(duration))


def sim_state_msg(stamp_ns: int, o: OracleSample, *, s_ground: float, h_ground: float,
                  mu: tuple[float, float, float], mass: float, com: Sequence[float],
                  primitive: str, camera_in_base: tuple[NDArray, NDArray] | None):
    """`/ccr/sim/state`: the oracle (every SimState and ContactState field filled)."""
    T = _types()
    CS = T["ccr_msgs/msg/ContactState"]
    contacts = []
    for name in CONTACT_NAMES:
        c = o.contacts[name]
        contacts.append(CS(
            name=name, geometry=c.geometry, mode=c.mode,
            points_x=np.ascontiguousarray(c.points[:, 0], dtype=np.float64),
            points_y=np.ascontiguousarray(c.points[:, 1], dtype=np.float64),
            object_vertices=np.asarray(c.object_vertices, dtype=np.int32),
            normal_x=float(c.normal[0]), normal_y=float(c.normal[1]),
            f_normal=float(c.f_normal), f_tangent=float(c.f_tangent),
            slip_velocity=float(c.slip_velocity)))
    if camera_in_base is None:
        cam = _pose(T, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    else:
        cam = _pose(T, camera_in_base[0], camera_in_base[1])
    return T["ccr_msgs/msg/SimState"](
        header=_header(stamp_ns, "plane"),
        x_h=float(o.hand_pose[0]), y_h=float(o.hand_pose[1]), theta_h=float(o.hand_pose[2]),
        x_o=float(o.object_pose[0]), y_o=float(o.object_pose[1]),
        theta_o=float(o.object_pose[2]), s_hand=float(o.s_hand), s_ground=float(s_ground),
        h_ground=float(h_ground), mu_hand=float(mu[0]), mu_ground=float(mu[1]),
        mu_wall=float(mu[2]), mass=float(mass), com_x=float(com[0]), com_y=float(com[1]),
        vertices_x=np.ascontiguousarray(o.vertices[:, 0], dtype=np.float64),
        vertices_y=np.ascontiguousarray(o.vertices[:, 1], dtype=np.float64),
        f_x=float(o.wrench[0]), f_y=float(o.wrench[1]), tau=float(o.wrench[2]),
        primitive=primitive, contacts=contacts, camera_in_base=cam)


def camera_info_msg(stamp_ns: int, fields: Mapping, frame_id: str = "camera_optical"):
    """`/ccr/camera/camera_info` from `CameraSensor.camera_info_fields()`."""
    T = _types()
    roi = T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0,
                                                do_rectify=False)
    return T["sensor_msgs/msg/CameraInfo"](
        header=_header(stamp_ns, frame_id), height=int(fields["height"]),
        width=int(fields["width"]), distortion_model=str(fields["distortion_model"]),
        d=np.asarray(fields["d"], dtype=np.float64), k=np.asarray(fields["k"], dtype=np.float64),
        r=np.asarray(fields["r"], dtype=np.float64), p=np.asarray(fields["p"], dtype=np.float64),
        binning_x=int(fields.get("binning_x", 0)), binning_y=int(fields.get("binning_y", 0)),
        roi=roi)


def compressed_image_msg(stamp_ns: int, jpeg: bytes, frame_id: str = "camera_optical"):
    """`/ccr/camera/image/compressed`: one JPEG frame."""
    T = _types()
    return T["sensor_msgs/msg/CompressedImage"](
        header=_header(stamp_ns, frame_id), format="jpeg",
        data=np.frombuffer(jpeg, dtype=np.uint8).copy())
