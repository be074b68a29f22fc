"""Smoother gaps and wrap-around, oracle accuracy and its transition window, recorded
detections, cache robustness."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from ccr_replay.groundtruth import (
    DetectionCache,
    DetectorParams,
    GroundTruthError,
    TagDetection,
    content_hash,
    smooth_poses,
)
from ccr_replay.groundtruth.accuracy import gt_accuracy
from ccr_replay.groundtruth.recorded import RecordedTag, detections_from_recorded
from ccr_replay.groundtruth.synthetic import (
    SyntheticTag,
    default_camera,
    tag_corners_in_plane,
)
from ccr_replay.model import wrap_angle


def test_long_gaps_stay_gaps_short_ones_are_bridged():
    t = np.arange(0, 4, 1 / 30)
    poses = np.column_stack([0.01 * t, np.zeros_like(t), np.zeros_like(t)])
    poses[30:33] = np.nan  # 0.13 s: bridged (max_gap 0.17 s)
    poses[60:75] = np.nan  # 0.53 s: a gap
    s = smooth_poses(t, poses)
    assert np.all(np.isfinite(s.pose[30:33])) and s.interpolated[30:33].all()
    assert np.all(np.isnan(s.pose[60:75])) and (s.segment[60:75] == -1).all()
    assert len(set(s.segment[s.segment >= 0])) == 2
    # a constant velocity is recovered (noise-free), bridged frames included; the zero-velocity
    # prior of each segment's first state biases its first frames by ~0.1 % (measured 1e-5 m/s)
    ok = np.isfinite(s.velocity[:, 0])
    assert np.allclose(s.velocity[ok, 0], 0.01, atol=5e-5)
    assert np.allclose(s.pose[30:33, 0], 0.01 * t[30:33], atol=1e-6)


def test_angle_unwrapped_across_pi():
    t = np.arange(0, 2, 1 / 30)
    th = wrap_angle(np.pi - 0.2 + 0.3 * t)  # crosses +π → −π
    s = smooth_poses(t, np.column_stack([np.zeros_like(t), np.zeros_like(t), th]))
    # a wrap would show as a ±2π/dt velocity spike; the prior's start bias is ~3e-4 rad/s
    assert np.allclose(s.velocity[:, 2], 0.3, atol=1e-3)
    assert np.allclose(wrap_angle(s.pose[:, 2] - th), 0, atol=1e-4)  # start bias 2e-5 rad


def _oracle(t, x, modes):
    return pd.DataFrame({"t": t, "x_o": x, "y_o": 0.0, "theta_o": 0.0, "s_hand": 0.0,
                         "s_ground": x, "ground_mode": modes, "ground_geometry": "point"})


def test_accuracy_against_oracle_and_transition_window():
    to = np.arange(0, 2, 0.005)  # 200 Hz oracle
    modes = np.where(to < 1.0, "stick", "slide_positive")
    oracle = _oracle(to, 0.001 * to, modes)
    tg = np.arange(0, 2, 1 / 30)
    gt_modes = np.where(tg < 1.1, "stick", "slide_positive")  # late by 0.1 s (lag)
    table = pd.DataFrame({"t": tg, "x_o": 0.001 * tg + 0.0005, "y_o": 0.0, "theta_o": 0.01,
                          "s_hand": 0.0, "s_ground": 0.001 * tg, "ground_mode": gt_modes,
                          "ground_geometry": "point"})
    acc = gt_accuracy(table, oracle, transition_window=0.15)
    assert acc["position_error_mm"]["median"] == pytest.approx(0.5, abs=1e-6)
    assert acc["angle_error_deg"]["median"] == pytest.approx(np.degrees(0.01), rel=1e-6)
    # the 0.1 s lag falls inside the ±0.15 s window: full agreement; without a window, not
    assert acc["label_agreement"]["ground_mode"] == 1.0
    assert acc["label_agreement"]["ground_geometry"] == 1.0
    assert gt_accuracy(table, oracle, transition_window=0.0)["label_agreement"][
        "ground_mode"] < 1.0
    assert acc["label_frames"]["ground_mode"] < len(tg)


def test_recorded_detections_project_to_normalised_corners():
    cam = default_camera()
    # a tag 0.5 m in front of the camera, its frame = camera axes turned 180° about x
    # (tag z towards the camera), rotated 30° in its plane
    a = np.radians(30)
    Rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    R = np.diag([1.0, -1.0, -1.0]) @ Rz
    from ccr_replay.groundtruth.calibration import rotation_to_quaternion

    tag = RecordedTag(4, 0.04, (0.02, -0.01, 0.5), rotation_to_quaternion(R))
    det = detections_from_recorded([tag], cam)
    assert len(det) == 1 and det[0].backend == "recorded" and det[0].tag_id == 4
    # the same tag as a plane tag seen by a camera at z_P = 0.5 looking down −z_P
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T[:3, 3] = (0.0, 0.0, 0.5)
    plane_tag = SyntheticTag(4, 0.04, 0.02, 0.01, a, 0.0)
    expect = cam.project_from_plane(tag_corners_in_plane(plane_tag), T)
    assert np.allclose(det[0].corners, expect, atol=1e-9)
    behind = RecordedTag(5, 0.04, (0.0, 0.0, -0.5), (0, 0, 0, 1))
    assert detections_from_recorded([behind], cam) == []


def test_cache_survives_a_corrupt_file_and_hashes_directories(tmp_path):
    logdir = tmp_path / "bag2"
    logdir.mkdir()
    (logdir / "a.db3").write_bytes(b"abc")
    (logdir / "metadata.yaml").write_text("x: 1\n")
    h1 = content_hash(logdir)
    (logdir / "a.db3").write_bytes(b"abd")
    assert content_hash(logdir) != h1
    with pytest.raises(GroundTruthError, match="no such file"):
        content_hash(tmp_path / "nope")
    cache = DetectionCache(tmp_path / "cache")
    view = cache.for_log(logdir, DetectorParams())
    det = TagDetection(3, np.arange(8, dtype=float).reshape(4, 2), "opencv")
    view.put(7, [det])
    view.put(8, [])
    view.flush()
    again = cache.for_log(logdir, DetectorParams())
    assert again.get(8) == [] and again.get(9) is None
    got = again.get(7)[0]
    assert got.tag_id == 3 and np.array_equal(got.corners, det.corners)
    assert np.isnan(got.quality)
    again.path.write_text("{not json")  # a corrupt cache file is a miss, not an error
    assert len(cache.for_log(logdir, DetectorParams())) == 0
    assert json.loads((tmp_path / "cache" / "hashes.json").read_text())
