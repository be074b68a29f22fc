"""`ccr-replay run` end to end on a scripted log (real MCAP written with LogWriter, no camera):
archive layout and contents, provenance, config resolution, association, metrics, Ctrl-C
safety, rerun, and one-line errors for bad input.

The scripted story (tests/regression/scripted_log.py) is known exactly, so the expected values
below come from it, not from the code under test.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ccr_replay.config import ConfigError, config_hash
from ccr_replay.pipeline import parse_override, resolve_config, run_pipeline

_SPEC = importlib.util.spec_from_file_location(
    "scripted_log", Path(__file__).resolve().parents[1] / "regression" / "scripted_log.py"
)
scripted = sys.modules.setdefault("scripted_log", importlib.util.module_from_spec(_SPEC))
if not hasattr(scripted, "write_scripted_log"):
    _SPEC.loader.exec_module(scripted)

CLI = str(Path(sys.executable).with_name("ccr-replay"))


@pytest.fixture(scope="module")
def scripted_log(tmp_path_factory) -> Path:
    return scripted.write_scripted_log(tmp_path_factory.mktemp("log") / "scripted.mcap")


@pytest.fixture(scope="module")
def run(scripted_log, tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "scripted"
    return run_pipeline(scripted_log, out, resolve_config(), command_line=["test"])


def test_archive_layout_and_top_level_keys(run):
    names = {p.name for p in run.out_dir.iterdir()}
    assert {
        "results.json",
        "timeseries.parquet",
        "report.html",
        "report.pdf",
        "figures",
        "frames",
    } <= names
    assert not [p for p in run.out_dir.parent.iterdir() if ".tmp-" in p.name]
    res = json.loads((run.out_dir / "results.json").read_text())
    for key in ("metrics", "config", "provenance", "timings"):
        assert key in res
    # Figures of the friction part (Fig. 5-4 cones) are there although the log has no camera.
    figs = {p.name for p in (run.out_dir / "figures").iterdir()}
    assert any("hand_cone" in f for f in figs) and any("ground_cone" in f for f in figs)


def test_provenance_hash_and_versions(run, scripted_log):
    prov = run.results["provenance"]
    assert prov["input"]["sha256"] == hashlib.sha256(scripted_log.read_bytes()).hexdigest()
    assert prov["tool"]["ccr-replay"]
    assert prov["dependencies"]["numpy"] == np.__version__
    assert prov["command_line"] == ["test"]


def test_resolved_config_is_complete_and_hashed(run):
    cfg = run.results["config"]
    assert cfg["pipeline"]["profile"] == "sim"
    assert cfg["friction"]["hand"]["epsilon"] == 3.0  # DESIGN §6 default, recorded
    assert run.results["config_hash"] == config_hash(cfg)


def test_timings_per_stage_and_realtime_factor(run):
    tim = run.results["timings"]
    # 6 s at 200 Hz: 1200 wrench samples, plus a start and a stop event per scripted
    # primitive, each fed to the friction stage.
    n_events = 2 * sum(1 for p in scripted.PHASES if p.primitive)
    assert tim["stages"]["friction"]["calls"] == 1200 + n_events
    assert tim["stages"]["read log"]["calls"] >= 2400  # poses + wrenches (+ commands)
    assert tim["log_duration_s"] == pytest.approx(scripted.DURATION, abs=0.02)
    assert tim["realtime_factor"] == pytest.approx(tim["log_duration_s"] / tim["total_s"])


def test_timeseries_associates_hand_pose_and_oracle(run):
    ts = pd.read_parquet(run.out_dir / "timeseries.parquet")
    assert len(ts) == 1200
    truth = [scripted.state_at(t) for t in ts["t"]]
    # The scripted pose is written without noise: the io projection and the association must
    # reproduce it to float32-ish precision (1 µm / 1e-6 rad).
    np.testing.assert_allclose(ts["x_h"], [s["x_h"] for s in truth], atol=1e-6)
    np.testing.assert_allclose(ts["theta_h"], [s["theta_h"] for s in truth], atol=1e-6)
    # Log times are float seconds since the epoch (≈1.7e9 s, ULP 2.4e-7 s): re-evaluating the
    # script at the archived times differs by up to |dθ/dt|·ULP ≈ 0.15 rad/s · 2.4e-7 s.
    np.testing.assert_allclose(ts["oracle_theta_o"], [s["theta_o"] for s in truth], atol=1e-7)
    assert list(ts["oracle_hand_mode"]) == [s["hand_mode"] for s in truth]
    # The wrench in P: F = F_n n̂_h + F_t t̂_h with sensor noise σ = 0.05 N per component
    # (5σ bound).
    np.testing.assert_allclose(ts["f_normal"], [s["f_normal"] for s in truth], atol=0.25)


def test_commands_become_intervals(run):
    got = [(c["primitive"], c["t_start"], c["t_stop"], c["delta_theta_o"], c["delta_s_hand"])
           for c in run.results["commands"]]
    want = [(p.primitive, p.t0, p.t1, p.d_theta, p.d_s_hand) for p in scripted.PHASES
            if p.primitive]
    assert [g[0] for g in got] == [w[0] for w in want]
    for g, w in zip(got, want, strict=True):
        # start/stop events are stamped on the 200 Hz sample grid: within one period (5 ms)
        assert g[1] == pytest.approx(w[1], abs=0.0051)
        assert g[2] == pytest.approx(w[2], abs=0.0051)
        assert g[3:] == pytest.approx(w[3:])


def test_friction_metrics_follow_the_script(run):
    m = run.results["metrics"]
    assert m["truth"] == "oracle"  # no camera: the oracle is the truth
    hand = m["scores"]["fr_vs_oracle"]["modes"]["hand"]
    # During the scripted hand slide the wrench sits on the true cone edge, outside the
    # (inner, conservative) estimated cone: every slide sample is called a slide ...
    assert hand["recall"]["slide_positive"] >= 0.95
    # ... and no true slide is ever called stick (the costly error of §3.1).
    assert hand["conservative_rate"] == pytest.approx(0.0, abs=0.01)
    # μ_h from eq. 3.1: tan θ_meas = |F_t| / (F_n + ε) = 5 / 13 at the slide; the increase-only
    # filter approaches it from below (noise σ 0.05 N moves it by < 0.01).
    mu = m["friction"]["mu_hand_estimate"]
    assert 0.30 <= mu <= 5 / 13 + 0.01
    assert m["friction"]["mu_hand_true"] == scripted.MU_HAND


def test_no_camera_run_says_why(run):
    st = run.results["stages"]
    assert st["friction"]["status"] == "ok"
    assert st["groundtruth"]["status"] == "skipped" and "camera" in st["groundtruth"]["reason"]
    html = run.html.read_text(encoding="utf-8")
    assert "the log has no camera" in html and "no camera frames in this log" in html


def test_config_overrides_and_errors(tmp_path):
    cfg = resolve_config(
        {"friction": {"mode": {"margin": 1.5}}},
        [
            parse_override("friction.mode.margin=2.5"),
            parse_override("pipeline.stages=['friction']"),
        ],
    )
    assert cfg.stages["friction"].mode.margin == 2.5  # CLI beats TOML beats defaults
    assert cfg.pipeline.stages == ("friction",)
    assert cfg.hash != resolve_config().hash
    with pytest.raises(ConfigError, match=r"friction\.mode\.margn"):
        resolve_config(None, [parse_override("friction.mode.margn=1")])
    with pytest.raises(ConfigError, match="unknown config table"):
        resolve_config({"frction": {}})
    with pytest.raises(ConfigError, match="unknown stage"):
        resolve_config(None, [parse_override("pipeline.stages=['nope']")])
    toml = tmp_path / "c.toml"
    toml.write_text("[pipeline]\nreport_frames = 2\n")
    assert resolve_config(toml).pipeline.report_frames == 2


def _cli(*args, **kw):
    env = {**os.environ, "MUJOCO_GL": "egl"}
    return subprocess.Popen(
        [CLI, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, **kw
    )


def test_sigint_leaves_no_archive_and_rerun_works(scripted_log, tmp_path):
    out = tmp_path / "reports" / "scripted"
    p = _cli("run", str(scripted_log), "--out", str(out), "--quiet")
    # Interrupt while the archive is being assembled — its temporary folder holds the results
    # but the report (seconds of work) is not finished: the worst moment, a half-written
    # archive on disk, and far from the final rename.
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and p.poll() is None:
        tmps = [q for q in out.parent.iterdir() if ".tmp-" in q.name] if out.parent.exists() \
            else []
        if tmps and (tmps[0] / "timeseries.parquet").exists():
            break
        time.sleep(0.01)
    assert p.poll() is None, "run finished before it could be interrupted"
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    assert not out.exists()
    assert [q.name for q in out.parent.iterdir()] == []  # no temporary folder left either

    # Rerun (metrics-only archive: the report is built by `ccr-replay report` below).
    p = _cli("run", str(scripted_log), "--out", str(out), "--quiet",
             "--set", "friction.mode.margin=2.0", "--set", "pipeline.report=false")
    so, err = p.communicate(timeout=300)
    assert p.returncode == 0, err
    assert "ccr-replay run:" in so and "real time" in so
    res = json.loads((out / "results.json").read_text())
    assert res["config"]["friction"]["mode"]["margin"] == 2.0
    assert not (out / "report.html").exists()

    # `ccr-replay report ARCHIVE` builds the report from the archive alone.
    p = _cli("report", str(out))
    so, err = p.communicate(timeout=300)
    assert p.returncode == 0, err
    assert (out / "report.pdf").stat().st_size > 0 and (out / "report.html").stat().st_size > 0


def test_out_folder_that_is_not_an_archive_is_never_replaced(scripted_log, tmp_path):
    from ccr_replay.pipeline import PipelineError

    precious = tmp_path / "thesis"
    precious.mkdir()
    (precious / "chapter1.tex").write_text("keep me")
    with pytest.raises(PipelineError, match="not a results archive"):
        run_pipeline(scripted_log, precious, resolve_config())
    assert (precious / "chapter1.tex").read_text() == "keep me"


@pytest.mark.parametrize("case", ["missing", "corrupt", "bad_override", "not_archive"])
def test_bad_input_one_line_exit_2(case, tmp_path, scripted_log):
    if case == "missing":
        args = ["run", str(tmp_path / "nope.mcap"), "--out", str(tmp_path / "o")]
        needle = "nope.mcap"
    elif case == "corrupt":
        bad = tmp_path / "bad.mcap"
        bad.write_bytes(b"\x89MCAP0\r\n" + b"\x00garbage" * 20)
        args = ["run", str(bad), "--out", str(tmp_path / "o")]
        needle = "bad.mcap"
    elif case == "bad_override":
        args = ["run", str(scripted_log), "--set", "friction.nope=1", "--out", str(tmp_path / "o")]
        needle = "friction.nope"
    else:
        args = ["report", str(tmp_path)]
        needle = "results.json"
    before = scripted_log.stat().st_mtime_ns
    p = _cli(*args)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 2, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and needle in lines[0], err
    assert not (tmp_path / "o").exists()
    assert scripted_log.stat().st_mtime_ns == before


def test_tag_never_detected_falls_back_to_the_oracle(tmp_path):
    # The demo fixture's object is the triangle (tag 11); claiming a square (another tag id)
    # means the tag is never found: the run still completes, says so, and scores against the
    # oracle instead of an empty ground truth.
    demo = Path(__file__).resolve().parents[2] / "datasets/fixtures/triangle_mixed_short.mcap"
    cfg = resolve_config(None, [
        parse_override("pipeline.shape='square'"),
        parse_override("pipeline.stages=['groundtruth', 'friction']"),
        parse_override("pipeline.report=false"),
        {"pipeline": {"cache_dir": str(tmp_path / "cache")}},
    ])
    res = run_pipeline(demo, tmp_path / "out", cfg).results
    assert res["stages"]["groundtruth"]["summary"]["gt_frames"] == 0
    assert any("never detected" in n for n in res["notes"])
    assert res["metrics"]["truth"] == "oracle"
    assert "fr_vs_oracle" in res["metrics"]["scores"]
    assert "fr_vs_gt" not in res["metrics"]["scores"]
