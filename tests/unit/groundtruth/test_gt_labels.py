"""GT labels: contact geometry cases, slip directions, and the justification of the defaults."""

from __future__ import annotations

import numpy as np
import pytest

from ccr_replay.groundtruth import LabelParams, SmootherParams, compute_labels, smooth_poses
from ccr_replay.model import regular_polygon

SQUARE = regular_polygon(4, 0.1)  # 10 cm square, centroid origin, faces axis-aligned


def _rot(th):
    return np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])


def _one(obj, vel=(0, 0, 0), hand=(np.nan, np.nan, np.nan), hvel=(0, 0, 0), **kw):
    df = compute_labels(np.array([0.0]), np.array([obj], float), np.array([vel], float),
                        np.array([hand], float), np.array([hvel], float), SQUARE,
                        LabelParams(h_ground=0.0, **kw))
    return df.iloc[0]


def test_ground_flush_point_none():
    # regular_polygon's orientation: find the rotation that puts a face down, then place it
    verts = SQUARE.vertices
    low = np.min(verts[:, 1])
    flat = _one((0.0, -low, 0.0))
    assert flat.ground_geometry == "flush" and flat.ground_mode == "stick"
    # pivoted 5° about a bottom vertex: one vertex on the ground
    th = np.radians(5)
    v = verts @ _rot(th).T
    tilt = _one((0.0, -np.min(v[:, 1]), th))
    assert tilt.ground_geometry == "point"
    # lifted by 5 mm: no ground contact
    assert _one((0.0, -low + 0.005, 0.0)).ground_geometry == "none"
    # 0.3° tilt: the far vertex is 0.5 mm up, within the 1 mm flush margin → still flush
    th = np.radians(0.3)
    v = verts @ _rot(th).T
    assert _one((0.0, -np.min(v[:, 1]), th)).ground_geometry == "flush"


def test_slip_directions_ground_and_hand():
    low = np.min(SQUARE.vertices[:, 1])
    top = np.max(SQUARE.vertices[:, 1])
    y_o = -low
    hand = (0.01, y_o + top, 0.0)  # palm flush on the top face, θ_h = 0 (faces down)
    # object slides +x at 5 mm/s, hand moves with it: ground slide_positive, hand stick
    r = _one((0.0, y_o, 0.0), vel=(0.005, 0, 0), hand=hand, hvel=(0.005, 0, 0))
    assert r.ground_mode == "slide_positive" and r.hand_geometry == "flush"
    assert r.hand_mode == "stick"
    assert r.s_hand == pytest.approx(0.01)
    # hand slides along -t_h over a still object: hand slide_negative, ground stick
    r = _one((0.0, y_o, 0.0), hand=hand, hvel=(-0.005, 0, 0))
    assert r.hand_mode == "slide_negative" and r.ground_mode == "stick"
    # pivot about the lowest vertex (ω = 0.05 rad/s): that material point is still
    w = 0.05
    th = np.radians(2)
    v = SQUARE.vertices @ _rot(th).T
    rel = v[np.argmin(v[:, 1])]  # pivot vertex relative to the centroid
    v_o = np.array([w * rel[1], -w * rel[0]])  # v_o = −ω × rel, ω × r = ω (−r_y, r_x)
    r = _one((0.0, -np.min(v[:, 1]), th), vel=(v_o[0], v_o[1], w))
    assert r.ground_geometry == "point" and r.ground_mode == "stick"


def test_hand_point_contact_and_walls():
    low = np.min(SQUARE.vertices[:, 1])
    top = np.max(SQUARE.vertices[:, 1])
    th = np.radians(20)  # palm tilted 20° resting on the top-left vertex
    v = np.add(SQUARE.vertices, (0.0, -low))
    tl = v[np.argmin(v[:, 0] - v[:, 1])]
    # TCP 2 cm along the palm from the vertex: the vertex is on the palm line
    hand = (tl[0] + 0.02 * np.cos(th), tl[1] + 0.02 * np.sin(th), th)
    r = _one((0.0, -low, 0.0), hand=hand)
    assert r.hand_geometry == "point"
    # walls: right wall 1 mm from the right face → flush; left wall far → none
    xr = np.max(SQUARE.vertices[:, 0]) + 0.001
    r = _one((0.0, -low, 0.0), wall_right_x=xr, wall_left_x=-0.5)
    assert r.wall_right_geometry == "flush" and r.wall_left_geometry == "none"
    r = _one((0.0, -low, 0.0), vel=(0, 0.004, 0), wall_right_x=xr)
    assert r.wall_right_mode == "slide_positive"
    assert top > 0  # the square has a top face (sanity of the fixture geometry)


def test_unknown_when_no_pose():
    df = compute_labels(np.array([0.0]), np.full((1, 3), np.nan), np.full((1, 3), np.nan),
                        np.full((1, 3), np.nan), np.full((1, 3), np.nan), SQUARE, LabelParams())
    assert df.ground_mode.iloc[0] == "unknown" and df.hand_geometry.iloc[0] == "unknown"


def _contact_speed(t, truth, rng, sigma_xy, sigma_th, r):
    z = truth + rng.normal(0, [sigma_xy, sigma_xy, sigma_th], size=truth.shape)
    s = smooth_poses(t, z, SmootherParams())
    # material-point speed at a contact r [m] from the centroid (worst case: ω ⟂ r)
    return np.abs(s.velocity[:, 0]) + r * np.abs(s.velocity[:, 2])


def test_slip_threshold_default_is_justified_by_the_gt_noise():
    """Why LabelParams.slip_speed = 2 mm/s (and SmootherParams' noise model).

    Per-frame GT noise measured on MuJoCo camera logs (tri25 dev log, calibrated extrinsics):
    position p95 ≈ 0.13 mm, θ_o p95 ≈ 0.09° → σ ≈ 0.08 mm, 0.05°; we use 1.5× that. A
    contact 7 cm from the centroid (the largest library shapes) is the worst case.
    """
    rng = np.random.default_rng(0)
    t = np.arange(0, 20, 1 / 30)
    thr = LabelParams().slip_speed
    # (a) a static object: the smoothed contact speed stays far below the threshold
    still = np.zeros((len(t), 3))
    v = _contact_speed(t, still, rng, 1.2e-4, np.radians(0.075), 0.07)
    # measured 1.1 mm/s; the threshold keeps a 25 % margin over it
    assert np.percentile(v, 99.9) < 0.75 * thr
    # (b) the slowest commanded slide (10 mm in 2.6 s ≈ 3.8 mm/s) is labelled a slide from
    #     within the 0.15 s transition window after it starts
    x = 0.0038 * np.clip(t - 5.0, 0, 2.6)
    slide = np.column_stack([x, np.zeros_like(t), np.zeros_like(t)])
    s = smooth_poses(t, slide + rng.normal(0, [1.2e-4, 1.2e-4, np.radians(0.075)],
                                          size=slide.shape))
    during = (t > 5.15) & (t < 7.45)
    assert np.mean(s.velocity[during, 0] > thr) > 0.99
    outside = (t < 4.85) | (t > 7.75)
    assert np.mean(np.abs(s.velocity[outside, 0]) < thr) > 0.99
