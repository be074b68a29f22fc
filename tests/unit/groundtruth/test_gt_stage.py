"""End-to-end GT stage on a rendered sequence: accuracy, labels, robustness, cache."""

from __future__ import annotations

import json

import numpy as np
import pytest
from gt_scene import TAG_Z, render_sequence

from ccr_replay.groundtruth import (
    DetectionCache,
    DetectorParams,
    GroundTruthParams,
    GroundTruthStage,
    LabelParams,
)
from ccr_replay.groundtruth.synthetic import default_camera, default_extrinsics
from ccr_replay.model import wrap_angle

RATE = 30.0
N = 60


def _truth():
    """Square (90 mm) resting on the ground y = 0: still 0.5 s, slides +x at 12 mm/s for 1 s,
    still 0.5 s; the palm sits flush on its top face and moves with it."""
    t = np.arange(N) / RATE
    x = np.clip(t - 0.5, 0.0, 1.0) * 0.012 - 0.01
    obj = np.column_stack([x, np.full(N, 0.045), np.zeros(N)])
    hand = np.column_stack([x + 0.005, np.full(N, 0.09), np.zeros(N)])
    return t, obj, hand


@pytest.fixture(scope="module")
def sequence():
    t, obj, hand = _truth()
    frames, shape = render_sequence(obj, hand, no_tag=(10,), occlude={40: 0.45})
    frames[25].img = None  # an undecodable frame
    return t, obj, hand, frames, shape


def _params(backend="pupil"):
    return GroundTruthParams(detector=DetectorParams(backend=backend), tag_plane_z=TAG_Z,
                             labels=LabelParams(h_ground=0.0))


def _run(sequence, cache=None, backend="pupil"):
    t, _obj, hand, frames, shape = sequence
    stage = GroundTruthStage(shape, default_camera(), default_extrinsics(), _params(backend),
                             cache=cache)
    for f in frames:
        stage.update_frame(f)
    return stage, stage.finish(t, hand)


def test_accuracy_counts_and_labels(sequence):
    t, obj, _hand, _frames, _shape = sequence
    _stage, res = _run(sequence)
    c = res.counts
    assert c["frames"] == N and c["no_tag"] >= 1 and c["no_image"] == 1
    # frame 40's tag is 45 % covered: it is either not detected or rejected, never used
    assert res.table.loc[40, "status"] in ("no_tag", "rejected")
    # single missing frames are bridged by the smoother (gap 2/30 s < max_gap)
    assert c["gt_frames"] == N
    tab = res.table
    err = np.hypot(tab.x_o - obj[:, 0], tab.y_o - obj[:, 1])
    aerr = np.abs(wrap_angle(tab.theta_o - obj[:, 2]))
    # acceptance budget (issue 6): median ≤ 1 mm, p95 ≤ 3 mm, θ median ≤ 0.5°; the synthetic
    # frames are cleaner than MuJoCo's, so the same bounds leave a wide margin here
    assert np.median(err) < 1e-3 and np.percentile(err, 95) < 3e-3
    assert np.degrees(np.median(aerr)) < 0.5
    # s_h = t_h·(r_h − r_o) = +5 mm throughout
    assert np.allclose(tab.s_hand, 0.005, atol=1e-3)
    # s_g: ground contact centre x relative to the start: 0 → 12 mm
    assert abs(tab.s_ground.iloc[-1] - 0.012) < 1e-3
    assert set(tab.ground_geometry) == {"flush"} and set(tab.hand_geometry) == {"flush"}
    # ground stick / slide: compare outside ±0.2 s of the two velocity steps (transition window)
    away = (np.abs(t - 0.5) > 0.2) & (np.abs(t - 1.5) > 0.2)
    truth = np.where((t > 0.5) & (t < 1.5), "slide_positive", "stick")
    agree = np.mean(tab.ground_mode.to_numpy()[away] == truth[away])
    assert agree >= 0.95
    # the hand moves with the object: it sticks
    assert np.mean(tab.hand_mode.to_numpy()[away] == "stick") >= 0.95


def test_second_run_uses_the_cache_and_does_no_detection(sequence, tmp_path):
    cache = DetectionCache(tmp_path)
    log = tmp_path / "fake.mcap"
    log.write_bytes(b"log content")
    params = _params()
    view = cache.for_log(log, params.detector)
    stage1, res1 = _run(sequence, cache=view)
    view.flush()
    assert stage1.detection_calls == N - 1  # the undecodable frame is not cached
    files = list((tmp_path / "detections").rglob("*.json"))
    assert len(files) == 1 and not list(tmp_path.rglob(".tmp-*"))
    json.loads(files[0].read_text())  # a complete, valid file
    view2 = cache.for_log(log, params.detector)
    decodes_before = sum(f.decodes for f in sequence[3])
    stage2, res2 = _run(sequence, cache=view2)
    assert stage2.detection_calls == 0 and view2.hits == N - 1
    # only the undecodable frame was decoded again
    assert sum(f.decodes for f in sequence[3]) - decodes_before == 1
    assert np.allclose(res1.table.x_o, res2.table.x_o, equal_nan=True)
    # a different backend, or different content, is a different key
    other = cache.for_log(log, DetectorParams(backend="opencv"))
    assert len(other) == 0
    log.write_bytes(b"other content")
    assert len(cache.for_log(log, params.detector)) == 0


def test_no_camera_counts_every_frame(sequence):
    t, _obj, hand, frames, shape = sequence
    stage = GroundTruthStage(shape, None, None, _params())
    for f in frames[:5]:
        assert stage.update_frame(f).status == "no_image"
    res = stage.finish(t, hand)
    assert res.counts["no_image"] == 5 and res.counts["gt_frames"] == 0
    assert set(res.table.ground_mode) == {"unknown"}


def test_pnp_method_agrees_with_planar(sequence):
    _t, obj, _hand, frames, shape = sequence
    p = GroundTruthParams(detector=DetectorParams(backend="pupil"), tag_plane_z=TAG_Z,
                          method="pnp")
    stage = GroundTruthStage(shape, default_camera(), default_extrinsics(), p)
    for f in frames[:8]:
        stage.update_frame(f)
    ok = [r for r in stage.frames if r.status == "ok"]
    assert len(ok) == 8
    # free 6-DoF PnP of a 50 mm tag at 0.55 m: ~1 mm of depth/position noise allowed
    for r in ok:
        assert np.hypot(*(r.object_pose[:2] - obj[r.index, :2])) < 2e-3
