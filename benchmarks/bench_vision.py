"""Vision heuristic speed: ms per 640×480 frame of the fast implementation next to the
pure-Python reference (tests/unit/vision/vision_reference.py) on the same frames, plus where the
fast implementation's time goes. Target (DESIGN §10): ≤ 5 ms per frame.

    .venv/bin/python benchmarks/bench_vision.py            # synthetic frames (tests' scenes)
    .venv/bin/python benchmarks/bench_vision.py LOG [N]    # the first N estimated frames of a log

Both wall-clock and process CPU time are printed: on a shared machine the wall clock includes
waiting for a core. The baseline is the reference, measured in the same run on the same frames.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "unit" / "vision"))

from vision_reference import reference_heuristic  # noqa: E402

from ccr_replay.model.hull import OnlineHullEstimator  # noqa: E402
from ccr_replay.vision import VisionEstimator, VisionParams, run_heuristic  # noqa: E402
from ccr_replay.vision.heuristic import flood_fill, random_tests  # noqa: E402
from ccr_replay.vision.hull_adapter import _CHUNK, _DENSE, hull_params  # noqa: E402


def _synthetic_cases() -> list[tuple[np.ndarray, np.ndarray, dict]]:
    from test_vision_heuristic import _palm_px, _palm_seeds
    from vision_frames import scenes

    out = []
    for sc in scenes():
        seeds = _palm_seeds(sc.hand_pose, VisionParams())
        out.append((sc.image, seeds, {"palm_px": _palm_px(sc.hand_pose)}))
    return out


def _log_cases(path: str, n: int) -> list[tuple[np.ndarray, np.ndarray, dict]]:
    from ccr_replay.io import open_log

    out = []
    with open_log(path) as log:
        est = VisionEstimator()
        est.set_camera(log.camera_info(), log.camera_in_plane())
        for s in log.stream():
            if hasattr(s, "image"):
                img = s.image()
                if est.update(s) is not None and est.last_result is not None:
                    r = est.last_result
                    out.append((img, r.seed_px[None, :], {}))
                    if len(out) >= n:
                        break
            elif hasattr(s, "f_normal"):
                est.update_normal_force(s.t, s.f_normal)
            elif hasattr(s, "theta_h"):
                est.update_hand_pose(s.t, s.x_h, s.y_h, s.theta_h)
    return out


def _time(fn, cases, repeat: int) -> tuple[float, float]:
    """(wall ms, CPU ms) per frame."""
    fn(*cases[0])
    w0, c0 = time.perf_counter(), time.process_time()
    for _ in range(repeat):
        for case in cases:
            fn(*case)
    n = repeat * len(cases)
    return 1e3 * (time.perf_counter() - w0) / n, 1e3 * (time.process_time() - c0) / n


def main(argv: list[str]) -> int:
    cases = _log_cases(argv[0], int(argv[1]) if len(argv) > 1 else 20) if argv else (
        _synthetic_cases())
    if not cases:
        print("no frames")
        return 1
    params = VisionParams()
    h, w = cases[0][0].shape[:2]
    print(f"{len(cases)} frames of {w}×{h}; {'log ' + argv[0] if argv else 'synthetic scenes'}")

    same = 0
    for img, seeds, kw in cases:
        a = run_heuristic(img, seeds, params, **kw)
        b = reference_heuristic(img, seeds, params, **kw)
        pts_equal = [tuple(p) for p in a.lattice_points.tolist()] == b.get("lattice_points")
        tests_equal = a.test_accepted.tolist() == b.get("test_accepted")
        poly_equal = a.ok and np.allclose(a.polygon_px, np.array(b.get("polygon_px")), atol=1e-6)
        same += int(pts_equal and tests_equal and bool(poly_equal))
    print(f"fast == reference (accepted points, tests, vertices): {same}/{len(cases)} frames")

    fast_w, fast_c = _time(lambda img, s, kw: run_heuristic(img, s, params, **kw), cases, 5)
    ref_w, ref_c = _time(lambda img, s, kw: reference_heuristic(img, s, params, **kw), cases, 1)
    print(f"{'':24}{'wall ms/frame':>15}{'CPU ms/frame':>15}")
    print(f"{'reference (pure Python)':24}{ref_w:15.2f}{ref_c:15.2f}")
    print(f"{'fast (numpy)':24}{fast_w:15.2f}{fast_c:15.2f}")
    print(f"speed-up: {ref_c / fast_c:.1f}× (CPU), {ref_w / fast_w:.1f}× (wall); "
          f"target ≤ 5 ms: {'met' if fast_c <= 5.0 else 'NOT met'} (CPU)")

    # where the fast implementation's time goes (CPU ms per frame)
    results = [(img, run_heuristic(img, s, params, **kw)) for img, s, kw in cases]
    results = [(img, r) for img, r in results if r.ok]
    hp = hull_params(params)
    stride = results[0][1].stride

    def fill(img, r):
        flood_fill(img, r.seed_points, stride, params.color_distance)

    def tests(img, r):
        random_tests(img, r.boundary_points, r.centroid_px, r.blob_mean_bgr, stride,
                     params.color_distance, params.random_picks,
                     params.tests_per_boundary_point, params.rng_seed)

    def feed(img, r):
        e = OnlineHullEstimator(hp)
        q = (r.hull_points - r.centroid_px) @ e.directions.T
        e.filter.update_many(q, chunk=_CHUNK, dense_per_round=_DENSE)
        return e

    feeds = [feed(img, r) for img, r in results]
    k = [0]

    def build(img, r):
        feeds[k[0] % len(feeds)].build()
        k[0] += 1

    print("split (CPU ms/frame, one fill):")
    for name, fn in (("flood fill", fill), ("random tests", tests),
                     ("hull feed (model update_many)", feed), ("hull build (model)", build)):
        print(f"  {name:32}{_time(fn, results, 5)[1]:8.2f}")
    print(f"  points fed to the hull: {np.mean([len(r.hull_points) for _, r in results]):.0f}"
          " per frame")

    # the hull feed's speed settings (hull_adapter._CHUNK, _DENSE); the boundaries are the same
    print("hull feed settings (CPU ms/frame; identical boundaries for every setting):")
    ref_b = [feed(img, r).filter.values for img, r in results]
    for dense in (None, math.inf):
        for chunk in (64, 128, 192):
            def feed_with(img, r, chunk=chunk, dense=dense):
                e = OnlineHullEstimator(hp)
                e.filter.update_many((r.hull_points - r.centroid_px) @ e.directions.T,
                                     chunk=chunk, dense_per_round=dense)
                return e
            same_b = all(np.array_equal(feed_with(img, r).filter.values, b)
                         for (img, r), b in zip(results, ref_b, strict=True))
            label = f"chunk {chunk}, dense {'model default' if dense is None else dense}"
            print(f"  {label:32}{_time(feed_with, results, 5)[1]:8.2f}"
                  f"{'' if same_b else '  DIFFERENT boundaries'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
