"""Time association: interpolation, gaps, angles, SE(2) arcs, clock offset."""

import math

import numpy as np
import pytest

from ccr_replay.metrics import (
    MetricsError,
    associate_angle,
    associate_labels,
    associate_scalar,
    associate_se2,
    estimate_clock_offset,
)


def test_scalar_linear_between_samples_and_exact_at_samples():
    t_gt = [0.0, 0.1, 0.2]
    v_gt = [0.0, 1.0, 3.0]
    out = associate_scalar(t_gt, v_gt, [0.0, 0.05, 0.1, 0.15, 0.2], max_gap=0.15)
    # Hand-computed linear interpolation; float64 arithmetic on short decimals: 1e-12.
    np.testing.assert_allclose(out, [0.0, 0.5, 1.0, 2.0, 3.0], atol=1e-12)


def test_scalar_no_gt_across_gap_nor_outside_range():
    t_gt = [0.0, 0.1, 0.5, 0.6]  # 0.4 s gap between 0.1 and 0.5
    v_gt = [0.0, 1.0, 5.0, 6.0]
    out = associate_scalar(t_gt, v_gt, [-0.01, 0.05, 0.3, 0.55, 0.61], max_gap=0.2)
    assert math.isnan(out[0]) and math.isnan(out[2]) and math.isnan(out[4])
    np.testing.assert_allclose(out[[1, 3]], [0.5, 5.5], atol=1e-12)


def test_clock_offset_shifts_gt_onto_estimate_clock():
    # GT stamped 0.0 happened at estimate time 0.02: value at est time 0.07 is GT's at 0.05.
    out = associate_scalar([0.0, 0.1], [0.0, 1.0], [0.07], max_gap=0.2, clock_offset=0.02)
    np.testing.assert_allclose(out, [0.5], atol=1e-12)


def test_angle_takes_short_arc_through_pi():
    # 3.1 → −3.1 rad is a +0.083 rad step through π, not a −6.2 rad swing through 0.
    out = associate_angle([0.0, 1.0], [3.1, -3.1], [0.5], max_gap=2.0)
    assert abs(abs(out[0]) - math.pi) < 1e-9


def test_se2_interpolation_follows_the_arc_of_a_rotating_body():
    # A body on a rigid arm of radius 1 about the origin: pose (cos a, sin a, a). The geodesic
    # between a = 0 and a = π/2 passes through a = π/4 on the circle, not the chord midpoint.
    poses = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, math.pi / 2]])
    out = associate_se2([0.0, 1.0], poses, [0.5], max_gap=2.0)
    c = math.cos(math.pi / 4)
    np.testing.assert_allclose(out[0], [c, c, math.pi / 4], atol=1e-9)


def test_se2_gap_gives_nan_row():
    poses = np.zeros((3, 3))
    out = associate_se2([0.0, 0.1, 1.0], poses, [0.05, 0.5], max_gap=0.2)
    assert np.all(np.isfinite(out[0])) and np.all(np.isnan(out[1]))


def test_labels_nearest_sample_and_none_across_gap():
    out = associate_labels(
        [0.0, 0.1, 0.2, 1.0], ["stick", "stick", "slide_positive", "none"],
        [0.04, 0.16, 0.6], max_gap=0.15,
    )
    assert list(out) == ["stick", "slide_positive", None]


def test_unsorted_gt_times_refused():
    with pytest.raises(MetricsError, match="sorted"):
        associate_scalar([0.0, 0.2, 0.1], [0, 1, 2], [0.1], max_gap=1.0)


def test_clock_offset_is_recovered():
    rng = np.random.default_rng(0)
    t = np.arange(0.0, 5.0, 0.005)
    true_offset = 0.037
    t_gt = np.arange(0.0, 5.0, 1 / 30)
    v_gt = np.sin(2.0 * t_gt) + 0.3 * np.sin(5.3 * t_gt)
    # The estimate clock sees GT's event at t_gt at t_gt + offset.
    v_est = np.sin(2.0 * (t - true_offset)) + 0.3 * np.sin(5.3 * (t - true_offset))
    v_est += rng.normal(0.0, 0.01, t.size)
    got = estimate_clock_offset(t, v_est, t_gt, v_gt, max_offset=0.1, step=0.002, max_gap=0.1)
    # 2 ms grid refined by a parabola; linear interpolation of a 30 Hz signal biases the cost
    # minimum by well under a millisecond: 1.5 ms is a safe bound.
    assert abs(got - true_offset) < 1.5e-3
