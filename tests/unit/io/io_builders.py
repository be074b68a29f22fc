"""Shared builders for the io tests: one message of every type we use, as ROS 2 instances."""

from __future__ import annotations

import cv2
import numpy as np

from ccr_replay.io import typestore


def _t():
    return typestore().types


def header(t_ns: int, frame: str):
    T = _t()
    return T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9),
        frame_id=frame,
    )


def pose_stamped(t_ns: int, x: float, y: float, z: float, q=(0.0, 0.0, 0.0, 1.0), frame="base"):
    T = _t()
    return T["geometry_msgs/msg/PoseStamped"](
        header=header(t_ns, frame),
        pose=T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=x, y=y, z=z),
            orientation=T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]),
        ),
    )


def wrench_stamped(t_ns: int, f=(0.0, 0.0, 0.0), m=(0.0, 0.0, 0.0), frame="ee"):
    T = _t()
    V = T["geometry_msgs/msg/Vector3"]
    return T["geometry_msgs/msg/WrenchStamped"](
        header=header(t_ns, frame),
        wrench=T["geometry_msgs/msg/Wrench"](force=V(x=f[0], y=f[1], z=f[2]), torque=V(*m)),
    )


def transform_stamped(t_ns: int, parent: str, child: str, tr=(0.0, 0.0, 0.0), q=(0, 0, 0, 1.0)):
    T = _t()
    return T["geometry_msgs/msg/TransformStamped"](
        header=header(t_ns, parent),
        child_frame_id=child,
        transform=T["geometry_msgs/msg/Transform"](
            translation=T["geometry_msgs/msg/Vector3"](x=tr[0], y=tr[1], z=tr[2]),
            rotation=T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]),
        ),
    )


def tf_message(transforms):
    return _t()["tf2_msgs/msg/TFMessage"](transforms=list(transforms))


