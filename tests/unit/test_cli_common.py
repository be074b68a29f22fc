"""cli/_common: atomic output folders and files, and --config loading."""

from __future__ import annotations

import os
from dataclasses import dataclass

import pytest
from ccr_replay_cli._common import (
    params_from_config,
    record_config,
    write_file_atomically,
    write_folder_atomically,
)

from ccr_replay.config import ConfigError
from ccr_replay.errors import CcrReplayError


class _OutError(CcrReplayError):
    pass


def test_folder_is_replaced_whole_or_not_at_all(tmp_path) -> None:
    out = tmp_path / "out"
    write_folder_atomically(out, lambda d: (d / "a.txt").write_text("1"), _OutError)
    assert sorted(p.name for p in out.iterdir()) == ["a.txt"]
    write_folder_atomically(out, lambda d: (d / "b.txt").write_text("2"), _OutError)
    assert sorted(p.name for p in out.iterdir()) == ["b.txt"]  # replaced, not merged

    def failing(d):
        (d / "c.txt").write_text("half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        write_folder_atomically(out, failing, _OutError)
    assert sorted(p.name for p in out.iterdir()) == ["b.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no temporary left
    (tmp_path / "file").write_text("x")
    with pytest.raises(_OutError, match="must be a folder"):
        write_folder_atomically(tmp_path / "file", lambda d: None, _OutError)


def test_file_write_keeps_the_old_file_on_failure(tmp_path) -> None:
    path = tmp_path / "s.json"
    write_file_atomically(path, lambda p: p.write_text("new"), mode=0o644)
    assert path.read_text() == "new" and (os.stat(path).st_mode & 0o777) == 0o644

    def failing(p):
        p.write_text("half")
        raise RuntimeError

    with pytest.raises(RuntimeError):
        write_file_atomically(path, failing)
    assert path.read_text() == "new"
    assert [p.name for p in tmp_path.iterdir()] == ["s.json"]


@dataclass(frozen=True)
class _Params:
    a: float = 1.0
    b: int = 2


def test_params_from_config_section_and_fallback(tmp_path) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text("[stage]\na = 3.5\n")
    assert params_from_config(_Params(), None, "stage") == _Params()
    assert params_from_config(_Params(), cfg, "stage") == _Params(a=3.5)
    assert params_from_config(_Params(), cfg, "other") == _Params()  # no table: defaults
    flat = tmp_path / "flat.toml"
    flat.write_text("b = 7\n")
    assert params_from_config(_Params(), flat, "stage", whole_table_fallback=True) == _Params(b=7)
    bad = tmp_path / "bad.toml"
    bad.write_text("[stage]\nzzz = 1\n")
    with pytest.raises(ConfigError, match=r"stage\.zzz"):
        params_from_config(_Params(), bad, "stage")
    r = record_config({"log": "x"}, _Params())
    assert list(r) == ["log", "config", "config_hash"] and r["config"] == {"a": 1.0, "b": 2}
