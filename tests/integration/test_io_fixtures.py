"""The committed simulator fixtures (one per format) read back through the `sim` profile
agree with the simulator's own oracle: hand pose and wrench projected to P from the 3D TCP pose
in `base` and the noisy on-hand F/T reading in `ee` must match the oracle's true planar values.

Tolerances: the oracle wrench is noise-free while the logged one carries sensor noise; the
measured median deviation is 0.05–0.3 N (per fixture), so a median bound of 1 N leaves room,
while any sign or frame mistake would be off by the contact force itself (≈ 10–30 N).
Poses are exact up to the simulator's float32/timing jitter: measured max |Δθ_h| ≈ 3.5 mrad,
bound 10 mrad; positions bound 2 mm (the oracle is sampled at the same 200 Hz).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ccr_replay.io import open_log

FIXTURES = Path(__file__).resolve().parents[2] / "datasets" / "fixtures"
CASES = [
    ("agnostic_01_triangle_short.bag", "bag"),
    ("agnostic_03_square_short", "rosbag2-sqlite3"),
    ("agnostic_08_pentagon_short", "rosbag2-mcap"),
    ("triangle_mixed_short.mcap", "mcap"),
]


@pytest.mark.parametrize(("name", "fmt"), CASES)
def test_fixture_planar_signals_match_oracle(name, fmt):
    with open_log(FIXTURES / name, profile=None) as log:
        assert log.format == fmt and log.profile.name == "sim"
        pose, wrench, oracle = log.hand_pose(), log.wrench(), log.oracle()
        assert log.camera_info() is not None and log.camera_in_plane() is not None
        assert log.warnings == []
    k = np.clip(np.searchsorted(oracle.t, pose.t), 0, len(oracle) - 1)
    assert np.abs(pose.theta_h - oracle.theta_h.to_numpy()[k]).max() < 0.01
    assert np.abs(pose.x_h - oracle.x_h.to_numpy()[k]).max() < 0.002
    assert np.abs(pose.y_h - oracle.y_h.to_numpy()[k]).max() < 0.002
    k = np.clip(np.searchsorted(oracle.t, wrench.t), 0, len(oracle) - 1)
    for col in ("f_x", "f_y"):
        assert np.median(np.abs(wrench[col] - oracle[col].to_numpy()[k])) < 1.0, col
    # torque about the TCP: measured median deviation 1–2 mN m against a median |tau| of
    # ~0.15 N m; a wrong TCP offset of 1 cm at 20 N would already add 0.2 N m
    assert np.median(np.abs(wrench.tau - oracle.tau.to_numpy()[k])) < 0.02
    pressing = wrench.f_normal > 5.0
    assert pressing.mean() > 0.5  # the trials press most of the time
    assert (wrench.f_y[pressing] < 0).mean() > 0.9  # pushing down on an object on the ground


@pytest.mark.parametrize(("name", "fmt"), CASES[-1:])
def test_oracle_true_camera_is_near_the_calibrated_tf_static_one(name, fmt):
    # The simulator publishes the camera "as calibrated" on /tf_static (the true pose perturbed
    # by about 1 mm and 0.2 deg, DESIGN §3.3) and the true pose in the oracle: both read
    # independently here must agree within a few mm / 1 deg, and must not be identical.
    with open_log(FIXTURES / name) as log:
        oracle = log.oracle()
        T_cal = log.static_tf().lookup("base", "camera_optical")
    first = oracle.iloc[0]
    p_true = np.array([first[f"camera_in_base_{k}"] for k in ("x", "y", "z")])
    q = np.array([first[f"camera_in_base_{k}"] for k in ("qx", "qy", "qz", "qw")])
    assert abs(np.linalg.norm(q) - 1.0) < 1e-6
    x, y, z, w = q
    R_true = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    offset_m = np.linalg.norm(T_cal[:3, 3] - p_true)
    cos_angle = (np.trace(R_true.T @ T_cal[:3, :3]) - 1.0) / 2.0
    angle_deg = np.degrees(np.arccos(np.clip(cos_angle, -1.0, 1.0)))
    assert 1e-5 < offset_m < 0.005
    assert 0.01 < angle_deg < 1.0


def test_profile_extrinsics_override_the_logged_tf_static(tmp_path):
    # A calibration override (`[camera] use_profile_extrinsics = true`, as `ccr-replay
    # calibrate` writes it) must replace the log's own /tf_static camera pose.
    profile = tmp_path / "calibrated.toml"
    profile.write_text(
        'name = "sim_calibrated"\n[camera]\nuse_profile_extrinsics = true\n'
        "plane_to_camera = { translation = [0.1, 0.2, 0.6], rotation = [0, 0, 0, 1] }\n"
    )
    log_path = FIXTURES / "triangle_mixed_short.mcap"
    with open_log(log_path) as log:
        T_logged = log.camera_in_plane()
    with open_log(log_path, profile=profile) as log:
        T_override = log.camera_in_plane()
    np.testing.assert_allclose(T_override[:3, 3], [0.1, 0.2, 0.6])
    np.testing.assert_allclose(T_override[:3, :3], np.eye(3))
    assert np.linalg.norm(T_logged[:3, 3] - T_override[:3, 3]) > 0.05
