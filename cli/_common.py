"""Pieces shared by the sub-command modules (private; not a command: `main._COMMAND_MODULES`
lists the commands).

Loading a `--config` TOML table into a stage's parameter dataclass, recording the resolved
config in a result, printing the log's warnings and JSON, and writing an output folder or file
atomically (built under a temporary name next to it, then renamed: an interrupted or failed run
leaves the previous output, never a half-written one).
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any, TypeVar

from ccr_replay.config import config_hash, load_toml, override, to_dict
from ccr_replay.errors import CcrReplayError

__all__ = [
    "LOG_HELP",
    "params_from_config",
    "print_json",
    "print_warnings",
    "record_config",
    "write_file_atomically",
    "write_folder_atomically",
    "write_text_atomically",
]

#: Help text of a command's LOG argument.
LOG_HELP = "Log: .bag file, rosbag2 directory or .mcap file."

P = TypeVar("P")


def params_from_config(
    params: P, config: Path | None, section: str, *, whole_table_fallback: bool = False
) -> P:
    """`params` overridden by the `[section]` table of the TOML file `config` (if given).

    Unknown keys are refused with their dotted name (`section.key`), by `config.override`.
    `whole_table_fallback`: a file without a `[section]` table is read as that table itself.
    """
    if config is None:
        return params
    table = load_toml(config)
    sub = table.get(section, table if whole_table_fallback else {})
    return override(params, sub, prefix=f"{section}.")


def record_config(result: dict[str, Any], params: Any) -> dict[str, Any]:
    """Add the resolved parameters (`config`) and their `config_hash` to `result`; returns it."""
    resolved = to_dict(params)
    result["config"] = resolved
    result["config_hash"] = config_hash(resolved)
    return result


def print_warnings(warnings: Iterable[str]) -> None:
    """Each warning as one `ccr-replay: warning: …` line on stderr."""
    for w in warnings:
        print(f"ccr-replay: warning: {w}", file=sys.stderr)


def print_json(data: Any) -> None:
    """`data` as indented JSON on stdout."""
    print(json.dumps(data, indent=2))


def write_folder_atomically(
    out: Path, fill: Callable[[Path], None], error: type[CcrReplayError]
) -> None:
    """Create the folder `out` with the files `fill(tmp)` writes into the folder it is given.

    `fill` writes into a fresh temporary sibling folder, which then replaces `out` (an existing
    `out` folder is moved aside first and deleted after the swap). On any exception the
    temporary folder is removed and `out` is left as it was. `out` naming an existing file
    raises `error` (the command's `CcrReplayError` subclass).
    """
    out = out.resolve()
    if out.exists() and not out.is_dir():
        raise error(f"{out}: --out must be a folder, a file of that name exists")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        fill(tmp)
        old = None
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old.", dir=out.parent))
            os.replace(out, old / out.name)
        os.replace(tmp, out)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def write_file_atomically(
    path: Path, write: Callable[[Path], None], *, suffix: str = "", mode: int | None = None
) -> None:
    """Create the file `path` by `write(tmp)` on a temporary file in the same folder, then a
    rename (the folder must exist). `suffix`: the temporary name's ending (e.g. matplotlib picks
    the image format from it); `mode`: permission bits set before the rename (mkstemp's are
    0o600). On any exception the temporary file is removed and `path` is left as it was.
    """
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        if mode is not None:
            os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text_atomically(path: Path, text: str) -> None:
    """Write `text` (UTF-8) to `path` (its folder created if needed) atomically."""
    path = path.resolve()
    path.parent.mkdir(parents=True, exist_ok=True)
    write_file_atomically(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))
