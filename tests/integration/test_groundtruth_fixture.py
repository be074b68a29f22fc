"""Ground truth on the committed simulator fixture: accuracy vs oracle, calibration, cache, CLI.

Acceptance of issue 6 measured on `datasets/fixtures/triangle_mixed_short.mcap` (15 s, 451
frames of MuJoCo renders at 640x480, JPEG 55, /tf_static perturbed by 1 mm / 0.2°).
"""

from __future__ import annotations

import json
import os
import sys
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ccr_replay.groundtruth import DetectionCache, DetectorParams, GroundTruthParams
from ccr_replay.groundtruth.runner import run_calibration, run_groundtruth
from ccr_replay.io import load_profile, open_log

ROOT = Path(__file__).resolve().parents[2]
FIXTURE = ROOT / "datasets" / "fixtures" / "triangle_mixed_short.mcap"


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("gt_cache")


class _Result:
    def __init__(self, returncode: int, stdout: str, stderr: str) -> None:
        self.returncode, self.stdout, self.stderr = returncode, stdout, stderr


def _cli(args, cache_dir):
    """Run the `ccr-replay` entry point in-process (its real argv parsing and error mapping;
    a subprocess per call would spend ~10 s importing every command's dependencies)."""
    import contextlib
    import io

    from ccr_replay_cli.main import run

    out, err = io.StringIO(), io.StringIO()
    old_argv, old_env = sys.argv, os.environ.get("CCR_REPLAY_CACHE")
    sys.argv = ["ccr-replay", *args]
    os.environ["CCR_REPLAY_CACHE"] = str(cache_dir)
    code = 0
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            run()
    except SystemExit as exc:
        code = int(exc.code or 0)
    finally:
        sys.argv = old_argv
        if old_env is None:
            os.environ.pop("CCR_REPLAY_CACHE", None)
        else:
            os.environ["CCR_REPLAY_CACHE"] = old_env
    return _Result(code, out.getvalue(), err.getvalue())


def _true_extrinsics() -> np.ndarray:
    """T_P←camera of the fixture's simulated camera (the scenario's camera table)."""
    from ccr_replay.sim.camera import CameraParams, optical_pose_in_base

    manifest = tomllib.loads((ROOT / "datasets" / "manifest.toml").read_text())
    spec = next(f for f in manifest["fixtures"] if f["file"].endswith(FIXTURE.name))
    sc = tomllib.loads((ROOT / "datasets" / spec["scenario"]).read_text())
    cam = {k: v for k, v in sc.get("camera", {}).items() if k != "enabled"}
    pos_b, R_b = optical_pose_in_base(CameraParams.from_table(cam))
    R_BP = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])  # base ← P (DESIGN §3.3)
    T = np.eye(4)
    T[:3, :3] = R_BP.T @ R_b
    T[:3, 3] = R_BP.T @ pos_b
    return T


def _plane_error_mm(camera, T, T_true, z=0.0308) -> float:
    """Mean displacement on the tag plane of image points back-projected with T vs the truth."""
    from ccr_replay.groundtruth import intersect_plane

    u, v = np.meshgrid(np.linspace(80, 560, 7), np.linspace(60, 420, 5))
    px = np.column_stack([u.ravel(), v.ravel()])
    d = intersect_plane(camera, T, px, z) - intersect_plane(camera, T_true, px, z)
    return float(1000 * np.mean(np.linalg.norm(d, axis=1)))


def test_cli_groundtruth_with_palm_calibration_meets_acceptance(cache_dir, tmp_path):
    out = tmp_path / "gt"
    r = _cli(["groundtruth", str(FIXTURE), "--extrinsics", "palm", "--json", "--out", str(out),
              "--cross-check-every", "10"], cache_dir)
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    for key in ("frames", "detected_fraction", "position_error_mm", "angle_error_deg",
                "label_agreement", "backend_corner_disagreement_px"):
        assert key in s
    assert s["frames"] == 451 and s["detected_fraction"] > 0.98
    # issue 6 acceptance: median ≤ 1 mm, p95 ≤ 3 mm, θ_o median ≤ 0.5°; labels ≥ 95 % outside
    # the ±0.15 s transition window; backends agree to a median < 0.5 px
    assert s["position_error_mm"]["median"] <= 1.0 and s["position_error_mm"]["p95"] <= 3.0
    assert s["angle_error_deg"]["median"] <= 0.5
    for name, frac in s["label_agreement"].items():
        assert frac >= 0.95, name
    assert s["backend_corner_disagreement_px"]["median"] < 0.5
    tab = pd.read_parquet(out / "groundtruth.parquet")
    assert len(tab) == 451
    assert {"t", "theta_o", "s_hand", "s_ground", "hand_mode", "ground_geometry",
            "vertices_x"} <= set(tab.columns)
    assert json.loads((out / "groundtruth.json").read_text())["frames"] == 451
    # the second run finds every detection in the cache
    r2 = _cli(["groundtruth", str(FIXTURE), "--json", "--cross-check-every", "10"], cache_dir)
    assert r2.returncode == 0, r2.stderr
    assert json.loads(r2.stdout)["detection_calls"] == 0


