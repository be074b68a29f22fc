"""The simulated camera against MuJoCo renders of a small scene of our own (DESIGN §3.3, §4).

The scene: a grey back plate, a fronto-parallel coloured box with an AprilTag 36h11 texture (made
with `cv2.aruco.generateImageMarker`), and the camera of `camera_mjcf`. Expected values come from
the geometry of the scene and OpenCV's own projection (`cv2.projectPoints`), never from the code
under test.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import cv2
import mujoco
import numpy as np
import pytest

from ccr_replay.errors import CcrReplayError
from ccr_replay.sim.camera import (
    CameraError,
    CameraParams,
    CameraSensor,
    camera_mjcf,
    plane_to_base,
)

# Object: a blue box centred at (x, y) in P, half sizes (hx, hy, 0.03), carrying on its front an
# orange plate 0.4 mm thick whose face is at z_P = +HZ (the sides of the box are not orange, so
# the orange silhouette is the front face alone, as in the simulator's scene).
HZ = 0.0304
FACE_RGBA = "0.85 0.35 0.10 1"
SIDE_RGBA = "0.20 0.25 0.60 1"
TAG_ID = 7
TAG_SIDE = 0.04  # black-square side of the tag [m]


def _tag_png(path: Path) -> None:
    """Write tag TAG_ID (36h11): 200 px black square plus a 50 px white quiet zone (2 cells)."""
    d = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
    img = cv2.aruco.generateImageMarker(d, TAG_ID, 200)  # 200 px = the black square (8 cells)
    img = cv2.copyMakeBorder(img, 50, 50, 50, 50, cv2.BORDER_CONSTANT, value=255)
    cv2.imwrite(str(path), cv2.cvtColor(img, cv2.COLOR_GRAY2BGR))


BACK_RGBA = "0.30 0.45 0.30 1"


def _scene(
    tmp: Path,
    params: CameraParams,
    boxes: list[tuple[float, float, float, float]],
    tag: bool,
    side_rgba: str = SIDE_RGBA,
) -> mujoco.MjModel:
    """A world with the camera, a back plate at z_P = −0.1 and coloured fronto-parallel boxes."""
    png = tmp / "tag.png"
    _tag_png(png)
    geoms = []
    for k, (x, y, hx, hy) in enumerate(boxes):
        c = plane_to_base((x, y, 0.0))
        geoms.append(
            f'<geom name="box{k}" type="box" pos="{c[0]} {c[1]} {c[2]}" '
            f'size="{hx} 0.03 {hy}" rgba="{side_rgba}"/>'
        )
        c = plane_to_base((x, y, HZ - 0.0002))
        geoms.append(
            f'<geom name="face{k}" type="box" pos="{c[0]} {c[1]} {c[2]}" '
            f'size="{hx} 0.0002 {hy}" rgba="{FACE_RGBA}"/>'
        )
    if tag:
        x, y = boxes[0][:2]
        c = plane_to_base((x, y, HZ + 0.0005))
        # the tag texture covers 300 px of which 200 are the black square: plate side = 1.5 × tag
        half = 0.75 * TAG_SIDE
        geoms.append(
            f'<geom type="box" pos="{c[0]} {c[1]} {c[2]}" size="{half} 0.0005 {half}" '
            f'material="tag"/>'
        )
    back = plane_to_base((0.0, 0.1, -0.1))
    xml = f"""
<mujoco>
  <asset>
    <texture name="tag" type="2d" file="{png}"/>
    <material name="tag" texture="tag"/>
  </asset>
  <worldbody>
    {camera_mjcf(params)}
    <geom type="box" pos="{back[0]} {back[1]} {back[2]}" size="1 0.001 1" rgba="{BACK_RGBA}"/>
    {"".join(geoms)}
  </worldbody>
