"""Extrinsics from the palm tag vs hand poses: recovery, outlier rejection, errors."""

from __future__ import annotations

import numpy as np
import pytest
from gt_scene import PALM_TAG_POSE, PALM_TAG_SIZE

from ccr_replay.groundtruth import (
    CalibrationError,
    CalibrationParams,
    DetectorParams,
    calibrate_extrinsics,
    make_detector,
)
from ccr_replay.groundtruth.calibration import rotation_to_quaternion
from ccr_replay.groundtruth.recorded import quaternion_to_rotation
from ccr_replay.groundtruth.synthetic import (
    SyntheticTag,
    default_camera,
    default_extrinsics,
    render_tags,
)
from ccr_replay.model import compose

CAM = default_camera()
T_TRUE = default_extrinsics()


def _perturbed(T: np.ndarray, shift_m: float, angle_deg: float) -> np.ndarray:
    a = np.deg2rad(angle_deg) * np.array([0.6, -0.8, 0.0])
    th = np.linalg.norm(a)
    k = a / th
    Kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    R = np.eye(3) + np.sin(th) * Kx + (1 - np.cos(th)) * Kx @ Kx
    out = T.copy()
    out[:3, :3] = R @ T[:3, :3]
    out[:3, 3] += shift_m * np.array([0.0, 0.6, 0.8])
    return out


def _plane_error_mm(T: np.ndarray) -> float:
    """Mean displacement [mm] on the plane z_P = 0.03 of pixels back-projected with T vs truth
    (the error that matters for the GT: where a pixel lands on the object's plane)."""
    from ccr_replay.groundtruth import intersect_plane

    u, v = np.meshgrid(np.linspace(100, 540, 5), np.linspace(80, 400, 5))
    px = np.column_stack([u.ravel(), v.ravel()])
    a = intersect_plane(CAM, T, px, 0.03)
    b = intersect_plane(CAM, T_TRUE, px, 0.03)
    return float(1000 * np.mean(np.linalg.norm(a - b, axis=1)))


@pytest.fixture(scope="module")
def palm_frames():
    """20 frames of the palm tag at hand poses spread over the workspace."""
    rng = np.random.default_rng(7)
    det = make_detector(DetectorParams(backend="pupil"))
    hand_t = np.arange(0, 4.0, 0.005)  # 200 Hz hand poses
    hand = np.column_stack(
        [
            0.08 * np.sin(1.3 * hand_t),
            0.09 + 0.04 * np.cos(0.9 * hand_t),
            0.3 * np.sin(0.7 * hand_t),
        ]
    )
    dets = []
    for k in range(20):
        t = 0.2 * k
        i = round(t / 0.005)
        tp = compose(hand[i], np.asarray(PALM_TAG_POSE))
        img = render_tags(
            CAM,
            T_TRUE,
            [SyntheticTag(10, PALM_TAG_SIZE, *tp, 0.0308)],
            seed=int(rng.integers(1000)),
        )
        for d in det.detect(img):
            dets.append((t, d))
    return dets, hand_t, hand


def test_recovers_extrinsics_better_than_perturbed(palm_frames):
    dets, ht, hp = palm_frames
    T0 = _perturbed(T_TRUE, 0.001, 0.2)  # the simulator's default /tf_static error
    res = calibrate_extrinsics(dets, ht, hp, CAM, T0)
    assert res.frames == 20 and res.inlier_corners == 80
    # clean synthetic corners (~0.05 px): residuals well below the 2 px RANSAC threshold
    assert res.residual_px["median"] < 0.3 and res.residual_mm["median"] < 0.3
    assert res.initial_residual_px["median"] > 1.0  # 0.2° at 0.55 m ≈ 2 px
    e0, e1 = _plane_error_mm(T0), _plane_error_mm(res.T_P_cam)
    # the perturbed extrinsics misplace the plane by ~2 mm; the fit must do > 5× better
    assert e0 > 1.0 and e1 < e0 / 5
    dt = np.linalg.norm(res.T_P_cam[:3, 3] - T_TRUE[:3, 3])
    assert dt < 1e-3


def test_rejects_outlier_frames(palm_frames):
    dets, ht, hp = palm_frames
    hp_bad = hp.copy()
    # two frames' hand poses are 2 cm off (e.g. a mis-synchronised stamp): RANSAC drops them
    for t_bad in (0.4, 2.2):
        i = round(t_bad / 0.005)
        hp_bad[i - 2 : i + 3, 0] += 0.02
    res = calibrate_extrinsics(dets, ht, hp_bad, CAM, None)
    assert res.inlier_corners == 72
    assert _plane_error_mm(res.T_P_cam) < 0.5


def test_unknown_tag_rotation_is_found(palm_frames):
    dets, ht, hp = palm_frames
    # the palm tag mounted a quarter turn from what the parameters say: still calibrates
    p = CalibrationParams(tag_pose_in_hand=(0.0, 0.042, np.pi / 2))
    res = calibrate_extrinsics(dets, ht, hp, CAM, None, p)
    assert res.corner_shift != 0 and _plane_error_mm(res.T_P_cam) < 0.5


def test_too_few_frames_is_an_error(palm_frames):
    dets, ht, hp = palm_frames
    with pytest.raises(CalibrationError, match="palm tag id 10 seen with a hand pose in 3"):
        calibrate_extrinsics(dets[:3], ht, hp, CAM, None)


def test_quaternion_round_trip():
    for T in (T_TRUE, _perturbed(T_TRUE, 0.0, 37.0)):
        q = rotation_to_quaternion(T[:3, :3])
        assert np.allclose(quaternion_to_rotation(q), T[:3, :3], atol=1e-12)
