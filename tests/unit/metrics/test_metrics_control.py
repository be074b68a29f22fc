"""Commanded vs realised motions (Fig. 5-5) on hand-made traces."""

import math

import numpy as np
import pytest

from ccr_replay.metrics import commanded_motions, summarise_motions


def test_ratios_errors_and_skips():
    t = np.arange(0.0, 10.0, 0.01)
    # θ_o: a 0.1 rad pivot over [1, 3] fully realised; s_h: 8 mm of a commanded 10 mm over
    # [4, 6]; s_g has no truth (NaN) during its command; one command cut by the log's end.
    theta = np.clip((t - 1.0) / 2.0, 0.0, 1.0) * 0.1 + math.pi - 0.05  # crosses +π: wraps
    theta = np.mod(theta + math.pi, 2 * math.pi) - math.pi
    s_hand = np.clip((t - 4.0) / 2.0, 0.0, 1.0) * 0.008
    s_ground = np.full_like(t, np.nan)
    commands = [
        {"primitive": "pivot", "t_start": 1.0, "t_stop": 3.0, "delta_theta_o": 0.1},
        {"primitive": "slide_hand_right", "t_start": 4.0, "t_stop": 6.0, "delta_s_hand": 0.01},
        {"primitive": "slide_object_right", "t_start": 6.0, "t_stop": 8.0,
         "delta_s_ground": 0.01},
        {"primitive": "pivot", "t_start": 9.0, "t_stop": 9.99, "delta_theta_o": 0.1,
         "truncated": True},
    ]
    ms = commanded_motions(t, {"theta_o": theta, "s_hand": s_hand, "s_ground": s_ground},
                           commands)
    assert [(m["primitive"], m["quantity"]) for m in ms] == [
        ("pivot", "theta_o"), ("slide_hand_right", "s_hand")]
    # Wrapped difference across ±π: the pivot realised its 0.1 rad, not 0.1 − 2π.
    assert ms[0]["ratio"] == pytest.approx(1.0, abs=1e-9)
    assert ms[1]["ratio"] == pytest.approx(0.8, abs=1e-9)
    # Control error = target − current: Δ at the start, Δ − realised at the end.
    assert ms[1]["error"][0] == pytest.approx(0.01) and ms[1]["error"][-1] == pytest.approx(0.002)
    s = summarise_motions(ms)
    assert s["s_hand"]["final_error_median"] == pytest.approx(0.002)
    assert s["theta_o"]["n"] == 1 and "s_ground" not in s


def test_table51_definitions_on_known_polygons():
    from ccr_replay.metrics.table51 import table51_errors

    # (a) a 6×10 cm rectangle leaning on a right wall at x = 0, ground y = 0, estimated 3 mm
    # too low and 4 mm into the wall on every frame.
    est = np.array([[-0.06, -0.003], [0.004, 0.02], [-0.02, 0.1], [-0.08, 0.07]])
    r = table51_errors("wall_pivot", [est, est], 0.0, 0.0, "right")
    assert r["n"] == 2
    assert r["rmse_y"] == pytest.approx(0.003) and r["rmse_x"] == pytest.approx(0.004)
    assert r["rmse"] == pytest.approx(math.sqrt((0.003**2 + 0.004**2) / 2))
    # (b) pivot vertex 5 mm from the corner (3, 4 mm off).
    tri = np.array([[0.003, 0.004], [-0.1, 0.05], [-0.02, 0.12]])
    assert table51_errors("triangle_pivot", [tri], 0.0, 0.0, "right")["rmse"] == pytest.approx(
        0.005)
    # (c) left wall at x = −0.2: the GT top corner away from the wall is (−0.14, 0.1); the
    # nearest estimated vertex is 2 mm to its right.
    gt = np.array([[-0.2, 0.0], [-0.14, 0.0], [-0.14, 0.1], [-0.2, 0.1]])
    est_c = gt + np.array([0.002, 0.0])
    r = table51_errors("object_corner", [est_c], 0.0, -0.2, "left", [gt])
    assert r["rmse"] == pytest.approx(0.002)
