"""Hand and ground cones, hand-computed cases (thesis eq. 3.1, §3.1; DESIGN §6)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ccr_replay.friction import (
    GroundConeEstimator,
    GroundConeParams,
    HandConeEstimator,
    HandConeParams,
    hand_cone_rows,
    hand_theta_measurement,
    prior_ground_rows,
    split_ground_rows,
    true_ground_cone_rows,
)
from ccr_replay.model.hull import clip_polygon, polygon_area


def test_theta_measurement_eq_3_1() -> None:
    # F_n = 7, F_t = −4, ε = 3: atan(4/10)
    assert hand_theta_measurement(7.0, -4.0, 3.0) == pytest.approx(math.atan(0.4), abs=1e-15)
    # F_n + ε < 0 (pulling): atan2 > π/2 → capped at π/2
    assert hand_theta_measurement(-5.0, 1.0, 3.0) == pytest.approx(math.pi / 2, abs=1e-15)
    # ε keeps tiny wrenches from producing large angles
    assert hand_theta_measurement(0.0, 0.3, 3.0) == pytest.approx(math.atan(0.1), abs=1e-15)


def test_hand_rows_unit_normals_and_sides() -> None:
    a, b = hand_cone_rows(1.0)
    r = math.sqrt(0.5)
    np.testing.assert_allclose(a, [[-r, r, 0.0], [-r, -r, 0.0]], atol=1e-15)
    np.testing.assert_allclose(b, [0.0, 0.0])
    # F_t = +μ F_n is on the slide_positive boundary, F_t = −μ F_n on slide_negative
    w = np.array([10.0, 10.0, 0.0])
    assert a[0] @ w == pytest.approx(0.0, abs=1e-12)
    assert a[1] @ w < 0
    assert np.allclose(np.linalg.norm(a[:, :2], axis=1), 1.0)


def test_hand_cone_prior_until_trusted_then_conservative() -> None:
    est = HandConeEstimator(HandConeParams())
    assert est.mu == 0.1 and not est.trusted  # prior before data
    rng = np.random.default_rng(0)
    mu_true = 0.5
    fn = rng.uniform(5, 25, 6000)
    ft = rng.uniform(-1, 1, 6000) * mu_true * fn  # inside the true cone, up to its boundary
    for k in range(6000):
        est.add(fn[k], ft[k])
        if k == 5:
            # six samples in: still the prior (θ ≤ atan 0.1 — the filter has barely moved)
            assert not est.trusted and est.mu == 0.1
    assert est.trusted
    # ε makes every θ_meas < atan(μ_true): the estimate can never exceed the truth...
    assert est.mu < mu_true
    # ...and with samples up to the boundary it gets close: at F_n = 25, atan(12.5/28) ≈ 0.446
    assert est.mu > 0.7 * mu_true


def test_split_ground_rows_angle_bands() -> None:
    deg = np.array([30.0, 85.0, 95.0, 150.0, 200.0, 330.0, 79.0, 101.0])
    n = np.column_stack([np.cos(np.radians(deg)), np.sin(np.radians(deg))])
    b = np.arange(len(deg), dtype=float)
    (ap, bp), (an, bn), (al, bl) = split_ground_rows(n, b, math.radians(10.0))
    assert an.shape == (2, 3) and al.shape == (2, 3)
    # (0°, 80°) → slides +x; (100°, 180°) → slides −x; 80°..100° lift-off; the rest dropped
    assert sorted(bp.tolist()) == [0.0, 6.0]
    assert sorted(bn.tolist()) == [3.0, 7.0]
    assert sorted(bl.tolist()) == [1.0, 2.0]
    assert ap.shape == (2, 3) and np.all(ap[:, 2] == 0)


def test_prior_ground_rows_hand_computed() -> None:
    (ap, bp), (an, bn), (al, bl) = prior_ground_rows(0.3)
    assert bp.tolist() == bn.tolist() == bl.tolist() == [0.0]  # all through the origin
    k = 1 / math.hypot(1, 0.3)
    np.testing.assert_allclose(ap, [[k, 0.3 * k, 0]], atol=1e-15)
    np.testing.assert_allclose(an, [[-k, 0.3 * k, 0]], atol=1e-15)
    np.testing.assert_allclose(al, [[0, 1, 0]])
    # pressing down 10 N with 3 N sideways is on the boundary |F_x| = 0.3·(−F_y)
    assert ap[0] @ [3.0, -10.0, 0] == pytest.approx(0.0, abs=1e-12)


def _ground_stream(rng, n: int, mu_g: float, weight: float) -> np.ndarray:
    """Hand forces in the true ground cone |F_x| ≤ μ_g (W − F_y), pressing 3..25 N, with
    phases on both sliding boundaries (as when the object is pushed left and right)."""
    fy = -rng.uniform(3, 25, n)
    frac = rng.uniform(-1, 1, n)
    frac[: n // 3] = 1.0  # slides +x: on the boundary
    frac[n // 3 : 2 * n // 3] = -1.0
    fx = frac * mu_g * (weight - fy)
    return np.column_stack([fx, fy]) + rng.normal(0, 0.05, (n, 2))


def test_ground_cone_polygon_inside_true_cone_and_split() -> None:
    rng = np.random.default_rng(2)
    mu_g, weight = 0.6, 3.0
    pts = _ground_stream(rng, 6000, mu_g, weight)[rng.permutation(6000)]
    est = GroundConeEstimator(GroundConeParams())
    assert est.cone.polygon is None and est.cone.from_prior == (True, True, True)
    rebuilds = sum(est.add(x, y) for x, y in pts)
    assert rebuilds == 60  # every 100 fed samples
    cone = est.cone
    assert cone.polygon is not None and cone.from_prior[:2] == (False, False)
    a, b = true_ground_cone_rows(mu_g, weight)
    area = polygon_area(cone.polygon)
    inside = polygon_area(clip_polygon(cone.polygon, a, b))
    # noise σ = 0.05 N against a ~20×30 N polygon: at most a sliver may stick out
    assert inside / area > 0.98
    # the side rows recover μ_g: row (1, μ)/‖·‖ → μ = a_y/a_x
    mu_pos = cone.a_pos[:, 1] / cone.a_pos[:, 0]
    mu_neg = cone.a_neg[:, 1] / -cone.a_neg[:, 0]
    assert np.any(np.abs(mu_pos - mu_g) < 0.05) and np.any(np.abs(mu_neg - mu_g) < 0.05)
    # a stick sample well inside is far from both side rows; a boundary sample is not
    sp, sn, _ = cone.slack(0.0, -10.0)
    assert sp < -3 and sn < -3
    sp, sn, _ = cone.slack(mu_g * (weight + 10.0), -10.0)
    assert sp > -1.0


def test_ground_rebuild_failure_keeps_previous_cone() -> None:
    est = GroundConeEstimator(GroundConeParams(rebuild_every=1))
    before = est.cone
    est.add(0.0, -5.0)  # one sample: no bounded polygon yet
    assert est.cone is before
