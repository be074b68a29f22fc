"""Packaging checks: the explicit package list in pyproject.toml matches the source tree, and
the console script starts. A sub-package missing from the list would be absent from a wheel and
from a non-editable install, which only shows on a user's machine."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _declared_packages() -> set[str]:
    with (ROOT / "pyproject.toml").open("rb") as fh:
        return set(tomllib.load(fh)["tool"]["setuptools"]["packages"])


def test_every_subpackage_is_declared() -> None:
    on_disk = {
        ".".join(init.parent.relative_to(ROOT).parts)
        for init in (ROOT / "ccr_replay").rglob("__init__.py")
    }
    on_disk.add("ccr_replay_cli")
    declared = _declared_packages()
    assert on_disk - declared == set(), "add these packages to pyproject.toml"
    assert declared - on_disk == set(), "these declared packages do not exist"


def test_console_script_help_exits_zero() -> None:
    exe = Path(sys.executable).with_name("ccr-replay")
    result = subprocess.run([str(exe), "--help"], capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr
    assert "ccr-replay" in result.stdout


def test_ci_entry_calls_make_test() -> None:
    assert "make test" in (ROOT / ".ci" / "run").read_text()
