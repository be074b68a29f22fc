"""Camera benchmark: render time per frame and JPEG bytes per frame (issue 5, DESIGN §12).

Renders the simulator's own scene (triangle on a vertex, palm on top, a wall) with the camera
settings of `CameraParams()` and, as the baseline measured in the same run, with MuJoCo's
default rendering settings (4× MSAA, shadows with a 4096 px shadow map, reflections). Prints
ms/frame for the bare render and for the whole capture (render + distortion remap + noise +
JPEG), bytes/frame, and the ratios against the baseline.

    MUJOCO_GL=egl .venv/bin/python benchmarks/bench_camera.py [--frames N]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np

from ccr_replay.sim.camera import CameraParams, CameraSensor, camera_mjcf
from ccr_replay.sim.scenario import scenario_from_dict
from ccr_replay.sim.scene import build_scene


def _scene(params: CameraParams):
    sc = scenario_from_dict(
        {
            "object": {"shape": "triangle", "theta": 3.14159265},
            "environment": {"wall_left": -0.2},
            "primitive": [{"name": "pivot"}],
        }
    )
    scene = build_scene(sc, camera_mjcf(params))
    mujoco.mj_forward(scene.model, scene.data)
    return scene


def _measure(params: CameraParams, frames: int) -> dict[str, float]:
    scene = _scene(params)
    cam = CameraSensor(scene.model, params, np.random.default_rng(0))
    try:
        for _ in range(3):  # warm-up (GL context, texture upload)
            cam.capture(scene.data)
        t0 = time.perf_counter()
        for _ in range(frames):
            cam.render_rgb(scene.data)
        render = (time.perf_counter() - t0) / frames
        sizes = []
        t0 = time.perf_counter()
        for _ in range(frames):
            jpeg = cam.capture(scene.data)
            sizes.append(len(jpeg) if jpeg is not None else 0)
        capture = (time.perf_counter() - t0) / frames
    finally:
        cam.close()
    return {"render_ms": 1e3 * render, "capture_ms": 1e3 * capture,
            "bytes": float(np.mean(sizes))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--frames", type=int, default=30)
    args = ap.parse_args()
    ours = CameraParams()
    baseline = dataclasses.replace(ours, samples=4, shadows=True, reflections=True,
                                   shadow_size=4096)
    variants = {
        "baseline (MuJoCo defaults: 4x MSAA, shadows 4096, reflections)": baseline,
        "shadows off, MSAA 4": dataclasses.replace(baseline, shadows=False, reflections=False),
        "shadows 1024, MSAA 0": dataclasses.replace(ours, shadows=True, shadow_size=1024),
        "ours (CameraParams(): no shadows, MSAA 0)": ours,
        "ours + distortion": dataclasses.replace(ours, distortion=(-0.25, 0.08, 0.0, 0.0, 0.0)),
        "ours, JPEG quality 60 (fixtures)": dataclasses.replace(ours, jpeg_quality=60),
    }
    results = {name: _measure(p, args.frames) for name, p in variants.items()}
    base = results[next(iter(variants))]
    print(f"camera 640x480, {args.frames} frames per variant, MUJOCO_GL="
          f"{os.environ.get('MUJOCO_GL')}")
    print(f"{'variant':<66} {'render ms':>9} {'capture ms':>10} {'bytes/frame':>11} "
          f"{'speed-up':>8}")
    for name, r in results.items():
        print(f"{name:<66} {r['render_ms']:9.1f} {r['capture_ms']:10.1f} {r['bytes']:11.0f} "
              f"{base['capture_ms'] / r['capture_ms']:7.2f}x")


if __name__ == "__main__":
    main()
