"""The committed fixture logs and the full-length dataset of the thesis experiments (§5.1, §5.2).

- `FIXTURES`: short (10–20 s) versions of the scenarios in `datasets/scenarios/`, committed under
  `datasets/fixtures/` and listed, with their checksums, in `datasets/manifest.toml`.
- `full_set()`: every thesis scenario at full length (30–90 s), for `make datasets`.

Regenerate with ``python -m ccr_replay.sim.datasets`` (fixtures and manifest) or
``python -m ccr_replay.sim.datasets --full --out datasets/generated`` (full set). The same seed
gives the same message contents (and, for a given library version, the same bytes).

Every log is written to a temporary path next to its target and renamed when complete, so an
interrupted run never leaves a half-written fixture.
"""

from __future__ import annotations

import dataclasses
import hashlib
import shutil
import tempfile
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ccr_replay.sim.errors import DatasetError, SimError, SimFailureError

__all__ = [
    "FIXTURES",
    "DatasetError",
    "DatasetSpec",
    "datasets_dir",
    "full_set",
    "generate",
    "generate_fixtures",
    "log_sha256",
    "log_size",
    "main",
    "read_manifest",
    "verify_manifest",
    "write_manifest",
]

#: Size limits of the committed fixtures (issue 5): per fixture and all together [bytes].
MAX_FIXTURE_BYTES = 10 * 1000 * 1000
MAX_TOTAL_BYTES = 60 * 1000 * 1000

_SUFFIX = {"bag": ".bag", "mcap": ".mcap", "rosbag2-sqlite3": "", "rosbag2-mcap": ""}


@dataclass(frozen=True)
class DatasetSpec:
    """One log to generate.

    Attributes:
        file: output path relative to the datasets folder (e.g. ``fixtures/x.mcap``); a
            rosbag2 log is a directory.
        format: ``bag`` | ``rosbag2-sqlite3`` | ``rosbag2-mcap`` | ``mcap``.
        scenario: scenario TOML, relative to the datasets folder.
        seed: master seed (overrides the scenario's).
        duration_s: simulated duration [s]; None = the scenario's full length.
        camera: overrides of the scenario's `[camera]` table (e.g. JPEG quality for size).
        compression: log compression passed to `LogWriter` (None = uncompressed).
    """

    file: str
    format: str
    scenario: str
    seed: int
    duration_s: float | None = None
    camera: Mapping[str, Any] = field(default_factory=dict)
    compression: str | None = None


# JPEG quality and durations of the fixtures: chosen so that each stays under 10 MB and all under
# 60 MB (measured: ~10 kB per frame at quality 60, SimState 0.8 kB at 200 Hz, ~0.5 MB/s in all;
# sizes in datasets/manifest.toml). The full set keeps the scenarios' own camera settings.
_FIXTURE_CAMERA = {"enabled": True, "jpeg_quality": 55}

#: The committed fixtures. Every §5.1 format once (triangle_mixed_short.mcap is `make demo`'s
#: log), plus each §5.2 wall trial.
FIXTURES: tuple[DatasetSpec, ...] = (
    DatasetSpec("fixtures/triangle_mixed_short.mcap", "mcap",
                "scenarios/triangle_mixed.toml", 11, 15.0, _FIXTURE_CAMERA, "zstd"),
    DatasetSpec("fixtures/agnostic_01_triangle_short.bag", "bag",
                "scenarios/agnostic_01_triangle.toml", 101, 13.0, _FIXTURE_CAMERA, "lz4"),
    DatasetSpec("fixtures/agnostic_03_square_short", "rosbag2-sqlite3",
                "scenarios/agnostic_03_square.toml", 103, 13.0, _FIXTURE_CAMERA, "zstd-file"),
    DatasetSpec("fixtures/agnostic_08_pentagon_short", "rosbag2-mcap",
                "scenarios/agnostic_08_pentagon.toml", 108, 13.0, _FIXTURE_CAMERA, "zstd"),
    DatasetSpec("fixtures/wall_a_rectangle_corner_short.mcap", "mcap",
                "scenarios/wall_a_rectangle_corner.toml", 201, 13.0, _FIXTURE_CAMERA, "zstd"),
    DatasetSpec("fixtures/wall_b_triangle_corner_short.mcap", "mcap",
                "scenarios/wall_b_triangle_corner.toml", 202, 13.0, _FIXTURE_CAMERA, "zstd"),
    DatasetSpec("fixtures/wall_c_rectangle_flush_short.mcap", "mcap",
                "scenarios/wall_c_rectangle_flush.toml", 203, 13.0, _FIXTURE_CAMERA, "zstd"),
)

