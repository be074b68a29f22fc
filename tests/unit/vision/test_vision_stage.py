"""The pipeline-shaped `VisionStage` fed with `ccr_replay.io` sample types, and the debug
figure."""

from __future__ import annotations

import io
import math

import numpy as np
from matplotlib.figure import Figure
from vision_frames import T_PLANE_CAMERA, CameraInfoLike, scenes

from ccr_replay.io.samples import CameraFrame, PoseSample, WrenchSample
from ccr_replay.report.vision_figures import vision_debug_figure
from ccr_replay.vision import VisionParams
from ccr_replay.vision.stage import VisionStage


def _samples(scene, n_frames: int, f_normal: float = 10.0):
    x, y, th = scene.hand_pose
    fx, fy = f_normal * math.sin(th), -f_normal * math.cos(th)
    for k in range(n_frames):
        t = k / 30
        yield PoseSample(t, x, y, th)
        yield WrenchSample(t + 0.001, fx, fy, 0.0, f_normal, 0.0)
        img = scene.image
        yield CameraFrame(k, t + 0.002, "jpeg", "camera_optical", lambda img=img: img)


def test_stage_table_summary_and_overlays() -> None:
    scene = scenes()[3]  # pentagon
    stage = VisionStage(VisionParams(), CameraInfoLike(), T_PLANE_CAMERA, every=2)
    assert stage.kinds == {"pose", "wrench", "frame"}
    for s in _samples(scene, 6):
        stage.update(s)
    out = stage.finish()
    assert list(out.table["index"]) == [0, 2, 4]  # every 2nd frame
    assert list(out.table["ok"]) == [1, 1, 1]
    assert list(out.table["n_vertices"]) == [5, 5, 5]
    assert set(out.table["seed_source"]) == {"palm"}
    # the vertex mean agrees with the true one within 3 mm (each vertex is within ~3 mm)
    c = scene.vertices.mean(axis=0)
    assert np.all(np.hypot(out.table["x_c"] - c[0], out.table["y_c"] - c[1]) < 0.003)
    assert out.summary["frames"] == 3 and out.summary["estimated"] == 3
    assert out.summary["ms_per_frame"] > 0
    ov = out.frame_overlays[2]
    assert len(ov["vis_vertices"]) == 5 and ov["z_face"] == 0.03


def test_stage_without_contact_counts_no_seed() -> None:
    scene = scenes()[1]
    stage = VisionStage(VisionParams(), CameraInfoLike(), T_PLANE_CAMERA)
    for s in _samples(scene, 2, f_normal=0.5):  # below the 2 N contact threshold
        stage.update(s)
    out = stage.finish()
    assert list(out.table["ok"]) == [0, 0]
    assert list(out.table["failure"]) == ["no_seed", "no_seed"]
    assert out.summary["failures"]["no_seed"] == 2


def test_debug_figure_renders() -> None:
    scene = scenes()[0]
    stage = VisionStage(VisionParams(), CameraInfoLike(), T_PLANE_CAMERA)
    for s in _samples(scene, 1):
        stage.update(s)
    res = stage.estimator.last_result
    assert res is not None and res.ok
    fig = vision_debug_figure(scene.image, res, title="triangle")
    assert isinstance(fig, Figure) and len(fig.axes) == 6
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=60)
    assert buf.getvalue()[:4] == b"\x89PNG"
    # the panels show what the result holds: 3 vertices drawn in the last panel
    last = fig.axes[5]
    xs = np.concatenate([ln.get_xdata() for ln in last.get_lines() if ln.get_marker() == "o"])
    assert len(xs) == 3
