"""Camera model, ray–plane intersection, 2D rigid fit, planar vs PnP tag pose."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from ccr_replay.groundtruth import (
    CameraModel,
    DetectorParams,
    GroundTruthError,
    fit_rigid_2d,
    intersect_plane,
    make_detector,
    tag_pose_planar,
    tag_pose_pnp,
)
from ccr_replay.groundtruth.synthetic import (
    SyntheticTag,
    default_camera,
    default_extrinsics,
    render_tags,
    tag_corners_in_plane,
)
from ccr_replay.model import wrap_angle

T = default_extrinsics()
DIST = np.array([-0.15, 0.08, 0.0012, -0.0009, -0.01])


def test_camera_from_camera_info_and_undistortion_round_trip():
    K = default_camera().K
    P = np.hstack([K, np.zeros((3, 1))])
    info = SimpleNamespace(width=640, height=480, K=K, D=list(DIST), P=P)
    cam = CameraModel.from_camera_info(info)
    assert cam.has_distortion
    pts = np.array([[0.05, -0.03, 0.5], [-0.2, 0.15, 0.6], [0.0, 0.0, 1.0]])
    px = cam.project(pts)
    rays = cam.rays(px)
    expect = pts / np.linalg.norm(pts, axis=1, keepdims=True)
    # iterative undistortion converges to ~1e-9 rad on these mild coefficients
    assert np.allclose(rays, expect, atol=1e-7)
    # K all zero (drivers that fill only P): P's left block is used; D ignored on request
    info0 = SimpleNamespace(width=640, height=480, K=np.zeros((3, 3)), D=list(DIST), P=info.P)
    cam0 = CameraModel.from_camera_info(info0, use_distortion=False)
    assert np.allclose(cam0.K, K) and not cam0.has_distortion
    with pytest.raises(GroundTruthError, match="focal"):
        CameraModel.from_camera_info(SimpleNamespace(width=1, height=1, K=np.zeros((3, 3)),
                                                     D=[], P=np.zeros((3, 4))))


def test_fit_rigid_2d_recovers_exact_transform():
    rng = np.random.default_rng(3)
    src = rng.normal(size=(6, 2))
    th = 2.7
    R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    dst = src @ R.T + [0.3, -1.2]
    pose, rms = fit_rigid_2d(src, dst)
    assert np.allclose(pose, [0.3, -1.2, th], atol=1e-12) and rms < 1e-12
    with pytest.raises(GroundTruthError):
        fit_rigid_2d(src[:1], dst[:1])


@pytest.mark.parametrize("dist", [np.zeros(5), DIST])
def test_planar_and_pnp_pose_from_exact_corners(dist):
    cam = CameraModel(640, 480, default_camera().K, dist)
    tag = SyntheticTag(1, 0.04, 0.07, 0.05, -2.2, 0.031)
    px = cam.project_from_plane(tag_corners_in_plane(tag), T)
    planar = tag_pose_planar(px, cam, T, 0.04, 0.031)
    assert np.allclose(planar.pose, [0.07, 0.05, -2.2], atol=1e-8)
    pnp = tag_pose_pnp(px, cam, T, 0.04)
    assert np.allclose(pnp.pose, [0.07, 0.05, -2.2], atol=1e-6)
    assert abs(pnp.z - 0.031) < 1e-6 and pnp.tilt < 1e-6
    # the plane points of the corners are the true ones
    pts = intersect_plane(cam, T, px, 0.031)
    assert np.allclose(pts, tag_corners_in_plane(tag)[:, :2], atol=1e-9)


def test_ray_parallel_to_plane_gives_nan():
    cam = default_camera()
    side = np.eye(4)  # camera looking along x_P: rays through the centre never reach z_P = 0.03
    side[:3, :3] = np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0]], float)
    pts = intersect_plane(cam, side, np.array([[cam.K[0, 2], cam.K[1, 2]]]), 0.03)
    assert np.all(np.isnan(pts))


def test_rendered_tag_pose_accuracy_planar_beats_pnp():
    cam = default_camera()
    det = make_detector(DetectorParams(backend="pupil"))
    rng = np.random.default_rng(5)
    e_pl, e_pnp, a_pl = [], [], []
    for k in range(8):
        tag = SyntheticTag(4, 0.04, rng.uniform(-0.1, 0.1), rng.uniform(0.05, 0.2),
                           rng.uniform(-3, 3), 0.0308)
        img = render_tags(cam, T, [tag], seed=k)
        c = det.detect(img)[0].corners
        pl = tag_pose_planar(c, cam, T, 0.04, 0.0308)
        pn = tag_pose_pnp(c, cam, T, 0.04)
        e_pl.append(np.hypot(pl.pose[0] - tag.x, pl.pose[1] - tag.y))
        e_pnp.append(np.hypot(pn.pose[0] - tag.x, pn.pose[1] - tag.y))
        a_pl.append(abs(wrap_angle(pl.pose[2] - tag.theta)))
    # corner noise ~0.05 px ≈ 0.05 mm at 0.55 m: planar median measured ~0.02 mm; 0.2 mm and
    # 0.3° are the per-frame budget that keeps the smoothed GT well inside 1 mm / 0.5°.
    assert np.median(e_pl) < 2e-4 and np.degrees(np.median(a_pl)) < 0.3
    # the 3-DoF fit is not worse than the free 6-DoF PnP (which also estimates depth)
    assert np.median(e_pl) <= np.median(e_pnp) + 1e-5