#: Scenario files that belong to the full thesis set (DESIGN §4 "Thesis experiments to mirror").
_FULL_PATTERNS = ("agnostic_*.toml", "wall_*.toml")


def datasets_dir() -> Path:
    """The repository's `datasets/` folder (next to the `ccr_replay` package)."""
    return Path(__file__).resolve().parents[2] / "datasets"


def full_set(root: Path | None = None, fmt: str = "mcap") -> list[DatasetSpec]:
    """Every thesis scenario at full length, one `fmt` log each, named after the scenario."""
    root = datasets_dir() if root is None else Path(root)
    from ccr_replay.sim.scenario import load_scenario

    specs = []
    for pattern in _FULL_PATTERNS:
        for path in sorted((root / "scenarios").glob(pattern)):
            sc = load_scenario(path)
            specs.append(
                DatasetSpec(
                    file=f"{path.stem}{_SUFFIX[fmt]}",
                    format=fmt,
                    scenario=f"scenarios/{path.name}",
                    seed=sc.seed,
                    duration_s=None,
                    compression="zstd" if fmt != "bag" else "lz4",
                )
            )
    return specs


# --- checksums ---------------------------------------------------------------------------------


def _files(path: Path) -> list[Path]:
    """The files of a log: itself, or a rosbag2 directory's files in sorted relative order."""
    if path.is_file():
        return [path]
    if path.is_dir():
        return sorted((p for p in path.rglob("*") if p.is_file()),
                      key=lambda p: p.relative_to(path).as_posix())
    raise DatasetError(f"{path}: no such fixture")


def log_sha256(path: str | Path) -> str:
    """SHA-256 of a log file, or of a rosbag2 directory's files' bytes in sorted path order."""
    h = hashlib.sha256()
    for f in _files(Path(path)):
        with f.open("rb") as fh:
            for block in iter(lambda fh=fh: fh.read(1 << 20), b""):
                h.update(block)
    return h.hexdigest()


def log_size(path: str | Path) -> int:
    """Total size in bytes of a log file or rosbag2 directory."""
    return sum(f.stat().st_size for f in _files(Path(path)))


# --- generation --------------------------------------------------------------------------------


def _simulate(scenario: Any, out: Path, fmt: str, compression: str | None) -> None:
    """Run the simulator on a resolved scenario and write the log at `out`."""
    import inspect

    from ccr_replay.sim.runner import simulate

    kwargs: dict[str, Any] = {"fmt": fmt}
    if compression is not None and "compression" in inspect.signature(simulate).parameters:
        kwargs["compression"] = compression
    simulate(scenario, out, **kwargs)


def _resolve(spec: DatasetSpec, root: Path) -> Any:
    """The scenario of `spec` with its seed, duration and camera overrides applied."""
    from ccr_replay.sim.camera import CameraParams
    from ccr_replay.sim.scenario import load_scenario

    sc = load_scenario(root / spec.scenario, seed=spec.seed)
    changes: dict[str, Any] = {}
    if spec.duration_s is not None:
        changes["duration"] = float(spec.duration_s)
    if spec.camera:
        camera = {**(sc.camera or {}), **spec.camera}
        CameraParams.from_table(camera)  # refuse bad overrides before a long run
        changes["camera"] = camera
    return dataclasses.replace(sc, **changes) if changes else sc


