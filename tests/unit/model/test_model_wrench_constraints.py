"""Wrench constraint rows: hand-computed rows (App. D), closed-form cone membership."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ccr_replay.model import (
    GRAVITY,
    WrenchConstraints,
    appd_constraints,
    basic_contact_rows,
    gravity_terms,
    ground_flush_torque_rows,
    ground_friction_rows,
    hand_friction_rows,
    hand_point_contact_row,
    hand_to_world_wrench,
    hand_torque_rows,
    max_normal_force_row,
    pivot_configuration,
    regular_polygon,
)
from ccr_replay.model.feasibility import FeasibilityParams

TOL = 1e-12  # row coefficients are exact expressions of O(1) numbers


def test_hand_friction_rows_app_d():
    right, left = hand_friction_rows(0.5)
    assert right.coeffs == (-0.5, 1.0, 0.0) and right.bound == 0.0  # D.4
    assert left.coeffs == (-0.5, -1.0, 0.0)  # D.5
    assert (right.motion, left.motion) == ("hand_slide_right", "hand_slide_left")


@pytest.mark.parametrize("theta", [0.0, 0.4, -0.9])
def test_ground_friction_rows_match_d18_d19(theta):
    mu, m = 0.3, 0.22
    right, left = ground_friction_rows(mu, m, theta)
    c, s = math.cos(theta), math.sin(theta)
    # D.18 / D.19 typed from the thesis
    np.testing.assert_allclose(right.coeffs, [-mu * c + s, mu * s + c, 0], atol=TOL)
    np.testing.assert_allclose(left.coeffs, [-mu * c - s, mu * s - c, 0], atol=TOL)
    assert right.bound == pytest.approx(mu * m * GRAVITY, abs=TOL)
    assert (right.motion, left.motion) == ("object_slide_right", "object_slide_left")


def test_torque_rows_hand_values():
    rows = WrenchConstraints.of(hand_torque_rows(0.05, (-0.02, 0.08)))
    assert rows.labels == [
        "hand_flush_left",
        "hand_flush_right",
        "hand_overhang_left",
        "hand_overhang_right",
    ]
    # c = −τ/F_n: τ = 0.1 → c = −0.01 inside [−0.02, 0.05]; τ = 0.3 → c = −0.03 outside
    assert rows.satisfied([10.0, 0.0, 0.1])
    viol = rows.residuals([10.0, 0.0, 0.3]) > 0
    assert [r.label for r, v in zip(rows, viol, strict=True) if v] == ["hand_overhang_left"]
    assert rows.rows[2].motion == "hand_pivot_left"
    pc = hand_point_contact_row(0.02)
    assert pc.kind == "eq" and pc.value([10.0, 0.0, -0.2]) == pytest.approx(0.0, abs=TOL)


def test_appd_rows_match_d31_d32_d36():
    b = 0.13
    d = b * math.sqrt(3) / 2  # height of the triangle
    l = 2 * d / 3  # ground vertex → centroid
    m = 0.22
    poly = regular_polygon(3, b)
    for theta, s in ((0.0, 0.0), (0.3, 0.01), (-0.5, -0.02)):
        cfg = pivot_configuration(poly, theta, s)
        rows = {r.label: r for r in appd_constraints(poly, m, cfg, FeasibilityParams())}
        np.testing.assert_allclose(
            rows["hand_overhang_left"].coeffs, [-(0.5 * b + s), 0, 1], atol=1e-12
        )  # D.31
        np.testing.assert_allclose(
            rows["hand_overhang_right"].coeffs, [-(0.5 * b - s), 0, -1], atol=1e-12
        )  # D.32
        eq = rows["ground_torque_balance"]
        np.testing.assert_allclose(eq.coeffs, [-s, -d, 1], atol=1e-12)  # D.36
        assert eq.bound == pytest.approx(-m * GRAVITY * l * math.sin(theta), abs=1e-12)
        assert eq.kind == "eq"


def test_ground_flush_torque_rows_hand_values():
    hand = (0.0, 0.1, 0.0)
    left, right = (-0.05, 0.0), (0.05, 0.0)
    rows = WrenchConstraints.of(ground_flush_torque_rows(hand, left, right))
    # pushing straight down through the middle: τ_A = 0.5 ≥ 0, τ_B = −0.5 ≤ 0
    np.testing.assert_allclose(rows.residuals([10.0, 0.0, 0.0]), [-0.5, -0.5], atol=TOL)
    # the same 10 N applied at x = 0.07 (beyond the right end): τ about the TCP = −0.7
    r = rows.residuals([10.0, 0.0, -0.7])
    assert r[0] > 0 and r[1] < 0
    assert rows.rows[0].motion == "ground_pivot_right"


def test_gravity_terms_and_basic_rows():
    m, lv = 0.3, 0.06
    alpha, beta = gravity_terms([0.0, -lv], [0.0, 0.0], m)
    assert alpha == pytest.approx(0.0, abs=TOL) and beta == pytest.approx(m * GRAVITY * lv)
    # direct: COM at R(θ)(0, lv) from the vertex, torque of (0, −mg) about the vertex
    th = 0.4
    r = np.array([-math.sin(th) * lv, math.cos(th) * lv])
    # r × (0, −mg) = −mg r_x
    assert alpha * math.cos(th) + beta * math.sin(th) == pytest.approx(-r[0] * m * GRAVITY)
    hand, ground = basic_contact_rows(0.0)
    assert hand.coeffs == (-1.0, 0.0, 0.0)
    np.testing.assert_allclose(ground.coeffs, [-1.0, 0.0, 0.0], atol=TOL)  # 2.65: −F_hy ≥ 0
    assert max_normal_force_row(30.0).value([31.0, 0, 0]) == pytest.approx(1.0)


wrench = st.tuples(st.floats(-30, 30), st.floats(-30, 30), st.floats(-2, 2))


@settings(max_examples=150, deadline=None)
@given(wrench, st.floats(0.0, 1.5))
def test_hand_cone_rows_equal_closed_form(w, mu):
    rows = WrenchConstraints.of(hand_friction_rows(mu))
    f_n, f_t, _ = w
    margin = mu * f_n - abs(f_t)
    if abs(margin) < 1e-9:
        return
    assert rows.satisfied(w, tol=0.0) == (margin > 0)


@settings(max_examples=150, deadline=None)
@given(
    wrench, st.floats(0.0, 1.5), st.floats(0.05, 1.0), st.floats(-1.2, 1.2), st.floats(-0.3, 0.3)
)
def test_ground_cone_rows_equal_closed_form(w, mu, m, theta_h, gamma):
    rows = WrenchConstraints.of(ground_friction_rows(mu, m, theta_h, ground_angle=gamma))
    f_x, f_y, _ = hand_to_world_wrench(w, theta_h)
    # ground force on the object: F_g = −F_h + m g ĵ; Coulomb: |F_g·t̂_g| ≤ μ F_g·n̂_g
    t_g = np.array([math.cos(gamma), math.sin(gamma)])
    n_g = np.array([-t_g[1], t_g[0]])
    f_g = -np.array([f_x, f_y]) + np.array([0.0, m * GRAVITY])
    margin = mu * (f_g @ n_g) - abs(f_g @ t_g)
    if abs(margin) < 1e-9:
        return
    assert rows.satisfied(w, tol=0.0) == (margin > 0)
    # horizontal ground: the DESIGN §6 form |F_x| ≤ μ (m g − F_y)
    if gamma == 0.0:
        assert (abs(f_x) < mu * (m * GRAVITY - f_y)) == (margin > 0)


@settings(max_examples=150, deadline=None)
@given(wrench, st.floats(0.01, 0.08))
def test_torque_cone_rows_equal_closed_form(w, l):
    rows = WrenchConstraints.of(hand_torque_rows(l))
    f_n, _, tau = w
    margin = l * f_n - abs(tau)
    if abs(margin) < 1e-9:
        return
    assert rows.satisfied(w, tol=0.0) == (margin > 0)


@settings(max_examples=60, deadline=None)
@given(wrench, st.floats(-3, 3))
def test_rows_in_world_frame_are_the_same_constraints(w, theta_h):
    rows = WrenchConstraints.of(
        hand_friction_rows(0.4), ground_friction_rows(0.6, 0.3, theta_h), hand_torque_rows(0.05)
    )
    A_p, b = rows.in_world(theta_h)
    w_p = hand_to_world_wrench(w, theta_h)
    np.testing.assert_allclose(A_p @ w_p - b, rows.residuals(w), atol=1e-9)