</mujoco>"""
    return mujoco.MjModel.from_xml_string(xml)


def _capture(model: mujoco.MjModel, params: CameraParams, seed: int = 0) -> np.ndarray:
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    cam = CameraSensor(model, params, np.random.default_rng(seed))
    try:
        jpeg = cam.capture(data)
    finally:
        cam.close()
    assert jpeg is not None
    img = cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR)
    assert img.shape == (params.height, params.width, 3)
    return img


def _project(
    params: CameraParams, pts_plane: np.ndarray, K: np.ndarray, D: np.ndarray
) -> np.ndarray:
    """Project points given in P with OpenCV, from the *scenario's* camera geometry."""
    c = plane_to_base(params.position)
    z = plane_to_base(params.look_at) - c
    z /= np.linalg.norm(z)
    up = np.array([0.0, 0.0, 1.0])
    y = -(up - z * (up @ z))
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    R_cb = np.vstack([x, y, z])  # base → camera
    pts_b = np.array([plane_to_base(p) for p in pts_plane])
    rvec, _ = cv2.Rodrigues(R_cb)
    tvec = -R_cb @ c
    uv, _ = cv2.projectPoints(pts_b.reshape(-1, 1, 3), rvec, tvec, K, D)
    return uv.reshape(-1, 2)


def _face_mask(img: np.ndarray) -> np.ndarray:
    """Pixels of the orange face colour (hue ≈ 10°, saturated), holes (the tag) filled."""
    hsv = cv2.cvtColor(img, cv2.COLOR_BGR2HSV)
    m = cv2.inRange(hsv, (0, 120, 60), (20, 255, 255))
    contours, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    out = np.zeros_like(m)
    cv2.drawContours(out, [max(contours, key=cv2.contourArea)], -1, 255, thickness=cv2.FILLED)
    return out > 0


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / (a | b).sum())


def _box_front_corners(x: float, y: float, hx: float, hy: float) -> np.ndarray:
    return np.array(
        [[x - hx, y - hy, HZ], [x + hx, y - hy, HZ], [x + hx, y + hy, HZ], [x - hx, y + hy, HZ]]
    )


# --- parameters ------------------------------------------------------------------------------


def test_from_table_parses_and_refuses_bad_fields() -> None:
    p = CameraParams.from_table(
        {"rate_hz": 15, "position": [0.1, 0.2, 0.5], "distortion": [-0.2, 0.05, 0, 0, 0]}
    )
    assert p.rate_hz == 15.0 and p.position == (0.1, 0.2, 0.5)
    assert p.distortion == (-0.2, 0.05, 0.0, 0.0, 0.0) and p.has_distortion
    with pytest.raises(CameraError, match=r"\[camera\]: unknown key\(s\) fov\b"):
        CameraParams.from_table({"fov": 40})
    with pytest.raises(CameraError, match=r"\[camera\]\.width: expected int"):
        CameraParams.from_table({"width": "640"})
    with pytest.raises(CameraError, match=r"\[camera\]\.distortion: expected 5 numbers"):
        CameraParams.from_table({"distortion": [0.1, 0.2]})
    with pytest.raises(CameraError, match=r"\[camera\]\.drop_rate"):
        CameraParams.from_table({"drop_rate": 1.5})
    with pytest.raises(CameraError, match="look_at must differ"):
        CameraParams.from_table({"position": [0, 0, 0], "look_at": [0, 0, 0]})
    assert issubclass(CameraError, CcrReplayError)


def test_intrinsics_follow_the_vertical_field_of_view() -> None:
    p = CameraParams(width=640, height=480, fovy_deg=60.0)
    K = p.intrinsic_matrix()
    # f = (h/2)/tan(fovy/2) = 240/tan(30°) = 415.692 px
    assert K[0, 0] == pytest.approx(240 / math.tan(math.radians(30)), rel=1e-12)
    assert K[1, 1] == K[0, 0]
    assert (K[0, 2], K[1, 2]) == (319.5, 239.5)


