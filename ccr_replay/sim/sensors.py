"""Simulated sensors: wrist F/T, hand pose (proprioception) and timestamp jitter (DESIGN §4).

Noise model (units SI; frames as published, DESIGN §3.3):
- F/T: the true environment-on-hand wrench in the `ee` frame about the TCP, plus a bias
  (drawn once, then a random walk: slow drift), plus white Gaussian noise, then quantised to the
  ATI Gamma resolution (1/160 N, 1/2000 N m; thesis §2.1).
- Hand pose: true TCP pose in P plus white noise (~0.1 mm, ~0.05°).
- Stamps: header stamp = sample time + clipped Gaussian jitter; log (receive) time = sample time
  + a uniform latency. Every draw comes from the generator handed in, in a fixed order.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ccr_replay.sim.scenario import NoiseSpec

__all__ = ["FTSensor", "PoseSensor", "StampClock"]


class FTSensor:
    """Wrist force/torque sensor (6 axes, frame `ee`: x = n̂_h, y = t̂_h, z = z_P)."""

    def __init__(self, noise: NoiseSpec, rng: np.random.Generator, rate_hz: float) -> None:
        self.noise = noise
        self.rng = rng
        self.dt = 1.0 / rate_hz
        sf, st = noise.force_bias_std, noise.torque_bias_std
        self.bias = np.concatenate([rng.normal(0.0, sf, 3), rng.normal(0.0, st, 3)])
        self._walk = np.array([noise.force_bias_walk] * 3 + [noise.torque_bias_walk] * 3)
        self._white = np.array([noise.force_std] * 3 + [noise.torque_std] * 3)
        q = np.array([noise.force_quantum] * 3 + [noise.torque_quantum] * 3)
        self._q = np.where(q > 0, q, 1.0)
        self._quantise = q > 0

    def measure(self, true_ee: NDArray[np.float64]) -> NDArray[np.float64]:
        """One reading (force xyz, torque xyz) [N, N m] from the true wrench in `ee`."""
        self.bias = self.bias + self.rng.normal(0.0, 1.0, 6) * self._walk * np.sqrt(self.dt)
        raw = np.asarray(true_ee, dtype=float) + self.bias + self.rng.normal(0.0, 1.0, 6) \
            * self._white
        return np.where(self._quantise, np.round(raw / self._q) * self._q, raw)


class PoseSensor:
    """Hand pose (x_h, y_h, θ_h) in P with white noise [m, m, rad]."""

    def __init__(self, noise: NoiseSpec, rng: np.random.Generator) -> None:
        self.sigma = np.array([noise.position_std, noise.position_std, noise.angle_std])
        self.rng = rng

    def measure(self, true_pose: NDArray[np.float64]) -> NDArray[np.float64]:
        """One reading of the TCP pose in P."""
        return np.asarray(true_pose, dtype=float) + self.rng.normal(0.0, 1.0, 3) * self.sigma


class StampClock:
    """Header stamps with jitter and log times with latency, both in integer ns."""

    def __init__(self, noise: NoiseSpec, rng: np.random.Generator, start_ns: int = 0) -> None:
        self.noise = noise
        self.rng = rng
        self.start_ns = int(start_ns)

    def stamps(self, t: float) -> tuple[int, int]:
        """(header stamp, log time) [ns] for a sample taken at sim time `t` [s]."""
        s = self.noise.stamp_jitter_std
        jitter = float(np.clip(self.rng.normal(0.0, s), -3 * s, 3 * s)) if s > 0 else 0.0
        lo, hi = self.noise.latency
        latency = float(self.rng.uniform(lo, hi)) if hi > lo else float(lo)
        header = self.start_ns + max(round((t + jitter) * 1e9), 0)
        log = self.start_ns + round((t + max(latency, 0.0)) * 1e9)
        return header, log
