"""The shared pinhole camera (model/camera.py) and rotation helpers (model/rotation.py) against
hand-computed values."""

from __future__ import annotations

import numpy as np
import pytest

from ccr_replay.model import (
    ModelError,
    PinholeCamera,
    intersect_rays_with_plane,
    invert_transform,
    make_transform,
    quat_to_matrix,
    rotation_to_quaternion,
)

K = np.array([[600.0, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]])
S45 = np.sqrt(0.5)
# camera 0.5 m above the plane z_P = 0 looking down -z_P: optical x = x_P, y = -y_P, z = -z_P
T_P_CAM = np.array([[1.0, 0, 0, 0.1], [0, -1.0, 0, 0.2], [0, 0, -1.0, 0.5], [0, 0, 0, 1.0]])


def test_quaternion_hand_values() -> None:
    # +90° about x: (sin 45°, 0, 0, cos 45°); maps y → z, z → −y
    R = quat_to_matrix([S45, 0.0, 0.0, S45])
    np.testing.assert_allclose(R, [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-15)
    # 180° about z: w = 0, the branch where R[2, 2] is the largest diagonal entry
    q = rotation_to_quaternion(np.diag([-1.0, -1.0, 1.0]))
    np.testing.assert_allclose(q, (0.0, 0.0, 1.0, 0.0), atol=1e-15)
    # w ≥ 0 whatever sign the matrix came from; zero quaternion = identity
    q = rotation_to_quaternion(quat_to_matrix([0.0, 0.0, -S45, -S45]))
    np.testing.assert_allclose(q, (0.0, 0.0, S45, S45), atol=1e-15)
    np.testing.assert_array_equal(quat_to_matrix([0.0, 0.0, 0.0, 0.0]), np.eye(3))


def test_transform_round_trip() -> None:
    T = make_transform((0.1, -0.2, 0.3), (0.0, S45, 0.0, S45))
    np.testing.assert_allclose(T[:3, 3], (0.1, -0.2, 0.3))
    # tolerance: a few ulps of products of O(1) numbers
    np.testing.assert_allclose(invert_transform(T) @ T, np.eye(4), atol=1e-15)


def test_pinhole_projection_and_plane_intersection_hand_values() -> None:
    cam = PinholeCamera(640, 480, K, np.zeros(5))
    # a point 1 m ahead, 0.1 m right, 0.2 m down: u = 320 + 600·0.1, v = 240 + 500·0.2
    np.testing.assert_allclose(cam.project(np.array([[0.1, 0.2, 1.0]])), [[380.0, 340.0]])
    assert np.all(np.isnan(cam.project(np.array([[0.0, 0.0, -1.0]]))))  # behind the camera
    # the principal point looks straight down: it meets z_P = 0 below the camera centre;
    # (u, v) = (380, 340) is 0.1 right, 0.2 down per metre of depth → (0.1 + 0.05, 0.2 − 0.1)
    px = np.array([[320.0, 240.0], [380.0, 340.0]])
    np.testing.assert_allclose(cam.intersect_plane(T_P_CAM, px, 0.0),
                               [[0.1, 0.2], [0.15, 0.1]], atol=1e-15)
    # and projecting those plane points from P gives the pixels back
    pts = np.array([[0.1, 0.2, 0.0], [0.15, 0.1, 0.0]])
    np.testing.assert_allclose(cam.project_from_plane(pts, T_P_CAM), px, atol=1e-12)
    # a plane above the camera is behind it; a ray parallel to the plane never meets it
    assert np.all(np.isnan(cam.intersect_plane(T_P_CAM, px, 1.0)))
    assert np.all(np.isnan(intersect_rays_with_plane(np.array([[1.0, 0.0, 0.0]]), T_P_CAM, 0.0)))


def test_pinhole_distortion_round_trip_and_validation() -> None:
    cam = PinholeCamera(640, 480, K, [-0.2, 0.05, 0.001, -0.001, 0.0])
    assert cam.has_distortion and cam.dist_coeffs.shape == (5,)
    pts = np.array([[0.2, -0.1, 1.0], [-0.3, 0.25, 1.5]])
    px = cam.project(pts)
    # rays through the distorted pixels point back at the points: the undistortion iterates
    # to 1e-10 (normalised units), so 1e-8 on unit directions is a safe margin
    d = pts / np.linalg.norm(pts, axis=1, keepdims=True)
    np.testing.assert_allclose(cam.rays(px), d, atol=1e-8)
    assert PinholeCamera(640, 480, K, []).dist_coeffs.tolist() == [0.0] * 5
    with pytest.raises(ModelError, match="focal"):
        PinholeCamera(640, 480, np.zeros((3, 3)), [])
