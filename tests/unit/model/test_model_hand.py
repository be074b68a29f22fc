"""Palm frames, wrench components, COP (2.37, 2.52) and torque transport (2.29)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ccr_replay.model import (
    cross2,
    hand_normal,
    hand_tangent,
    hand_to_world_wrench,
    line_cop,
    palm_cop,
    palm_cop_point,
    palm_endpoints,
    transport_torque,
    world_to_hand_wrench,
)

TOL = 1e-12  # exact arithmetic on O(1) numbers


def test_hand_axes_hand_values():
    np.testing.assert_allclose(hand_tangent(0.0), [1, 0], atol=TOL)
    np.testing.assert_allclose(hand_normal(0.0), [0, -1], atol=TOL)  # palm faces down
    np.testing.assert_allclose(hand_tangent(math.pi / 2), [0, 1], atol=TOL)
    np.testing.assert_allclose(hand_normal(math.pi / 2), [1, 0], atol=TOL)


def test_wrench_components_hand_values():
    # palm facing down pressing with 5 N and pushing 2 N to the right
    np.testing.assert_allclose(world_to_hand_wrench([2, -5, 0.1], 0.0), [5, 2, 0.1], atol=TOL)
    # palm facing +x (θ_h = π/2): pressing along +x is F_n
    np.testing.assert_allclose(world_to_hand_wrench([3, 1, 0], math.pi / 2), [3, 1, 0], atol=TOL)


def test_palm_cop_of_a_point_force():
    # a force (1, −10) N applied 3 cm along t̂ from the TCP (θ_h = 0): τ = 0.03·(−10) = −0.3
    tau = float(cross2([0.03, 0.0], [1.0, -10.0]))
    assert tau == pytest.approx(-0.3, abs=TOL)
    assert palm_cop(10.0, tau) == pytest.approx(0.03, abs=TOL)
    np.testing.assert_allclose(palm_cop_point((0.5, 0.2, 0.0), 10.0, tau), [0.53, 0.2], atol=TOL)
    assert math.isnan(palm_cop(0.0, 0.1)) and math.isnan(palm_cop(1.0, 0.1, min_normal=2.0))
    lo, hi = palm_endpoints((0, 0, math.pi / 2))
    np.testing.assert_allclose([lo, hi], [[0, -0.05], [0, 0.05]], atol=TOL)


def test_transport_and_line_cop_hand_values():
    # (−0.1, 0) × (0, −10) = 1.0
    assert transport_torque(0.0, [0, -10], [0, 0], [0.1, 0]) == pytest.approx(1.0, abs=TOL)
    g, h = [0.05, 0.0], [-0.05, 0.0]
    assert line_cop([0, -10], 0.0, [0, 0], g, h) == pytest.approx(0.5, abs=TOL)
    # τ_Q = 0.25 + 10 Q_x = 0 → Q_x = −0.025 = −0.05 + 0.1 γ → γ = 0.25
    assert line_cop([0, -10], 0.25, [0, 0], g, h) == pytest.approx(0.25, abs=TOL)
    assert math.isnan(line_cop([1, 0], 0.0, [0, 0], g, h))  # force along the line


finite = st.floats(-50, 50, allow_nan=False)
pts = st.tuples(st.floats(-1, 1), st.floats(-1, 1))


@settings(max_examples=80, deadline=None)
@given(finite, st.tuples(finite, finite), pts, pts, pts, st.floats(-4, 4))
def test_torque_transport_consistency(tau, force, a, b, c, theta):
    direct = transport_torque(tau, force, a, c)
    via_b = transport_torque(transport_torque(tau, force, a, b), force, b, c)
    assert direct == pytest.approx(via_b, abs=1e-9)
    # hand ↔ world components are inverse and keep the torque
    w = np.array([force[0], force[1], tau])
    np.testing.assert_allclose(
        hand_to_world_wrench(world_to_hand_wrench(w, theta), theta), w, atol=1e-9
    )


@settings(max_examples=80, deadline=None)
@given(
    st.floats(-math.pi, math.pi),
    st.floats(-0.04, 0.04),
    st.floats(0.03, 0.12),
    st.lists(
        st.tuples(st.floats(0, 1), st.floats(0.0, 20.0), st.floats(-0.5, 0.5)),
        min_size=1,
        max_size=8,
    ),
)
def test_cop_inside_flush_contact_segment(theta_h, face_centre, face_half, loads):
    """Flush contact: any distribution of pushing forces (normal ≥ 0, friction within the
    cone) over the overlap of palm [−l, l] and face gives a palm COP inside that overlap."""
    l = 0.05
    lo, hi = max(-l, face_centre - face_half), min(l, face_centre + face_half)
    t, n = hand_tangent(theta_h), hand_normal(theta_h)
    force = np.zeros(2)
    tau = 0.0
    total_n = 0.0
    for u, f_n, ratio in loads:
        x = lo + u * (hi - lo)
        f = f_n * n + ratio * f_n * t
        force += f
        tau += float(cross2(x * t, f))  # about the TCP (origin)
        total_n += f_n
    if total_n < 1e-6:
        return
    w = world_to_hand_wrench([force[0], force[1], tau], theta_h)
    assert w[0] == pytest.approx(total_n, rel=1e-9)
    c = palm_cop(w[0], w[2])
    assert lo - 1e-9 <= c <= hi + 1e-9
