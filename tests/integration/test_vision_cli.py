"""`ccr-replay vision` end to end on logs made by the MuJoCo simulator (real renders, real MCAP,
real oracle), plus its bad-input behaviour."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ccr_replay.io import open_log
from ccr_replay.sim import load_scenario
from ccr_replay.sim.runner import simulate
from ccr_replay.vision import VisionParams
from ccr_replay.vision.replay import replay_log, score_frames

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "datasets" / "scenarios" / "agnostic_01_triangle.toml"


@pytest.fixture(scope="module")
def sim_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """1.2 s of the §5.1 triangle trial (36 camera frames, palm pressing from the start)."""
    out = tmp_path_factory.mktemp("vision_sim") / "triangle.mcap"
    sc = load_scenario(SCENARIO, seed=101)
    simulate(sc, out, "mcap", duration=1.2)
    return out


@pytest.fixture(scope="module")
def no_camera_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("vision_nocam") / "nocam.mcap"
    simulate(load_scenario(SCENARIO, seed=3), out, "mcap", duration=0.2, with_camera=False)
    return out


class _Result:
    def __init__(self, returncode: int, stdout: str, stderr: str) -> None:
        self.returncode, self.stdout, self.stderr = returncode, stdout, stderr


def _cli(capsys: pytest.CaptureFixture, monkeypatch: pytest.MonkeyPatch, *args: str) -> _Result:
    """Run the console script's entry point in-process (same code path as `ccr-replay`,
    including the error → exit code 2 mapping), capturing its output."""
    from ccr_replay_cli.main import run

    monkeypatch.setattr(sys, "argv", ["ccr-replay", *args])
    capsys.readouterr()
    code = 0
    try:
        run()
    except SystemExit as exc:
        code = int(exc.code or 0)
    out = capsys.readouterr()
    return _Result(code, out.out, out.err)


def test_vision_cli_json_and_outputs(sim_log: Path, tmp_path: Path, capsys, monkeypatch) -> None:
    out = tmp_path / "vis"
    proc = _cli(capsys, monkeypatch, "vision", str(sim_log), "--json", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    res = json.loads(proc.stdout)
    for key in ("frames", "estimated_fraction", "vertex_error_mm", "vertex_count_correct",
                "ms_per_frame"):
        assert key in res
    assert {"median", "p95"} <= set(res["vertex_error_mm"])
    assert res["frames"] >= 30 and res["scored"]
    # the acceptance numbers: ≥ 90% of frames with the object in view estimated,
    # median nearest-vertex error ≤ 5 mm, correct vertex count in ≥ 80% of frames
    assert res["frames_in_view"] >= 30
    assert res["estimated_fraction_in_view"] >= 0.9
    assert res["vertex_error_mm"]["median"] <= 5.0
    assert res["vertex_count_correct"] >= 0.8
    assert set(res["failures"]) == {
        "no_seed", "seed_off_image", "occluded", "no_boundary", "degenerate_hull"
    }
    # the output folder: summary, per-frame table with vertex lists, debug figure
    assert json.loads((out / "vision.json").read_text())["frames"] == res["frames"]
    table = pd.read_parquet(out / "vision_frames.parquet")
    assert len(table) == res["frames"]
    ok = table[table["ok"] == 1]
    assert len(ok) == res["estimated"]
    assert all(len(x) == 3 for x in ok["vertices_x"])  # the triangle
    png = (out / "vision_debug.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".vis.")]  # no temp left


def test_vision_text_output_and_every(sim_log: Path, capsys, monkeypatch) -> None:
    proc = _cli(capsys, monkeypatch, "vision", str(sim_log), "--every", "3", "--max-frames", "5")
    assert proc.returncode == 0, proc.stderr
    assert "frames:" in proc.stdout and "every 3" in proc.stdout
    assert "nearest-vertex error median" in proc.stdout


def test_replay_is_deterministic(sim_log: Path) -> None:
    runs = []
    for _ in range(2):
        with open_log(sim_log) as log:
            rep = replay_log(log, VisionParams(), every=4)
            runs.append(rep)
    a, b = runs
    assert [e.index for e in a.estimates] == [e.index for e in b.estimates]
    for ea, eb in zip(a.estimates, b.estimates, strict=True):
        assert np.array_equal(ea.vertices, eb.vertices)


def test_score_against_oracle_in_library(sim_log: Path) -> None:
    with open_log(sim_log) as log:
        rep = replay_log(log, VisionParams(), every=6)
        oracle = log.oracle()
    res = score_frames(rep, oracle)
    assert res["estimated"] == len(rep.estimates)
    # without the oracle nothing is scored, the counts stay
    bare = score_frames(rep, None)
    assert bare["vertex_error_mm"]["median"] is None and bare["frames"] == res["frames"]


def test_log_without_camera_is_one_line_error(no_camera_log: Path, capsys, monkeypatch) -> None:
    proc = _cli(capsys, monkeypatch, "vision", str(no_camera_log))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and str(no_camera_log) in lines[0] and "camera" in lines[0]
    assert "Traceback" not in proc.stderr


def test_missing_log_and_bad_out(sim_log: Path, tmp_path: Path, capsys, monkeypatch) -> None:
    proc = _cli(capsys, monkeypatch, "vision", str(tmp_path / "nope.mcap"))
    assert proc.returncode == 2 and "nope.mcap" in proc.stderr
    assert "Traceback" not in proc.stderr
    target = tmp_path / "afile"
    target.write_text("keep me")
    before = sim_log.stat().st_mtime_ns, sim_log.stat().st_size
    proc = _cli(capsys, monkeypatch, "vision", str(sim_log), "--every", "10", "--out", str(target))
    assert proc.returncode == 2 and "afile" in proc.stderr
    assert target.read_text() == "keep me"  # nothing overwritten
    assert (sim_log.stat().st_mtime_ns, sim_log.stat().st_size) == before  # input untouched


def test_bad_config_key(sim_log: Path, tmp_path: Path, capsys, monkeypatch) -> None:
    cfg = tmp_path / "v.toml"
    cfg.write_text("[vision]\ncolour_distance = 30\n")
    proc = _cli(capsys, monkeypatch, "vision", str(sim_log), "--config", str(cfg))
    assert proc.returncode == 2 and "colour_distance" in proc.stderr