def test_calibration_beats_the_perturbed_tf_static(cache_dir, tmp_path):
    params = GroundTruthParams(detector=DetectorParams(backend="opencv"))
    with open_log(FIXTURE) as log:
        from ccr_replay.groundtruth import CameraModel

        camera = CameraModel.from_camera_info(log.camera_info())
        run = run_calibration(log, params=params, cache=DetectionCache(cache_dir))
    T_true = _true_extrinsics()
    e0 = _plane_error_mm(camera, run.initial_extrinsics, T_true)
    e1 = _plane_error_mm(camera, run.calibration.T_P_cam, T_true)
    # /tf_static is off by 1 mm / 0.2° (~2 mm on the plane); the palm-tag fit must be ≥ 5×
    # closer to the true camera where it matters (on the tag plane), and the residuals small
    assert e0 > 1.0 and e1 < e0 / 5
    assert run.calibration.residual_px["median"] < 0.5
    acc0, acc1 = run.accuracy_initial, run.accuracy_calibrated
    assert acc1["position_error_mm"]["median"] < acc0["position_error_mm"]["median"] / 5


def test_cli_calibrate_writes_a_profile_the_io_accepts(cache_dir, tmp_path):
    out = tmp_path / "sim_calibrated.toml"
    r = _cli(["calibrate", str(FIXTURE), "--out", str(out), "--json", "--no-evaluate"],
             cache_dir)
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["inlier_corners"] >= 0.9 * s["corners"]
    prof = load_profile(out)
    assert prof.camera.use_profile_extrinsics
    assert np.allclose(prof.camera.plane_to_camera.translation,
                       s["plane_to_camera"]["translation"])
    # --extrinsics FILE uses it
    r2 = _cli(["groundtruth", str(FIXTURE), "--extrinsics", str(out), "--json",
               "--cross-check-every", "0"], cache_dir)
    assert r2.returncode == 0, r2.stderr
    assert json.loads(r2.stdout)["position_error_mm"]["median"] < 0.5


def test_bad_input_is_one_line_exit_2(cache_dir, tmp_path):
    r = _cli(["groundtruth", str(tmp_path / "missing.mcap")], cache_dir)
    assert r.returncode == 2 and "missing.mcap" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    r = _cli(["groundtruth", str(FIXTURE), "--backend", "nope"], cache_dir)
    assert r.returncode == 2 and "--backend" in r.stderr
    bad = tmp_path / "bad.toml"
    bad.write_text("[camera]\nplane_to_camera = 3\n")
    r = _cli(["groundtruth", str(FIXTURE), "--extrinsics", str(bad)], cache_dir)
    assert r.returncode == 2 and "bad.toml" in r.stderr


def test_recorded_detections_absent_is_a_clear_error():
    from ccr_replay.groundtruth import GroundTruthError

    with open_log(FIXTURE) as log, pytest.raises(GroundTruthError, match="redetect"):
        run_groundtruth(log, detections="recorded")


