"""Ground-truth benchmark: tag detection ms/frame per backend, and the cached rerun.

Run: `.venv/bin/python benchmarks/bench_groundtruth.py [LOG] [--frames N]`
(default LOG: datasets/fixtures/triangle_mixed_short.mcap). Measures, in this process:
- JPEG decode ms/frame (the baseline every detector pays anyway),
- detection ms/frame for OpenCV (CORNER_REFINE_APRILTAG) on the full frame and with ROI
  tracking (the default), and pupil-apriltags, side by side, with their ratios; the DESIGN §10
  budget is ≤ 10 ms per frame,
- the whole `run_groundtruth` on the log cold (empty cache) and warm (second run), and the
  speed-up of the cached rerun (no detection at all).
Prints; asserts nothing.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("log", nargs="?",
                    default=str(ROOT / "datasets" / "fixtures" / "triangle_mixed_short.mcap"))
    ap.add_argument("--frames", type=int, default=120)
    args = ap.parse_args()

    from ccr_replay.groundtruth import (
        DetectionCache,
        DetectorParams,
        GroundTruthParams,
        make_detector,
    )
    from ccr_replay.groundtruth.runner import run_groundtruth
    from ccr_replay.io import open_log

    with open_log(args.log) as log:
        frames = []
        t0 = time.perf_counter()
        for k, f in enumerate(log.frames()):
            if k >= args.frames:
                break
            frames.append(f.image())
        decode_ms = 1000 * (time.perf_counter() - t0) / max(len(frames), 1)
        print(f"log {args.log}: {len(frames)} frames {frames[0].shape[1]}x{frames[0].shape[0]}")
        print(f"decode (baseline): {decode_ms:7.2f} ms/frame")
        per = {}
        variants = {
            "opencv full-frame": DetectorParams(backend="opencv", roi_tracking=False),
            "opencv roi (default)": DetectorParams(backend="opencv"),
            "pupil": DetectorParams(backend="pupil"),
        }
        for backend, dp in variants.items():
            det = make_detector(dp)
            det.detect(frames[0])  # warm-up
            times = []
            for img in frames:
                t = time.perf_counter()
                det.detect(img)
                times.append(1000 * (time.perf_counter() - t))
            per[backend] = statistics.median(times)
            print(f"detect {backend:21s}: median {per[backend]:7.2f} ms/frame, "
                  f"p90 {sorted(times)[int(0.9 * len(times))]:7.2f} ms  "
                  f"({per[backend] / decode_ms:5.2f}x decode)")
        print(f"opencv full-frame / pupil: {per['opencv full-frame'] / per['pupil']:.2f}x; "
              f"opencv roi / pupil: {per['opencv roi (default)'] / per['pupil']:.2f}x; "
              f"roi speed-up: {per['opencv full-frame'] / per['opencv roi (default)']:.2f}x")

        with tempfile.TemporaryDirectory() as tmp:
            cache = DetectionCache(tmp)
            p = GroundTruthParams()
            t = time.perf_counter()
            cold = run_groundtruth(log, params=p, cache=cache, cross_check_every=0)
            cold_s = time.perf_counter() - t
            t = time.perf_counter()
            warm = run_groundtruth(log, params=p, cache=cache, cross_check_every=0)
            warm_s = time.perf_counter() - t
        n = cold.result.counts["frames"]
        print(f"run_groundtruth cold: {cold_s:7.2f} s ({cold.detection_calls} detections, "
              f"{1000 * cold_s / n:.1f} ms/frame)")
        print(f"run_groundtruth warm: {warm_s:7.2f} s ({warm.detection_calls} detections, "
              f"{warm.cache_hits} cache hits)  speed-up {cold_s / warm_s:.1f}x")
        print(f"  warm split: detections {warm.timings['detection']:.2f} s, pose+labels "
              f"{warm.timings['pose_and_labels']:.2f} s, accuracy {warm.timings['accuracy']:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