def test_mjcf_camera_pose_matches_the_plane_geometry(tmp_path: Path) -> None:
    p = CameraParams(position=(0.05, 0.2, 0.5), look_at=(0.0, 0.1, 0.0))
    model = _scene(tmp_path, p, [(0.0, 0.1, 0.05, 0.05)], tag=False)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    # position of the camera in base: (x_P, −z_P, y_P)
    np.testing.assert_allclose(data.cam_xpos[0], [0.05, -0.5, 0.2], atol=1e-9)
    # MuJoCo looks along −z of the camera frame: that axis must point at look_at
    fwd = -data.cam_xmat[0].reshape(3, 3)[:, 2]
    want = np.array([0.0, 0.0, 0.1]) - np.array([0.05, -0.5, 0.2])  # look_at − centre, base
    np.testing.assert_allclose(fwd, want / np.linalg.norm(want), atol=1e-9)
    cam = CameraSensor(model, p, np.random.default_rng(1))
    try:
        pos, q = cam.true_pose_in_base()
        np.testing.assert_allclose(pos, data.cam_xpos[0], atol=1e-12)
        pos_c, q_c = cam.calibrated_pose_in_base()
        # default calibration error: exactly 1 mm and 0.2° (DESIGN/issue 5)
        assert np.linalg.norm(pos_c - pos) == pytest.approx(0.001, rel=1e-9)
        angle = 2 * math.degrees(math.acos(min(1.0, abs(float(np.dot(q, q_c))))))
        assert angle == pytest.approx(0.2, rel=1e-6)
        info = cam.camera_info_fields()
        assert info["distortion_model"] == "plumb_bob" and len(info["d"]) == 5
        assert info["width"] == 640 and info["height"] == 480
        P = np.reshape(info["p"], (3, 4))
        np.testing.assert_array_equal(P[:, :3], np.reshape(info["k"], (3, 3)))
    finally:
        cam.close()


# --- projection ------------------------------------------------------------------------------


def test_principal_point_and_focal_length_match_the_render(tmp_path: Path) -> None:
    """Anti-aliased squares: their coverage-weighted centroids sit at the projected centres.

    A fronto-parallel square projects to a square, so its centroid is the projection of its
    centre. With 8× MSAA, coverage is resolved to 1/8 px² per pixel, so the centroid of a 60 px
    square is good to ≲ 0.05 px; the tolerance 0.15 px rejects the half-pixel offset of the
    OpenGL pixel-centre convention (c = w/2 instead of (w−1)/2) by a factor 3.
    """
    p = CameraParams(noise_std=0.0, vignetting=0.0, samples=8, jpeg_quality=100,
                     key_light_diffuse=0.0, ambient=1.0, diffuse=0.0)
    boxes = [(0.0, 0.1, 0.025, 0.025), (-0.15, 0.2, 0.025, 0.025), (0.16, -0.0, 0.025, 0.025)]
    # pure ambient light and box sides of the background colour: every edge pixel is a blend of
    # exactly two colours, so its red value gives its coverage
    model = _scene(tmp_path, p, boxes, tag=False, side_rgba=BACK_RGBA)
    img = _capture(model, p)
    mask = _face_mask(img)  # face colour reference
    assert mask.any()
    K = p.intrinsic_matrix()
    centres = _project(p, np.array([[x, y, HZ] for x, y, _, _ in boxes]), K, np.zeros(5))
    red = img[..., 2].astype(float)
    fg = np.median(red[mask])
    vv, uu = np.mgrid[: p.height, : p.width]
    for (_x, _y, hx, _), c in zip(boxes, centres, strict=True):
        z = p.position[2] - HZ  # the optical axis is −z_P here (look_at at the same height)
        side_px = K[0, 0] * 2 * hx / z
        # coverage weight inside a window 4 px larger than the square: blend between the local
        # background (median of the window's border) and the face colour, in the red channel
        half = side_px / 2 + 4
        near = (np.abs(uu - c[0]) <= half) & (np.abs(vv - c[1]) <= half)
        border = near & ~((np.abs(uu - c[0]) <= half - 2) & (np.abs(vv - c[1]) <= half - 2))
        bg = np.median(red[border])
        ww = np.clip((red - bg) / (fg - bg), 0.0, 1.0) * near
        centroid = np.array([(ww * uu).sum(), (ww * vv).sum()]) / ww.sum()
        np.testing.assert_allclose(centroid, c, atol=0.15)
        # area: (f·2hx/Z)² with Z the depth of the front face, to 2%: off-axis squares also show
        # the plate's 0.4 mm edge (~0.5%) and JPEG's chroma subsampling blurs the red edge. The
        # focal length is pinned harder by the off-axis centroids above: 160 px off-axis, a 0.1%
        # focal error would move them by 0.16 px.
        assert ww.sum() == pytest.approx(side_px**2, rel=0.02)


