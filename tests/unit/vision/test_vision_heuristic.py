"""The App. B heuristic: the fast implementation against the pure-Python reference, accuracy on
synthetic frames with known vertices, determinism, failure kinds, parameter scaling."""

from __future__ import annotations

import math

import numpy as np
import pytest
from vision_frames import (
    T_PLANE_CAMERA,
    CameraInfoLike,
    FrameSample,
    make_frame,
    regular_polygon,
    scenes,
    to_px,
)
from vision_reference import reference_heuristic

from ccr_replay.config import override
from ccr_replay.vision import (
    FAILURE_KINDS,
    VisionError,
    VisionEstimator,
    VisionParams,
    run_heuristic,
)

SCENES = scenes()


def _palm_seeds(hand, params: VisionParams) -> np.ndarray:
    """The estimator's candidate seeds for a pressing palm, projected by hand (vision_frames)."""
    est = VisionEstimator(params)
    _press(est, hand)
    pts, source = est.seed_points()
    assert source == "palm"
    return to_px(pts)


def _estimator(params: VisionParams | None = None) -> VisionEstimator:
    est = VisionEstimator(params or VisionParams())
    est.set_camera(CameraInfoLike(), T_PLANE_CAMERA)
    return est


def _press(est: VisionEstimator, hand, f_normal: float = 10.0) -> None:
    x, y, th = hand
    est.update_hand_pose(0.0, x, y, th)
    # F = F_n n̂_h with n̂_h = (sin θ_h, −cos θ_h) (DESIGN §2)
    est.update_wrench(0.0, f_normal * math.sin(th), -f_normal * math.cos(th), 0.0)


def _nearest_errors(est_vertices: np.ndarray, true_vertices: np.ndarray) -> np.ndarray:
    d = np.linalg.norm(true_vertices[:, None, :] - est_vertices[None, :, :], axis=2)
    return d.min(axis=1)


def _palm_px(hand) -> np.ndarray:
    """The palm contact segment's end points in pixels (hand-written projection)."""
    x, y, th = hand
    t_hat = np.array([math.cos(th), math.sin(th)])
    return to_px(np.array([[x, y]]) + np.array([[-0.05], [0.05]]) * t_hat)


@pytest.mark.parametrize("hint", [True, False], ids=["palm-hint", "largest-blob"])
@pytest.mark.parametrize("k", range(len(SCENES)))
def test_fast_matches_reference(k: int, hint: bool) -> None:
    scene = SCENES[k]
    params = VisionParams()
    seeds = _palm_seeds(scene.hand_pose, params)
    palm = _palm_px(scene.hand_pose) if hint else None
    fast = run_heuristic(scene.image, seeds, params, palm_px=palm)
    ref = reference_heuristic(scene.image, seeds, params, palm_px=palm)
    assert fast.failure is None and ref["failure"] is None
    assert tuple(fast.seed_px.tolist()) == tuple(ref["seed_px"])
    assert [tuple(p) for p in fast.seed_points.tolist()] == ref["seed_points"]
    assert [tuple(p) for p in fast.lattice_points.tolist()] == ref["lattice_points"]
    assert np.array_equal(fast.blob_mean_bgr, np.array(ref["blob_mean_bgr"]))
    assert [tuple(p) for p in fast.boundary_points.tolist()] == ref["boundary_points"]
    assert [tuple(p) for p in fast.test_points.tolist()] == ref["test_points"]
    assert fast.test_accepted.tolist() == ref["test_accepted"]
    # Same points fed in the same order to the same hull estimator; the only difference is the
    # model's batched feed vs one point at a time, equal up to the last bit of n̂_j·p and of
    # the running mean (~1e-14 px), hence 1e-6 px.
    np.testing.assert_allclose(fast.polygon_px, np.array(ref["polygon_px"]), rtol=0, atol=1e-6)


@pytest.mark.parametrize("k", range(len(SCENES)))
def test_vertices_in_plane_on_synthetic_frames(k: int) -> None:
    scene = SCENES[k]
    est = _estimator(override(VisionParams(), {"face_offset_m": 0.03}))
    _press(est, scene.hand_pose)
    out = est.update(FrameSample(scene.image, t=1.5, index=7))
    assert out is not None, est.last_failure
    assert out.t == 1.5 and out.index == 7 and out.seed_source == "palm"
    assert len(out.vertices) == len(scene.vertices)
    # 1 px ≈ 0.9 mm at this range; the hull cuts corners by a few px and JPEG/AA blur edges:
    # every true vertex within 5 mm (the median criterion, applied to each vertex)
    err = _nearest_errors(out.vertices, scene.vertices)
    assert err.max() < 0.005, err
    # CCW in P (positive shoelace area), like every polygon in DESIGN §2
    x, y = out.vertices[:, 0], out.vertices[:, 1]
    assert np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y) > 0
    # back-projection agrees with the hand-written projection of the estimate
    np.testing.assert_allclose(to_px(out.vertices), out.vertices_px, atol=1e-6)


