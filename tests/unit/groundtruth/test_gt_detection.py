"""Tag detection backends: corner order, pixel convention, agreement, robustness."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from ccr_replay.groundtruth import (
    DetectorParams,
    GroundTruthError,
    make_detector,
    official_tag_bits,
    opencv_rotation_steps,
)
from ccr_replay.groundtruth.camera import CameraModel
from ccr_replay.groundtruth.synthetic import (
    SyntheticTag,
    default_camera,
    default_extrinsics,
    render_tags,
    tag_corners_in_plane,
)

CAM = default_camera()
T = default_extrinsics()
# Tag poses spanning all four quadrants of in-plane rotation and several image positions.
POSES = [(-0.08, 0.06, 0.2), (0.05, 0.15, 1.9), (0.0, 0.1, -2.6), (0.09, 0.18, -1.2),
         (-0.03, 0.2, 3.1)]


@pytest.fixture(scope="module")
def frames():
    out = []
    for k, (x, y, th) in enumerate(POSES):
        tag = SyntheticTag(5, 0.035, x, y, th, 0.03)
        img = render_tags(CAM, T, [tag], seed=k)
        out.append((img, CAM.project_from_plane(tag_corners_in_plane(tag), T)))
    return out


def test_official_bits_match_pupil_decoding():
    # pupil-apriltags is an independent implementation of the official family: an 8x8 image of
    # our official bit pattern (padded with a white quiet zone, upscaled) must decode as id 0
    # with corner 0 at the image's bottom-left (official order: lb, rb, rt, lt).
    bits = official_tag_bits()
    img = np.full((10, 10), 255, np.uint8)
    img[1:9, 1:9] = bits
    img = cv2.resize(img, (300, 300), interpolation=cv2.INTER_NEAREST)
    det = make_detector(DetectorParams(backend="pupil", corner_frame="official")).detect(img)
    assert [d.tag_id for d in det] == [0]
    c = det[0].corners  # pupil's own order (only the 0.5 px convention shift applied)
    # bottom-left = large v, small u (pixels 30..270 are the black square)
    assert c[0][0] < 150 < c[0][1]
    assert c[1][0] > 150 and c[1][1] > 150
    assert c[2][0] > 150 > c[2][1]


def test_opencv_rotation_is_measured():
    d = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
    img = cv2.aruco.generateImageMarker(d, 0, 8, borderBits=1)
    k = opencv_rotation_steps()
    assert np.array_equal(np.rot90(img, k), official_tag_bits())


@pytest.mark.parametrize("backend", ["opencv", "pupil"])
def test_corners_in_normalised_order_and_pixel_convention(frames, backend):
    det = make_detector(DetectorParams(backend=backend))
    errs = []
    for img, truth in frames:
        found = det.detect(img)
        assert [d.tag_id for d in found] == [5]
        errs.append(np.linalg.norm(found[0].corners - truth, axis=1))
    errs = np.concatenate(errs)
    # Exact synthetic corners: measured median 0.08 px (OpenCV) / 0.04 px (pupil); the worst
    # corner, 0.87 px (OpenCV) at θ = 3.1 rad (edges 2.4° off the pixel axes), comes from the
    # quad fit, not the convention. A wrong corner order is off by the tag side (~40 px), a
    # wrong pixel convention shifts *every* corner by 0.5·√2 = 0.71 px: the median bound 0.2 px
    # rejects the latter, the max bound 1.2 px the former while allowing the measured worst.
    assert np.median(errs) < 0.2
    assert np.max(errs) < 1.2


def test_backends_agree_below_half_a_pixel_with_distortion():
    cam = CameraModel(640, 480, CAM.K, np.array([-0.12, 0.05, 0.001, -0.0008, 0.0]))
    a = make_detector(DetectorParams(backend="opencv"))
    b = make_detector(DetectorParams(backend="pupil"))
    diffs = []
    for k, (x, y, th) in enumerate(POSES[:3]):
        img = render_tags(cam, T, [SyntheticTag(7, 0.04, x, y, th, 0.03)], seed=10 + k)
        da, db = a.detect(img), b.detect(img)
        assert len(da) == len(db) == 1
        diffs.append(np.linalg.norm(da[0].corners - db[0].corners, axis=1))
    # DESIGN §5 acceptance: the backends agree to < 0.5 px median.
    assert np.median(np.concatenate(diffs)) < 0.5


def test_opencv_texture_frame_rotates_the_order(frames):
    x, y, th = POSES[0]
    tag = SyntheticTag(5, 0.035, x, y, th, 0.03)
    img = render_tags(CAM, T, [tag], seed=3, tag_frame="official")
    truth = CAM.project_from_plane(tag_corners_in_plane(tag), T)
    off = make_detector(DetectorParams(corner_frame="official")).detect(img)[0].corners
    tex = make_detector(DetectorParams(corner_frame="opencv-texture")).detect(img)[0].corners
    assert np.allclose(np.roll(tex, opencv_rotation_steps(), axis=0), off)
    # an officially printed tag is read right with corner_frame="official"
    assert np.max(np.linalg.norm(off - truth, axis=1)) < 1.2
    tex_p = make_detector(DetectorParams(backend="pupil", corner_frame="opencv-texture"))
    assert np.allclose(tex_p.detect(img)[0].corners, tex, atol=0.5)


def test_no_tag_and_bad_input():
    blank = np.full((480, 640, 3), 128, np.uint8)
    for backend in ("opencv", "pupil"):
        assert make_detector(DetectorParams(backend=backend)).detect(blank) == []
    with pytest.raises(GroundTruthError, match="uint8"):
        make_detector().detect(np.zeros((10, 10), np.float32))
    with pytest.raises(GroundTruthError, match="backend"):
        make_detector(DetectorParams(backend="nope"))  # type: ignore[arg-type]


def test_roi_tracking_matches_full_frame_and_finds_new_tags():
    full = make_detector(DetectorParams(roi_tracking=False))
    roi = make_detector(DetectorParams(roi_tracking=True, roi_full_every=4))
    seen = []
    for k in range(8):
        tags = [SyntheticTag(5, 0.035, -0.05 + 0.004 * k, 0.1, 0.3 + 0.02 * k, 0.03)]
        if k >= 3:  # a second tag appears far from the first one's crop
            tags.append(SyntheticTag(9, 0.035, 0.12, 0.2, 0.0, 0.03))
        img = render_tags(CAM, T, tags, seed=40 + k)
        a = {d.tag_id: d.corners for d in full.detect(img)}
        b = {d.tag_id: d.corners for d in roi.detect(img)}
        seen.append(set(b))
        for tid in set(a) & set(b):
            # same detector on a crop: identical up to the crop's effect on thresholding
            assert np.max(np.abs(a[tid] - b[tid])) < 0.2
        assert 5 in b
    # tag 9 (from frame 3) is found at the latest at the next forced full frame (frame 4)
    assert all(9 in s for s in seen[4:])
    assert roi.roi_frames > 0 and roi.full_frames >= 2
