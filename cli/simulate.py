"""`ccr-replay simulate SCENARIO -o OUT`: run a scenario in the simulator and write its log."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from ccr_replay_cli._common import write_file_atomically
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from ccr_replay.io import FORMATS
from ccr_replay.sim import SimError, SimFailureError, load_scenario, simulate

_FORMAT_HELP = "Log format: " + " | ".join(FORMATS) + "."


def _write_json(path: Path, data: dict) -> None:
    """Write JSON atomically (temporary file in the same folder, then rename)."""
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise SimError(f"{path}: the folder {parent} does not exist")
    text = json.dumps(data, indent=2) + "\n"
    write_file_atomically(path, lambda tmp: tmp.write_text(text, encoding="utf-8"), mode=0o644)


def register(app: typer.Typer) -> None:
    """Register the `simulate` command."""

    @app.command("simulate")
    def simulate_cmd(
        scenario: Annotated[Path, typer.Argument(help="Scenario TOML (datasets/scenarios/).")],
        out: Annotated[Path, typer.Option("-o", "--out", help="Output log (must not exist).")],
        fmt: Annotated[str, typer.Option("--format", help=_FORMAT_HELP)] = "mcap",
        seed: Annotated[int | None, typer.Option("--seed", help="Override the seed.")] = None,
        duration: Annotated[
            float | None, typer.Option("--duration", help="Simulated seconds (default: all).")
        ] = None,
        summary_json: Annotated[
            Path | None, typer.Option("--summary-json", help="Write the command summary here.")
        ] = None,
        no_camera: Annotated[
            bool, typer.Option("--no-camera", help="Do not render the camera.")
        ] = False,
        quiet: Annotated[bool, typer.Option("--quiet", help="No progress bar.")] = False,
    ) -> None:
        """Simulate SCENARIO (MuJoCo, impedance palm, CCR controller) and write a log."""
        if fmt not in FORMATS:
            raise SimError(f"--format: unknown format {fmt!r} (known: {', '.join(FORMATS)})")
        if duration is not None and duration <= 0:
            raise SimError(f"--duration: must be > 0, got {duration}")
        sc = load_scenario(scenario, seed=seed)
        t_total = duration if duration is not None else sc.end_time
        with Progress(
            TextColumn("[bold]simulate[/] {task.description}"), BarColumn(),
            TextColumn("{task.completed:.1f}/{task.total:.1f} s sim"), TimeElapsedColumn(),
            disable=quiet, transient=False,
        ) as bar:
            task = bar.add_task(sc.name, total=t_total)

            def progress(t: float, t_end: float) -> None:
                bar.update(task, completed=min(t, t_end))

            try:
                result = simulate(sc, out, fmt, duration=duration, progress=progress,
                                  with_camera=not no_camera)
            except SimFailureError as exc:
                partial = getattr(exc, "result", None)
                if summary_json is not None and partial is not None:
                    _write_json(summary_json, partial.summary())
                raise SimError(f"{scenario}: {exc} (the log written so far is {out})") from None
        if summary_json is not None:
            _write_json(summary_json, result.summary())
        rt = result.duration / result.wall_time if result.wall_time > 0 else float("inf")
        typer.echo(f"wrote {out} ({fmt}, {result.messages} messages, {result.duration:.2f} s "
                   f"simulated, {rt:.1f}x real time, {len(result.commands)} commands)")