def test_same_frame_same_answer() -> None:
    scene = SCENES[0]
    seeds = _palm_seeds(scene.hand_pose, VisionParams())
    a = run_heuristic(scene.image, seeds)
    b = run_heuristic(scene.image.copy(), seeds)
    assert np.array_equal(a.test_points, b.test_points)
    assert np.array_equal(a.polygon_px, b.polygon_px)
    # another RNG seed draws other tests: the result really depends on the seeded draws
    c = run_heuristic(scene.image, seeds, override(VisionParams(), {"rng_seed": 1}))
    assert not np.array_equal(a.test_points, c.test_points)


def test_previous_estimate_seeds_next_frame() -> None:
    scene = SCENES[1]
    est = _estimator()
    _press(est, scene.hand_pose)
    first = est.update(FrameSample(scene.image, t=0.0, index=0))
    assert first is not None
    _press(est, scene.hand_pose, f_normal=0.5)  # below the 2 N contact threshold
    second = est.update(FrameSample(scene.image, t=1 / 30, index=1))
    assert second is not None and second.seed_source == "previous"
    assert len(second.vertices) == len(scene.vertices)
    assert _nearest_errors(second.vertices, scene.vertices).max() < 0.005


def test_tag_on_seed_needs_the_fallback() -> None:
    """On the 15 cm triangle the 3 cm palm seed sits on the centred 45 mm tag (inradius
    4.3 cm; with its quiet zone the tag reaches to 1.1 cm from the palm along n̂_h): App. B
    alone fills the tag, not the face; the fall-back seeds find the face."""
    scene = SCENES[0]
    only_b = override(
        VisionParams(), {"fallback_seed_offsets_m": [], "fallback_seed_lateral_m": []}
    )
    res = run_heuristic(scene.image, _palm_seeds(scene.hand_pose, only_b), only_b)
    assert res.failure is not None or len(res.polygon_px) != 3
    res = run_heuristic(scene.image, _palm_seeds(scene.hand_pose, VisionParams()))
    assert res.ok and len(res.polygon_px) == 3


def test_failure_kinds_are_counted_not_raised() -> None:
    scene = SCENES[1]
    est = _estimator()
    frame = FrameSample(scene.image)
    assert est.update(frame) is None and est.last_failure == "no_seed"
    _press(est, (5.0, 5.0, 0.0))  # palm far outside the view
    assert est.update(frame) is None and est.last_failure == "seed_off_image"
    _press(est, (0.15, 0.2, 0.0))  # seed on the uniform background: the fill reaches the border
    assert est.update(frame) is None and est.last_failure == "occluded"
    _press(est, scene.hand_pose)
    assert est.update(frame) is not None
    assert est.failures == {
        "no_seed": 1,
        "seed_off_image": 1,
        "occluded": 1,
        "no_boundary": 0,
        "degenerate_hull": 0,
    }
    assert set(est.failures) == set(FAILURE_KINDS)
    assert est.summary()["frames"] == 4 and est.summary()["estimated"] == 1


def test_no_boundary_and_degenerate_hull() -> None:
    flat = np.full((120, 160, 3), 90, dtype=np.uint8)
    keep = override(VisionParams(), {"reject_border_blobs": False})
    assert run_heuristic(flat, (80.0, 60.0), keep).failure == "no_boundary"
    scene = SCENES[1]
    seeds = _palm_seeds(scene.hand_pose, VisionParams())
    huge = override(VisionParams(), {"min_hull_area_px2": 1e9})
    assert run_heuristic(scene.image, seeds, huge).failure == "degenerate_hull"


def test_occluded_object() -> None:
    """Something without a uniform region (a 3 px black/white checker) covers the object and
    the seeds: the fill cannot grow, no estimate."""
    verts = regular_polygon(4, 0.10, centre=(0.0, 0.05))
    scene = make_frame(verts, seed=9)
    img = scene.image.copy()
    px = to_px(verts)
    u0, v0 = px.min(axis=0).astype(int) - 2
    u1, v1 = px.max(axis=0).astype(int) + 2
    yy, xx = np.mgrid[v0:v1, u0:u1]
    img[v0:v1, u0:u1] = (((yy // 3 + xx // 3) % 2) * 255).astype(np.uint8)[:, :, None]
    res = run_heuristic(img, _palm_seeds(scene.hand_pose, VisionParams()))
    assert res.failure == "occluded"
    # the same frame without the cover is fine
    assert run_heuristic(scene.image, _palm_seeds(scene.hand_pose, VisionParams())).ok


def test_pixel_parameters_scale_with_width() -> None:
    p = VisionParams()
    s1280 = p.scaled(1280)
    s640 = p.scaled(640)
    assert (s1280.stride, s1280.seed_radius) == (8, 16.0)  # DESIGN §7 reference values
    assert (s640.stride, s640.seed_radius) == (4, 8.0)
    assert p.scaled(320).stride == 2


def test_bad_image_and_params_raise_vision_error() -> None:
    with pytest.raises(VisionError, match="uint8"):
        run_heuristic(np.zeros((10, 10, 3), dtype=float), (5.0, 5.0))
    with pytest.raises(VisionError, match="H×W×3"):
        run_heuristic(np.zeros((10, 10), dtype=np.uint8), (5.0, 5.0))
    with pytest.raises(VisionError, match="color_distance"):
        VisionEstimator(VisionParams(color_distance=0.0))
    est = VisionEstimator()
    with pytest.raises(VisionError, match="camera"):
        est.update(FrameSample(SCENES[0].image))
