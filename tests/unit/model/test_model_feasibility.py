"""App. D feasibility: hand-derived cells, solver agreement, symmetry, and the qualitative
trends of Figs. D-7/D-8."""

import math

import numpy as np
import pytest

from ccr_replay.model import (
    APPD_MU_PAIRS,
    FeasibilityParams,
    ModelError,
    appd_constraints,
    feasibility_map,
    motion_feasible,
    pivot_configuration,
    regular_polygon,
)

TRI = regular_polygon(3, 0.13)  # App. D: side 13 cm
MASS = 0.22  # kg
D = 0.13 * math.sqrt(3) / 2  # triangle height: palm ↔ ground vertex distance


def _rows(theta, s, mu_h, mu_g):
    params = FeasibilityParams(mu_hand=mu_h, mu_ground=mu_g)
    return appd_constraints(TRI, MASS, pivot_configuration(TRI, theta, s), params)


def test_upright_centre_cell_by_hand():
    """θ = 0, s = 0. Torque balance gives τ = d F_t, so COP c = −d F_t / F_n.
    - static: F_t = 0 (press straight down) satisfies everything strictly → feasible;
    - hand slide: F_t = ±μ_h F_n → |c| = d μ_h: 0.0113 m < a = 0.05 m for μ_h = 0.1
      (feasible), 0.0563 m > a for μ_h = 0.5 (infeasible);
    - object slide: |F_t| = μ_g (m g + F_n) < μ_h F_n needs μ_h > μ_g strictly.
    """
    assert motion_feasible(_rows(0, 0, 0.3, 0.3), "static")[0]
    assert motion_feasible(_rows(0, 0, 0.1, 0.5), "hand_slide_left")[0]
    assert not motion_feasible(_rows(0, 0, 0.5, 0.1), "hand_slide_right")[0]
    assert motion_feasible(_rows(0, 0, 0.5, 0.1), "object_slide_right")[0]
    assert not motion_feasible(_rows(0, 0, 0.1, 0.5), "object_slide_right")[0]
    assert not motion_feasible(_rows(0, 0, 0.3, 0.3), "object_slide_left")[0]
    assert D * 0.1 < 0.05 < D * 0.5  # the hand-derived thresholds used above


def test_witness_satisfies_the_complementary_equality():
    rows = _rows(0.2, 0.01, 0.1, 0.5)
    ok, w = motion_feasible(rows, "hand_slide_right")
    assert ok
    f_n, f_t, _tau = w
    assert f_t == pytest.approx(0.1 * f_n, rel=1e-7, abs=1e-9)  # on the cone boundary
    res = {r.label: r.value(w) for r in rows}
    assert abs(res["ground_torque_balance"]) < 1e-7
    assert all(
        v < 0 for k, v in res.items() if k not in ("ground_torque_balance", "hand_stick_right")
    )
    with pytest.raises(ModelError, match="no complementary constraint"):
        motion_feasible(rows, "ground_pivot_left")


def test_vertex_solver_agrees_with_linprog():
    # 7 × 5 cells × 5 motions × 3 pairs: both solvers must give the same booleans everywhere
    for mu_h, mu_g in APPD_MU_PAIRS:
        params = FeasibilityParams(mu_hand=mu_h, mu_ground=mu_g, n_theta=7, n_s=5)
        fast = feasibility_map(TRI, MASS, params, solver="vertices")
        ref = feasibility_map(TRI, MASS, params, solver="linprog")
        for m in fast.maps:
            np.testing.assert_array_equal(fast.maps[m], ref.maps[m], err_msg=f"{m} {mu_h}")


def test_trends_and_mirror_symmetry_of_the_maps():
    maps = [
        feasibility_map(TRI, MASS, FeasibilityParams(mu_hand=mh, mu_ground=mg, n_theta=13, n_s=9))
        for mh, mg in APPD_MU_PAIRS
    ]  # μ_h rises 0.1 → 0.5 while μ_g falls 0.5 → 0.1
    static = [m.fraction("static") for m in maps]
    hand = [m.fraction("hand_slide_left") + m.fraction("hand_slide_right") for m in maps]
    obj = [m.fraction("object_slide_left") + m.fraction("object_slide_right") for m in maps]
    assert static[0] > static[1] > static[2]  # static region shrinks as μ_g falls
    assert hand[0] > hand[1] > hand[2]  # hand-slide regions grow as μ_h falls
    assert obj[0] < obj[1] < obj[2]  # object slides get easier as μ_g falls
    # The triangle is symmetric: (θ, s) → (−θ, −s) mirrors left and right motions.
    for fm in maps:
        np.testing.assert_array_equal(fm.maps["static"], fm.maps["static"][::-1, ::-1])
        np.testing.assert_array_equal(
            fm.maps["hand_slide_left"], fm.maps["hand_slide_right"][::-1, ::-1]
        )
        np.testing.assert_array_equal(
            fm.maps["object_slide_left"], fm.maps["object_slide_right"][::-1, ::-1]
        )


def test_impossible_geometry_is_marked_invalid():
    sq = regular_polygon(4, 0.1)
    fm = feasibility_map(
        sq, 0.2, FeasibilityParams(theta_min_deg=-80, theta_max_deg=80, n_theta=5, n_s=3)
    )
    # palm on face 0, pivot on vertex 2, which sits at the bottom-left corner at θ = 0 with
    # vertex 3 beside it on the ground: turning CW (θ < 0) pushes vertex 3 below the ground
    np.testing.assert_array_equal(fm.valid[:, 0], [False, False, True, True, True])
    assert not any(fm.maps[m][:2].any() for m in fm.maps)
    d = fm.to_dict()
    assert d["theta_deg"] == [-80.0, -40.0, 0.0, 40.0, 80.0]
    assert set(d) >= {
        "s_m",
        "static",
        "hand_slide_left",
        "hand_slide_right",
        "object_slide_left",
        "object_slide_right",
        "fraction",
    }


@pytest.mark.parametrize("name", ["appd_triangle", "pentagon", "rectangle"])
def test_batch_rows_equal_per_cell_rows(name):
    from ccr_replay.model.feasibility import _appd_rows_batch
    from ccr_replay.shapes import load_shape

    shape = load_shape(name)
    params = FeasibilityParams(mu_hand=0.4, mu_ground=0.7, max_normal_force=25.0)
    rng = np.random.default_rng(3)
    th = rng.uniform(-1.0, 1.0, 12)
    ss = rng.uniform(-0.04, 0.04, 12)
    A, b, valid = _appd_rows_batch(shape.polygon, shape.mass, th, ss, params)
    for k in range(th.size):
        cfg = pivot_configuration(shape.polygon, th[k], ss[k])
        ref = appd_constraints(shape.polygon, shape.mass, cfg, params)
        assert valid[k] == cfg.valid
        np.testing.assert_allclose(A[k], ref.A, atol=1e-12)
        np.testing.assert_allclose(b[k], ref.b, atol=1e-12)
    empty = feasibility_map(shape.polygon, shape.mass, params, theta=[3.0], s=[0.0])
    assert not empty.valid.any() and not any(v.any() for v in empty.maps.values())
