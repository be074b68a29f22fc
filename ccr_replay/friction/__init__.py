"""Friction estimator (thesis §3.1, App. A; DESIGN §6): hand and ground friction cones from the
measured wrenches, stick/slip per contact, wall contact.

Streaming stage: ``FrictionEstimator(FrictionParams()).update(sample) -> FrictionEstimate``.
Whole-table replay: ``replay_friction(wrench_df, commands_df)``; validation against the simulator
oracle: ``score_against_oracle(run, oracle_df)``. The hull estimator itself lives in
``ccr_replay.model.hull`` (shared with the vision heuristic).
"""

from ccr_replay.friction.errors import FrictionError
from ccr_replay.friction.ground_cone import (
    GroundCone,
    GroundConeEstimator,
    prior_ground_rows,
    split_ground_rows,
)
from ccr_replay.friction.hand_cone import HandConeEstimator, hand_cone_rows, hand_theta_measurement
from ccr_replay.friction.modes import MODES, SlipLatch, detect_walls
from ccr_replay.friction.params import (
    FrictionParams,
    GroundConeParams,
    HandConeParams,
    ModeParams,
    WallParams,
)
from ccr_replay.friction.replay import TIMESERIES_COLUMNS, FrictionRun, replay_friction, replay_log
from ccr_replay.friction.scoring import (
    GRAVITY,
    friction_summary,
    score_against_oracle,
    true_ground_cone_rows,
)
from ccr_replay.friction.stage import FrictionEstimate, FrictionEstimator, WrenchSample

__all__ = [
    "GRAVITY",
    "MODES",
    "TIMESERIES_COLUMNS",
    "FrictionError",
    "FrictionEstimate",
    "FrictionEstimator",
    "FrictionParams",
    "FrictionRun",
    "GroundCone",
    "GroundConeEstimator",
    "GroundConeParams",
    "HandConeEstimator",
    "HandConeParams",
    "ModeParams",
    "SlipLatch",
    "WallParams",
    "WrenchSample",
    "detect_walls",
    "friction_summary",
    "hand_cone_rows",
    "hand_theta_measurement",
    "prior_ground_rows",
    "replay_friction",
    "replay_log",
    "score_against_oracle",
    "split_ground_rows",
    "true_ground_cone_rows",
]
