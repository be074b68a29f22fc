"""Generating fixtures (real simulator, real log files) and the manifest machinery (issue 5)."""

from __future__ import annotations

import hashlib
import subprocess
import sys
from pathlib import Path

import pytest

from ccr_replay.errors import CcrReplayError
from ccr_replay.sim.datasets import (
    DatasetError,
    DatasetSpec,
    generate,
    log_sha256,
    log_size,
    read_manifest,
    verify_manifest,
    write_manifest,
)

ROOT = Path(__file__).resolve().parents[2]

# One short pivot of the library square (it pivots from flush contact, see the scenarios).
TINY = """
[scenario]
name = "tiny"
seed = 3
settle = 0.3
tail = 0.1

[object]
shape = "square"

[friction]
mu_hand = 0.25
mu_ground = 0.8

[camera]
enabled = true
rate_hz = 10.0

[[primitive]]
name = "pivot"
delta_theta_o = 0.12566370614359174
duration = 1.0
"""


@pytest.fixture(scope="module")
def root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    r = tmp_path_factory.mktemp("datasets")
    (r / "scenarios").mkdir()
    (r / "scenarios" / "tiny.toml").write_text(TINY)
    return r


def _spec(**kw) -> DatasetSpec:
    base = {"file": "fixtures/tiny.mcap", "format": "mcap", "scenario": "scenarios/tiny.toml",
            "seed": 5, "duration_s": 0.8, "camera": {"jpeg_quality": 50}}
    return DatasetSpec(**{**base, **kw})


def test_generate_is_deterministic_and_leaves_no_temporaries(root: Path) -> None:
    a = generate(_spec(), root)
    digest_a = log_sha256(a)
    b = generate(_spec(file="fixtures/tiny_again.mcap"), root)
    # same scenario, same seed, same code: byte-identical MCAP files
    assert log_sha256(b) == digest_a
    c = generate(_spec(file="fixtures/tiny_seed6.mcap", seed=6), root)
    assert log_sha256(c) != digest_a  # another seed: other noise
    leftovers = [p.name for p in (root / "fixtures").iterdir() if p.name.startswith(".")]
    assert leftovers == []
    # regenerating over an existing fixture replaces it (only once the new log is complete)
    again = generate(_spec(), root)
    assert log_sha256(again) == digest_a


def test_generate_writes_the_requested_format(root: Path) -> None:
    from rosbags.highlevel import AnyReader

    from ccr_replay.io import typestore

    p = generate(_spec(file="fixtures/tiny_bag.bag", format="bag"), root)
    with AnyReader([p], default_typestore=typestore()) as reader:
        topics = {c.topic for c in reader.connections}
        duration = (reader.end_time - reader.start_time) * 1e-9
    assert "/ccr/camera/image/compressed" in topics and "/ccr/sim/state" in topics
    assert duration == pytest.approx(0.8, abs=0.05)  # the spec's duration, not the scenario's


def test_bad_overrides_are_one_line_errors(root: Path) -> None:
    with pytest.raises(CcrReplayError, match=r"\[camera\]: unknown key\(s\) quality") as e:
        generate(_spec(camera={"quality": 50}), root)
    assert "\n" not in str(e.value)
    with pytest.raises(CcrReplayError, match=r"nope\.toml"):
        generate(_spec(scenario="scenarios/nope.toml"), root)
    assert not (root / "fixtures" / "nope.mcap").exists()


def test_directory_checksum_is_over_sorted_file_bytes(tmp_path: Path) -> None:
    d = tmp_path / "bag2"
    (d / "sub").mkdir(parents=True)
    (d / "metadata.yaml").write_bytes(b"meta")
    (d / "b_0.db3").write_bytes(b"second")
    (d / "sub" / "a.bin").write_bytes(b"third")
    # sorted relative paths: b_0.db3, metadata.yaml, sub/a.bin
    want = hashlib.sha256(b"second" + b"meta" + b"third").hexdigest()
    assert log_sha256(d) == want
    assert log_size(d) == 6 + 4 + 5


def test_manifest_round_trip_and_verification(tmp_path: Path) -> None:
    (tmp_path / "fixtures").mkdir()
    f = tmp_path / "fixtures" / "x.mcap"
    f.write_bytes(b"0123456789")
    row = {"file": "fixtures/x.mcap", "format": "mcap", "scenario": "scenarios/x.toml",
           "seed": 1, "duration_s": 12.0, "size_bytes": 10,
           "sha256": hashlib.sha256(b"0123456789").hexdigest()}
    write_manifest([row], tmp_path / "manifest.toml")
    assert read_manifest(tmp_path / "manifest.toml") == [row]
    assert verify_manifest(tmp_path) == []
    f.write_bytes(b"0123456780")  # same size, one byte changed
    problems = verify_manifest(tmp_path)
    assert len(problems) == 1 and "fixtures/x.mcap: sha256" in problems[0]
    f.unlink()
    assert verify_manifest(tmp_path) == ["fixtures/x.mcap: missing"]
    (tmp_path / "manifest.toml").write_text("[[fixtures]]\nfile = 3\n")
    with pytest.raises(DatasetError, match=r"manifest.toml: \[\[fixtures\]\] #0: field 'file'"):
        read_manifest(tmp_path / "manifest.toml")


def test_check_command_on_the_committed_manifest() -> None:
    res = subprocess.run([sys.executable, "-m", "ccr_replay.sim.datasets", "--check"],
                         capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert res.returncode == 0, res.stderr
