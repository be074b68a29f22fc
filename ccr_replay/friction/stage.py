"""The friction stage: `FrictionEstimator(params).update(sample) -> FrictionEstimate` (DESIGN §6).

Fed in log-time order with every sample of the planar stream; it uses

- wrench samples: any object with attributes t [s], f_x, f_y [N, P frame], f_normal, f_tangent
  [N, hand components] (e.g. `WrenchSample`, a row of `PlanarLog.wrench()`), the wrench
  exerted by the hand on the object (DESIGN §2);
- command samples: any object with `primitive` and `event` ("start"/"stop") attributes
  (ccr_msgs/PrimitiveCommand), which switch walls on/off when `walls = "commands"`;

and ignores everything else (poses, camera frames), returning the current estimate. The stage
never reads files and never sees the oracle. Every sample is processed (the reference replay
kept only the newest message per topic).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ccr_replay.friction.errors import FrictionError
from ccr_replay.friction.ground_cone import GroundCone, GroundConeEstimator
from ccr_replay.friction.hand_cone import HandConeEstimator
from ccr_replay.friction.modes import SlipLatch, detect_walls
from ccr_replay.friction.params import FrictionParams
from ccr_replay.io.samples import WrenchSample  # the planar stream's sample, re-exported

__all__ = ["FrictionEstimate", "FrictionEstimator", "WrenchSample"]


@dataclass(frozen=True)
class FrictionEstimate:
    """The friction stage's output after one sample.

    t: log time of the last wrench sample [s] (NaN before any).
    mu_hand: μ_h in use (the prior until trusted) [-]; theta_hand: filtered cone half-angle
        [rad]; hand_trusted: θ > atan(trust_mu).
    hand_rows, hand_offsets: (2, 3) rows over (F_n, F_t, τ), order [slide_positive,
        slide_negative], A @ w ≤ b.
    ground: the ground cone (polygon, split rows over (F_x, F_y, τ) in P).
    hand_mode: "none" (F_n ≤ contact_force), "stick", "slide_positive", "slide_negative"
        (sign of d s_h/dt). ground_mode: "stick", "slide_positive", "slide_negative" (sign of
        the object's x velocity), from the ground rows whether the hand touches or not.
    walls_allowed: whether ground constraints are frozen; wall_left, wall_right: wall contact.
    hand_slack, ground_slack: (positive, negative) max(A·w − b) [N] of the last sample.
    """

    t: float
    mu_hand: float
    theta_hand: float
    hand_trusted: bool
    hand_rows: NDArray[np.float64]
    hand_offsets: NDArray[np.float64]
    ground: GroundCone
    hand_mode: str
    ground_mode: str
    walls_allowed: bool
    wall_left: bool
    wall_right: bool
    hand_slack: tuple[float, float]
    ground_slack: tuple[float, float]

    @property
    def wall_contact(self) -> bool:
        """Any wall contact detected."""
        return self.wall_left or self.wall_right


def _nearer(slack: tuple[float, float]) -> str:
    """The slide direction of the nearer of two constraints (larger slack; positive on ties)."""
    return "slide_positive" if slack[0] >= slack[1] else "slide_negative"


class FrictionEstimator:
    """Streaming friction estimator (hand cone, ground cone, stick/slip, walls)."""

    def __init__(self, params: FrictionParams | None = None):
        self.params = params or FrictionParams()
        p = self.params
        if p.walls not in ("never", "always", "commands"):
            raise FrictionError(
                f"friction parameter 'walls' must be never|always|commands, got {p.walls!r}"
            )
        if p.ground.rebuild_every < 1:
            raise FrictionError("friction parameter 'ground.rebuild_every' must be >= 1")
        if p.mode.margin < 0 or p.mode.latch < 0 or p.mode.onset < 0:
            raise FrictionError(
                "friction parameters 'mode.margin', 'mode.latch' and 'mode.onset' must be >= 0"
            )
        self.hand = HandConeEstimator(p.hand)
        self.ground = GroundConeEstimator(p.ground)
        self._hand_latch = SlipLatch(p.mode.margin, p.mode.latch)
        self._ground_latch = SlipLatch(p.mode.margin, p.mode.latch)
        self._hand_onset = math.nan  # log time the current hand contact was established
        self._log_start = math.nan  # log time of the first wrench sample
        self._wall_primitive = False
        self._last_wall = False
        self._setup = True  # no contact-changing primitive has started yet
        #: True once the set-up's ground cone was dropped (the first primitive was a wall one)
        self.setup_discarded = False
        self._trust_angle = p.hand.trust_angle
        self._prior_angle = math.atan(p.hand.mu_prior)
        self._estimate = self._make(math.nan, "none", "stick", False, False, (-math.inf,) * 2,
                                    (-math.inf,) * 2)

    @property
    def walls_allowed(self) -> bool:
        """Whether walls are allowed now (ground constraints frozen)."""
        mode = self.params.walls
        return mode == "always" or (mode == "commands" and self._wall_primitive)

    @property
    def estimate(self) -> FrictionEstimate:
        """The latest estimate."""
        return self._estimate

    def _make(self, t, hand_mode, ground_mode, left, right, hs, gs) -> FrictionEstimate:
        a, b = self.hand.rows()
        theta = self.hand.theta
        trusted = theta > self._trust_angle
        return FrictionEstimate(
            t=t,
            mu_hand=math.tan(theta) if trusted else self.params.hand.mu_prior,
            theta_hand=theta,
            hand_trusted=trusted,
            hand_rows=a,
            hand_offsets=b,
            ground=self.ground.cone,
            hand_mode=hand_mode,
            ground_mode=ground_mode,
            walls_allowed=self.walls_allowed,
            wall_left=left,
            wall_right=right,
            hand_slack=hs,
            ground_slack=gs,
        )

    def update(self, sample: object) -> FrictionEstimate:
        """Process one stream sample (see the module docstring) and return the estimate."""
        if hasattr(sample, "f_normal"):
            return self._update_wrench(sample)
        if hasattr(sample, "primitive") and hasattr(sample, "event"):
            self._command(str(sample.primitive), str(sample.event))
        return self._estimate

    def _command(self, name: str, event: str) -> None:
        """A primitive starts or stops: switch walls (walls = "commands") and settle the
        provisional set-up cone (see `FrictionParams.provisional_setup`)."""
        p = self.params
        if event == "start":
            # a keep primitive ("hold") has the contacts of the primitive before it
            keep = name in p.keep_primitives
            wall = self._last_wall if keep else name in p.wall_primitives
            self._wall_primitive = self._last_wall = wall
            if self._setup and not keep:
                self._setup = False
                if wall and p.walls == "commands" and p.provisional_setup:
                    # the trial started at the wall: what was learnt so far may include wall
                    # load, so it cannot bound ground friction — back to the prior
                    self.ground.reset()
                    self.setup_discarded = True
        elif event == "stop":
            self._wall_primitive = False

    def _update_wrench(self, s: object) -> FrictionEstimate:
        try:
            t = float(s.t)
            f_x, f_y = float(s.f_x), float(s.f_y)
            f_n, f_t = float(s.f_normal), float(s.f_tangent)
        except (AttributeError, TypeError, ValueError) as exc:
            raise FrictionError(f"friction: bad wrench sample ({exc})") from None
        if not all(math.isfinite(v) for v in (t, f_x, f_y, f_n, f_t)):
            # a NaN/inf sample carries no information; the io layer reports such samples
            return self._estimate
        p = self.params
        in_contact = f_n > p.contact_force
        walls_allowed = self.walls_allowed
        if in_contact:
            self.hand.add(f_n, f_t)
            if not walls_allowed:
                self.ground.add(f_x, f_y)
        # classification against the constraints as they are after this sample
        if in_contact:
            # rows (−sin θ, ±cos θ, 0)·w ≤ 0 of the μ_h in use (θ itself once trusted)
            th = self.hand.theta
            if th <= self._trust_angle:
                th = self._prior_angle
            s_, c_ = math.sin(th), math.cos(th)
            hand_slack = (-s_ * f_n + c_ * f_t, -s_ * f_n - c_ * f_t)
            hand_mode = self._hand_latch.update(t, *hand_slack)
            if math.isnan(self._hand_onset):
                self._hand_onset = t
            if t - self._hand_onset < p.mode.onset:
                hand_mode = _nearer(hand_slack)  # contact just made: may slide
        else:
            self._hand_latch.reset()
            self._hand_onset = math.nan
            hand_slack = (-math.inf, -math.inf)
            hand_mode = "none"
        sp, sn, _ = self.ground.cone.slack(f_x, f_y)
        ground_slack = (sp, sn)
        # also without hand contact: a near-zero force sits at the hull's origin vertex, so the
        # ground "may slide" — no information is no licence to call a stick (§3.1)
        ground_mode = self._ground_latch.update(t, sp, sn)
        if math.isnan(self._log_start):
            self._log_start = t
        if t - self._log_start < p.mode.onset:
            ground_mode = _nearer(ground_slack)  # the object may still be settling
        left = right = False
        if walls_allowed and in_contact:
            left, right = detect_walls(sp, sn, p.wall.violation)
        self._estimate = self._make(t, hand_mode, ground_mode, left, right, hand_slack,
                                    ground_slack)
        return self._estimate
