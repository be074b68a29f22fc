"""The committed fixture logs (issue 5): manifest, checksums, topics, tags, silhouettes, distortion.

These tests read the committed files in `datasets/fixtures/`; they never regenerate them. The
expected silhouettes come from the oracle (`/ccr/sim/state`: object vertices, true camera pose)
projected with OpenCV and the published CameraInfo, independently of the renderer.
"""

from __future__ import annotations

import hashlib
import math
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import cv2
import numpy as np
import pytest

from ccr_replay.io import open_log, typestore
from ccr_replay.shapes import load_shape
from ccr_replay.sim.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
DATASETS = ROOT / "datasets"
MANIFEST = DATASETS / "manifest.toml"
ROWS = tomllib.loads(MANIFEST.read_text())["fixtures"]
IDS = [Path(r["file"]).name for r in ROWS]
PALM_TAG_ID = 10

# DESIGN §3.3: topic → nominal rate [Hz] (None: once / on change)
TOPICS = {
    "/ccr/ee_pose": 200.0,
    "/ccr/ft_wrench": 200.0,
    "/ccr/camera/image/compressed": 30.0,
    "/ccr/camera/camera_info": 30.0,
    "/tf_static": None,
    "/ccr/command": None,
    "/ccr/sim/state": 200.0,
}


def _files(path: Path) -> list[Path]:
    if path.is_file():
        return [path]
    return sorted((p for p in path.rglob("*") if p.is_file()),
                  key=lambda p: p.relative_to(path).as_posix())


def _detector() -> cv2.aruco.ArucoDetector:
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_APRILTAG
    d = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
    return cv2.aruco.ArucoDetector(d, params)


def _camera_in_base(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """True optical-frame pose in base from the first SimState (read with rosbags directly)."""
    from rosbags.highlevel import AnyReader

    with AnyReader([path], default_typestore=typestore()) as reader:
        conns = [c for c in reader.connections if c.topic == "/ccr/sim/state"]
        for conn, _, raw in reader.messages(connections=conns):
            pose = reader.deserialize(raw, conn.msgtype).camera_in_base
            p, q = pose.position, pose.orientation
            return np.array([p.x, p.y, p.z]), np.array([q.x, q.y, q.z, q.w])
    raise AssertionError(f"{path}: no /ccr/sim/state message")


def _rot_xyzw(q: np.ndarray) -> np.ndarray:
    x, y, z, w = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


class _Projector:
    """Plane points → pixels with the published intrinsics and the oracle's true extrinsics."""

    def __init__(self, path: Path, K: np.ndarray, D: np.ndarray) -> None:
        c, q = _camera_in_base(path)
        R_bc = _rot_xyzw(q)  # optical → base
        self.rvec, _ = cv2.Rodrigues(R_bc.T)
        self.tvec = -R_bc.T @ c
        self.K, self.D = K, D

    def __call__(self, pts_plane: np.ndarray, distort: bool = True) -> np.ndarray:
        # base = (x_P, −z_P, y_P) (DESIGN §3.3)
        pb = np.column_stack([pts_plane[:, 0], -pts_plane[:, 2], pts_plane[:, 1]])
        uv, _ = cv2.projectPoints(pb.reshape(-1, 1, 3), self.rvec, self.tvec, self.K,
                                  self.D if distort else None)
        return uv.reshape(-1, 2)


def _prism_mask(proj: _Projector, V: np.ndarray, half_t: float, shape: tuple[int, int],
                distort: bool = True) -> np.ndarray:
    """Silhouette of the extruded polygon: the filled outline of its projected, densely sampled
    front and back edges (dense so that distortion bends the outline)."""
    pts = []
    for z in (half_t, -half_t):
        for i in range(len(V)):
            a, b = V[i], V[(i + 1) % len(V)]
            s = np.linspace(0.0, 1.0, 24, endpoint=False)[:, None]
            e = a + s * (b - a)
            pts.append(np.column_stack([e, np.full(len(e), z)]))
    uv = proj(np.concatenate(pts), distort)
    hull = cv2.convexHull(np.round(uv * 16).astype(np.int32))
    m = np.zeros(shape, np.uint8)
    cv2.fillPoly(m, [hull], 1, shift=4)
    return m > 0


def _colour_mask(img: np.ndarray, rgb: tuple[int, int, int]) -> np.ndarray:
    """Pixels of the face's hue (±12°, circular; shading changes value, not hue), saturated and
    not dark; closed and filled (the tag inside the face is part of the silhouette)."""
    hsv = cv2.cvtColor(img, cv2.COLOR_BGR2HSV_FULL).astype(np.int16)  # hue 0..255
    ref = cv2.cvtColor(np.uint8([[rgb[::-1]]]), cv2.COLOR_BGR2HSV_FULL)[0, 0].astype(np.int16)
    dh = np.abs(hsv[..., 0] - ref[0])
    dh = np.minimum(dh, 256 - dh)
    m = ((dh <= 9) & (hsv[..., 1] >= 90) & (hsv[..., 2] >= 40)).astype(np.uint8)
    m = cv2.morphologyEx(m, cv2.MORPH_CLOSE, np.ones((5, 5), np.uint8))
    contours, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    out = np.zeros_like(m)
    if contours:
        cv2.drawContours(out, [max(contours, key=cv2.contourArea)], -1, 1, cv2.FILLED)
    return out > 0


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max((a | b).sum(), 1))


