"""Synthetic camera frames with known ground truth for the vision tests and the benchmark.

A uniformly coloured convex polygon (the object's front face, at z_P = FACE_Z) carrying a
tag-like black/white square, a dark palm rectangle resting on one of its faces, a darker ground
band, a brightness gradient, Gaussian noise and a JPEG round trip, seen by a pinhole camera that
looks straight at the plane P. The projection here is written out by hand (it does not use the
code under test): camera centre C = (0, CAM_Y, CAM_Z) in P, optical axes x_c = x_P, y_c = −y_P,
z_c = −z_P, so u = cx + f·(x − 0)/(CAM_Z − z), v = cy − f·(y − CAM_Y)/(CAM_Z − z).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

WIDTH, HEIGHT = 640, 480
# The simulator's default camera (sim/camera.py): 45° vertical field of view, 0.55 m in front
# of the plane, looking at (0, 0.10, 0); OpenCV principal point at the image centre.
FOCAL = (HEIGHT / 2) / math.tan(math.radians(45.0) / 2)
CX, CY = (WIDTH - 1) / 2, (HEIGHT - 1) / 2
CAM_Y, CAM_Z = 0.10, 0.55
FACE_Z = 0.03
PALM_HALF_LENGTH = 0.05
PALM_THICKNESS = 0.02

K = np.array([[FOCAL, 0.0, CX], [0.0, FOCAL, CY], [0.0, 0.0, 1.0]])
T_PLANE_CAMERA = np.array(
    [
        [1.0, 0.0, 0.0, 0.0],
        [0.0, -1.0, 0.0, CAM_Y],
        [0.0, 0.0, -1.0, CAM_Z],
        [0.0, 0.0, 0.0, 1.0],
    ]
)


class CameraInfoLike:
    """What `PlanarLog.camera_info()` returns, for the synthetic camera."""

    def __init__(self) -> None:
        self.width = WIDTH
        self.height = HEIGHT
        self.K = K.copy()
        self.D = np.zeros(5)
        self.P = np.hstack([K, np.zeros((3, 1))])
        self.frame_id = "camera_optical"


def to_px(points_xy: np.ndarray, z: float = FACE_Z) -> np.ndarray:
    """Pixels (N, 2) of plane points (N, 2) at z_P = z (hand-written pinhole)."""
    p = np.asarray(points_xy, dtype=float)
    depth = CAM_Z - z
    u = CX + FOCAL * p[:, 0] / depth
    v = CY - FOCAL * (p[:, 1] - CAM_Y) / depth
    return np.column_stack([u, v])


def regular_polygon(n: int, side: float, centre=(0.0, 0.0), angle: float = 0.0) -> np.ndarray:
    """Vertices (n, 2) CCW of a regular n-gon with the given side [m], centred at `centre`."""
    r = side / (2 * math.sin(math.pi / n))
    a = angle + 2 * math.pi * np.arange(n) / n - math.pi / 2 + math.pi / n
    return np.column_stack([centre[0] + r * np.cos(a), centre[1] + r * np.sin(a)])


@dataclass(frozen=True)
class SyntheticFrame:
    """One frame and its truth."""

    image: np.ndarray
    vertices: np.ndarray  # true vertices in P [m], CCW
    hand_pose: tuple[float, float, float]  # (x_h, y_h, theta_h) [m, m, rad]
    t: float = 0.0
    index: int = 0

    def image_copy(self) -> np.ndarray:
        """A fresh copy of the image."""
        return self.image.copy()


class FrameSample:
    """A `CameraFrame`-like sample (t, index, image())."""

    def __init__(self, image: np.ndarray, t: float = 0.0, index: int = 0):
        self._image = image
        self.t = t
        self.index = index

    def image(self) -> np.ndarray:
        """The BGR image."""
        return self._image


def _fill(img: np.ndarray, pts_px: np.ndarray, colour) -> None:
    shift = 4
    p = np.round(pts_px * (1 << shift)).astype(np.int32)
    cv2.fillConvexPoly(img, p, colour, lineType=cv2.LINE_AA, shift=shift)


def palm_on_face(vertices: np.ndarray, face: int) -> tuple[float, float, float]:
    """Hand pose (x_h, y_h, θ_h) with the palm centred on face `face` (vertex i → i+1)."""
    a = vertices[face]
    b = vertices[(face + 1) % len(vertices)]
    d = b - a
    phi = math.atan2(-d[0], d[1])  # outward normal angle of a CCW polygon's edge
    mid = (a + b) / 2
    return float(mid[0]), float(mid[1]), phi - math.pi / 2


def make_frame(
    vertices: np.ndarray,
    face: int | None = None,
    colour=(60, 90, 200),
    noise: float = 3.0,
    jpeg_quality: int = 85,
    seed: int = 0,
    tag: bool = True,
    tag_size: float = 0.045,
    palm: bool = True,
) -> SyntheticFrame:
    """Render the scene described in the module docstring (BGR uint8, 640×480)."""
    rng = np.random.default_rng(seed)
    v = np.asarray(vertices, dtype=float)
    yy, xx = np.mgrid[0:HEIGHT, 0:WIDTH]
    grey = 115 + 20 * (xx / WIDTH) - 10 * (yy / HEIGHT)
    img = np.repeat(grey[:, :, None], 3, axis=2)
    ground_v = to_px(np.array([[0.0, 0.0]]), 0.0)[0, 1]
    img[yy > ground_v] *= 0.7
    img = np.clip(img, 0, 255).astype(np.uint8)
    _fill(img, to_px(v), colour)
    if tag:
        # like the simulator's tag: size s (black border included) on a white quiet zone of
        # 10/8·s, 6×6 random data cells of s/8, centred on the vertex mean, axis-aligned in P
        c = v.mean(axis=0)
        cell = tag_size / 8

        def square(x0, y0, x1, y1):
            return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])

        q = 0.625 * tag_size
        _fill(img, to_px(c + square(-q, -q, q, q)), (255, 255, 255))
        q = 0.5 * tag_size
        _fill(img, to_px(c + square(-q, -q, q, q)), (0, 0, 0))
        bits = rng.integers(0, 2, size=(6, 6))
        for i in range(6):
            for j in range(6):
                if bits[i, j]:
                    x0, y0 = -q + (j + 1) * cell, -q + (i + 1) * cell
                    _fill(img, to_px(c + square(x0, y0, x0 + cell, y0 + cell)), (255, 255, 255))
    if face is None:
        face = int(np.argmax((v + np.roll(v, -1, axis=0))[:, 1]))  # the highest face
    hand = palm_on_face(v, face)
    if palm:
        x, y, th = hand
        t_hat = np.array([math.cos(th), math.sin(th)])
        n_hat = np.array([math.sin(th), -math.cos(th)])
        c = np.array([x, y])
        rect = np.array(
            [
                c - PALM_HALF_LENGTH * t_hat,
                c + PALM_HALF_LENGTH * t_hat,
                c + PALM_HALF_LENGTH * t_hat - PALM_THICKNESS * n_hat,
                c - PALM_HALF_LENGTH * t_hat - PALM_THICKNESS * n_hat,
            ]
        )
        _fill(img, to_px(rect), (35, 35, 40))
    if noise > 0:
        img = np.clip(img + rng.normal(0.0, noise, img.shape), 0, 255).astype(np.uint8)
    ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, jpeg_quality])
    assert ok
    img = cv2.imdecode(buf, cv2.IMREAD_COLOR)
    return SyntheticFrame(image=img, vertices=v, hand_pose=hand)


def seed_px_from_palm(hand: tuple[float, float, float], offset: float = 0.03) -> np.ndarray:
    """The App. B palm seed (centre + offset along n̂_h) in pixels (hand-written projection)."""
    x, y, th = hand
    p = np.array([[x + offset * math.sin(th), y - offset * math.cos(th)]])
    return to_px(p)[0]


def scenes() -> list[SyntheticFrame]:
    """A small, varied set of frames: triangle, square, rectangle, pentagon, hexagon."""
    rect = np.array([[-0.06, 0.0], [0.06, 0.0], [0.06, 0.07], [-0.06, 0.07]])
    tilted_sq = regular_polygon(4, 0.09, centre=(0.02, 0.07), angle=math.radians(20))
    return [
        make_frame(regular_polygon(3, 0.15, centre=(0.0, 0.05)), seed=1),
        make_frame(regular_polygon(4, 0.10, centre=(0.0, 0.05)), seed=2, tag_size=0.05),
        make_frame(rect, seed=3, colour=(200, 120, 40), tag_size=0.04),
        make_frame(regular_polygon(5, 0.09, centre=(-0.03, 0.06)), seed=4, tag_size=0.04),
        make_frame(
            regular_polygon(6, 0.06, centre=(0.03, 0.06)), seed=5, colour=(40, 170, 60),
            tag_size=0.04,
        ),
        make_frame(tilted_sq, seed=6, tag_size=0.04),
    ]
