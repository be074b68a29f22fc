"""Synthetic camera frames of tag36h11 markers lying in planes z_P = const, with exact corners.

Used by the tests and the benchmark to know the true tag corners to sub-pixel precision:
markers (with a white quiet zone) are warped by their exact plane-to-image homography onto a
textured background, with supersampling (anti-aliasing), optional plumb-bob distortion
(remap), blur, noise and JPEG compression. Pixel convention as in `camera` (integer = centre).

A marker is placed by its *tag pose in P*: (x, y, θ) of the tag centre in the plane z_P = z,
tag x axis = the printed tag's right, tag y axis = the printed tag's up (the tag faces +z_P,
i.e. the camera); the tag frame is chosen by `render_tags(tag_frame=...)`. The tag size
is the side of the black square [m] (AprilTag convention).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ccr_replay.groundtruth.camera import CameraModel, invert_transform
from ccr_replay.groundtruth.detection import opencv_rotation_steps

__all__ = [
    "SyntheticTag",
    "default_camera",
    "default_extrinsics",
    "render_tags",
    "tag_corners_in_plane",
]

# Cells of the black square of a tag36h11 marker (6 data bits + 1 black border bit per side).
_TAG36H11_CELLS = 8


@dataclass(frozen=True)
class SyntheticTag:
    """One marker: id, black-square side [m], pose (x, y, θ) in P [m, m, rad], plane z_P [m]."""

    tag_id: int
    size: float
    x: float
    y: float
    theta: float
    z: float = 0.0
    occlude_fraction: float = 0.0  # fraction of the tag's right side painted over (grey)


def default_camera(width: int = 640, height: int = 480, fx: float = 620.0) -> CameraModel:
    """A 640x480 pinhole camera (no distortion), principal point near the centre."""
    K = np.array([[fx, 0.0, width / 2 - 0.5 + 3.2], [0.0, fx, height / 2 - 0.5 - 2.1], [0, 0, 1]])
    return CameraModel(width, height, K, np.zeros(5))


def default_extrinsics(
    distance: float = 0.55, centre: tuple[float, float] = (0.0, 0.12), tilt_deg: float = 4.0
) -> np.ndarray:
    """T_P←cam of a camera on +z_P looking at the plane point `centre`, slightly rotated."""
    R0 = np.diag([1.0, -1.0, -1.0])  # x_cam = x_P, y_cam = -y_P, z_cam = -z_P
    a = np.deg2rad(tilt_deg)
    Rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    b = np.deg2rad(0.6 * tilt_deg)
    Rz = np.array([[np.cos(b), -np.sin(b), 0], [np.sin(b), np.cos(b), 0], [0, 0, 1]])
    R = R0 @ Rx @ Rz
    T = np.eye(4)
    T[:3, :3] = R
    # place the camera so that its optical axis passes through the plane point `centre`
    axis = R[:, 2]
    target = np.array([centre[0], centre[1], 0.0])
    T[:3, 3] = target - axis * (distance / abs(axis[2]))
    return T


def tag_corners_in_plane(tag: SyntheticTag) -> np.ndarray:
    """True corners (4, 3) in P [m], normalised order BL, BR, TR, TL of the tag frame."""
    h = tag.size / 2
    local = np.array([[-h, -h], [h, -h], [h, h], [-h, h]])
    c, s = np.cos(tag.theta), np.sin(tag.theta)
    R = np.array([[c, -s], [s, c]])
    xy = local @ R.T + [tag.x, tag.y]
    return np.column_stack([xy, np.full(4, tag.z)])


def _marker_texture(tag_id: int, px_per_cell: int, quiet_cells: int,
                    tag_frame: str = "opencv-texture") -> tuple[np.ndarray, int]:
    side = _TAG36H11_CELLS * px_per_cell
    dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
    marker = cv2.aruco.generateImageMarker(dictionary, tag_id, side, borderBits=1)
    if tag_frame == "official":
        # OpenCV's image is the official tag rotated by k·90° (see detection)
        marker = np.ascontiguousarray(np.rot90(marker, opencv_rotation_steps()))
    q = quiet_cells * px_per_cell
    tex = np.full((side + 2 * q, side + 2 * q), 255, np.uint8)
    tex[q : q + side, q : q + side] = marker
    return tex, q


def _texture_to_tag(side_px: int, q: int, size: float) -> np.ndarray:
    """3x3 affine: texture pixel (u, v) → tag-frame (x, y) [m] (y up)."""
    k = size / side_px
    # pixel centre u ↔ x = (u + 0.5 - q) * k - size/2 ; v down ↔ y up
    return np.array(
        [[k, 0, (0.5 - q) * k - size / 2], [0, -k, -(0.5 - q) * k + size / 2], [0, 0, 1.0]]
    )


def _background(width: int, height: int, rng: np.random.Generator) -> np.ndarray:
    """Smooth random colour texture (float32 BGR) of the given size."""
    low = rng.uniform(90, 170, size=(height // 48 + 2, width // 48 + 2, 3)).astype(np.float32)
    return cv2.resize(low, (width, height), interpolation=cv2.INTER_LINEAR)


def render_tags(
    camera: CameraModel,
    T_P_cam: np.ndarray,
    tags: list[SyntheticTag],
    *,
    seed: int = 0,
    supersample: int = 3,
    blur_sigma: float = 0.6,
    noise_sigma: float = 2.0,
    jpeg_quality: int | None = 90,
    px_per_cell: int = 24,
    quiet_cells: int = 1,
    faces: list[tuple[np.ndarray, tuple[int, int, int]]] | None = None,
    tag_frame: str = "opencv-texture",
) -> np.ndarray:
    """Render a BGR uint8 frame of the given tags (and optional coloured planar polygons).

    `faces`: list of (polygon (N, 3) in P [m], BGR colour) drawn before the tags (e.g. the
    object's coloured front face). `tag_frame`: which upright image the tag pose refers to —
    "opencv-texture" (OpenCV's generated image, as our simulator) or "official".
    Distortion from `camera.D` is applied by remapping.
    """
    rng = np.random.default_rng(seed)
    W, H, S = camera.width, camera.height, supersample
    # ideal (undistorted) image rendered at S× resolution
    Ks = camera.K.copy()
    Ks[0, :] *= S
    Ks[1, :] *= S
    Ks[0, 2] = S * (camera.K[0, 2] + 0.5) - 0.5
    Ks[1, 2] = S * (camera.K[1, 2] + 0.5) - 0.5
    ideal = _background(W * S, H * S, rng)
    T_cam_P = invert_transform(T_P_cam)

    def plane_h(z: float) -> np.ndarray:
        # homography: (x, y) in the plane z_P = z → ideal supersampled pixel
        M = T_cam_P[:3, :3] @ np.array([[1, 0, 0], [0, 1, 0], [0, 0, z]]) + np.column_stack(
            [np.zeros(3), np.zeros(3), T_cam_P[:3, 3]]
        )
        return Ks @ M

    for poly, colour in faces or []:
        poly = np.asarray(poly, dtype=float)
        cam = poly @ T_cam_P[:3, :3].T + T_cam_P[:3, 3]
        uv = (cam @ Ks.T)[:, :2] / cam[:, 2:3]
        cv2.fillPoly(ideal, [np.round(uv * 16).astype(np.int32)], colour, cv2.LINE_AA, shift=4)

    for tag in tags:
        tex, q = _marker_texture(tag.tag_id, px_per_cell, quiet_cells, tag_frame)
        side_px = _TAG36H11_CELLS * px_per_cell
        if tag.occlude_fraction > 0:
            cut = round(tex.shape[1] * (1 - tag.occlude_fraction))
            tex[:, cut:] = 128
        c, s = np.cos(tag.theta), np.sin(tag.theta)
        pose = np.array([[c, -s, tag.x], [s, c, tag.y], [0, 0, 1.0]])
        H_img = plane_h(tag.z) @ pose @ _texture_to_tag(side_px, q, tag.size)
        # warp only into the bounding box of the texture's image (with a 2 px border)
        n = tex.shape[0]
        box = np.array([[-0.5, -0.5, 1], [n - 0.5, -0.5, 1], [n - 0.5, n - 0.5, 1],
                        [-0.5, n - 0.5, 1]]) @ H_img.T
        uv = box[:, :2] / box[:, 2:3]
        x0 = int(np.clip(np.floor(uv[:, 0].min()) - 2, 0, W * S))
        x1 = int(np.clip(np.ceil(uv[:, 0].max()) + 3, 0, W * S))
        y0 = int(np.clip(np.floor(uv[:, 1].min()) - 2, 0, H * S))
        y1 = int(np.clip(np.ceil(uv[:, 1].max()) + 3, 0, H * S))
        if x1 <= x0 or y1 <= y0:
            continue
        shift = np.array([[1, 0, -x0], [0, 1, -y0], [0, 0, 1.0]])
        Hr = shift @ H_img
        size = (x1 - x0, y1 - y0)
        warped = cv2.warpPerspective(tex.astype(np.float32), Hr, size, flags=cv2.INTER_LINEAR)
        mask = cv2.warpPerspective(np.ones_like(tex, np.float32), Hr, size,
                                   flags=cv2.INTER_LINEAR)
        roi = ideal[y0:y1, x0:x1]
        roi *= (1.0 - mask)[:, :, None]
        roi += (warped * mask)[:, :, None]

    img = np.zeros((H, W, 3), np.float32)  # S×S box filter (exact pixel-centre mapping)
    for i in range(S):
        for j in range(S):
            img += ideal[i::S, j::S]
    img *= 1.0 / (S * S)
    if camera.has_distortion:
        # for every distorted output pixel, where is it in the ideal image?
        u, v = np.meshgrid(np.arange(W, dtype=np.float64), np.arange(H, dtype=np.float64))
        ideal_uv = camera.undistort_pixels(np.column_stack([u.ravel(), v.ravel()]))
        mx = ideal_uv[:, 0].reshape(H, W).astype(np.float32)
        my = ideal_uv[:, 1].reshape(H, W).astype(np.float32)
        img = cv2.remap(img, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    if blur_sigma > 0:
        img = cv2.GaussianBlur(img, (0, 0), blur_sigma)
    if noise_sigma > 0:
        noise = np.empty_like(img)
        cv2.randn(noise, 0.0, float(noise_sigma))
        img = img + noise
    out = np.clip(img + 0.5, 0, 255).astype(np.uint8)
    if jpeg_quality is not None:
        _ok, buf = cv2.imencode(".jpg", out, [cv2.IMWRITE_JPEG_QUALITY, int(jpeg_quality)])
        out = cv2.imdecode(buf, cv2.IMREAD_COLOR)
    return out
