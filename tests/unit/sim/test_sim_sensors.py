"""Sensor models: quantisation, noise level, bias drift, stamps (DESIGN §4)."""

from __future__ import annotations

import numpy as np
import pytest

from ccr_replay.sim import NoiseSpec
from ccr_replay.sim.sensors import FTSensor, PoseSensor, StampClock


def test_ft_quantised_noisy_and_biased():
    noise = NoiseSpec()
    ft = FTSensor(noise, np.random.default_rng(1), rate_hz=200.0)
    truth = np.array([3.0, -1.0, 0.0, 0.0, 0.0, 0.2])
    r = np.array([ft.measure(truth) for _ in range(4000)])
    # ATI Gamma resolution: integer multiples of 1/160 N and 1/2000 N m
    assert np.allclose(r[:, :3] * 160, np.round(r[:, :3] * 160), atol=1e-9)
    assert np.allclose(r[:, 3:] * 2000, np.round(r[:, 3:] * 2000), atol=1e-9)
    # white noise sigma 0.06 N: the sample std of 4000 detrended readings is within 10%
    # (std of the estimate ~ 1/sqrt(2n) = 1.1%; the slow drift is removed by differencing)
    d = np.diff(r[:, 0]) / np.sqrt(2.0)
    assert np.std(d) == pytest.approx(noise.force_std, rel=0.10)
    # bias: initial sigma 0.15 N plus a 0.01 N/sqrt(s) walk over 20 s: |mean error| < 1 N
    assert abs(np.mean(r[:, 0]) - 3.0) < 1.0
    assert abs(np.mean(r[:, 0]) - 3.0) > 1e-3  # it is biased, not exact


def test_sensors_are_reproducible():
    a = FTSensor(NoiseSpec(), np.random.default_rng(7), 200.0)
    b = FTSensor(NoiseSpec(), np.random.default_rng(7), 200.0)
    w = np.array([1.0, 2.0, 0.0, 0.0, 0.0, 0.1])
    assert np.array_equal(a.measure(w), b.measure(w))
    p = PoseSensor(NoiseSpec(), np.random.default_rng(3))
    r = np.array([p.measure(np.zeros(3)) for _ in range(3000)])
    assert np.std(r[:, 0]) == pytest.approx(1e-4, rel=0.1)  # 0.1 mm
    assert np.std(r[:, 2]) == pytest.approx(np.radians(0.05), rel=0.1)  # 0.05 deg


def test_stamps_jitter_and_latency():
    noise = NoiseSpec()
    clock = StampClock(noise, np.random.default_rng(0), start_ns=10**9)
    for k in range(1, 500):
        t = k * 0.005
        header, log = clock.stamps(t)
        assert abs(header - (10**9 + t * 1e9)) <= 3 * noise.stamp_jitter_std * 1e9 + 1
        lat = log - (10**9 + t * 1e9)
        assert noise.latency[0] * 1e9 - 1 <= lat <= noise.latency[1] * 1e9 + 1