def _scenario(row: dict):
    return load_scenario(DATASETS / row["scenario"])


# --- manifest ------------------------------------------------------------------------------------


def test_manifest_covers_the_required_fixtures() -> None:
    files = {r["file"] for r in ROWS}
    assert "fixtures/triangle_mixed_short.mcap" in files  # `make demo`
    assert {r["format"] for r in ROWS} == {"bag", "rosbag2-sqlite3", "rosbag2-mcap", "mcap"}
    # a §5.1 (object-agnostic) trial in each of the four formats
    agnostic = {r["format"] for r in ROWS
                if "agnostic_" in r["scenario"] or "triangle_mixed" in r["scenario"]}
    assert agnostic == {"bag", "rosbag2-sqlite3", "rosbag2-mcap", "mcap"}
    for trial in ("wall_a_", "wall_b_", "wall_c_"):
        assert any(trial in r["scenario"] for r in ROWS), trial
    total = 0
    for r in ROWS:
        assert 10.0 <= r["duration_s"] <= 20.0, r["file"]
        assert r["size_bytes"] <= 10_000_000, r["file"]
        assert (DATASETS / r["scenario"]).is_file(), r["scenario"]
        total += r["size_bytes"]
    assert total <= 60_000_000


@pytest.mark.parametrize("row", ROWS, ids=IDS)
def test_manifest_checksum_and_size_match(row: dict) -> None:
    path = DATASETS / row["file"]
    h = hashlib.sha256()
    size = 0
    for f in _files(path):
        data = f.read_bytes()
        h.update(data)
        size += len(data)
    assert size == row["size_bytes"]
    assert h.hexdigest() == row["sha256"]


# --- contents ------------------------------------------------------------------------------------


@pytest.mark.parametrize("row", ROWS, ids=IDS)
def test_topics_rates_and_duration(row: dict) -> None:
    from rosbags.highlevel import AnyReader

    path = DATASETS / row["file"]
    with AnyReader([path], default_typestore=typestore()) as reader:
        counts: dict[str, int] = {}
        for c in reader.connections:
            counts[c.topic] = counts.get(c.topic, 0) + c.msgcount
        duration = (reader.end_time - reader.start_time) * 1e-9
    assert set(TOPICS) <= set(counts), sorted(counts)
    assert duration == pytest.approx(row["duration_s"], abs=0.5)
    for topic, hz in TOPICS.items():
        if hz is None:
            continue
        # dropped camera frames and start/end effects: within 5% of the nominal rate
        assert counts[topic] / duration == pytest.approx(hz, rel=0.05), topic
    assert counts["/tf_static"] == 1
    assert counts["/ccr/command"] >= 2  # at least one start/stop pair


@pytest.mark.parametrize("row", ROWS, ids=IDS)
def test_ccr_replay_info_lists_the_topics(row: dict) -> None:
    exe = Path(sys.executable).with_name("ccr-replay")
    env = {**os.environ, "COLUMNS": "200"}
    res = subprocess.run([str(exe), "info", str(DATASETS / row["file"])], capture_output=True,
                         text=True, timeout=120, env=env)
    assert res.returncode == 0, res.stderr
    out = res.stdout
    for topic, hz in TOPICS.items():
        assert topic in out, topic
        if hz is not None:
            line = next(ln for ln in out.splitlines() if topic in ln)
            rates = [float(tok) for tok in line.replace("Hz", " ").split()
                     if _is_number(tok)]
            assert any(abs(r - hz) <= 0.05 * hz for r in rates), line


def _is_number(tok: str) -> bool:
    try:
        return math.isfinite(float(tok))
    except ValueError:
        return False


@pytest.mark.parametrize("row", ROWS, ids=IDS)
def test_tags_detected_in_90_percent_of_frames(row: dict) -> None:
    sc = _scenario(row)
    tag_id = load_shape(sc.object.shape).tag_id
    log = open_log(DATASETS / row["file"])
    det = _detector()
    n = obj = palm = 0
    frames = list(log.frames())
    assert len(frames) >= 0.9 * 30 * row["duration_s"]
    # every third frame (a systematic sample of ~130-150 frames keeps the test fast; a 90% rate
    # measured on it has a binomial standard error of ~2.5%)
    for frame in frames[::3]:
        img = frame.image()
        assert img.shape == (480, 640, 3)
        _, ids, _ = det.detectMarkers(cv2.cvtColor(img, cv2.COLOR_BGR2GRAY))
        found = set() if ids is None else set(ids.ravel().tolist())
        n += 1
        obj += tag_id in found
        palm += PALM_TAG_ID in found
    assert obj / n >= 0.90, f"object tag {tag_id} in {obj}/{n} frames"
    assert palm / n >= 0.90, f"palm tag in {palm}/{n} frames"


