"""A simulated run with the camera: image, camera info and TF topics, tags visible."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from mcap.reader import make_reader

from ccr_replay.io import open_log, typestore
from ccr_replay.sim import PALM_TAG_ID, load_scenario, simulate

SCENARIO = Path(__file__).resolve().parents[1] / "unit" / "sim" / "scenarios" / "test_camera.toml"


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    sc = load_scenario(SCENARIO)
    out = tmp_path_factory.mktemp("cam") / "cam.mcap"
    return sc, simulate(sc, out, "mcap")


def test_camera_topics_at_rate(run):
    sc, res = run
    with open_log(res.path) as log:
        info = log.camera_info()
        frames = list(log.frames())
        oracle = log.oracle()
        T = log.camera_in_plane()
    assert (info.width, info.height) == (640, 480)
    # 1.0 s at 30 Hz of sim time (first frame at the first tick): 30 or 31 frames
    assert 30 <= len(frames) <= 31
    # frames at k/30 s, to the 0.5 ms physics step
    assert np.all(np.abs(np.diff([f.t for f in frames]) - 1 / 30) <= 0.0005 + 1e-9)
    # /tf_static carries the calibrated (perturbed) extrinsics, the oracle the true ones:
    # they differ by the camera's extrinsics error (defaults 1 mm, 0.2 deg) but not by 1 cm
    assert T.shape == (4, 4)
    with res.path.open("rb") as fh:
        raw = next(m for _s, ch, m in make_reader(fh).iter_messages(topics=["/ccr/sim/state"]))
    state = typestore().deserialize_cdr(bytes(raw.data), "ccr_msgs/msg/SimState")
    p = state.camera_in_base.position
    p_true = np.array([p.x, p.z, -p.y])  # base -> P: x_P = x_b, y_P = z_b, z_P = -y_b
    assert np.linalg.norm(p_true - np.array(sc.camera.get("position", (0.0, 0.10, 0.55)))) \
        < 1e-9
    d = np.linalg.norm(T[:3, 3] - p_true)
    assert 1e-6 < d < 0.01
    assert len(oracle) == round(1.0 * 200)


def test_tags_are_visible_in_the_frames(run):
    sc, res = run
    det = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(
        cv2.aruco.DICT_APRILTAG_36h11))
    with open_log(res.path) as log:
        frames = list(log.frames())
        first, last = frames[0].image(), frames[-1].image()
    from ccr_replay.shapes import load_shape

    tag = load_shape(sc.object.shape).tag_id
    for img in (first, last):
        _corners, ids, _ = det.detectMarkers(img)
        assert ids is not None and {tag, PALM_TAG_ID} <= set(ids.ravel().tolist())
