"""Acceptance of the vision heuristic on the committed fixture logs (issue 8): vertices found in
≥ 90% of the frames with the object in view, median nearest-vertex error ≤ 5 mm, the true
vertex count in ≥ 80% of the frames, and the same frame always giving the same answer."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from ccr_replay.io import open_log
from ccr_replay.vision import VisionEstimator, VisionParams
from ccr_replay.vision.replay import replay_log, score_frames

ROOT = Path(__file__).resolve().parents[2]
MANIFEST = ROOT / "datasets" / "manifest.toml"
FIXTURES = [e["file"] for e in tomllib.loads(MANIFEST.read_text()).get("fixtures", [])]
# every 5th frame (6 per second of log) keeps the whole set to a few seconds of CPU
EVERY = 5


@pytest.mark.parametrize("name", FIXTURES)
def test_fixture_acceptance(name: str) -> None:
    path = ROOT / "datasets" / name
    assert path.exists(), f"{path} listed in the manifest is missing"
    with open_log(path) as log:
        rep = replay_log(log, VisionParams(), every=EVERY)
        oracle = log.oracle()
    res = score_frames(rep, oracle)
    assert res["scored"] and res["frames_in_view"] >= 0.9 * res["frames"]
    assert res["estimated_fraction_in_view"] >= 0.90, res
    assert res["vertex_error_mm"]["median"] <= 5.0, res
    assert res["vertex_count_correct"] >= 0.80, res


def test_same_frame_same_answer_on_a_fixture() -> None:
    """Process the same camera frames twice in opposite orders (with the palm seed of each
    frame's own time): identical vertices."""
    path = ROOT / "datasets" / FIXTURES[0]
    frames, seeds = [], []
    with open_log(path) as log:
        est = VisionEstimator()
        est.set_camera(log.camera_info(), log.camera_in_plane())
        for s in log.stream():
            if hasattr(s, "image"):
                if s.index % 40 == 20:
                    frames.append(s)
                    seeds.append((est.hand_pose, est.f_normal))  # the state at this frame
                if len(frames) == 4:
                    break
            elif hasattr(s, "f_normal"):
                est.update_normal_force(s.t, s.f_normal)
            elif hasattr(s, "theta_h"):
                est.update_hand_pose(s.t, s.x_h, s.y_h, s.theta_h)
        cam = (log.camera_info(), log.camera_in_plane())

    def run(order):
        out = {}
        for k in order:
            e = VisionEstimator()
            e.set_camera(*cam)
            pose, fn = seeds[k]
            e.update_hand_pose(0.0, *pose)
            e.update_normal_force(0.0, fn)
            r = e.update(frames[k])
            assert r is not None
            out[k] = r.vertices
        return out

    a = run(range(len(frames)))
    b = run(reversed(range(len(frames))))
    for k in a:
        assert np.array_equal(a[k], b[k])
