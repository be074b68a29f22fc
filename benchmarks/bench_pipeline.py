"""Pipeline benchmark (DESIGN §10): whole-replay speed against real time and against reading
the log alone, the detection cache's effect, and the report's cost — all measured in this run.

Baselines measured in the same run:
- "read only": one pass over `PlanarLog.stream()` (oracle included, frames not decoded) — the
  floor any replay pays;
- "cold" vs "warm": the same replay with an empty and with a filled tag-detection cache;
- "serial" vs "parallel": `pipeline.workers=1` against `pipeline.workers=2` (the cold tag
  detections in a worker process while the main process runs the other stages), each with its
  own empty cache; the two archives' time series are checked to be identical.

    .venv/bin/python benchmarks/bench_pipeline.py [LOG] [--stages a,b] [--vision-every N]

LOG defaults to datasets/fixtures/triangle_mixed_short.mcap. Prints seconds, the real-time
factor (log duration / processing time; DESIGN §10 asks ≥ 10× on 2 cores with camera), the
per-stage split, and the ratios.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import pandas as pd

from ccr_replay.io import open_log
from ccr_replay.pipeline import parse_override, resolve_config, run_pipeline
from ccr_replay.report import build_report, load_archive

ROOT = Path(__file__).resolve().parents[1]


def _read_only(log: Path) -> tuple[float, int]:
    t0 = time.perf_counter()
    pl = open_log(log)
    n = sum(1 for _ in pl.stream(include_oracle=True))
    pl.close()
    return time.perf_counter() - t0, n


def _replay(log: Path, out: Path, cache: Path, extra: list[str]) -> tuple[float, dict]:
    cfg = resolve_config(None, [parse_override(o) for o in
                                ["pipeline.report=false", f"pipeline.cache_dir='{cache}'",
                                 *extra]])
    t0 = time.perf_counter()
    res = run_pipeline(log, out, cfg, command_line=["bench"]).results
    return time.perf_counter() - t0, res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("log", nargs="?", default=str(ROOT / "datasets/fixtures/"
                                                  "triangle_mixed_short.mcap"))
    ap.add_argument("--stages", default=None, help="comma-separated stages (default: all)")
    ap.add_argument("--vision-every", type=int, default=1)
    a = ap.parse_args()
    log = Path(a.log)
    extra = [f"pipeline.vision_every={a.vision_every}"]
    if a.stages:
        extra.append("pipeline.stages=[" + ",".join(f"'{s}'" for s in a.stages.split(",")) + "]")
    with tempfile.TemporaryDirectory() as tmp:
        tmp_p = Path(tmp)
        t_read, n = _read_only(log)
        t_cold, res = _replay(log, tmp_p / "cold", tmp_p / "cache",
                              [*extra, "pipeline.workers=1"])
        t_warm, res_w = _replay(log, tmp_p / "warm", tmp_p / "cache",
                              [*extra, "pipeline.workers=1"])
        t_par, res_p = _replay(log, tmp_p / "par", tmp_p / "cache_par",
                              [*extra, "pipeline.workers=2"])
        t_par_w, _ = _replay(log, tmp_p / "par_warm", tmp_p / "cache_par",
                              [*extra, "pipeline.workers=2"])
        a = pd.read_parquet(tmp_p / "cold" / "timeseries.parquet")
        b = pd.read_parquet(tmp_p / "par" / "timeseries.parquet")
        cols = [c for c in a.columns if not c.endswith("_ms")]  # *_ms: stage timings
        same = list(a.columns) == list(b.columns) and a[cols].equals(b[cols])
        t0 = time.perf_counter()
        build_report(load_archive(tmp_p / "warm"))
        t_report = time.perf_counter() - t0
    dur = res["timings"]["log_duration_s"]
    print(f"log: {log.name}  duration {dur:.1f} s  samples {n}")
    print(f"read only (baseline)     {t_read:7.2f} s   {dur / t_read:6.1f}× real time")
    print(f"replay, cold cache       {t_cold:7.2f} s   {dur / t_cold:6.1f}× real time   "
          f"{t_cold / t_read:5.2f}× read-only")
    print(f"replay, warm cache       {t_warm:7.2f} s   {dur / t_warm:6.1f}× real time   "
          f"cold/warm {t_cold / t_warm:5.2f}")
    print(f"parallel (2 workers), cold {t_par:5.2f} s   {dur / t_par:6.1f}× real time   "
          f"serial/parallel {t_cold / t_par:5.2f}   (pre-pass: "
          f"{res_p['timings']['detection_prepass']}; CPUs {os.cpu_count()})")
    print(f"parallel (2 workers), warm {t_par_w:5.2f} s   {dur / t_par_w:6.1f}× real time   "
          f"serial/parallel {t_warm / t_par_w:5.2f}")
    print(f"serial and parallel time series identical: {same}")
    print(f"report (HTML + PDF)      {t_report:7.2f} s")
    print("per stage, serial (cold → warm):")
    cold, warm = res["timings"]["stages"], res_w["timings"]["stages"]
    for k, v in cold.items():
        w = warm.get(k, {}).get("seconds", float("nan"))
        ms = v.get("ms_per_call")
        print(f"  {k:14s} {v['seconds']:7.2f} s → {w:7.2f} s   calls {v['calls']:6d}"
              + (f"   {ms:.3f} ms/call" if ms is not None else ""))


if __name__ == "__main__":
    main()
