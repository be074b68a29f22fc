"""Simulator acceptance (issue 4), measured on the oracle of short real runs.

Each scenario (tests/unit/sim/scenarios/test_*.toml) runs once per module through MuJoCo, the
impedance palm, the QP controller and a real MCAP writer; the checks read the oracle trace that
`simulate` returns (the same samples it wrote to /ccr/sim/state, cross-checked against the log
read back with `ccr_replay.io.open_log`).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from ccr_replay.io import open_log
from ccr_replay.sim import load_scenario, simulate

SCENARIOS = Path(__file__).resolve().parents[1] / "unit" / "sim" / "scenarios"
SLIDE = 2  # OracleTrace.mode codes: 1 stick, 2 slide +, 3 slide −


def _run(tmp_path_factory, name: str, fmt: str = "mcap"):
    sc = load_scenario(SCENARIOS / f"{name}.toml")
    out = tmp_path_factory.mktemp(name) / f"{name}.{'mcap' if fmt == 'mcap' else 'log'}"
    return sc, simulate(sc, out, fmt)


@pytest.fixture(scope="module")
def pivot(tmp_path_factory):
    return _run(tmp_path_factory, "test_pivot")


@pytest.fixture(scope="module")
def hand_slide(tmp_path_factory):
    return _run(tmp_path_factory, "test_hand_slide")


@pytest.fixture(scope="module")
def object_slide(tmp_path_factory):
    return _run(tmp_path_factory, "test_object_slide")


def _net_force_ratio(tr) -> np.ndarray:
    """|hand + ground + walls + gravity| / |hand force| per sample (forces on the object)."""
    net = sum(tr.force[c] for c in tr.force) + np.array([0.0, -tr.weight])
    return np.linalg.norm(net, axis=1) / np.maximum(np.linalg.norm(tr.wrench[:, :2], axis=1), 1e-9)


@pytest.fixture(scope="module")
def wall_pivot(tmp_path_factory):
    return _run(tmp_path_factory, "test_wall_pivot")


@pytest.mark.parametrize("run", ["pivot", "hand_slide", "object_slide", "wall_pivot"])
def test_quasi_static_during_commanded_motion(run, request):
    _sc, res = request.getfixturevalue(run)
    tr = res.trace
    moving = tr.command >= 0
    assert moving.sum() > 100
    ratio = _net_force_ratio(tr)[moving]
    # issue 4: net wrench below 5% of the hand force for >= 95% of the samples
    assert np.mean(ratio < 0.05) >= 0.95
    # the torque part, made a force by the object's radius (largest vertex distance from the
    # centroid): |net torque about the COM| < 5% of |hand force| · radius
    radius = float(np.max(np.linalg.norm(tr.vertices[0] - tr.vertices[0].mean(axis=0), axis=1)))
    hand = np.maximum(np.linalg.norm(tr.wrench[:, :2], axis=1), 1e-9)
    assert np.mean((np.abs(tr.net_torque) / (hand * radius))[moving] < 0.05) >= 0.95


def test_pivot_sticks_and_realises_the_command(pivot):
    _sc, res = pivot
    assert [c.primitive for c in res.commands] == ["pivot", "pivot"]
    for c in res.commands:
        assert abs(c.commanded["theta_o"]) == pytest.approx(math.radians(7.2))
        # issue 4: realized/commanded in [0.8, 1.2]
        assert 0.8 <= c.realized["theta_o"] / c.commanded["theta_o"] <= 1.2
        # issue 4: ground contact drifts < 1 mm per 7.2 deg, s_h changes < 1 mm
        assert c.drift["ground"] < 1e-3
        assert c.drift["hand"] < 1e-3
    summary = res.summary()
    assert set(summary) == {"commands", "sticking_drift_m"}
    assert set(summary["sticking_drift_m"]["pivot"]) == {"ground", "hand"}
    assert set(summary["commands"][0]) == {"primitive", "t_start", "t_end", "commanded", "realized"}


def test_pivot_contacts_in_the_oracle(pivot):
    _sc, res = pivot
    tr = res.trace
    # the triangle stands on one vertex and the palm is flush on a face longer than the palm
    assert np.all(tr.geometry["ground"] == 1)  # point
    assert np.all(tr.geometry["hand"] == 2)  # flush
    assert np.all(tr.geometry["wall_left"] == 0)
    # both contacts stick throughout (nothing commanded them to slide)
    assert np.mean(tr.mode["ground"] == 1) > 0.99
    assert np.mean(tr.mode["hand"] == 1) > 0.99
    # the palm presses: normal force into the object, F_n within the controller's bounds
    assert np.all(tr.f_normal["hand"][tr.t > 0.1] > 1.0)
    assert np.all(tr.f_normal["hand"] < 32.0 + 3.0)


def _motion_mask(tr, res, primitive: str) -> np.ndarray:
    m = np.zeros(len(tr.t), dtype=bool)
    for c in res.commands:
        if c.primitive == primitive:
            # the reference ramps over the first 60% of the duration (PrimitiveSpec.ramp)
            m |= (tr.t >= c.t_start) & (tr.t <= c.t_start + 0.6 * (c.t_end - c.t_start))
    return m


def _on_cone(tr, contact: str, mask: np.ndarray, mu: float) -> float:
    """Share of the masked samples whose |f_t|/f_n is within 5% of the true μ (issue 4).

    The controller's slides are stick-slip at ~20 Hz (as with a real impedance-controlled
    palm); the one or two samples at the start and end of each slip phase are still above the
    oracle's slip speed while friction is leaving the cone, so we require 95% of the slide
    samples (measured: 98–100%), not all of them.
    """
    fn = tr.f_normal[contact][mask]
    ft = np.abs(tr.f_tangent[contact][mask])
    ok = (fn > 0.1) & (np.abs(ft - mu * fn) <= 0.05 * mu * np.maximum(fn, 0.1))
    return float(np.mean(ok))


def test_hand_slides_happen_on_the_cone_boundary(hand_slide):
    sc, res = hand_slide
    tr = res.trace
    for c in res.commands:
        assert 0.8 <= c.realized["s_hand"] / c.commanded["s_hand"] <= 1.2
        assert c.drift["ground"] < 1e-3  # issue 4: ground drift < 1 mm in hand slides
    for prim, code in (("slide_hand_right", 2), ("slide_hand_left", 3)):
        m = _motion_mask(tr, res, prim)
        sliding = m & (tr.mode["hand"] == code)
        assert sliding.sum() > 0.5 * m.sum()  # "in slide mode for most of the motion"
        assert _on_cone(tr, "hand", sliding, sc.friction.mu_hand) >= 0.95


def test_object_slide_happens_on_the_cone_boundary(object_slide):
    sc, res = object_slide
    tr = res.trace
    (c,) = res.commands
    assert 0.8 <= c.realized["s_ground"] / c.commanded["s_ground"] <= 1.2
    assert c.drift["hand"] < 1e-3  # the palm sticks while the object slides
    m = _motion_mask(tr, res, "slide_object_right")
    sliding = m & (tr.mode["ground"] == 2)
    assert sliding.sum() > 0.5 * m.sum()
    assert _on_cone(tr, "ground", sliding, sc.friction.mu_ground) >= 0.95


def test_log_contents_match_the_oracle(pivot):
    sc, res = pivot
    with open_log(res.path) as log:
        oracle = log.oracle()
        wrench = log.wrench()
        pose = log.hand_pose()
        commands = log.commands()
    assert len(oracle) == len(res.trace.t)
    np.testing.assert_allclose(oracle["theta_o"].to_numpy(), res.trace.obj[:, 2], atol=1e-12)
    assert oracle["mu_hand"].iloc[0] == sc.friction.mu_hand
    assert set(oracle["ground_geometry"]) == {"point"}
    # 200 Hz sensors over the 4.8 s run (first sample after one period)
    assert len(wrench) == len(pose) == round(4.8 * 200)
    # the measured wrench follows the noise-free one within the F/T noise (σ 0.06 N, bias
    # σ 0.15 N + drift): 1 N bounds every sample
    f_true = np.interp(wrench["t"], oracle["t"], oracle["f_y"])
    assert np.max(np.abs(wrench["f_y"].to_numpy() - f_true)) < 1.0
    # quantisation of the raw F/T (1/160 N) shows in the hand-frame normal force
    fn = wrench["f_normal"].to_numpy() * 160.0
    assert np.max(np.abs(fn - np.round(fn))) < 1e-6
    # the published hand pose (PoseStamped in `base`, read back through the io's `sim`
    # profile) is the oracle's TCP pose plus 0.1 mm / 0.05 deg noise: 5 sigma bounds
    for col, tol in (("x_h", 5e-4), ("y_h", 5e-4), ("theta_h", 5 * np.radians(0.05))):
        true = np.interp(pose["t"], oracle["t"], oracle[col])
        assert np.max(np.abs(pose[col].to_numpy() - true)) < tol
    # and the wrench's hand-frame normal force is the oracle's palm normal force (same sign)
    fn_true = np.interp(wrench["t"], oracle["t"], oracle["hand_f_normal"])
    assert np.median(np.abs(wrench["f_normal"].to_numpy() - fn_true)) < 0.5
    assert list(commands["event"]) == ["start", "stop", "start", "stop"]
    assert list(commands["primitive"]) == ["pivot"] * 4


def test_wall_pivot_in_the_corner(wall_pivot):
    _sc, res = wall_pivot
    tr = res.trace
    for c in res.commands:
        assert 0.8 <= c.realized["theta_o"] / c.commanded["theta_o"] <= 1.2
        # the corner vertex sticks on the ground and on the wall, the palm on the object
        assert c.drift["ground"] < 1e-3 and c.drift["wall"] < 1e-3 and c.drift["hand"] < 1e-3
    moving = tr.command >= 0
    # the same vertex touches ground and wall: both point contacts, sticking, loaded
    assert np.all(tr.geometry["ground"][moving] == 1)
    assert np.all(tr.geometry["wall_right"][moving] == 1)
    assert np.mean(tr.mode["wall_right"][moving] == 1) > 0.99
    # the vertex starts ~0.3 mm off the wall (1 mm contact sphere, see docs/sim.md) and is
    # pressed into it once the first pivot pushes towards the wall: loaded for most of it
    assert np.mean(tr.f_normal["wall_right"][moving] > 0.5) > 0.9
