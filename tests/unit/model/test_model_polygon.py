"""ConvexPolygon: hand-computed geometry and the documented validation rules."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ccr_replay.model import ConvexPolygon, ModelError, regular_polygon

TOL = 1e-12  # exact arithmetic on small numbers


def test_square_properties_and_recentring():
    p = ConvexPolygon.from_vertices([[1, 1], [3, 1], [3, 3], [1, 3]])
    np.testing.assert_allclose(p.centring_offset, [2, 2], atol=TOL)
    np.testing.assert_allclose(p.vertices, [[-1, -1], [1, -1], [1, 1], [-1, 1]], atol=TOL)
    assert p.area == pytest.approx(4.0, abs=TOL)
    assert p.perimeter == pytest.approx(8.0, abs=TOL)
    np.testing.assert_allclose(p.normals, [[0, -1], [1, 0], [0, 1], [-1, 0]], atol=TOL)
    np.testing.assert_allclose(p.phi, [-math.pi / 2, 0, math.pi / 2, math.pi], atol=TOL)
    np.testing.assert_allclose(p.d, [1, 1, 1, 1], atol=TOL)
    np.testing.assert_allclose(p.centroid, [0, 0], atol=TOL)
    # rotated by 90° and moved to (1, 0): vertex 0 (−1, −1) → (1 + 1, −1)
    np.testing.assert_allclose(p.world_vertices((1, 0, math.pi / 2))[0], [2, -1], atol=TOL)
    assert p.contains([[0, 0]], margin=0.5).all()
    assert not p.contains([[0.9, 0]], margin=0.5).any()
    assert p.face_most_opposite([0, -1]) == 2  # a palm pushing down touches the top face


def test_triangle_centroid_and_no_recentre():
    p = ConvexPolygon.from_vertices([[0, 0], [3, 0], [0, 3]], recentre=False)
    assert p.area == pytest.approx(4.5, abs=TOL)
    np.testing.assert_allclose(p.centroid, [1, 1], atol=TOL)


def test_clockwise_is_fixed_keeping_first_vertex():
    p = ConvexPolygon.from_vertices([[0, 0], [0, 1], [1, 1], [1, 0]], recentre=False)
    np.testing.assert_allclose(p.vertices, [[0, 0], [1, 0], [1, 1], [0, 1]], atol=TOL)
    assert p.area > 0


@pytest.mark.parametrize(
    ("vertices", "message"),
    [
        ([[0, 0], [2, 0], [1, 0.5], [2, 2], [0, 2]], "not convex at vertex 2"),
        ([[0, 0], [1, 0], [1, 0], [0, 1]], "repeated"),
        ([[0, 0], [1, 0], [2, 0], [1, 1]], "collinear"),
        ([[0, 0], [1, 0]], "at least 3"),
        ([[0, 0], [1, float("nan")], [0, 1]], "NaN"),
        ([[0, 0], [1, 1], [2, 2]], "zero area|collinear"),
        # pentagram: every turn is a left turn, but it winds twice
        ([[math.cos(a), math.sin(a)] for a in np.arange(5) * 4 * math.pi / 5], "self-inter"),
    ],
)
def test_bad_vertex_lists_are_refused(vertices, message):
    with pytest.raises(ModelError, match=message):
        ConvexPolygon.from_vertices(vertices, name="myshape.json")


def test_regular_triangle_appd():
    b = 0.13
    p = regular_polygon(3, b)
    np.testing.assert_allclose(p.face_lengths, [b] * 3, atol=1e-12)
    assert p.area == pytest.approx(math.sqrt(3) / 4 * b * b, rel=1e-12)
    np.testing.assert_allclose(p.normals[0], [0, -1], atol=1e-12)
    np.testing.assert_allclose(p.d, [b / (2 * math.sqrt(3))] * 3, atol=1e-12)  # inradius


@st.composite
def convex_lists(draw):
    n = draw(st.integers(3, 9))
    angles = sorted(
        draw(
            st.lists(
                st.floats(0, 2 * math.pi, exclude_max=True), min_size=n, max_size=n, unique=True
            )
        )
    )
    gaps = np.diff(np.r_[angles, angles[0] + 2 * math.pi])
    if gaps.min() < 0.05 or gaps.max() > math.pi - 0.05:
        angles = list(np.arange(n) * 2 * math.pi / n)
    a, b = draw(st.floats(0.03, 0.2)), draw(st.floats(0.03, 0.2))
    cx, cy = draw(st.floats(-1, 1)), draw(st.floats(-1, 1))
    pts = [[cx + a * math.cos(t), cy + b * math.sin(t)] for t in angles]
    if draw(st.booleans()):
        pts = pts[::-1]
    return pts


@settings(max_examples=60, deadline=None)
@given(convex_lists())
def test_valid_polygons_are_ccw_centred_and_supported(pts):
    p = ConvexPolygon.from_vertices(pts)
    assert p.area > 0
    np.testing.assert_allclose(p.centroid, [0, 0], atol=1e-12)
    assert np.all(p.d > 0)
    # every vertex lies on or inside every face line
    assert np.all(p.vertices @ p.normals.T <= p.d + 1e-12)
    np.testing.assert_allclose(np.linalg.norm(p.normals, axis=1), 1.0, atol=1e-12)