def _sampled(row: dict, k: int = 6):
    """k evenly spaced frames with the oracle sample nearest in time."""
    log = open_log(DATASETS / row["file"])
    info = log.camera_info()
    oracle = log.oracle()
    assert info is not None and oracle is not None
    t_or = oracle["t"].to_numpy()
    # frames inside the oracle's time span (the first oracle sample follows the first physics
    # tick, a frame may be stamped at t = 0)
    frames = [f for f in log.frames() if t_or[0] <= f.t <= t_or[-1]]
    picks = [frames[i] for i in np.linspace(0, len(frames) - 1, k).round().astype(int)]
    out = []
    for f in picks:
        j = int(np.argmin(np.abs(t_or - f.t)))
        # the oracle runs at 200 Hz: the nearest sample is within half a period (+ jitter)
        assert abs(t_or[j] - f.t) < 0.004
        V = np.column_stack([oracle["vertices_x"].iloc[j], oracle["vertices_y"].iloc[j]])
        out.append((f.image(), V))
    return log, info, out


@pytest.mark.parametrize("row", ROWS, ids=IDS)
def test_silhouette_matches_the_projected_oracle_polygon(row: dict) -> None:
    sc = _scenario(row)
    shape = load_shape(sc.object.shape)
    _log, info, samples = _sampled(row)
    proj = _Projector(DATASETS / row["file"], info.K, info.D)
    for img, V in samples:
        want = _prism_mask(proj, V, 0.5 * sc.object.thickness, img.shape[:2])
        seen = _colour_mask(img, shape.face_colour_rgb)
        assert _iou(seen, want) >= 0.95


DISTORTED = [r for r in ROWS if np.any(np.asarray(
    (load_scenario(DATASETS / r["scenario"]).camera or {}).get("distortion", [0.0]) ) != 0)]


def test_a_fixture_has_lens_distortion() -> None:
    assert DISTORTED, "no fixture exercises undistortion"


@pytest.mark.parametrize("row", DISTORTED, ids=[Path(r["file"]).name for r in DISTORTED])
def test_with_distortion_the_projection_matches_only_after_undistortion(row: dict) -> None:
    sc = _scenario(row)
    shape = load_shape(sc.object.shape)
    log, info, samples = _sampled(row, k=4)
    assert np.any(info.D != 0)
    proj = _Projector(DATASETS / row["file"], info.K, info.D)
    det = _detector()
    oracle = log.oracle()
    tag_obj = shape.tag_corners()  # object frame, tag BL, BR, TR, TL
    half_t = 0.5 * sc.object.thickness
    for img, V in samples:
        seen = _colour_mask(img, shape.face_colour_rgb)
        with_d = _iou(seen, _prism_mask(proj, V, half_t, img.shape[:2], distort=True))
        without = _iou(seen, _prism_mask(proj, V, half_t, img.shape[:2], distort=False))
        assert with_d >= 0.95
        assert without < with_d - 0.02
    # tag corners: raw detections sit on the distorted projection; undistorted ones on the
    # pinhole projection (to 1 px: JPEG + noise + the detector's straight-edge fit)
    errs_raw, errs_und = [], []
    t_or = oracle["t"].to_numpy()
    for frame in list(log.frames())[::15]:
        corners, ids, _ = det.detectMarkers(cv2.cvtColor(frame.image(), cv2.COLOR_BGR2GRAY))
        if ids is None or shape.tag_id not in ids.ravel():
            continue
        c = corners[list(ids.ravel()).index(shape.tag_id)].reshape(4, 2)
        j = int(np.argmin(np.abs(t_or - frame.t)))
        x, y, th = (oracle[k].iloc[j] for k in ("x_o", "y_o", "theta_o"))
        R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
        P2 = tag_obj @ R.T + (x, y)
        P3 = np.column_stack([P2, np.full(4, half_t + 0.0008)])  # tag face (scene: 0.8 mm plate)
        pin = proj(P3, distort=False)
        # match detected corners to the expected ones by nearest neighbour (order-agnostic)
        und = cv2.undistortPoints(c.reshape(-1, 1, 2), info.K, info.D, P=info.K).reshape(-1, 2)
        errs_und.append(np.mean([np.min(np.linalg.norm(pin - u, axis=1)) for u in und]))
        errs_raw.append(np.mean([np.min(np.linalg.norm(pin - u, axis=1)) for u in c]))
    assert len(errs_und) >= 10
    assert float(np.median(errs_und)) < 1.0
    assert float(np.median(errs_raw)) > 2.0
