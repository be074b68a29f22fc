"""The batched feed of the model's App. A hull estimator, and the plane camera model."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
from vision_frames import FACE_Z, T_PLANE_CAMERA, K, scenes, seed_px_from_palm, to_px

from ccr_replay.model.hull import HullParams, OnlineHullEstimator
from ccr_replay.vision import PlaneCamera, VisionError, VisionParams, run_heuristic
from ccr_replay.vision.hull_adapter import fit_hull_px, hull_params


def test_vision_hull_settings_are_design_values() -> None:
    hp = hull_params(VisionParams())
    assert (hp.n_directions, hp.alpha, hp.step_ratio, hp.curvature_threshold) == (
        16,
        0.9,
        10,
        -0.5,
    )
    assert hp == HullParams.vision()


def test_fit_hull_equals_one_by_one_feed() -> None:
    """The batched feed used per frame gives the polygon of feeding the model's estimator one
    point at a time. Tolerance: the batched n̂_j·p products and running mean may differ from
    the one-by-one ones in the last bit (~1e-14 px), far below 1e-6 px."""
    hp = hull_params(VisionParams())
    for scene in scenes()[:3]:
        seeds = [seed_px_from_palm(scene.hand_pose, o) for o in (0.03, 0.015)]
        res = run_heuristic(scene.image, seeds)
        pts = res.hull_points - res.centroid_px
        est = OnlineHullEstimator(hp)
        for p in pts:
            est.add(p)
        one_by_one = est.build()
        assert one_by_one is not None
        np.testing.assert_allclose(
            fit_hull_px(pts, VisionParams()), one_by_one.vertices, rtol=0, atol=1e-6
        )


@pytest.mark.parametrize("chunk", [1, 7, 128, 10_000])
@pytest.mark.parametrize("dense", [0.0, 8.0, math.inf])
def test_vision_feed_settings_are_bit_identical_to_add(chunk: int, dense: float) -> None:
    """The vision feed's chunk and dense threshold (`hull_adapter._CHUNK`, `_DENSE`) only
    change the speed: every combination — dense 0 steps every chunk channel-parallel, inf
    always candidate by candidate — gives exactly (==, no tolerance) the boundaries of feeding
    the points one by one with `add`. Points: a noisy blob boundary in raster order plus
    scattered tests, like a frame's (boundaries rise monotonically, then jump)."""
    rng = np.random.default_rng(3)
    ang = np.sort(rng.uniform(0.0, 2.0 * np.pi, 300))
    ring = np.column_stack([np.cos(ang), np.sin(ang)]) * rng.uniform(40.0, 60.0, (300, 1))
    pts = np.concatenate([ring[np.lexsort((ring[:, 0], ring[:, 1]))],
                          rng.normal(0.0, 30.0, (200, 2))])
    hp = hull_params(VisionParams())
    one = OnlineHullEstimator(hp)
    for p in pts:
        one.add(p)
    many = OnlineHullEstimator(hp)
    many.add_many(pts, chunk=chunk, dense_per_round=dense)
    assert many.n_samples == one.n_samples == len(pts)
    assert np.array_equal(many.offsets, one.offsets)
    assert np.array_equal(many.filter.running_max, one.filter.running_max)


def test_square_points_give_a_square() -> None:
    # dense points on the boundary of a 100 px square, shuffled: 4 vertices within 2 px
    rng = np.random.default_rng(0)
    s = np.linspace(-50, 50, 101)
    edge = np.concatenate(
        [np.column_stack([s, -50 + 0 * s]), np.column_stack([50 + 0 * s, s])]
    )
    pts = np.concatenate([edge, -edge])
    pts = pts[rng.permutation(len(pts))]
    poly = fit_hull_px(pts, VisionParams())
    assert poly is not None and len(poly) == 4
    corners = np.array([[-50, -50], [50, -50], [50, 50], [-50, 50]], dtype=float)
    d = np.linalg.norm(corners[:, None] - poly[None], axis=2).min(axis=1)
    assert d.max() < 2.0, d


def test_camera_projection_round_trip() -> None:
    cam = PlaneCamera(640, 480, K, np.zeros(5), T_PLANE_CAMERA, face_z=FACE_Z)
    pts = np.array([[0.0, 0.1], [-0.12, 0.02], [0.2, 0.25]])
    px = cam.project(pts)
    np.testing.assert_allclose(px, to_px(pts), atol=1e-9)  # against the hand-written pinhole
    np.testing.assert_allclose(cam.backproject(px), pts, atol=1e-12)


def test_camera_with_distortion_round_trip() -> None:
    D = np.array([-0.12, 0.05, 0.001, -0.0005, 0.0])
    cam = PlaneCamera(640, 480, K, D, T_PLANE_CAMERA, face_z=FACE_Z)
    pts = np.array([[0.0, 0.1], [-0.15, 0.0], [0.18, 0.22]])
    px = cam.project(pts)
    # independent check of the distorted projection with OpenCV on camera-frame points
    cam_pts = np.column_stack([pts[:, 0], -(pts[:, 1] - 0.10), np.full(3, 0.55 - FACE_Z)])
    cv_px, _ = cv2.projectPoints(cam_pts.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), K, D)
    np.testing.assert_allclose(px, cv_px.reshape(-1, 2), atol=1e-9)
    # cv2.undistortPoints iterates (5 rounds by default): 1e-4 px ≈ 0.1 µm here is plenty
    np.testing.assert_allclose(cam.backproject(px), pts, atol=2e-5)


def test_camera_rejects_bad_models() -> None:
    with pytest.raises(VisionError, match="4×4"):
        PlaneCamera(640, 480, K, np.zeros(5), np.eye(3))
    with pytest.raises(VisionError, match="focal"):
        PlaneCamera(640, 480, np.zeros((3, 3)), np.zeros(5), T_PLANE_CAMERA)
    cam = PlaneCamera(640, 480, K, np.zeros(5), T_PLANE_CAMERA, face_z=1.0)  # plane behind
    assert np.all(np.isnan(cam.backproject(np.array([[320.0, 240.0]]))))
