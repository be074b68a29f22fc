"""Stick/slip latch, wall detection and the streaming stage (DESIGN §6), hand-computed cases."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from ccr_replay.config import override
from ccr_replay.friction import (
    FrictionError,
    FrictionEstimator,
    FrictionParams,
    SlipLatch,
    WrenchSample,
    detect_walls,
)


def test_latch_margin_and_hold_time() -> None:
    latch = SlipLatch(margin=1.0, latch=0.05)
    assert latch.update(0.00, -1.01, -5.0) == "stick"  # 1.01 N inside: not near
    assert latch.update(0.01, -0.99, -5.0) == "slide_positive"  # within 1 N
    assert latch.update(0.05, -4.0, -5.0) == "slide_positive"  # held: 0.04 s after trigger
    assert latch.update(0.06, -4.0, -5.0) == "slide_positive"  # exactly 0.05 s: still held
    assert latch.update(0.0601, -4.0, -5.0) == "stick"
    assert latch.update(0.07, -5.0, 2.0) == "slide_negative"  # past the constraint
    # both directions latched: the more recent trigger wins
    assert latch.update(0.08, 0.0, -5.0) == "slide_positive"
    # simultaneous triggers: the larger slack wins
    assert latch.update(0.2, -0.5, 0.3) == "slide_negative"


def test_detect_walls_threshold() -> None:
    assert detect_walls(3.01, -1.0, 3.0) == (False, True)  # +x row violated → wall on the right
    assert detect_walls(2.99, 3.5, 3.0) == (True, False)
    assert detect_walls(4.0, 4.0, 3.0) == (True, True)


@dataclass
class _Cmd:
    primitive: str
    event: str


def _sample(t: float, f_n: float, f_t: float, theta_h: float = 0.0) -> WrenchSample:
    """Wrench by the hand on the object from hand components (DESIGN §2 frames)."""
    n = np.array([math.sin(theta_h), -math.cos(theta_h)])
    tt = np.array([math.cos(theta_h), math.sin(theta_h)])
    f = f_n * n + f_t * tt
    return WrenchSample(t, float(f[0]), float(f[1]), 0.0, f_n, f_t)


def test_stage_hand_modes_prior_and_none() -> None:
    est = FrictionEstimator(FrictionParams())
    # no contact below 2 N
    assert est.update(_sample(0.0, 1.5, 0.0)).hand_mode == "none"
    # prior μ_h = 0.1: F_t = 0.5 N at F_n = 10 N is 0.5 N·cos from the boundary → slide call
    e = est.update(_sample(0.01, 10.0, 0.5))
    assert e.mu_hand == 0.1 and e.hand_mode == "slide_positive"
    # F_t = −3 N: past the negative boundary
    assert est.update(_sample(0.1, 10.0, -3.0)).hand_mode == "slide_negative"
    # centred: slack = −sin(atan 0.1)·10 N = −0.995 N ≥ −1 N → still "may slide" (the prior
    # μ_h = 0.1 is that strict at 10 N)
    assert est.update(_sample(0.2, 10.0, 0.0)).hand_mode == "slide_positive"
    # at 20 N the same centred wrench is 1.99 N inside: stick
    assert est.update(_sample(0.3, 20.0, 0.0)).hand_mode == "stick"


def test_stage_learns_hand_cone_and_classifies() -> None:
    est = FrictionEstimator(FrictionParams())
    rng = np.random.default_rng(3)
    mu = 0.5
    t = 0.0
    for _ in range(4000):  # learning phase: sticking and sliding both ways
        fn = rng.uniform(5, 25)
        est.update(_sample(t, fn, rng.choice([-1.0, 1.0]) * mu * fn))
        t += 0.005
    e = est.estimate
    assert e.hand_trusted and 0.7 * mu < e.mu_hand < mu
    # after 0.1 s of centred pushing the latch has released: stick
    for _ in range(20):
        e = est.update(_sample(t, 20.0, 0.0))
        t += 0.005
    assert e.hand_mode == "stick"
    e = est.update(_sample(t, 20.0, 0.5 * 20.0))
    assert e.hand_mode == "slide_positive"
    # the rows are those of the μ_h in use
    np.testing.assert_allclose(e.hand_rows[0], [-math.sin(e.theta_hand), math.cos(e.theta_hand), 0],
                               atol=1e-12)


def test_walls_frozen_ground_and_commands() -> None:
    est = FrictionEstimator(FrictionParams(walls="commands"))
    est.update(_Cmd("pivot", "start"))  # a wall-free primitive first: the set-up is kept
    # no wall primitive: a force far outside the prior ground cone is a ground slide, no wall
    e = est.update(_sample(0.0, 10.0, 0.0, theta_h=math.atan(1.0)))  # F = (7.07, −7.07)
    assert not e.walls_allowed and not e.wall_contact and e.ground_mode == "slide_positive"
    n_fed = est.ground.n_samples
    assert n_fed == 1
    est.update(_Cmd("pivot", "stop"))
    est.update(_Cmd("wall_pivot", "start"))
    e = est.update(_sample(0.01, 10.0, 0.0, theta_h=math.atan(1.0)))
    # prior row (1, 0.3)/‖·‖·F = (7.07 − 2.12)/1.044 = 4.74 N > 3 N → wall on the right
    assert e.walls_allowed and e.wall_right and not e.wall_left
    assert est.ground.n_samples == n_fed  # frozen: not fed
    e = est.update(_sample(0.02, 10.0, 0.0, theta_h=-math.atan(0.35)))
    # F = (−3.30, −9.44): row (−1, 0.3)/1.044 → (3.30 − 2.83)/1.044 = 0.45 N ≤ 3 N: no wall
    assert not e.wall_contact
    est.update(_Cmd("wall_pivot", "stop"))
    e = est.update(_sample(0.03, 10.0, 0.0, theta_h=math.atan(1.0)))
    assert not e.walls_allowed and not e.wall_contact


def _setup_stream(est: FrictionEstimator, n: int = 300) -> float:
    """n set-up samples with the hand force on |F_x| = 0.8·(−F_y) (the kind of load a wall can
    add to ground friction); returns the next log time."""
    rng = np.random.default_rng(8)
    t = 0.0
    for _ in range(n):
        fy = -rng.uniform(5.0, 20.0)
        fx = rng.choice([-0.8, 0.8]) * -fy
        f_n = math.hypot(fx, fy)
        est.update(WrenchSample(t, fx, fy, 0.0, f_n, 0.0))
        t += 0.005
    return t


def test_setup_cone_dropped_when_the_first_primitive_is_a_wall_one() -> None:
    # the trial starts at the wall: the set-up's cone may include wall load → back to the prior
    est = FrictionEstimator(FrictionParams(walls="commands"))
    t = _setup_stream(est)
    assert est.ground.cone.polygon is not None  # learnt provisionally, used meanwhile
    est.update(_Cmd("wall_pivot", "start"))
    assert est.setup_discarded
    assert est.ground.cone.polygon is None and est.ground.cone.from_prior == (True, True, True)
    assert est.ground.n_samples == 0
    # F = (7.07, −7.07): 4.74 N past the prior row (see above) → wall on the right; with the
    # set-up cone (|F_x| up to 0.8·(−F_y) learnt) it would have been inside
    e = est.update(_sample(t, 10.0, 0.0, theta_h=math.atan(1.0)))
    assert e.walls_allowed and e.wall_right

    # a wall-free first primitive confirms the set-up cone; a later wall primitive freezes it
    est = FrictionEstimator(FrictionParams(walls="commands"))
    t = _setup_stream(est)
    poly = est.ground.cone.polygon
    est.update(_Cmd("pivot", "start"))
    est.update(_Cmd("pivot", "stop"))
    est.update(_Cmd("wall_pivot", "start"))
    assert not est.setup_discarded and est.ground.cone.polygon is poly
    e = est.update(_sample(t, 10.0, 0.0, theta_h=math.atan(1.0)))
    assert e.walls_allowed and not e.wall_contact  # inside the learnt cone (ratio 1 vs ~0.8:
    # (7.07 − 0.8·7.07)/1.28 = 1.1 N past it at most, below the 3 N wall threshold)

    # provisional_setup = False: the reference behaviour, the set-up cone is kept
    est = FrictionEstimator(FrictionParams(walls="commands", provisional_setup=False))
    _setup_stream(est)
    poly = est.ground.cone.polygon
    est.update(_Cmd("wall_pivot", "start"))
    assert not est.setup_discarded and est.ground.cone.polygon is poly


def test_hold_keeps_the_walls_state_of_the_primitive_before() -> None:
    est = FrictionEstimator(FrictionParams(walls="commands"))
    est.update(_Cmd("hold", "start"))  # a hold first decides nothing about the set-up
    est.update(_Cmd("hold", "stop"))
    est.update(_Cmd("wall_pivot", "start"))
    assert est.walls_allowed and est.setup_discarded
    est.update(_Cmd("wall_pivot", "stop"))
    assert not est.walls_allowed
    est.update(_Cmd("hold", "start"))
    assert est.walls_allowed  # still at the wall
    est.update(_Cmd("hold", "stop"))
    est.update(_Cmd("pivot", "start"))
    est.update(_Cmd("pivot", "stop"))
    est.update(_Cmd("hold", "start"))
    assert not est.walls_allowed
    # keep_primitives = (): a hold is just a wall-free primitive
    est = FrictionEstimator(FrictionParams(walls="commands", keep_primitives=()))
    est.update(_Cmd("wall_pivot", "start"))
    est.update(_Cmd("wall_pivot", "stop"))
    est.update(_Cmd("hold", "start"))
    assert not est.walls_allowed


def test_contact_onset_may_slide() -> None:
    est = FrictionEstimator(FrictionParams())
    # first sample of the log, no hand contact, force well inside the prior ground cone
    # (F = (0, −1.5) → slack (0.3·(−1.5))/1.044 = −0.43 N: "may slide" anyway at that size) —
    # use the onset on the hand instead: an impact at F_n = 40 N, centred: slack
    # −sin(atan 0.1)·40 = −3.98 N, far inside, yet the contact was just made → may slide
    e = est.update(_sample(0.0, 40.0, 1.0))
    assert e.hand_mode == "slide_positive"  # nearer constraint: F_t > 0
    e = est.update(_sample(0.045, 40.0, -1.0))
    assert e.hand_mode == "slide_negative"  # still within 0.05 s of the onset
    e = est.update(_sample(0.05, 40.0, 0.0))
    assert e.hand_mode == "stick"  # 0.05 s after the onset: the wrench decides
    # ground: the first 0.05 s of the log; F = (0, −40) is 11.5 N inside the prior rows
    assert e.ground_mode == "stick"
    # contact lost and made again: a new onset
    assert est.update(_sample(0.06, 1.0, 0.0)).hand_mode == "none"
    assert est.update(_sample(0.065, 40.0, 0.0)).hand_mode.startswith("slide")
    assert est.update(_sample(0.12, 40.0, 0.0)).hand_mode == "stick"

    est = FrictionEstimator(FrictionParams())
    e = est.update(_sample(0.0, 40.0, 0.0))
    assert e.ground_mode.startswith("slide")  # the log's first moment: the object may settle
    assert est.update(_sample(0.05, 40.0, 0.0)).ground_mode == "stick"

    off = FrictionEstimator(override(FrictionParams(), {"mode": {"onset": 0.0}}))
    e = off.update(_sample(0.0, 40.0, 1.0))
    assert e.hand_mode == "stick" and e.ground_mode == "stick"


def test_stage_ignores_other_samples_and_bad_values() -> None:
    est = FrictionEstimator()
    first = est.estimate
    assert math.isnan(first.t)

    @dataclass
    class _Pose:
        t: float
        x_h: float

    assert est.update(_Pose(0.0, 1.0)) is first
    assert est.update(WrenchSample(0.1, math.nan, 0.0, 0.0, 5.0, 0.0)) is first
    assert est.hand.n_samples == 0

    @dataclass
    class _Bad:
        t: str
        f_x: float
        f_y: float
        f_normal: float
        f_tangent: float

    with pytest.raises(FrictionError, match="bad wrench sample"):
        est.update(_Bad("x", 0.0, 0.0, 0.0, 0.0))


def test_params_toml_override_and_validation() -> None:
    p = override(FrictionParams(), {"walls": "always", "mode": {"latch": 0.1},
                                    "ground": {"hull": {"n_directions": 32}}})
    assert p.walls == "always" and p.mode.latch == 0.1 and p.ground.hull.n_directions == 32
    assert FrictionEstimator(p).ground.hull.directions.shape == (32, 2)
    with pytest.raises(FrictionError, match="rebuild_every"):
        FrictionEstimator(override(FrictionParams(), {"ground": {"rebuild_every": 0}}))