def test_tag_detected_and_silhouette_matches_projection(tmp_path: Path) -> None:
    p = CameraParams()  # defaults: noise, vignetting, key light, JPEG 80, no distortion
    box = (0.02, 0.12, 0.06, 0.045)
    model = _scene(tmp_path, p, [box], tag=True)
    img = _capture(model, p)
    det = cv2.aruco.ArucoDetector(
        cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
    )
    corners, ids, _ = det.detectMarkers(cv2.cvtColor(img, cv2.COLOR_BGR2GRAY))
    assert ids is not None and list(ids.ravel()) == [TAG_ID]
    # the tag centre is where the camera model says (JPEG + noise: 0.5 px)
    centre = _project(p, np.array([[box[0], box[1], HZ + 0.001]]), p.intrinsic_matrix(), None)
    np.testing.assert_allclose(corners[0].reshape(4, 2).mean(axis=0), centre[0], atol=0.5)
    poly = _project(p, _box_front_corners(*box), p.intrinsic_matrix(), None)
    want = np.zeros(img.shape[:2], np.uint8)
    cv2.fillPoly(want, [np.round(poly * 16).astype(np.int32)], 1, shift=4)
    assert _iou(_face_mask(img), want > 0) >= 0.95


def test_frames_are_not_flat_and_are_reproducible(tmp_path: Path) -> None:
    p = CameraParams()
    model = _scene(tmp_path, p, [(0.0, 0.1, 0.05, 0.05)], tag=False)
    a, b, c = _capture(model, p, 3), _capture(model, p, 3), _capture(model, p, 4)
    np.testing.assert_array_equal(a, b)  # same seed, same bytes
    assert np.abs(a.astype(int) - c).max() > 0  # other seed, other noise
    # back plate (green channel, object excluded): the key light and the vignetting make the
    # smoothed brightness vary by more than 8 levels, far above what noise leaves after a 31×31
    # blur (2.5/31 ≈ 0.1 level)
    g = a[..., 1].astype(float)
    smooth = cv2.blur(g, (31, 31))
    plate = ~_face_mask(a)
    plate[120:360, 160:480] = False
    lo, hi = np.percentile(smooth[plate], [5, 95])
    assert hi - lo > 8.0
    # the noise itself, before JPEG: residual after a 9×9 mean has std σ·sqrt(1 − 1/81) ≈ 2.49
    # for σ = 2.5; 3200 samples → sampling error ~1.3%, shading inside the patch adds a little
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    cam = CameraSensor(model, p, np.random.default_rng(3))
    try:
        raw = cam.capture_bgr(data)[..., 1].astype(float)
    finally:
        cam.close()
    resid = (raw - cv2.blur(raw, (9, 9)))[200:280, 20:60]
    assert 2.2 < float(np.std(resid)) < 2.8


def test_dropped_frames() -> None:
    p = CameraParams(drop_rate=0.3)
    sphere = "<geom type='sphere' size='0.1'/>"
    xml = f"<mujoco><worldbody>{camera_mjcf(p)}{sphere}</worldbody></mujoco>"
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    cam = CameraSensor(model, p, np.random.default_rng(5))
    try:
        got = [cam.capture(data) is None for _ in range(60)]
    finally:
        cam.close()
    # Binomial(60, 0.3): mean 18, sd 3.5; [6, 30] is ±3.4 sd
    assert 6 <= sum(got) <= 30


