"""Admissible motions (Table 4.1) against hand values, and their first-order consistency
with the active kinematic constraints (2.66–2.80)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ccr_replay.model import (
    ContactConfiguration,
    ModelError,
    SystemState,
    admissible_motions,
    constraint_residuals,
    hand_flush_angle,
    hand_normal,
    hand_tangent,
    object_rotation,
    pivot_configuration,
    regular_polygon,
    sticking_coordinates,
    velocity_constraints,
    wall_icr,
)
from ccr_replay.shapes import load_shape

TOL = 1e-12


def test_hand_values():
    m = object_rotation((0.0, 0.2, 0.0), (0.0, 0.1, 0.0), (0.0, 0.0))
    np.testing.assert_allclose(m.hand, [-0.2, 0.0, 1.0], atol=TOL)  # ê_Z × (0, 0.2) = (−0.2, 0)
    np.testing.assert_allclose(m.object, [-0.1, 0.0, 1.0], atol=TOL)
    np.testing.assert_allclose(wall_icr((0.1, 0.0), (0.2, 0.05)), [0.1, 0.05], atol=TOL)
    assert hand_flush_angle(math.pi, -math.pi / 2) == pytest.approx(0.0, abs=TOL)
    with pytest.raises(ModelError, match="ground_geometry"):
        ContactConfiguration(ground_geometry="edge")


def _appd_state(poly, theta, s):
    cfg = pivot_configuration(poly, theta, s)
    state = SystemState(tuple(cfg.object_pose), tuple(cfg.hand_pose))
    return cfg, state


def _changes(cfg, poly, state, motion, eps):
    s1 = state.displaced(motion.object, motion.hand, eps)
    r0, r1 = constraint_residuals(cfg, poly, state), constraint_residuals(cfg, poly, s1)
    k0, k1 = sticking_coordinates(cfg, poly, state), sticking_coordinates(cfg, poly, s1)
    hol = max((abs(r1[k] - r0[k]) for k in r0), default=0.0)
    stick = max((abs(k1[k] - k0[k]) for k in k0), default=0.0)
    return hol, stick


def _check_first_order(cfg, poly, state, motions):
    assert motions, "configuration should admit motions"
    for m in motions:
        for eps in (1e-3, 1e-4):
            hol, stick = _changes(cfg, poly, state, m, eps)
            # Euler steps of a rigid motion err by ~ω²r ε²/2 (r ≲ 0.3 m) → ≤ ε²; a first-order
            # violation would be ~0.05·ε, i.e. 50× (ε = 1e-3) to 500× (ε = 1e-4) larger.
            assert hol <= eps**2, (m.name, eps, hol)
            assert stick <= eps**2, (m.name, eps, stick)
        J, _ = velocity_constraints(cfg, poly, state)
        np.testing.assert_allclose(J @ np.r_[m.object, m.hand], 0.0, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(
    st.sampled_from(["appd_triangle", "square", "pentagon", "rectangle"]),
    st.floats(-0.6, 0.6),
    st.floats(-0.03, 0.03),
    st.booleans(),
    st.booleans(),
)
def test_pivot_configurations_first_order(name, theta, s, ground_slides, hand_slides):
    poly = load_shape(name).polygon
    pc, state = _appd_state(poly, theta, s)
    cfg = ContactConfiguration(
        hand_geometry="flush",
        hand_face=pc.hand_face,
        hand_mode="slide" if hand_slides else "stick",
        ground_geometry="point",
        ground_vertices=(pc.ground_vertex,),
        ground_mode="slide" if ground_slides else "stick",
    )
    res = constraint_residuals(cfg, poly, state)
    assert max(abs(v) for v in res.values()) < 1e-12  # the state satisfies the configuration
    motions = admissible_motions(cfg, poly, state)
    names = {m.name for m in motions}
    assert "object_rotation" in names
    assert ("object_translate_right" in names) == ground_slides
    assert ("hand_translate_left" in names) == hand_slides
    _check_first_order(cfg, poly, state, motions)


def test_non_admissible_direction_breaks_a_constraint_to_first_order():
    poly = regular_polygon(3, 0.13)
    pc, state = _appd_state(poly, 0.2, 0.01)
    cfg = ContactConfiguration(hand_face=pc.hand_face, ground_vertices=(pc.ground_vertex,))
    # hand sliding while the configuration says "stick": the hand-stick coordinate changes by ε
    slide = next(
        m
        for m in admissible_motions(
            ContactConfiguration(
                hand_face=pc.hand_face, hand_mode="slide", ground_vertices=(pc.ground_vertex,)
            ),
            poly,
            state,
        )
        if m.name == "hand_translate_right"
    )
    _, stick = _changes(cfg, poly, state, slide, 1e-4)
    assert stick == pytest.approx(1e-4, rel=1e-6)


@settings(max_examples=30, deadline=None)
@given(st.floats(-1.2, 1.2), st.floats(-0.04, 0.04))
def test_hand_point_contact_and_flush_ground(theta_h, c):
    """Object-point/hand-line contact (2.73, 2.79) on a square resting flush and sliding."""
    poly = load_shape("square").polygon
    state0 = SystemState((0.0, 0.045, 0.0), (0.0, 0.0, 0.0))
    top = int(np.argmax(poly.world_vertices(state0.object_pose)[:, 1]))
    v_top = poly.world_vertices(state0.object_pose)[top]
    t_h = hand_tangent(theta_h)
    n_h = hand_normal(theta_h)
    if n_h[1] > -0.2:  # palm must face downwards onto the vertex
        return
    r_h = v_top - c * t_h
    state = SystemState(state0.object_pose, (r_h[0], r_h[1], theta_h))
    cfg = ContactConfiguration(
        hand_geometry="point",
        hand_vertex=top,
        hand_mode="slide",
        ground_geometry="flush",
        ground_vertices=(0, 1),
        ground_mode="slide",
    )
    assert max(abs(v) for v in constraint_residuals(cfg, poly, state).values()) < 1e-12
    motions = admissible_motions(cfg, poly, state)
    assert {m.name for m in motions} == {
        "object_translate_left",
        "object_translate_right",
        "hand_translate_left",
        "hand_translate_right",
        "hand_relative_rotation",
    }
    _check_first_order(cfg, poly, state, motions)


@settings(max_examples=30, deadline=None)
@given(st.floats(0.15, 0.6))
def test_wall_rotation_about_icr(theta_o):
    """Rectangle in a ground/right-wall corner (§5.2 a): one rotation about the ICR (2.80)."""
    poly = load_shape("rectangle").polygon
    vw = poly.world_vertices((0.0, 0.0, theta_o))
    g = int(np.argmin(vw[:, 1]))
    w = int(np.argmax(vw[:, 0]))
    r_o = np.array([0.0, -vw[g, 1]])
    wall_x = float(vw[w, 0] + r_o[0])
    # palm flush on the face most opposite to "down"
    face = poly.face_most_opposite(np.array([math.sin(-theta_o), -math.cos(-theta_o)]))
    theta_h = hand_flush_angle(theta_o, float(poly.phi[face]))
    a, b = poly.world_vertices((r_o[0], r_o[1], theta_o))[[face, (face + 1) % poly.n]]
    r_h = 0.5 * (a + b)
    state = SystemState((r_o[0], r_o[1], theta_o), (r_h[0], r_h[1], theta_h), 0.0, wall_x)
    cfg = ContactConfiguration(
        hand_face=face,
        ground_vertices=(g,),
        ground_mode="slide",
        wall="right",
        wall_vertex=w,
        wall_mode="slide",
    )
    assert max(abs(v) for v in constraint_residuals(cfg, poly, state).values()) < 1e-12
    motions = admissible_motions(cfg, poly, state)
    assert [m.name for m in motions] == ["object_rotation_wall"]
    _check_first_order(cfg, poly, state, motions)


def test_configuration_wrench_constraints_contain_app_d_rows():
    from ccr_replay.model import (
        FeasibilityParams,
        appd_constraints,
        configuration_wrench_constraints,
    )

    tri = load_shape("appd_triangle")
    pc, state = _appd_state(tri.polygon, 0.25, 0.012)
    cfg = ContactConfiguration(hand_face=pc.hand_face, ground_vertices=(pc.ground_vertex,))
    rows = configuration_wrench_constraints(
        cfg, tri.polygon, state, 0.3, 0.3, tri.mass, max_normal_force=30.0
    )
    ref = appd_constraints(tri.polygon, tri.mass, pc, FeasibilityParams())
    got = {r.label: r for r in rows}
    for r in ref:
        np.testing.assert_allclose(got[r.label].coeffs, r.coeffs, atol=1e-12, err_msg=r.label)
        assert got[r.label].bound == pytest.approx(r.bound, abs=1e-12)
    assert {"hand_contact", "ground_contact", "max_normal_force"} <= set(got)


def test_configuration_wrench_constraints_box_on_ground():
    """A 0.22 kg, 9 cm square resting flat, palm flush on top (θ_h = 0) at its centre."""
    from ccr_replay.model import configuration_wrench_constraints

    sq = load_shape("square")
    state = SystemState((0.0, 0.045, 0.0), (0.0, 0.09, 0.0))
    top = sq.polygon.face_most_opposite(hand_normal(0.0))
    cfg = ContactConfiguration(hand_face=top, ground_geometry="flush", ground_vertices=(0, 1))
    rows = configuration_wrench_constraints(cfg, sq.polygon, state, 0.5, 0.8, sq.mass)
    assert rows.satisfied([5.0, 0.0, 0.0])  # press straight down: sticks everywhere
    assert not rows.satisfied([5.0, 3.0, 0.0])  # F_t > μ_h F_n: hand slides
    # 20 N pressing 6 cm right of the TCP (τ = −1.2 N·m), 1.5 cm beyond the box's right end:
    # about that end the hand gives −0.3 N·m, gravity +0.045·0.22·9.81 = +0.097 N·m → tips
    bad = {r.label for r, v in zip(rows, rows.residuals([20.0, 0.0, -1.2]), strict=True) if v > 0}
    assert bad == {"hand_flush_right", "hand_overhang_right", "ground_flush_right"}
    # 5 N there (−0.075 N·m) does not overcome the weight: the box stays flush on the ground
    bad5 = {r.label for r, v in zip(rows, rows.residuals([5.0, 0.0, -0.3]), strict=True) if v > 0}
    assert "ground_flush_right" not in bad5
    # point contact: the COP equality sits at the touching vertex
    cfg_pt = ContactConfiguration(
        hand_geometry="point", hand_vertex=2, ground_geometry="flush", ground_vertices=(0, 1)
    )
    rows_pt = configuration_wrench_constraints(cfg_pt, sq.polygon, state, 0.5, 0.8, sq.mass)
    eq = next(r for r in rows_pt if r.label == "hand_point_contact")
    assert eq.coeffs[0] == pytest.approx(0.045, abs=1e-12)  # vertex 2 at x = +4.5 cm
