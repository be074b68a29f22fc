"""|error| statistics, confusion matrices and row-wise scoring."""

import math

import numpy as np
import pandas as pd
import pytest

from ccr_replay.metrics import (
    CONTACT_MODES,
    Confusion,
    MetricsError,
    confusion,
    error_stats,
    nearest_vertex_error,
    score_source,
)


def test_error_stats_hand_computed():
    s = error_stats([-3.0, 4.0, 0.0, float("nan")])
    assert s.n == 3
    # |e| = 0, 3, 4: values below computed by hand.
    assert s.rmse == pytest.approx(math.sqrt(25.0 / 3.0), rel=1e-12)
    assert s.mean == pytest.approx(7.0 / 3.0, rel=1e-12)
    assert s.median == 3.0 and s.max == 4.0
    assert s.p95 == pytest.approx(3.9, rel=1e-12)  # linear: 3 + 0.9·(4 − 3)
    assert s.std == pytest.approx(math.sqrt((49 / 9 + 4 / 9 + 25 / 9) / 3), rel=1e-12)


def test_error_stats_empty_is_nan_and_json_none():
    s = error_stats([float("nan")])
    assert s.n == 0 and math.isnan(s.rmse)
    assert s.to_dict()["rmse"] is None


def test_confusion_counts_precision_recall_conservative_rate():
    gt = ["stick"] * 6 + ["slide_positive"] * 3 + ["slide_negative"] + [None]
    est = (["stick"] * 5 + ["slide_positive"]
           + ["stick", "slide_positive", "slide_positive"] + ["stick"] + ["stick"])
    c = confusion(gt, est, CONTACT_MODES)
    assert c.n == 10  # the None row is left out
    i = {k: j for j, k in enumerate(CONTACT_MODES)}
    assert c.matrix[i["stick"], i["stick"]] == 5
    assert c.matrix[i["slide_positive"], i["stick"]] == 1
    assert c.matrix[i["slide_negative"], i["stick"]] == 1
    # Estimated stick: 7 samples, 2 of them truly sliding.
    assert c.conservative_rate == pytest.approx(2 / 7)
    assert c.precision["stick"] == pytest.approx(5 / 7)
    assert c.recall["stick"] == pytest.approx(5 / 6)
    assert c.recall["slide_positive"] == pytest.approx(2 / 3)
    assert math.isnan(c.recall["none"])
    assert c.accuracy == pytest.approx(7 / 10)
    back = Confusion.from_dict(c.to_dict())
    assert np.array_equal(back.matrix, c.matrix)


def test_confusion_refuses_unknown_labels_and_length_mismatch():
    with pytest.raises(MetricsError, match="sliding"):
        confusion(["stick"], ["sliding"])
    with pytest.raises(MetricsError, match="2 GT labels"):
        confusion(["stick", "stick"], ["stick"])


def test_nearest_vertex_error():
    gt = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    est = np.array([[0.0, 0.1], [1.0, 0.0], [0.0, 1.3], [5.0, 5.0]])
    assert nearest_vertex_error(gt, est) == pytest.approx((0.1 + 0.0 + 0.3) / 3)
    assert math.isnan(nearest_vertex_error(gt, np.zeros((0, 2))))


def test_score_source_wraps_angles_and_skips_missing():
    ts = pd.DataFrame({
        "t": [0.0, 0.1, 0.2],
        "gt_theta_o": [3.1, 0.0, float("nan")],
        "kin_theta_o": [-3.1, 0.01, 0.0],
        "gt_hand_mode": ["stick", "slide_positive", None],
        "kin_hand_mode": ["stick", "stick", "stick"],
    })
    m = score_source(ts, "kin", "gt")
    # 3.1 vs −3.1 is 0.083 rad apart across π, not 6.2 rad.
    assert m["errors"]["theta_o"]["max"] == pytest.approx(2 * math.pi - 6.2, abs=1e-9)
    assert m["errors"]["theta_o"]["n"] == 2
    assert "s_hand" not in m["errors"]
    assert m["modes"]["hand"]["conservative_rate"] == pytest.approx(0.5)
