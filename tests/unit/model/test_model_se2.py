"""SE(2) helpers against hand-computed values, plus group-law properties."""

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from ccr_replay.model import (
    ModelError,
    compose,
    interpolate,
    interpolate_poses,
    invert,
    rot,
    se2_exp,
    se2_log,
    transform_points,
    wrap_angle,
)

# Pure float arithmetic on O(1) numbers: 1e-12 is ~10^4 ulps, far below any real error.
TOL = 1e-12

coord = st.floats(-2.0, 2.0, allow_nan=False)
angle = st.floats(-3.0 * math.pi, 3.0 * math.pi, allow_nan=False)
poses = st.tuples(coord, coord, angle)


def test_wrap_angle_half_open_interval():
    assert wrap_angle(-math.pi) == pytest.approx(math.pi, abs=TOL)
    assert wrap_angle(math.pi) == pytest.approx(math.pi, abs=TOL)
    assert wrap_angle(3 * math.pi) == pytest.approx(math.pi, abs=TOL)
    assert wrap_angle(-1.5 * math.pi) == pytest.approx(0.5 * math.pi, abs=TOL)
    assert wrap_angle(0.5) == pytest.approx(0.5, abs=TOL)
    np.testing.assert_allclose(wrap_angle([2 * math.pi, -0.25]), [0.0, -0.25], atol=TOL)


def test_rot_compose_invert_transform_hand_values():
    np.testing.assert_allclose(rot(math.pi / 2) @ [1.0, 0.0], [0.0, 1.0], atol=TOL)
    np.testing.assert_allclose(
        compose((1, 0, math.pi / 2), (1, 0, 0)), [1, 1, math.pi / 2], atol=TOL
    )
    # R(π/2)^T = [[0, 1], [-1, 0]];  -R^T (1, 2) = (-2, 1)
    np.testing.assert_allclose(invert((1, 2, math.pi / 2)), [-2, 1, -math.pi / 2], atol=TOL)
    np.testing.assert_allclose(transform_points((1, 2, math.pi / 2), [[1, 0]]), [[1, 3]], atol=TOL)


def test_interpolate_hand_values():
    np.testing.assert_allclose(interpolate((0, 0, 0), (2, 0, 0), 0.5), [1, 0, 0], atol=TOL)
    np.testing.assert_allclose(
        interpolate((0, 0, 0), (0, 0, math.pi / 2), 0.5), [0, 0, math.pi / 4], atol=TOL
    )
    # short way round: 3 rad → −3 rad passes through π
    mid = interpolate((0, 0, 3.0), (0, 0, -3.0), 0.5)
    assert abs(wrap_angle(mid[2] - math.pi)) < 1e-12
    # (0,0,0) → (1,1,π/2) is a quarter circle about (0, 1): midpoint at 45°
    s = math.sqrt(0.5)
    np.testing.assert_allclose(
        interpolate((0, 0, 0), (1, 1, math.pi / 2), 0.5), [s, 1 - s, math.pi / 4], atol=1e-12
    )


def test_interpolate_poses_gaps_and_range():
    t = [0.0, 1.0, 3.0]
    p = [[0, 0, 0], [1, 0, 0], [3, 0, 0]]
    out = interpolate_poses(t, p, [-0.1, 0.0, 0.5, 1.0, 2.0, 3.0, 3.5], max_gap=1.5)
    assert np.isnan(out[0]).all() and np.isnan(out[-1]).all()
    np.testing.assert_allclose(out[1], [0, 0, 0], atol=TOL)
    np.testing.assert_allclose(out[2], [0.5, 0, 0], atol=TOL)
    np.testing.assert_allclose(out[3], [1, 0, 0], atol=TOL)
    assert np.isnan(out[4]).all()  # inside the 2 s gap > max_gap
    with pytest.raises(ModelError, match="strictly increasing"):
        interpolate_poses([0.0, 0.0], [[0, 0, 0], [1, 0, 0]], [0.0])


@settings(max_examples=60, deadline=None)
@given(poses, poses)
@example((0.0, 0.0, 0.0), (0.0, 1.0, 5.78e-9))  # tiny angle: cancellation in 1 − cos θ
def test_group_laws(a, b):
    ident = compose(a, invert(a))
    np.testing.assert_allclose(ident, [0, 0, 0], atol=1e-9)
    # (a ∘ b)⁻¹ = b⁻¹ ∘ a⁻¹
    lhs = invert(compose(a, b))
    rhs = compose(invert(b), invert(a))
    np.testing.assert_allclose(lhs[:2], rhs[:2], atol=1e-9)
    assert abs(wrap_angle(lhs[2] - rhs[2])) < 1e-9
    # exp ∘ log = id, and interpolation hits both ends
    e = se2_exp(se2_log(a))
    np.testing.assert_allclose(e[:2], a[:2], atol=1e-9)
    assert abs(wrap_angle(e[2] - a[2])) < 1e-9
    end = interpolate(a, b, 1.0)
    np.testing.assert_allclose(end[:2], b[:2], atol=1e-9)
    assert abs(wrap_angle(end[2] - b[2])) < 1e-9