def make_image(width: int = 64, height: int = 48, seed: int = 0) -> np.ndarray:
    """A deterministic BGR test picture: smooth gradients plus a few blocks (JPEG-friendly)."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:height, 0:width]
    img = np.stack([xx * 255 // width, yy * 255 // height, (xx + yy) * 127 // (width + height)], -1)
    img = img.astype(np.uint8)
    x0, y0 = int(rng.integers(0, width // 2)), int(rng.integers(0, height // 2))
    img[y0 : y0 + height // 4, x0 : x0 + width // 4] = (20, 200, 40)
    return img


def image_msg(t_ns: int, img: np.ndarray, encoding: str = "bgr8", frame="camera_optical"):
    T = _t()
    if encoding == "rgb8":
        data = img[..., ::-1]
    elif encoding == "mono8":
        data = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    else:
        data = img
    data = np.ascontiguousarray(data)
    ch = 1 if data.ndim == 2 else 3
    return T["sensor_msgs/msg/Image"](
        header=header(t_ns, frame),
        height=data.shape[0],
        width=data.shape[1],
        encoding=encoding,
        is_bigendian=0,
        step=data.shape[1] * ch,
        data=data.reshape(-1).astype(np.uint8),
    )


def compressed_msg(t_ns: int, img: np.ndarray, fmt: str = "jpeg", frame="camera_optical"):
    T = _t()
    ext = ".jpg" if fmt == "jpeg" else ".png"
    ok, buf = cv2.imencode(ext, img)
    assert ok
    return T["sensor_msgs/msg/CompressedImage"](
        header=header(t_ns, frame), format=fmt, data=buf.reshape(-1).astype(np.uint8)
    )


def camera_info_msg(t_ns: int, width=64, height=48, fx=50.0, frame="camera_optical"):
    T = _t()
    cx, cy = width / 2.0, height / 2.0
    return T["sensor_msgs/msg/CameraInfo"](
        header=header(t_ns, frame),
        height=height,
        width=width,
        distortion_model="plumb_bob",
        d=np.array([0.01, -0.02, 0.0, 0.0, 0.0]),
        k=np.array([fx, 0, cx, 0, fx, cy, 0, 0, 1.0]),
        r=np.eye(3).reshape(-1),
        p=np.array([fx, 0, cx, 0, 0, fx, cy, 0, 0, 0, 1.0, 0]),
        binning_x=0,
        binning_y=0,
        roi=T["sensor_msgs/msg/RegionOfInterest"](
            x_offset=0, y_offset=0, height=0, width=0, do_rectify=False
        ),
    )


def command_msg(t_ns: int, index: int, primitive: str, event: str, dth=0.0, dsg=0.0, dsh=0.0):
    return _t()["ccr_msgs/msg/PrimitiveCommand"](
        header=header(t_ns, "plane"),
        index=index,
        primitive=primitive,
        event=event,
        delta_theta_o=dth,
        delta_s_ground=dsg,
        delta_s_hand=dsh,
        duration=2.0,
    )


def contact_msg(name: str, geometry: str, mode: str, fn: float, ft: float, slip: float):
    return _t()["ccr_msgs/msg/ContactState"](
        name=name,
        geometry=geometry,
        mode=mode,
        points_x=np.array([0.1, 0.2]),
        points_y=np.array([0.0, 0.0]),
        object_vertices=np.array([0, 1], dtype=np.int32),
        normal_x=0.0,
        normal_y=1.0,
        f_normal=fn,
        f_tangent=ft,
        slip_velocity=slip,
    )


def sim_state_msg(t_ns: int, k: int = 0):
    T = _t()
    names = ("hand", "ground", "wall_left", "wall_right")
    contacts = [
        contact_msg(
            n,
            "point" if i < 2 else "none",
            "stick" if i < 2 else "none",
            5.0 + i + k,
            0.5 * i,
            0.001 * k,
        )
        for i, n in enumerate(names)
    ]
    return T["ccr_msgs/msg/SimState"](
        header=header(t_ns, "plane"),
        x_h=0.1 + k,
        y_h=0.2,
        theta_h=0.05,
        x_o=0.1,
        y_o=0.05,
        theta_o=0.01 * k,
        s_hand=0.002,
        s_ground=0.003,
        h_ground=0.0,
        mu_hand=0.5,
        mu_ground=0.8,
        mu_wall=0.3,
        mass=0.25,
        com_x=0.0,
        com_y=0.0,
        vertices_x=np.array([0.05, 0.15, 0.1]),
        vertices_y=np.array([0.0, 0.0, 0.09]),
        f_x=0.1,
        f_y=-5.0,
        tau=0.01,
        primitive="pivot",
        contacts=contacts,
        camera_in_base=T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=0.5, y=-1.0, z=0.3),
            orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        ),
    )


S45 = 0.7071067811865476
RX90 = (S45, 0.0, 0.0, S45)  # +90 deg about x: base -> plane (DESIGN §3.3)


def write_sim_log(
    path,
    fmt="mcap",
    *,
    n=40,
    dt_ns=5_000_000,
    t0=1_000_000_000,
    images=True,
    compression=None,
    extra=None,
    chunk_size=1 << 20,
):
    """A small log with the `sim` profile's topics.

    The hand sits at base (0.3, -0.01, 0.2) with the ee axes x_ee = n_h pointing down in P
    (theta_h = 0) and presses with 5 N: the sensor (environment on hand, frame ee) reads
    force.x = -5 N. `extra(writer, k, t)` may add messages per step.
    """
    from ccr_replay.io import LogWriter

    # R_base<-ee for theta_h = 0: x_ee = n_h = -y_P = -z_base, y_ee = t_h = x_P = x_base,
    # z_ee = z_P = -y_base.  Columns (x_ee, y_ee, z_ee) in base:
    # x_ee=(0,0,-1), y_ee=(1,0,0), z_ee=(0,-1,0)  -> quaternion below.
    q_ee = _quat_from_columns((0, 0, -1), (1, 0, 0), (0, -1, 0))
    img = make_image(64, 48)
    with LogWriter(path, fmt, compression=compression, chunk_size=chunk_size) as w:
        w.write(
            "/tf_static",
            "tf2_msgs/msg/TFMessage",
            t0,
            tf_message(
                [
                    transform_stamped(t0, "base", "plane", q=RX90),
                    transform_stamped(
                        t0, "base", "camera_optical", tr=(0.3, -1.0, 0.1), q=(-S45, 0.0, 0.0, S45)
                    ),
                    transform_stamped(t0, "ee", "ft_sensor", tr=(0.0, 0.0, 0.0)),
                ]
            ),
        )
        w.write(
            "/ccr/command",
            "ccr_msgs/msg/PrimitiveCommand",
            t0,
            command_msg(t0, 0, "pivot", "start", 0.0628),
        )
        for k in range(n):
            t = t0 + k * dt_ns
            w.write(
                "/ccr/ee_pose",
                "geometry_msgs/msg/PoseStamped",
                t,
                pose_stamped(t, 0.3, -0.01, 0.2 + 0.001 * k, q_ee),
            )
            w.write(
                "/ccr/ft_wrench",
                "geometry_msgs/msg/WrenchStamped",
                t,
                wrench_stamped(t, (-5.0, 0.5, 0.0), (0.0, 0.0, 0.02)),
            )
            w.write("/ccr/sim/state", "ccr_msgs/msg/SimState", t, sim_state_msg(t, k))
            if images and k % 6 == 0:
                w.write(
                    "/ccr/camera/image/compressed",
                    "sensor_msgs/msg/CompressedImage",
                    t,
                    compressed_msg(t, img, "png"),
                )
                w.write(
                    "/ccr/camera/camera_info", "sensor_msgs/msg/CameraInfo", t, camera_info_msg(t)
                )
            if extra is not None:
                extra(w, k, t)
        t_end = t0 + n * dt_ns
        w.write(
            "/ccr/command",
            "ccr_msgs/msg/PrimitiveCommand",
            t_end,
            command_msg(t_end, 0, "pivot", "stop", 0.0628),
        )
    return path


def _quat_from_columns(cx, cy, cz):
    from scipy.spatial.transform import Rotation

    R = np.column_stack([cx, cy, cz]).astype(float)
    return tuple(Rotation.from_matrix(R).as_quat())


#: R_base<-ee at theta_h = 0 in the sim frames: x_ee = n_h = -z_base, y_ee = t_h = x_base,
#: z_ee = z_P = -y_base.
Q_SIM_0 = _quat_from_columns((0, 0, -1), (1, 0, 0), (0, -1, 0))
