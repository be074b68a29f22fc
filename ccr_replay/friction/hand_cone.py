"""Hand (palm–object) friction cone estimator, thesis eq. (3.1) and DESIGN §6.

Per sample θ_meas = min(atan2(|F_t|, F_n + ε), π/2) goes through the increase-only filter of
eq. (A.3); μ_h = tan θ. The hand cone is symmetric about the palm normal, so one θ serves both
boundaries. Until θ > atan(trust_mu) the conservative prior μ_h = mu_prior is reported.

Constraint rows act on hand components w = (F_n, F_t, τ) [N, N, N·m] of the wrench by the hand
on the object; they have unit normals:

- row "slide_positive": (−sin θ, +cos θ, 0)·w ≤ 0, i.e. F_t ≤ μ_h F_n — at this boundary the hand
  slides along +t̂_h relative to the object (d s_h/dt > 0, ContactState sign convention);
- row "slide_negative": (−sin θ, −cos θ, 0)·w ≤ 0, i.e. −F_t ≤ μ_h F_n.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ccr_replay.friction.params import HandConeParams
from ccr_replay.model.hull import ScalarBoundaryFilter

__all__ = ["HandConeEstimator", "hand_cone_rows", "hand_theta_measurement"]


def hand_theta_measurement(f_normal: float, f_tangent: float, epsilon: float) -> float:
    """θ_meas = min(atan2(|F_t|, F_n + ε), π/2) [rad] (eq. 3.1), F in N."""
    return min(math.atan2(abs(f_tangent), f_normal + epsilon), math.pi / 2)


def hand_cone_rows(mu: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Rows (A (2, 3), b (2,)) of the hand cone for μ_h, order [slide_positive, slide_negative]."""
    th = math.atan(mu)
    s, c = math.sin(th), math.cos(th)
    return np.array([[-s, c, 0.0], [-s, -c, 0.0]]), np.zeros(2)


class HandConeEstimator:
    """Streaming μ_h estimate: `add(f_normal, f_tangent)` per in-contact sample."""

    def __init__(self, params: HandConeParams | None = None):
        self.params = params or HandConeParams()
        p = self.params
        self._filter = ScalarBoundaryFilter(p.alpha, p.step_ratio, p.warmup_samples)
        self._rows_mu = math.nan
        self._rows: tuple[NDArray[np.float64], NDArray[np.float64]] = hand_cone_rows(p.mu_prior)

    @property
    def n_samples(self) -> int:
        """Samples fed so far."""
        return self._filter.n_samples

    @property
    def theta(self) -> float:
        """Filtered cone half-angle θ [rad] (0 before any sample)."""
        return self._filter.value

    @property
    def trusted(self) -> bool:
        """True once θ > atan(trust_mu)."""
        return self.theta > self.params.trust_angle

    @property
    def mu_estimate(self) -> float:
        """tan θ, the filter's own estimate, trusted or not [-]."""
        return math.tan(self.theta)

    @property
    def mu(self) -> float:
        """The μ_h in use: tan θ once trusted, the prior before [-]."""
        return self.mu_estimate if self.trusted else self.params.mu_prior

    def add(self, f_normal: float, f_tangent: float) -> float:
        """Feed one sample [N]; returns the updated θ [rad]."""
        q = hand_theta_measurement(f_normal, f_tangent, self.params.epsilon)
        return self._filter.update(q)

    def rows(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Current constraint rows (see module docstring) for the μ_h in use (do not modify)."""
        mu = self.mu
        if mu != self._rows_mu:
            self._rows = hand_cone_rows(mu)
            self._rows_mu = mu
        return self._rows