def generate(
    spec: DatasetSpec,
    root: Path | None = None,
    out_dir: Path | None = None,
    *,
    simulate: Callable[[Any, Path, str, str | None], None] | None = None,
) -> Path:
    """Generate one log; returns its path. Writes to a temporary sibling, then renames.

    `root` is the datasets folder holding the scenarios; `out_dir` where `spec.file` goes
    (default: `root`). An existing target is replaced only once the new log is complete.
    """
    root = datasets_dir() if root is None else Path(root)
    out_dir = root if out_dir is None else Path(out_dir)
    target = out_dir / spec.file
    target.parent.mkdir(parents=True, exist_ok=True)
    scenario = _resolve(spec, root)
    run = _simulate if simulate is None else simulate
    with tempfile.TemporaryDirectory(prefix=".tmp-", dir=target.parent) as tmp:
        tmp_log = Path(tmp) / target.name
        run(scenario, tmp_log, spec.format, spec.compression)
        if not tmp_log.exists():
            raise DatasetError(f"{spec.scenario}: the simulator wrote no log at {tmp_log}")
        if target.is_dir():
            shutil.rmtree(target)
        elif target.exists():
            target.unlink()
        tmp_log.rename(target)
    return target


def generate_fixtures(
    root: Path | None = None,
    specs: Sequence[DatasetSpec] = FIXTURES,
    *,
    progress: Callable[[str], None] | None = None,
) -> Path:
    """Regenerate the fixtures and rewrite `manifest.toml`; returns the manifest path."""
    root = datasets_dir() if root is None else Path(root)
    manifest = root / "manifest.toml"
    for spec in specs:
        if progress is not None:
            progress(f"generating {spec.file} ({spec.format}, {spec.duration_s} s)")
        generate(spec, root)
        # the manifest is brought up to date after every log, so a failure later on leaves it
        # consistent with the files on disk
        write_manifest(_merge_manifest(manifest, [spec], root), manifest)
    return manifest


# --- manifest ----------------------------------------------------------------------------------


def _entry(spec: DatasetSpec, root: Path) -> dict[str, Any]:
    path = root / spec.file
    return {
        "file": spec.file,
        "format": spec.format,
        "scenario": spec.scenario,
        "seed": spec.seed,
        "duration_s": float(spec.duration_s) if spec.duration_s is not None else 0.0,
        "size_bytes": log_size(path),
        "sha256": log_sha256(path),
    }


def _merge_manifest(manifest: Path, specs: Iterable[DatasetSpec], root: Path) -> list[dict]:
    """Manifest rows: the regenerated `specs`, plus the rows of an existing manifest that are
    still `FIXTURES` (rows of retired fixtures are dropped)."""
    fresh = {s.file: _entry(s, root) for s in specs}
    current = {s.file for s in FIXTURES} | set(fresh)
    rows = []
    if manifest.exists():
        for row in read_manifest(manifest):
            if row["file"] in current:
                rows.append(fresh.pop(row["file"], row))
    rows.extend(fresh.values())
    return rows


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    raise DatasetError(f"manifest: cannot write value {v!r}")


def write_manifest(rows: Iterable[Mapping[str, Any]], path: Path) -> None:
    """Write `[[fixtures]]` rows to a TOML file (temporary file, then rename)."""
    lines = [
        "# Committed fixture logs (issue 5). Generated by `python -m ccr_replay.sim.datasets`;",
        "# do not edit by hand. file: relative to datasets/; sha256: of the file, or of a rosbag2",
        "# directory's files' bytes in sorted path order.",
        "",
    ]
    for row in rows:
        lines.append("[[fixtures]]")
        lines.extend(f"{k} = {_toml_value(v)}" for k, v in row.items())
        lines.append("")
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text("\n".join(lines), encoding="utf-8")
    tmp.replace(path)


_REQUIRED = {"file": str, "format": str, "scenario": str, "seed": int, "duration_s": float,
             "size_bytes": int, "sha256": str}