def test_distortion_is_applied_and_undistortion_recovers_the_pinhole(tmp_path: Path) -> None:
    """Barrel distortion moves an off-centre tag by pixels; only undistorted corners match K."""
    D = np.array([-0.30, 0.10, 0.001, -0.001, 0.0])
    p = CameraParams(distortion=tuple(D), noise_std=1.0)
    box = (-0.13, 0.24, 0.05, 0.04)  # towards the upper-left corner
    model = _scene(tmp_path, p, [box], tag=True)
    img = _capture(model, p)
    det = cv2.aruco.ArucoDetector(
        cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
    )
    corners, ids, _ = det.detectMarkers(cv2.cvtColor(img, cv2.COLOR_BGR2GRAY))
    assert ids is not None and TAG_ID in ids.ravel()
    seen = corners[list(ids.ravel()).index(TAG_ID)].reshape(4, 2)
    K = p.intrinsic_matrix()
    h = TAG_SIDE / 2
    x, y = box[:2]
    tag3 = np.array([[x + sx * h, y + sy * h, HZ + 0.001] for sx, sy in
                     [(-1, 1), (1, 1), (1, -1), (-1, -1)]])  # image TL, TR, BR, BL
    pin = _project(p, tag3, K, None)
    dist = _project(p, tag3, K, D)
    # the distortion is large here (several px), so the two hypotheses are distinguishable
    assert np.linalg.norm(pin - dist, axis=1).min() > 4.0
    # the detector fits straight lines to edges that the distortion bends (sagitta ≈ 0.5 px
    # over this 40 px tag) and the corners are integer-refined: 1.5 px, well below the 4 px gap
    np.testing.assert_allclose(seen, dist, atol=1.5)
    und = cv2.undistortPoints(seen.reshape(-1, 1, 2), K, D, P=K).reshape(-1, 2)
    np.testing.assert_allclose(und, pin, atol=1.5)
    assert np.linalg.norm(seen - pin, axis=1).min() > 2.5
    # silhouette: matches the distorted projection (dense edge sampling), not the pinhole one
    edges = _box_front_corners(*box)
    dense = np.concatenate([np.linspace(edges[i], edges[(i + 1) % 4], 50) for i in range(4)])
    masks = {}
    for name, dd in (("pin", None), ("dist", D)):
        poly = _project(p, dense, K, dd)
        m = np.zeros(img.shape[:2], np.uint8)
        cv2.fillPoly(m, [np.round(poly * 16).astype(np.int32)], 1, shift=4)
        masks[name] = m > 0
    seen_mask = _face_mask(img)
    assert _iou(seen_mask, masks["dist"]) >= 0.95
    assert _iou(seen_mask, masks["pin"]) < 0.90


def test_missing_camera_element_is_a_one_line_error() -> None:
    model = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
    with pytest.raises(CameraError, match="no camera named 'scene_camera'"):
        CameraSensor(model, CameraParams(), np.random.default_rng(0))


def test_params_are_frozen() -> None:
    p = CameraParams()
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.width = 10  # type: ignore[misc]


def test_a_missing_gl_driver_is_a_one_line_error_naming_the_packages(tmp_path: Path) -> None:
    """Point glvnd at a non-existent EGL vendor file: the process has no usable EGL driver,
    as on a machine without Mesa's EGL; the renderer must fail with one actionable line."""
    import os
    import subprocess
    import sys

    script = tmp_path / "nogl.py"
    script.write_text(
        "import numpy as np, mujoco\n"
        "from ccr_replay.sim.camera import CameraParams, CameraSensor, camera_mjcf, CameraError\n"
        "p = CameraParams()\n"
        "m = mujoco.MjModel.from_xml_string("
        "f'<mujoco><worldbody>{camera_mjcf(p)}</worldbody></mujoco>')\n"
        "try:\n"
        "    CameraSensor(m, p, np.random.default_rng(0))\n"
        "except CameraError as e:\n"
        "    print(e)\n"
        "    raise SystemExit(2)\n"
    )
    env = {**os.environ, "MUJOCO_GL": "egl",
           "__EGL_VENDOR_LIBRARY_FILENAMES": str(tmp_path / "none.json")}
    res = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         env=env, timeout=120)
    assert res.returncode == 2, res.stderr
    lines = res.stdout.strip().splitlines()
    assert len(lines) == 1
    assert "libegl1 libgl1-mesa-dri libegl-mesa0" in lines[0]
    assert "MUJOCO_GL=egl" in lines[0]
