"""The parallel replay (`pipeline.workers` ≥ 2: a tag-detection pre-pass in a worker process)
gives exactly the serial replay's results (DESIGN §10: faster, never different).

Real fixture log (MCAP from our MuJoCo simulator), real OpenCV detector, real process pool.
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from ccr_replay.pipeline import (
    PipelineParams,
    parse_override,
    resolve_config,
    resolved_workers,
    run_pipeline,
)

ROOT = Path(__file__).resolve().parents[2]
# the smallest camera fixture (~6 s, 30 Hz camera): keeps the two replays of this file short
LOG = ROOT / "datasets" / "fixtures" / "wall_b_triangle_corner_short.mcap"


def _run(out: Path, cache: Path, workers: int) -> dict:
    cfg = resolve_config(None, [parse_override(o) for o in (
        "pipeline.report=false", f"pipeline.cache_dir='{cache}'",
        f"pipeline.workers={workers}")])
    return run_pipeline(LOG, out, cfg, command_line=["test"]).results


def _cache_file(cache: Path) -> bytes:
    files = sorted(cache.glob("detections/*/*.json"))
    assert len(files) == 1, files
    return files[0].read_bytes()


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[int, tuple[Path, dict, bytes]]:
    tmp = tmp_path_factory.mktemp("parallel")
    out = {}
    for w in (1, 2):  # each with its own cold cache: both detect every frame
        res = _run(tmp / f"out{w}", tmp / f"cache{w}", w)
        out[w] = (tmp / f"out{w}", res, _cache_file(tmp / f"cache{w}"))
    return out


def test_parallel_timeseries_identical_to_serial(runs) -> None:
    serial, parallel = runs[1], runs[2]
    assert serial[1]["timings"]["detection_prepass"] is False
    assert parallel[1]["timings"]["detection_prepass"] is True
    a = pd.read_parquet(serial[0] / "timeseries.parquet")
    b = pd.read_parquet(parallel[0] / "timeseries.parquet")
    assert list(a.columns) == list(b.columns)
    # `*_ms` columns are wall-clock timings of a stage (vision's per-frame cost), not results
    cols = [c for c in a.columns if not c.endswith("_ms")]
    assert {"gt_theta_o", "gt_hand_mode", "vis_theta_o"} & set(cols)
    pd.testing.assert_frame_equal(a[cols], b[cols], check_exact=True)  # bit for bit


def test_parallel_metrics_and_cache_identical(runs) -> None:
    serial, parallel = runs[1], runs[2]
    assert serial[1]["metrics"] == parallel[1]["metrics"]
    gt = parallel[1]["metrics"]["ground_truth"]
    assert gt["frames"] > 100 and gt["detector_calls"] == gt["frames"]
    # the pre-pass filled the detection cache with the very detections of the serial pass
    assert serial[2] == parallel[2]
    assert json.loads(parallel[2])["frames"]


def test_warm_cache_parallel_setting_runs_serial_path(runs, tmp_path) -> None:
    # the parallel run's cache is warm now: no pre-pass, no detector call, same results
    cache = Path(str(runs[2][0]).replace("out2", "cache2"))
    res = _run(tmp_path / "warm", cache, 2)
    assert res["timings"]["detection_prepass"] is False
    assert res["metrics"]["ground_truth"]["detector_calls"] == 0
    # A warm cache replays corners rounded to 1e-6 px (cache.py, as for any warm serial run):
    # that moves θ_o by ~1e-8 rad, so the scores agree to 1e-6 relative, not bit for bit.
    got = res["metrics"]["scores"]["gt_vs_oracle"]["errors"]["theta_o"]
    ref = runs[1][1]["metrics"]["scores"]["gt_vs_oracle"]["errors"]["theta_o"]
    assert got["n"] == ref["n"]
    assert got["rmse"] == pytest.approx(ref["rmse"], rel=1e-6)


def test_workers_setting_recorded_and_resolved() -> None:
    assert resolved_workers(PipelineParams(workers=1)) == 1
    assert resolved_workers(PipelineParams(workers=3)) == 3
    assert 1 <= resolved_workers(PipelineParams()) <= 2  # auto: min(2, CPU count)
    cfg = resolve_config(None, [parse_override("pipeline.workers=1")])
    assert cfg.to_dict()["pipeline"]["workers"] == 1