def read_manifest(path: str | Path) -> list[dict[str, Any]]:
    """Parse `manifest.toml`; raises `DatasetError` naming the file and the bad field."""
    import tomllib

    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise DatasetError(f"{path}: no such manifest") from None
    except tomllib.TOMLDecodeError as exc:
        raise DatasetError(f"{path}: not valid TOML ({exc})") from None
    rows = data.get("fixtures")
    if not isinstance(rows, list):
        raise DatasetError(f"{path}: missing the [[fixtures]] array")
    for k, row in enumerate(rows):
        for key, typ in _REQUIRED.items():
            value = row.get(key)
            ok = isinstance(value, typ) and not isinstance(value, bool)
            if typ is float:
                ok = isinstance(value, (int, float)) and not isinstance(value, bool)
            if not ok:
                raise DatasetError(
                    f"{path}: [[fixtures]] #{k}: field '{key}' must be {typ.__name__}, "
                    f"got {value!r}"
                )
    return rows


def verify_manifest(root: Path | None = None) -> list[str]:
    """Check every manifest row against its file; returns the problems (empty = all good)."""
    root = datasets_dir() if root is None else Path(root)
    problems = []
    for row in read_manifest(root / "manifest.toml"):
        path = root / row["file"]
        if not path.exists():
            problems.append(f"{row['file']}: missing")
            continue
        size = log_size(path)
        if size != row["size_bytes"]:
            problems.append(f"{row['file']}: size {size} != manifest {row['size_bytes']}")
        digest = log_sha256(path)
        if digest != row["sha256"]:
            problems.append(f"{row['file']}: sha256 {digest[:12]}… != manifest "
                            f"{row['sha256'][:12]}…")
    return problems


# --- command line (`make datasets`) ------------------------------------------------------------


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m ccr_replay.sim.datasets [--full --out DIR] [--only NAME ...] [--check]``.

    Exit status: 0 done; 1 `--check` found a mismatch, or a `--full` trial failed in simulation
    (the others are still written); 2 bad input (one-line error on stderr).

    This module is the one place in the library with an argv entry point, because the Makefile's
    `make datasets` runs it as a module; everything it does is callable from Python.
    """
    import argparse
    import sys

    ap = argparse.ArgumentParser(prog="python -m ccr_replay.sim.datasets", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--full", action="store_true", help="the full-length set instead of fixtures")
    ap.add_argument("--out", type=Path, default=None,
                    help="output folder of --full (default datasets/generated)")
    ap.add_argument("--format", default="mcap", choices=sorted(_SUFFIX),
                    help="log format of --full (default mcap)")
    ap.add_argument("--only", nargs="*", default=None,
                    help="only the fixtures / scenarios whose file name contains one of these")
    ap.add_argument("--check", action="store_true", help="verify the manifest and exit")
    args = ap.parse_args(argv)

    def say(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    try:
        root = datasets_dir()
        if args.check:
            problems = verify_manifest(root)
            for p in problems:
                say(p)
            return 1 if problems else 0
        if args.full:
            out = args.out if args.out is not None else root / "generated"
            specs = full_set(root, args.format)
            if args.only:
                specs = [s for s in specs if any(o in s.file for o in args.only)]
            failed = []
            for spec in specs:
                say(f"generating {out / spec.file}")
                try:
                    generate(spec, root, out)
                except SimFailureError as exc:  # keep going: one trial failing is not fatal
                    say(f"ccr_replay.sim.datasets: {spec.scenario}: {exc}")
                    failed.append(spec.scenario)
            if failed:
                say(f"ccr_replay.sim.datasets: {len(failed)} of {len(specs)} scenario(s) failed: "
                    f"{', '.join(failed)}")
                return 1
            return 0
        specs = list(FIXTURES)
        if args.only:
            specs = [s for s in specs if any(o in s.file for o in args.only)]
        manifest = generate_fixtures(root, specs, progress=say)
        say(f"wrote {manifest}")
        return 0
    except SimError as exc:  # includes ScenarioError, DatasetError
        say(f"ccr_replay.sim.datasets: error: {exc}")
        return 2
    except Exception as exc:
        from ccr_replay.errors import CcrReplayError

        if isinstance(exc, CcrReplayError):
            say(f"ccr_replay.sim.datasets: error: {exc}")
            return 2
        raise


if __name__ == "__main__":
    raise SystemExit(main())
