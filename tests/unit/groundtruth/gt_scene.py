"""Synthetic camera sequences for the ground-truth tests: an object tag and the palm tag.

The truth is known exactly: object pose (x_o, y_o, θ_o) in P, hand pose, camera model and
extrinsics; frames are rendered by `ccr_replay.groundtruth.synthetic.render_tags` (exact
homographies, anti-aliased, JPEG).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ccr_replay.groundtruth.synthetic import (
    SyntheticTag,
    default_camera,
    default_extrinsics,
    render_tags,
)
from ccr_replay.model import compose
from ccr_replay.shapes import load_shape

TAG_Z = 0.0308  # object tag face z_P [m] (sim: thickness/2 + 0.8 mm)
PALM_TAG_POSE = (0.0, 0.042, 0.0)  # palm tag in the hand frame (sim defaults)
PALM_TAG_SIZE = 0.042


@dataclass
class Frame:
    """A frame object with the io `CameraFrame` interface (index, t, image())."""

    index: int
    t: float
    img: np.ndarray | None
    decodes: int = 0

    def image(self) -> np.ndarray:
        self.decodes += 1
        if self.img is None:
            raise ValueError("corrupt JPEG")
        return self.img


def render_sequence(
    object_poses: np.ndarray,
    hand_poses: np.ndarray | None = None,
    shape_name: str = "square",
    rate: float = 30.0,
    seed: int = 0,
    camera=None,
    T_P_cam=None,
    no_tag: tuple[int, ...] = (),
    occlude: dict[int, float] | None = None,
) -> tuple[list[Frame], object]:
    """Frames of the shape's tag at the given object poses (and the palm tag at hand poses)."""
    shape = load_shape(shape_name)
    camera = camera or default_camera()
    T = default_extrinsics() if T_P_cam is None else T_P_cam
    frames = []
    for k, pose in enumerate(object_poses):
        tags = []
        if k not in no_tag:
            tp = compose(pose, np.asarray(shape.tag_pose))
            tags.append(SyntheticTag(shape.tag_id, shape.tag_size, tp[0], tp[1], tp[2], TAG_Z,
                                     (occlude or {}).get(k, 0.0)))
        if hand_poses is not None:
            hp = compose(hand_poses[k], np.asarray(PALM_TAG_POSE))
            tags.append(SyntheticTag(10, PALM_TAG_SIZE, hp[0], hp[1], hp[2], 0.0308))
        verts = shape.polygon.world_vertices(pose)
        face = np.column_stack([verts, np.full(len(verts), TAG_Z - 0.0008)])
        img = render_tags(camera, T, tags, seed=seed + k, supersample=2,
                          faces=[(face, shape.face_colour_bgr)])
        frames.append(Frame(k, k / rate, img))
    return frames, shape
