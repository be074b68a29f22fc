"""Projection of logged 3D poses and sensor wrenches to the plane P, against hand-computed
values (DESIGN §2, §3.2, §3.3).

All expected numbers below are worked out by hand in the comments from the frame definitions;
the tolerance 1e-9 only absorbs float rounding (the quaternions are exact to ~1e-16, the
operations are a handful of products).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from io_builders import (
    command_msg,
    pose_stamped,
    tf_message,
    transform_stamped,
    wrench_stamped,
)
from scipy.spatial.transform import Rotation

from ccr_replay.io import LogWriter, open_log

TOL = 1e-9
S45 = math.sqrt(0.5)
T0 = 2_000_000_000


def _q(cols):
    """Quaternion xyzw of the rotation whose columns are the given axes."""
    return tuple(Rotation.from_matrix(np.column_stack(cols).astype(float)).as_quat())


def _write(path, pose_topic, wrench_topic, poses, wrenches, transforms=()):
    with LogWriter(path, "mcap") as w:
        if transforms:
            w.write("/tf_static", "tf2_msgs/msg/TFMessage", T0, tf_message(transforms))
        for k, ((pos, q), (f, m)) in enumerate(zip(poses, wrenches, strict=True)):
            t = T0 + k * 2_000_000
            w.write(pose_topic, "geometry_msgs/msg/PoseStamped", t, pose_stamped(t, *pos, q))
            w.write(wrench_topic, "geometry_msgs/msg/WrenchStamped", t, wrench_stamped(t, f, m))
        w.write(
            "/ccr/command", "ccr_msgs/msg/PrimitiveCommand", t, command_msg(t, 0, "hold", "start")
        )
    return path


# theta_h = 30 deg. In P: n = (sin 30, -cos 30) = (0.5, -0.8660), t = (cos 30, sin 30).
# P -> base (x_b = x_P, y_b = -z_P, z_b = y_P): n_base = (0.5, 0, -0.8660),
# t_base = (0.8660, 0, 0.5), z_ee = z_P = (0, -1, 0) in base.
C30, S30 = math.cos(math.pi / 6), 0.5
Q_SIM_30 = _q([(S30, 0, -C30), (C30, 0, S30), (0, -1, 0)])
# theta_h = 0: n_base = -z_base, t_base = x_base, z_ee = -y_base.
Q_SIM_0 = _q([(0, 0, -1), (1, 0, 0), (0, -1, 0)])


def test_sim_profile_pose_and_wrench(tmp_path):
    # /tf_static base->plane: +90 deg about x_base, plane origin at base (0.1, 0, 0.05).
    tfs = [transform_stamped(T0, "base", "plane", tr=(0.1, 0.0, 0.05), q=(S45, 0, 0, S45))]
    # TCP at base (0.25, 0.07, 0.13) -> P: x = 0.25 - 0.1 = 0.15, y = z_b - 0.05 = 0.08.
    # Sensor (environment on hand, frame ee): force (-4, 1, 0.3), torque (0.05, -0.02, 0.01)
    # -> on object: F_n = 4, F_t = -1, tau = -0.01;
    # F = F_n n + F_t t = (4*0.5 - 0.8660, -4*0.8660 - 0.5) = (1.1340, -3.9641).
    p = _write(
        tmp_path / "sim.mcap",
        "/ccr/ee_pose",
        "/ccr/ft_wrench",
        [((0.25, 0.07, 0.13), Q_SIM_30)],
        [((-4.0, 1.0, 0.3), (0.05, -0.02, 0.01))],
        tfs,
    )
    with open_log(p, "sim") as log:
        pose = log.hand_pose().iloc[0]
        w = log.wrench().iloc[0]
    assert pose.x_h == pytest.approx(0.15, abs=TOL)
    assert pose.y_h == pytest.approx(0.08, abs=TOL)
    assert pose.theta_h == pytest.approx(math.pi / 6, abs=TOL)
    assert w.f_normal == pytest.approx(4.0, abs=TOL)
    assert w.f_tangent == pytest.approx(-1.0, abs=TOL)
    assert w.tau == pytest.approx(-0.01, abs=TOL)
    assert w.f_x == pytest.approx(4 * S30 - C30, abs=TOL)
    assert w.f_y == pytest.approx(-4 * C30 - S30, abs=TOL)


def test_sim_profile_without_tf_static_uses_profile_plane(tmp_path):
    # No /tf_static: the profile's base->plane (+90 deg about x, no offset) applies.
    p = _write(
        tmp_path / "notf.mcap",
        "/ccr/ee_pose",
        "/ccr/ft_wrench",
        [((0.25, 0.07, 0.13), Q_SIM_30)],
        [((-4.0, 1.0, 0.3), (0.0, 0.0, 0.0))],
    )
    with open_log(p, "sim") as log:
        pose = log.hand_pose().iloc[0]
    assert (pose.x_h, pose.y_h) == pytest.approx((0.25, 0.13), abs=TOL)
    assert pose.theta_h == pytest.approx(math.pi / 6, abs=TOL)


@pytest.mark.parametrize("source", ["tf_static", "profile"])
def test_sensor_frame_rotated_and_offset_from_tcp(tmp_path, source):
    # The F/T sensor frame S is rotated +90 deg about z_ee (x_S = y_ee, y_S = -x_ee) and its
    # origin sits at (-0.04, 0.01, 0) in ee (4 cm behind the palm face, 1 cm along t).
    # Reading (on hand) f_S = (2, 3, 0), m_S = (0, 0, 0.1):
    #   f_ee = 2 y_ee + 3 (-x_ee) = (-3, 2, 0)
    #   m_TCP = m + p x f = (0, 0, 0.1 + (-0.04*2 - 0.01*(-3))) = (0, 0, 0.05)
    # On object: F_n = 3, F_t = -2, tau = -0.05. theta_h = 0: F = F_t t + F_n n = (-2, -3).
    q_s = (0.0, 0.0, S45, S45)
    tfs = [transform_stamped(T0, "base", "plane", q=(S45, 0, 0, S45))]
    extra = ""
    if source == "tf_static":
        tfs.append(transform_stamped(T0, "ee", "ft_sensor", tr=(-0.04, 0.01, 0.0), q=q_s))
    else:
        extra = (
            "sensor_in_tcp = { translation = [-0.04, 0.01, 0.0], "
            f"rotation = [0.0, 0.0, {S45!r}, {S45!r}] }}\n"
        )
    prof = tmp_path / "sensor.toml"
    prof.write_text(f'name = "sensor"\n[wrench]\nframe = "ft_sensor"\ntcp_frame = "ee"\n{extra}')
    p = _write(
        tmp_path / "s.mcap",
        "/ccr/ee_pose",
        "/ccr/ft_wrench",
        [((0.3, 0.0, 0.2), Q_SIM_0)],
        [((2.0, 3.0, 0.0), (0.0, 0.0, 0.1))],
        tfs,
    )
    with open_log(p, prof) as log:
        w = log.wrench().iloc[0]
    assert (w.f_normal, w.f_tangent, w.tau) == pytest.approx((3.0, -2.0, -0.05), abs=TOL)
    assert (w.f_x, w.f_y) == pytest.approx((-2.0, -3.0), abs=TOL)


def test_pbal_profile_pose_and_wrench(tmp_path):
    # theta_h = 60 deg. In P: n = (0.8660, -0.5), t = (0.5, 0.8660). wm from P:
    # x_wm = y_P, y_wm = -x_P, z_wm = z_P -> n_wm = (-0.5, -0.8660, 0),
    # t_wm = (0.8660, -0.5, 0), z_ee = z_wm. Check with pbal's own formula:
    # atan2(-R[1,0], -R[0,0]) = atan2(0.8660, 0.5) = 60 deg.
    c, s = 0.5, math.sqrt(3) / 2
    q = _q([(-c, -s, 0), (s, -c, 0), (0, 0, 1)])
    # EE origin at wm (0.2, -0.1, 0); TCP 0.041 m along z_ee (out of plane) ->
    # P: x = -y_wm = 0.1, y = x_wm = 0.2.
    # EE-frame wrench (on hand): force (-6, 0.5, 0.1), torque (0.3, 0.2, -0.04) ->
    # F_n = 6, F_t = -0.5, tau = 0.04; F = (6 s - 0.5 c, -6 c - 0.5 s).
    p = _write(
        tmp_path / "pbal.mcap",
        "/ee_pose_in_world_manipulation_from_franka_publisher",
        "/end_effector_sensor_in_end_effector_frame",
        [((0.2, -0.1, 0.0), q)],
        [((-6.0, 0.5, 0.1), (0.3, 0.2, -0.04))],
    )
    with open_log(p, "pbal") as log:
        pose = log.hand_pose().iloc[0]
        w = log.wrench().iloc[0]
    assert (pose.x_h, pose.y_h) == pytest.approx((0.1, 0.2), abs=TOL)
    assert pose.theta_h == pytest.approx(math.pi / 3, abs=TOL)
    assert (w.f_normal, w.f_tangent, w.tau) == pytest.approx((6.0, -0.5, 0.04), abs=TOL)
    assert (w.f_x, w.f_y) == pytest.approx((6 * s - 0.5 * c, -6 * c - 0.5 * s), abs=TOL)


@pytest.mark.parametrize("profile", ["sim", "pbal"])
def test_pressing_down_at_theta_zero(tmp_path, profile):
    # Palm facing down (theta_h = 0) on an object below it: the object pushes the hand up,
    # (0, +N) in P, i.e. along -n: the EE-frame sensor reads force.x = -N.
    if profile == "sim":
        topics = ("/ccr/ee_pose", "/ccr/ft_wrench")
        q = Q_SIM_0
    else:
        topics = (
            "/ee_pose_in_world_manipulation_from_franka_publisher",
            "/end_effector_sensor_in_end_effector_frame",
        )
        q = _q([(-1, 0, 0), (0, -1, 0), (0, 0, 1)])  # n_wm = -x_wm, t_wm = -y_wm
    p = _write(
        tmp_path / f"{profile}.mcap",
        *topics,
        [((0.0, 0.0, 0.0), q)],
        [((-7.0, 0.0, 0.0), (0.0, 0.0, 0.0))],
    )
    with open_log(p, profile) as log:
        pose = log.hand_pose().iloc[0]
        w = log.wrench().iloc[0]
    assert pose.theta_h == pytest.approx(0.0, abs=TOL)
    assert w.f_normal > 0 and w.f_normal == pytest.approx(7.0, abs=TOL)
    assert w.f_y < 0 and w.f_y == pytest.approx(-7.0, abs=TOL)
    assert w.f_x == pytest.approx(0.0, abs=TOL)


def test_hand_weight_and_bias_removal(tmp_path):
    # Hand below the sensor: 0.5 kg, COM 3 cm along t from the TCP, theta_h = 0.
    # Out of contact the on-hand sensor reads the weight (0, -4.905) N in P: along n
    # (n = (0, -1)) that is +4.905 -> force.x = +4.905; torque about the TCP
    # c_n W_t - c_t W_n = -0.03 * 4.905 = -0.14715 -> torque.z = -0.14715.
    # On top, a constant sensor offset (0.3, -0.2, 0) N / 0.01 N m, removed by the bias of
    # the first 4 samples; then a contact of 5 N (force.x -= 5) appears.
    mg = 0.5 * 9.81
    offset_f, offset_m = np.array([0.3, -0.2, 0.0]), np.array([0.0, 0.0, 0.01])
    wrenches = []
    for k in range(8):
        f = np.array([mg, 0.0, 0.0]) + offset_f
        m = np.array([0.0, 0.0, -0.03 * mg]) + offset_m
        if k >= 4:
            f[0] -= 5.0
        wrenches.append((tuple(f), tuple(m)))
    prof = tmp_path / "heavy.toml"
    prof.write_text(
        'name = "heavy"\n[wrench]\nbias_samples = 4\nhand_mass = 0.5\nhand_com = [0.0, 0.03]\n'
    )
    p = _write(
        tmp_path / "g.mcap",
        "/ccr/ee_pose",
        "/ccr/ft_wrench",
        [((0.3, 0.0, 0.2), Q_SIM_0)] * 8,
        wrenches,
    )
    with open_log(p, prof) as log:
        w = log.wrench()
    # first 4: nothing left; then F_n = 5, F_y = -5, no torque
    np.testing.assert_allclose(w[["f_normal", "f_tangent", "tau"]].to_numpy()[:4], 0, atol=TOL)
    np.testing.assert_allclose(w.f_normal.to_numpy()[4:], 5.0, atol=TOL)
    np.testing.assert_allclose(w.f_y.to_numpy()[4:], -5.0, atol=TOL)
    np.testing.assert_allclose(w.tau.to_numpy(), 0.0, atol=TOL)


def test_stream_matches_dataframes(tmp_path):
    poses = [((0.25, 0.07, 0.13 + 0.01 * k), Q_SIM_30) for k in range(5)]
    wrenches = [((-4.0 - k, 1.0, 0.0), (0.0, 0.0, 0.01 * k)) for k in range(5)]
    p = _write(tmp_path / "st.mcap", "/ccr/ee_pose", "/ccr/ft_wrench", poses, wrenches)
    with open_log(p, "sim") as log:
        w = log.wrench()
        hp = log.hand_pose()
        items = list(log.stream())
    ws = [it for it in items if type(it).__name__ == "WrenchSample"]
    ps = [it for it in items if type(it).__name__ == "PoseSample"]
    np.testing.assert_allclose([x.f_x for x in ws], w.f_x, atol=TOL)
    np.testing.assert_allclose([x.tau for x in ws], w.tau, atol=TOL)
    np.testing.assert_allclose([x.y_h for x in ps], hp.y_h, atol=TOL)
    assert [x.t for x in items] == sorted(x.t for x in items)