def _recorded_log(path: Path, poses: np.ndarray) -> None:
    """An MCAP with hand pose, wrench, camera info, /tf_static and apriltag_ros detections of
    the square's tag at the given object poses (tag pose in the camera optical frame)."""
    from ccr_replay.groundtruth.calibration import rotation_to_quaternion
    from ccr_replay.groundtruth.synthetic import default_camera, default_extrinsics
    from ccr_replay.io import LogWriter, typestore
    from ccr_replay.model import compose
    from ccr_replay.shapes import load_shape
    from ccr_replay.sim.messages import camera_info_msg, pose_msg, tf_static_msg, wrench_msg

    ts = typestore().types
    cam = default_camera()
    T_P_cam = default_extrinsics()
    R_BP = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])  # base ← P
    shape = load_shape("square")
    K = cam.K
    fields = {"width": 640, "height": 480, "distortion_model": "plumb_bob", "d": np.zeros(5),
              "k": K.ravel(), "r": np.eye(3).ravel(),
              "p": np.hstack([K, np.zeros((3, 1))]).ravel()}
    with LogWriter(path, "mcap") as w:
        w.write("/tf_static", "tf2_msgs/msg/TFMessage", 0, tf_static_msg(
            0, (R_BP @ T_P_cam[:3, 3], rotation_to_quaternion(R_BP @ T_P_cam[:3, :3]))))
        for k in range(200):
            ns = k * 5_000_000
            w.write("/ccr/ee_pose", "geometry_msgs/msg/PoseStamped", ns,
                    pose_msg(ns, (0.0, 0.2, 0.0)))
            w.write("/ccr/ft_wrench", "geometry_msgs/msg/WrenchStamped", ns,
                    wrench_msg(ns, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)))
        H = ts["std_msgs/msg/Header"]
        Time = ts["builtin_interfaces/msg/Time"]
        for k, pose in enumerate(poses):
            ns = k * 33_333_333
            hdr = H(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id="camera_optical")
            w.write("/ccr/camera/camera_info", "sensor_msgs/msg/CameraInfo", ns,
                    camera_info_msg(ns, fields))
            tag = compose(pose, np.asarray(shape.tag_pose))
            T_P_tag = np.eye(4)
            c, s_ = np.cos(tag[2]), np.sin(tag[2])
            T_P_tag[:3, :3] = [[c, -s_, 0], [s_, c, 0], [0, 0, 1]]
            T_P_tag[:3, 3] = (tag[0], tag[1], 0.0308)
            T_cam_tag = np.linalg.inv(T_P_cam) @ T_P_tag
            q = rotation_to_quaternion(T_cam_tag[:3, :3])
            P = ts["geometry_msgs/msg/Pose"](
                position=ts["geometry_msgs/msg/Point"](*T_cam_tag[:3, 3]),
                orientation=ts["geometry_msgs/msg/Quaternion"](*q))
            pwc = ts["geometry_msgs/msg/PoseWithCovarianceStamped"](
                header=hdr, pose=ts["geometry_msgs/msg/PoseWithCovariance"](
                    pose=P, covariance=np.zeros(36)))
            det = ts["apriltag_ros/msg/AprilTagDetection"](
                id=np.array([shape.tag_id], np.int32), size=np.array([shape.tag_size]),
                pose=pwc)
            w.write("/tag_detections", "apriltag_ros/msg/AprilTagDetectionArray", ns,
                    ts["apriltag_ros/msg/AprilTagDetectionArray"](header=hdr, detections=[det]))


def test_recorded_apriltag_ros_detections_give_the_object_pose(tmp_path):
    import dataclasses

    t = np.arange(30) / 30.0
    poses = np.column_stack([0.01 * t, np.full(30, 0.045), 0.1 * t])
    log_path = tmp_path / "recorded.mcap"
    _recorded_log(log_path, poses)
    prof = load_profile("sim")
    prof = dataclasses.replace(prof, topics=dataclasses.replace(
        prof.topics, tag_detections="/tag_detections"))
    # apriltag_ros poses are in the official tag frame: read them as such
    params = GroundTruthParams(detector=DetectorParams(corner_frame="official"))
    with open_log(log_path, profile=prof) as log:
        run = run_groundtruth(log, params=params, detections="recorded")
    tab = run.result.table
    assert run.summary()["detections"] == "recorded" and run.result.counts["ok"] == 30
    assert run.shape == "square"
    # exact recorded poses → exact object poses (up to the smoother's start bias, ~1e-6)
    assert np.allclose(tab[["x_o", "y_o"]].to_numpy(), poses[:, :2], atol=2e-5)
    assert np.allclose(tab["theta_o"], poses[:, 2], atol=2e-4)


def test_log_without_camera_is_counted_not_an_error(cache_dir, tmp_path):
    """A friction-only log (hand pose + wrench, no camera): GT runs, counts zero frames."""
    from ccr_replay.io import LogWriter
    from ccr_replay.sim.messages import pose_msg, wrench_msg

    log = tmp_path / "nocam.mcap"
    with LogWriter(log, "mcap") as w:
        for k in range(200):
            ns = k * 5_000_000
            w.write("/ccr/ee_pose", "geometry_msgs/msg/PoseStamped", ns,
                    pose_msg(ns, (0.01 * k / 200, 0.1, 0.0)))
            w.write("/ccr/ft_wrench", "geometry_msgs/msg/WrenchStamped", ns,
                    wrench_msg(ns, (-5.0, 0.0, 0.0), (0.0, 0.0, 0.0)))
    r = _cli(["groundtruth", str(log), "--json"], cache_dir)
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["frames"] == 0 and s["detected_fraction"] == 0.0
    assert s["position_error_mm"] is None
    r = _cli(["calibrate", str(log)], cache_dir)
    assert r.returncode == 2 and "no camera" in r.stderr
