"""`ccr-replay info` / `export` through the real console script (subprocess): good logs from
several writers, and every bad-input case of DESIGN §11 that belongs to log I/O — exit code 2,
exactly one stderr line naming the problem, and the input left byte-for-byte unchanged.

The CLI start-up dominates (it imports every command), so one module fixture prepares all
inputs and runs all invocations concurrently (4 at a time); each test then checks one result.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "unit" / "io"))
from io_builders import (
    Q_SIM_0,
    pose_stamped,
    wrench_stamped,
    write_sim_log,
)
from mcap.writer import Writer as McapWriter
from rosbags.rosbag2 import StoragePlugin
from test_io_read import _multi_file_bag

from ccr_replay.io import LogWriter, open_log

CLI = str(Path(sys.executable).with_name("ccr-replay"))


def digest(path: Path) -> str | None:
    """sha256 over a file, or over every file (name and bytes) of a directory."""
    if not path.exists():
        return None
    h = hashlib.sha256()
    files = sorted(path.rglob("*")) if path.is_dir() else [path]
    for f in files:
        if f.is_file():
            h.update(str(f.relative_to(path.parent)).encode())
            h.update(f.read_bytes())
    return h.hexdigest()


def _unknown_type_mcap(path: Path) -> Path:
    with path.open("wb") as fh:
        w = McapWriter(fh)
        w.start("ros2", "test")
        sid = w.register_schema("foo_msgs/msg/Bar", "ros2msg", b"float64 x\n")
        cp = w.register_channel("/ccr/ee_pose", "cdr", sid)
        sw = w.register_schema("geometry_msgs/msg/WrenchStamped", "ros2msg", b"")
        cw = w.register_channel("/ccr/ft_wrench", "cdr", sw)
        w.add_message(cp, 1, b"\x00\x01\x00\x00" + np.float64(1.0).tobytes(), 1)
        w.add_message(cw, 1, b"\x00\x01\x00\x00", 1)
        w.finish()
    return path


def _nan_log(path: Path) -> Path:
    with LogWriter(path, "mcap") as w:
        for k in range(10):
            t = 1_000_000_000 + k * 5_000_000
            z = float("nan") if k == 4 else 0.1
            w.write(
                "/ccr/ee_pose",
                "geometry_msgs/msg/PoseStamped",
                t,
                pose_stamped(t, 0.0, 0.0, z, Q_SIM_0),
            )
            w.write(
                "/ccr/ft_wrench",
                "geometry_msgs/msg/WrenchStamped",
                t,
                wrench_stamped(t, (-1.0, 0.0, 0.0)),
            )
    return path


def _truncated(d: Path, fmt: str) -> Path:
    # small chunks, as a long recording has many: a crash loses only the unfinished one
    full = write_sim_log(d / f"full.{fmt}", fmt, n=300, chunk_size=16_384)
    cut = d / f"crashed.{fmt}"
    data = full.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    return cut


@pytest.fixture(scope="module")
def cli(tmp_path_factory):
    """name → (CompletedProcess, input digest before, input digest after, tmp dir)."""
    d = tmp_path_factory.mktemp("cli")
    sim = write_sim_log(d / "trial.mcap", "mcap", n=60)
    folder = d / "folder"
    folder.mkdir()
    (folder / "notes.txt").write_text("hello")
    photo = d / "photo.mcap"
    photo.write_bytes(b"\xff\xd8\xff\xe0 JFIF, not a log")
    zero = d / "empty.bag"
    zero.touch()
    nothing = d / "nothing.mcap"
    with LogWriter(nothing, "mcap"):
        pass
    r2 = write_sim_log(d / "r2", "rosbag2-sqlite3", n=100)
    db = next(r2.glob("*.db3"))
    db.write_bytes(db.read_bytes()[: db.stat().st_size // 2])
    prof = d / "mine.toml"
    prof.write_text('name = "mine"\n[wrench]\nsign = "sideways"\n')
    multi_dir = d / "m"
    multi_dir.mkdir()
    multi = _multi_file_bag(multi_dir, StoragePlugin.MCAP, ".mcap")
    existing = d / "existing"
    existing.mkdir()
    (existing / "keep.txt").write_text("keep")
    (d / "tb").mkdir()
    (d / "tm").mkdir()
    cut_bag, cut_mcap = _truncated(d / "tb", "bag"), _truncated(d / "tm", "mcap")
    nan = _nan_log(d / "nan.mcap")
    cases = {
        "info_json": (sim, ["info", sim, "--json"]),
        "info_text": (sim, ["info", sim]),
        "info_multi": (multi, ["info", multi, "--json"]),
        "export_parquet": (sim, ["export", sim, "--out", d / "pq"]),
        "export_existing": (sim, ["export", sim, "--out", existing]),
        "missing": (d / "nope.bag", ["info", d / "nope.bag"]),
        "dir_without_bag": (folder, ["info", folder]),
        "unknown_format": (photo, ["info", photo]),
        "zero_bytes": (zero, ["info", zero]),
        "no_messages": (nothing, ["info", nothing]),
        "unknown_type": (
            d / "weird.mcap",
            ["export", _unknown_type_mcap(d / "weird.mcap"), "--out", d / "o1"],
        ),
        "missing_topic": (sim, ["export", sim, "--profile", "pbal", "--out", d / "o2"]),
        "truncated_sqlite3": (r2, ["info", r2]),
        "bad_profile": (sim, ["export", sim, "--profile", prof, "--out", d / "o3"]),
        "truncated_bag_info": (cut_bag, ["info", cut_bag, "--json"]),
        "truncated_mcap_info": (cut_mcap, ["info", cut_mcap, "--json"]),
        "nan": (nan, ["export", nan, "--out", d / "nan_out"]),
    }
    before = {k: digest(v[0]) for k, v in cases.items()}

    def call(args):
        cmd = [CLI, *map(str, args)]
        return subprocess.run(cmd, capture_output=True, text=True, timeout=300)

    with ThreadPoolExecutor(max_workers=4) as pool:
        futures = {k: pool.submit(call, v[1]) for k, v in cases.items()}
        results = {k: f.result() for k, f in futures.items()}
    return {k: (results[k], before[k], digest(cases[k][0]), d) for k in cases}


def assert_one_line_error(res: subprocess.CompletedProcess, *needles: str) -> None:
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert lines[0].startswith("ccr-replay: error: ")
    assert "Traceback" not in res.stderr
    for n in needles:
        assert n in lines[0], lines[0]


def test_info_json_and_text(cli):
    res, before, after, _ = cli["info_json"]
    assert res.returncode == 0, res.stderr
    assert before == after
    data = json.loads(res.stdout)
    assert data["format"] == "mcap"
    assert data["profile"] == "sim"
    # 60 steps of 5 ms; the stop command comes one step after the last sample
    assert data["duration_s"] == pytest.approx(0.3, abs=1e-9)
    topics = {t["name"]: t for t in data["topics"]}
    assert topics["/ccr/ee_pose"]["count"] == 60
    assert topics["/ccr/ee_pose"]["rate_hz"] == pytest.approx(200.0)
    assert topics["/ccr/ee_pose"]["type"] == "geometry_msgs/msg/PoseStamped"
    assert {"name", "type", "count", "rate_hz"} <= set(topics["/tf_static"])
    pbal = next(m for m in data["profiles"] if m["name"] == "pbal")
    assert not pbal["matches"]
    assert any("/end_effector_sensor_in_end_effector_frame" in m for m in pbal["missing"])
    text = cli["info_text"][0]
    assert text.returncode == 0 and "pbal: does not match: missing" in text.stdout
    assert "sim: matches" in text.stdout


def test_info_on_rosbag2_with_several_storage_files(cli):
    res, before, after, _ = cli["info_multi"]
    assert res.returncode == 0, res.stderr
    assert before == after
    data = json.loads(res.stdout)
    assert data["format"] == "rosbag2-mcap" and len(data["storage_files"]) == 2
    counts = {t["name"]: t["count"] for t in data["topics"]}
    assert counts == {"/ccr/ee_pose": 25, "/ccr/ft_wrench": 25}


def test_export_parquet_and_csv(cli):
    res, before, after, d = cli["export_parquet"]
    assert res.returncode == 0, res.stderr
    assert before == after
    out = d / "pq"
    wr = pd.read_parquet(out / "wrench.parquet")
    # write_sim_log: sensor force (-5, 0.5, 0) N in ee at theta_h = 0 -> F_n = 5, F_y = -5
    assert wr.f_normal.to_numpy() == pytest.approx(5.0)
    assert wr.f_y.to_numpy() == pytest.approx(-5.0)
    assert len(pd.read_parquet(out / "hand_pose.parquet")) == 60
    assert set(pd.read_parquet(out / "commands.parquet").event) == {"start", "stop"}
    assert json.loads((out / "export.json").read_text())["profile"] == "sim"
    assert not [p for p in d.iterdir() if p.name.startswith(".")]  # no temp folders left


def test_export_refuses_existing_output(cli):
    res, _, _, d = cli["export_existing"]
    assert_one_line_error(res, "existing", "exists")
    assert [p.name for p in (d / "existing").iterdir()] == ["keep.txt"]


BAD = {
    "missing": ["nope.bag", "no such file"],
    "dir_without_bag": ["folder", "directory without a bag"],
    "unknown_format": ["photo.mcap", "unknown log format"],
    "zero_bytes": ["empty.bag", "empty"],
    "no_messages": ["nothing.mcap", "empty log"],
    "unknown_type": ["/ccr/ee_pose", "foo_msgs/msg/Bar"],
    "missing_topic": [
        "profile 'pbal'",
        "/end_effector_sensor_in_end_effector_frame",
        "/ccr/ee_pose",
        "--profile sim",
    ],
    "truncated_sqlite3": ["r2", "malformed"],
    "bad_profile": ["mine.toml", "wrench.sign", "sideways"],
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_one_line_exit_2_input_unchanged(cli, case):
    res, before, after, d = cli[case]
    assert_one_line_error(res, *BAD[case])
    assert before == after
    assert not any((d / o).exists() for o in ("o1", "o2", "o3"))  # no half-written output


@pytest.mark.parametrize("fmt", ["bag", "mcap"])
def test_truncated_log_recovered_with_one_warning(cli, fmt):
    res, before, after, d = cli[f"truncated_{fmt}_info"]
    assert res.returncode == 0, res.stderr
    assert before == after
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ccr-replay: warning: "), res.stderr
    assert "truncated" in lines[0] and "recovered" in lines[0]
    counts = {t["name"]: t["count"] for t in json.loads(res.stdout)["topics"]}
    # the cut is in the middle of the file and all topics are interleaved at the same rate,
    # so roughly half of the 300 poses survive (16 kB chunks: at most one chunk is lost)
    assert 100 < counts["/ccr/ee_pose"] < 200
    # the recovered part is usable through the library as well (same count of poses)
    with open_log(d / ("tb" if fmt == "bag" else "tm") / f"crashed.{fmt}", "sim") as log:
        assert len(log.hand_pose()) == counts["/ccr/ee_pose"]
        assert any("truncated" in w for w in log.warnings)


def test_nan_samples_dropped_with_warning(cli):
    res, before, after, d = cli["nan"]
    assert res.returncode == 0, res.stderr
    assert before == after
    assert "dropped 1 of 10 pose samples with NaN/inf" in res.stderr
    assert len(pd.read_parquet(d / "nan_out" / "hand_pose.parquet")) == 9
