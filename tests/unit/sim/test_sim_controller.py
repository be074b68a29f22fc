"""The CCR QP controller (thesis eqs. 4.3–4.5, DESIGN §4) on hand-made states.

Expected values are worked out by hand from the DESIGN formulas: Δx_tar = g·K⁻¹·R(θ_h)·Δw with
g = 25 / control rate, hand components (F_n, F_t, τ), n̂_h = (sin θ, −cos θ), t̂_h = (cos θ, sin θ).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ccr_replay.sim import CcrController, ControllerParams, ControlState

K = (2000.0, 2000.0, 60.0)
HZ = 100.0
G = 25.0 / HZ  # 0.25 per step


def _controller(**kw) -> CcrController:
    return CcrController(ControllerParams(**kw), K, HZ, mu_hand=0.5, mu_ground=0.8,
                         weight=0.25 * 9.81, palm_half_length=0.05)


def _state(wrench=(20.0, 0.0, 0.0), theta_h=0.0, theta_o=math.pi, s_hand=0.0,
           s_ground=0.0) -> ControlState:
    # triangle standing on a vertex at the origin, palm 0.13 m above it
    return ControlState(
        wrench=np.array(wrench, dtype=float), hand_pose=np.array([0.0, 0.13, theta_h]),
        theta_o=theta_o, s_hand=s_hand, s_ground=s_ground,
        ground_vertices=np.array([[0.0, 0.0]]), com=np.array([0.0, 0.087]),
        lowest_vertex=np.array([0.0, 0.0]))


def _dw(dx: np.ndarray, theta_h: float = 0.0) -> np.ndarray:
    """Invert Δx = g K⁻¹ R Δw (θ_h given) to the wrench increment in hand components."""
    dF = np.array([dx[0] * K[0], dx[1] * K[1]]) / G
    n = np.array([math.sin(theta_h), -math.cos(theta_h)])
    t = np.array([math.cos(theta_h), math.sin(theta_h)])
    return np.array([dF @ n, dF @ t, dx[2] * K[2] / G])


def test_target_increment_formula():
    c = _controller()
    dx = c.target_increment(np.array([4.0, 2.0, 0.6]), 0.0)
    # θ_h = 0: ΔF = 4·(0, −1) + 2·(1, 0) = (2, −4) N; Δx = 0.25·(2/2000, −4/2000, 0.6/60)
    assert dx == pytest.approx([2.5e-4, -5e-4, 2.5e-3], abs=1e-12)
    dx = c.target_increment(np.array([0.0, 4.0, 0.0]), math.pi / 2)
    # θ_h = 90°: t̂ = (0, 1): ΔF = (0, 4) N
    assert dx == pytest.approx([0.0, 5e-4, 0.0], abs=1e-12)


def test_no_error_no_motion():
    c = _controller()
    st = _state()
    c.start("pivot", st, delta_theta_o=0.0, duration=2.0)
    dw = _dw(c.step(1.0, st))
    # all constraints satisfied, all errors zero: the regularised optimum is Δw = 0
    assert np.abs(dw) == pytest.approx(np.zeros(3), abs=1e-4)


def test_pivot_error_turns_torque_about_the_pivot_and_respects_constraints():
    c = _controller()
    st = _state()
    c.start("pivot", st, delta_theta_o=0.1, duration=1.0, ramp=0.5)
    dw = _dw(c.step(1.0, st))  # reference fully ramped: e = −0.1 rad
    # torque about the pivot p = (0, 0): d = r_h − p = (0, 0.13) = −0.13 n̂ → v = (0, −0.13, 1)
    assert dw @ np.array([0.0, -0.13, 1.0]) > 0.1
    # palm torque row (tr0 = 0.8): τ + Δτ ≤ ... : a·Δw ≤ −0.8·(a·w − b), a = (−0.042, 0, 1)
    a, b = np.array([-0.84 * 0.05, 0.0, 1.0]), -0.03
    assert a @ dw <= -0.8 * (a @ np.array([20.0, 0, 0]) - b) + 1e-6
    # hand friction rows with μ = 0.9·0.5, margin 1 N, tr0 = 0.5
    phi = math.atan(0.45)
    for sgn in (1, -1):
        a = np.array([-math.sin(phi), sgn * math.cos(phi), 0.0])
        assert a @ dw <= -0.5 * (a @ np.array([20.0, 0, 0]) + 1.0) + 1e-6


def test_violated_max_normal_is_pushed_back():
    c = _controller()
    st = _state(wrench=(34.0, 0.0, 0.0))
    c.start("pivot", st, delta_theta_o=0.0, duration=1.0)
    dw = _dw(c.step(0.5, st))
    # F_n ≤ 32 N violated by 2 N, tr1 = 3: ΔF_n ≤ −6 N (and the QP is feasible as posed)
    assert dw[0] <= -6.0 + 1e-4
    assert c.relaxed == 0


def test_infeasible_reference_qp_takes_a_share_of_the_correction():
    # F_n = 40 N: the max-normal row asks ΔF_n ≤ −24 N, but the hand-friction rows (tr0 = 0.5,
    # slack 15.4 N) then allow at most 0.41·|ΔF_n| ≤ 7.7 N: infeasible. Half the correction
    # (ΔF_n ≤ −12 N) is feasible.
    c = _controller()
    st = _state(wrench=(40.0, 0.0, 0.0))
    c.start("pivot", st, delta_theta_o=0.0, duration=1.0)
    dw = _dw(c.step(0.5, st))
    assert c.relaxed == 1
    assert dw[0] <= -12.0 + 1e-4


def test_hand_slide_drops_the_friction_row_on_its_side():
    # at the boundary of the (scaled) hand cone, F_t = 0.45·F_n − margin
    w = (20.0, 0.45 * 20.0 - 1.0 / math.cos(math.atan(0.45)), 0.0)
    st = _state(wrench=w)
    slide = _controller()
    slide.start("slide_hand_right", st, delta_s_hand=0.01, duration=1.0, ramp=0.5)
    dw_slide = _dw(slide.step(1.0, st))
    assert dw_slide[1] > 0.5  # pushes F_t beyond the cone: the hand may slide +t̂
    hold = _controller()
    hold.start("pivot", st, delta_theta_o=0.0, duration=1.0)
    phi = math.atan(0.45)
    a = np.array([-math.sin(phi), math.cos(phi), 0.0])
    dw_hold = _dw(hold.step(1.0, st))
    assert a @ dw_hold <= 1e-6  # pivot keeps the row: no increase of F_t past the boundary


def test_object_slide_drives_horizontal_force():
    th = math.radians(36.0)
    st = _state(wrench=(20.0, 0.0, 0.0), theta_h=th)
    c = _controller()
    c.start("slide_object_right", st, delta_s_ground=0.01, duration=1.0, ramp=0.5)
    dw = _dw(c.step(1.0, st), th)
    # horizontal force direction in hand components: (sin θ_h, cos θ_h, 0)
    assert dw @ np.array([math.sin(th), math.cos(th), 0.0]) > 0.5


def test_contradictory_violations_fall_back_instead_of_freezing():
    # F_n far above the max (32 N) and below the min (1 N) cannot both be fixed: the reference
    # QP is infeasible; the fallback still returns a finite, non-zero-motion increment.
    c = _controller(normal_min=50.0)
    st = _state(wrench=(40.0, 0.0, 0.0))
    c.start("pivot", st, delta_theta_o=0.05, duration=1.0, ramp=0.5)
    dx = c.step(1.0, st)
    assert np.all(np.isfinite(dx))
    assert c.relaxed == 1
    assert c.failures == 0
