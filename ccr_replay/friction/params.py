"""Parameters of the friction estimator (DESIGN §6; thesis §3.1, App. A).

Every default is the reference implementation's live value (public code of the thesis
authors) unless its docstring says otherwise. Forces in N, angles in rad, times in s of log time.
A TOML table overrides any field (`ccr_replay.config.override`), nested tables for the nested
dataclasses, e.g.::

    [friction]
    walls = "always"
    [friction.hand]
    epsilon = 3.0
    [friction.ground.hull]
    n_directions = 64
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from ccr_replay.model.hull import HullParams

__all__ = ["FrictionParams", "GroundConeParams", "HandConeParams", "ModeParams", "WallParams"]


@dataclass(frozen=True)
class HandConeParams:
    """Hand (palm–object) friction cone, eq. (3.1).

    epsilon: ε [N] added to F_n in θ_meas = min(atan2(|F_t|, F_n + ε), π/2).
    alpha, step_ratio, warmup_samples: the increase-only filter (A.3), as for the hull.
    mu_prior: conservative μ_h used until the estimate is trusted [-].
    trust_mu: the estimate is trusted once θ > atan(trust_mu) [-].
    """

    epsilon: float = 3.0
    alpha: float = 0.05
    step_ratio: int = 100
    warmup_samples: int = 29
    mu_prior: float = 0.1
    trust_mu: float = 0.1

    @property
    def trust_angle(self) -> float:
        """atan(trust_mu) [rad]."""
        return math.atan(self.trust_mu)


@dataclass(frozen=True)
class GroundConeParams:
    """Ground (object–ground) friction cone from the hull of hand forces (F_x, F_y) in P.

    hull: the App. A estimator settings (64 directions, α = 0.05, Δ_max ratio 100, warm-up 29,
        curvature threshold 0).
    mirror: also feed (−F_x, F_y) (symmetric ground friction).
    include_origin: add the origin to the point set (to the App. A polygon, exactly: the hull of
        its vertices and the origin — see `ccr_replay.friction.ground_cone`).
    rebuild_every: rebuild the polygon every this many fed wrench samples [-].
    liftoff_half_width: an edge whose outward normal is within this of 90° is the lift-off
        (ground contact) bound [rad] (10°).
    mu_prior: μ_g used before the first polygon, as |F_x| ≤ μ_g·(−F_y) (the object's weight,
        unknown, is left out, which is conservative) [-].
    max_outside_fraction: refuse a rebuild whose estimate has more than this fraction of its
        area outside the App. A internal polygon, i.e. beyond the data [-] (our addition; 1.0
        disables it and reproduces the reference).
    """

    hull: HullParams = field(default_factory=HullParams)
    mirror: bool = True
    include_origin: bool = True
    rebuild_every: int = 100
    liftoff_half_width: float = math.radians(10.0)
    mu_prior: float = 0.3
    max_outside_fraction: float = 0.05


@dataclass(frozen=True)
class ModeParams:
    """Contact-mode (stick/slip) classifier.

    margin: a contact "may slide" in a direction when the wrench is within this distance of (or
        past) a constraint of that direction, measured on unit-normal rows [N].
    latch: a "may slide" call is held for this long after its last trigger [s of log time].
    onset: for this long after a contact is established — the hand: F_n rises above
        `contact_force`; the ground: the first wrench sample of the log — the contact "may
        slide" whatever the wrench says, in the direction of its nearer constraint [s of log
        time]. The stick call rests on quasi-static balance, which does not hold while an impact
        or the settling of a new contact is under way (our addition; 0 disables it).
    """

    margin: float = 1.0
    latch: float = 0.05
    onset: float = 0.05


@dataclass(frozen=True)
class WallParams:
    """Wall-contact detection from frozen ground constraints.

    violation: wall contact when a frozen ground friction row is violated by more than this [N].
    """

    violation: float = 3.0


@dataclass(frozen=True)
class FrictionParams:
    """All parameters of `FrictionEstimator` (DESIGN §6).

    contact_force: hand contact when F_n exceeds this [N] (§3.2: "around 2–3 N"); samples below
        it are not fed to the cone estimators and the hand mode is "none". (Our choice: the
        reference fed every sample; gating keeps no-contact noise out of the filters.)
    walls: when walls are allowed — "never"; "always"; or "commands": while a wall primitive
        (`wall_primitives`) is running according to the logged commands. While walls are
        allowed the ground constraints are frozen and their violation signals wall contact.
    wall_primitives: primitive names (ccr_msgs/PrimitiveCommand) during which walls are allowed.
    keep_primitives: primitives that do not change the contact configuration ("hold"): they
        keep the walls state of the primitive before them (our addition; () disables it).
    provisional_setup: with walls = "commands", the ground cone learnt before the first
        primitive (the set-up: settling, establishing contact) is provisional — used, but
        dropped (back to the prior) when that first primitive is a wall primitive, because
        the set-up was then already at the wall and its wrenches may carry wall load (our
        addition; False reproduces the reference).
    """

    hand: HandConeParams = field(default_factory=HandConeParams)
    ground: GroundConeParams = field(default_factory=GroundConeParams)
    mode: ModeParams = field(default_factory=ModeParams)
    wall: WallParams = field(default_factory=WallParams)
    contact_force: float = 2.0
    walls: Literal["never", "always", "commands"] = "commands"
    wall_primitives: tuple[str, ...] = (
        "wall_pivot",
        "slide_hand_wall_left",
        "slide_hand_wall_right",
        "corner_pivot",
    )
    keep_primitives: tuple[str, ...] = ("hold",)
    provisional_setup: bool = True
