"""A scripted planar manipulation log in the simulator's format (DESIGN §3.3), for pipeline tests.

Not a simulation: a hand-written trajectory of a 10 cm square pressed by the palm, pivoted about
its bottom-right corner, then regrasped by a hand slide, with the wrench, hand pose, commands and
the SimState oracle written as real ROS 2 messages through `ccr_replay.io.LogWriter`. The
friction stage sees a known story: no contact, stick, a pivot (stick), a hand slide at the cone
edge (F_t = μ_h·F_n, μ_h = 0.5).

Frames (profile `sim`): /ccr/ee_pose is the TCP in `base` (x_P = x_base, y_P = z_base,
z_P = −y_base); /ccr/ft_wrench is environment-on-hand in `ee` (x_ee = n̂_h, y_ee = t̂_h), so the
message carries (−F_n, −F_t, −τ).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ccr_replay.io import LogWriter, typestore

MU_HAND = 0.5
MU_GROUND = 0.8
SIDE = 0.10
T0_NS = 1_700_000_000 * 10**9


@dataclass(frozen=True)
class Phase:
    """One scripted phase: [t0, t1) s, primitive ("" idle), target increments."""

    t0: float
    t1: float
    primitive: str
    d_theta: float = 0.0
    d_s_hand: float = 0.0
    d_s_ground: float = 0.0


PHASES = (
    Phase(0.0, 1.0, ""),
    Phase(1.0, 2.0, "hold"),
    Phase(2.0, 4.0, "pivot", d_theta=0.2),
    Phase(4.0, 5.5, "slide_hand_right", d_s_hand=0.010),
    Phase(5.5, 6.0, "hold"),
)
DURATION = PHASES[-1].t1


def state_at(t: float, noise: np.random.Generator | None = None) -> dict[str, float | str]:
    """The scripted true state at time t [s]: hand pose, wrench by the hand on the object,
    object pose, s_h, s_g, per-contact modes."""
    # Object angle: pivot CCW about the bottom-right corner (ground contact point) in phase 3.
    u_piv = min(max((t - 2.0) / 2.0, 0.0), 1.0)
    theta_o = 0.2 * (3 * u_piv**2 - 2 * u_piv**3)
    u_sl = min(max((t - 4.0) / 1.5, 0.0), 1.0)
    s_hand = 0.010 * (3 * u_sl**2 - 2 * u_sl**3)
    corner = np.array([0.05, 0.0])  # bottom-right corner, fixed on the ground (y = 0)
    # centroid relative to that corner, rotated with the object
    c, s = math.cos(theta_o), math.sin(theta_o)
    rel = np.array([-0.05, 0.05])
    x_o, y_o = corner + np.array([c * rel[0] - s * rel[1], s * rel[0] + c * rel[1]])
    # The palm lies flush on the top face: θ_h = θ_o, TCP on the face at offset s_hand.
    theta_h = theta_o
    t_h = np.array([c, s])
    n_h = np.array([s, -c])
    top_centre = np.array([x_o, y_o]) - 0.05 * n_h  # face centre, normal −n̂_h outward
    lift = 0.0
    if t < 1.0:
        lift = 0.02 * (1.0 - t)  # descending, not touching
    x_h, y_h = top_centre + s_hand * t_h - lift * n_h
    # Hand force: normal ramps 0 → 10 N in [1, 1.5] s; tangential at the cone edge while sliding.
    f_n = 0.0 if t < 1.0 else 10.0 * min((t - 1.0) / 0.5, 1.0)
    sliding = 4.0 <= t < 5.5
    f_t = MU_HAND * f_n if sliding else (0.8 * math.sin(3.0 * t) if f_n > 0 else 0.0)
    tau = -0.002 * f_n
    if noise is not None and f_n > 0:
        f_n += noise.normal(0.0, 0.05)
        f_t += noise.normal(0.0, 0.05)
    f = f_n * n_h + f_t * t_h
    hand_mode = "none" if t < 1.0 else ("slide_positive" if sliding else "stick")
    return {
        "x_h": float(x_h),
        "y_h": float(y_h),
        "theta_h": float(theta_h),
        "f_normal": float(f_n),
        "f_tangent": float(f_t),
        "tau": float(tau),
        "f_x": float(f[0]),
        "f_y": float(f[1]),
        "x_o": float(x_o),
        "y_o": float(y_o),
        "theta_o": float(theta_o),
        "s_hand": float(s_hand),
        "s_ground": 0.0,
        "hand_mode": hand_mode,
        "hand_geometry": "none" if t < 1.0 else "flush",
        "ground_mode": "stick",
        "ground_geometry": "flush" if t < 2.0 else "point",
    }


def _hdr(T, t_ns: int, frame: str):
    return T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9),
        frame_id=frame,
    )


def _quat_base_ee(theta_h: float) -> np.ndarray:
    """Quaternion (x, y, z, w) of R_base←ee: columns x_ee = n̂_h, y_ee = t̂_h, z_ee = z_P, in
    base coordinates ((a, b, c)_P = (a, −c, b)_base)."""
    c, s = math.cos(theta_h), math.sin(theta_h)
    cols = np.array([[s, 0.0, -c], [c, 0.0, s], [0.0, -1.0, 0.0]]).T
    return Rotation.from_matrix(cols).as_quat()


def write_scripted_log(
    path: str | Path, fmt: str = "mcap", rate: float = 200.0, oracle: bool = True, seed: int = 0
) -> Path:
    """Write the scripted log (no camera) to `path` in `fmt`; returns the path."""
    T = typestore().types
    rng = np.random.default_rng(seed)
    path = Path(path)
    V3 = T["geometry_msgs/msg/Vector3"]
    with LogWriter(path, fmt) as w:
        tf = T["geometry_msgs/msg/TransformStamped"](
            header=_hdr(T, T0_NS, "base"),
            child_frame_id="plane",
            transform=T["geometry_msgs/msg/Transform"](
                translation=V3(x=0.0, y=0.0, z=0.0),
                rotation=T["geometry_msgs/msg/Quaternion"](
                    x=math.sin(math.pi / 4), y=0.0, z=0.0, w=math.cos(math.pi / 4)
                ),
            ),
        )
        w.write(
            "/tf_static",
            "tf2_msgs/msg/TFMessage",
            T0_NS,
            T["tf2_msgs/msg/TFMessage"](transforms=[tf]),
        )
        n = round(DURATION * rate)
        phase_i = -1
        for k in range(n):
            t = k / rate
            t_ns = T0_NS + round(t * 1e9)
            # commands on phase change
            cur = next(i for i, p in enumerate(PHASES) if p.t0 <= t < p.t1)
            if cur != phase_i:
                if phase_i >= 0 and PHASES[phase_i].primitive:
                    w.write(
                        "/ccr/command",
                        "ccr_msgs/msg/PrimitiveCommand",
                        t_ns,
                        _command(T, t_ns, phase_i, "stop"),
                    )
                if PHASES[cur].primitive:
                    w.write(
                        "/ccr/command",
                        "ccr_msgs/msg/PrimitiveCommand",
                        t_ns,
                        _command(T, t_ns, cur, "start"),
                    )
                phase_i = cur
            st = state_at(t, rng)
            q = _quat_base_ee(st["theta_h"])
            pose = T["geometry_msgs/msg/PoseStamped"](
                header=_hdr(T, t_ns, "base"),
                pose=T["geometry_msgs/msg/Pose"](
                    position=T["geometry_msgs/msg/Point"](x=st["x_h"], y=0.0, z=st["y_h"]),
                    orientation=T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]),
                ),
            )
            w.write("/ccr/ee_pose", "geometry_msgs/msg/PoseStamped", t_ns, pose)
            wr = T["geometry_msgs/msg/WrenchStamped"](
                header=_hdr(T, t_ns, "ee"),
                wrench=T["geometry_msgs/msg/Wrench"](
                    force=V3(x=-st["f_normal"], y=-st["f_tangent"], z=0.0),
                    torque=V3(x=0.0, y=0.0, z=-st["tau"]),
                ),
            )
            w.write("/ccr/ft_wrench", "geometry_msgs/msg/WrenchStamped", t_ns, wr)
            if oracle:
                w.write(
                    "/ccr/sim/state",
                    "ccr_msgs/msg/SimState",
                    t_ns,
                    _sim_state(T, t_ns, state_at(t), PHASES[cur].primitive),
                )
        last = T0_NS + round(DURATION * 1e9)
        if PHASES[phase_i].primitive:
            w.write(
                "/ccr/command",
                "ccr_msgs/msg/PrimitiveCommand",
                last,
                _command(T, last, phase_i, "stop"),
            )
    return path


def _command(T, t_ns: int, i: int, event: str):
    p = PHASES[i]
    return T["ccr_msgs/msg/PrimitiveCommand"](
        header=_hdr(T, t_ns, "plane"),
        index=i,
        primitive=p.primitive,
        event=event,
        delta_theta_o=p.d_theta,
        delta_s_ground=p.d_s_ground,
        delta_s_hand=p.d_s_hand,
        duration=p.t1 - p.t0,
    )


def _sim_state(T, t_ns: int, st: dict, primitive: str):
    c, s = math.cos(st["theta_o"]), math.sin(st["theta_o"])
    local = np.array([[-0.05, -0.05], [0.05, -0.05], [0.05, 0.05], [-0.05, 0.05]])
    verts = local @ np.array([[c, s], [-s, c]]) + np.array([st["x_o"], st["y_o"]])
    contacts = []
    for name in ("hand", "ground", "wall_left", "wall_right"):
        geom = st.get(f"{name}_geometry", "none")
        mode = st.get(f"{name}_mode", "none")
        contacts.append(
            T["ccr_msgs/msg/ContactState"](
                name=name,
                geometry=geom,
                mode=mode,
                points_x=np.zeros(0),
                points_y=np.zeros(0),
                object_vertices=np.zeros(0, dtype=np.int32),
                normal_x=0.0,
                normal_y=1.0,
                f_normal=0.0,
                f_tangent=0.0,
                slip_velocity=0.0,
            )
        )
    return T["ccr_msgs/msg/SimState"](
        header=_hdr(T, t_ns, "plane"),
        x_h=st["x_h"],
        y_h=st["y_h"],
        theta_h=st["theta_h"],
        x_o=st["x_o"],
        y_o=st["y_o"],
        theta_o=st["theta_o"],
        s_hand=st["s_hand"],
        s_ground=st["s_ground"],
        h_ground=0.0,
        mu_hand=MU_HAND,
        mu_ground=MU_GROUND,
        mu_wall=0.3,
        mass=0.25,
        com_x=0.0,
        com_y=0.0,
        vertices_x=verts[:, 0].copy(),
        vertices_y=verts[:, 1].copy(),
        f_x=st["f_x"],
        f_y=st["f_y"],
        tau=st["tau"],
        primitive=primitive,
        contacts=contacts,
        camera_in_base=T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=0.0),
            orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        ),
    )
