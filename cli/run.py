"""`ccr-replay run LOG`: replay a log through the enabled stages and write the results archive.

Examples::

    ccr-replay run datasets/fixtures/triangle_mixed_short.mcap
    ccr-replay run my.bag --profile pbal --shape triangle --out reports/trial3
    ccr-replay run my.mcap --config tuned.toml --set friction.mode.margin=2.0
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn, TimeElapsedColumn

from ccr_replay.pipeline import parse_override, resolve_config, run_pipeline


def register(app: typer.Typer) -> None:
    """Register the `run` command."""

    @app.command("run")
    def run(
        log: Annotated[Path, typer.Argument(help="Log: ROS 1 .bag, rosbag2 folder or .mcap.")],
        profile: Annotated[str | None, typer.Option("--profile", "-p",
                                                    help="Topic profile (default sim).")] = None,
        shape: Annotated[str | None, typer.Option(help="Shape library name of the object.")] = None,
        config: Annotated[Path | None, typer.Option("--config", "-c",
                                                    help="TOML file of parameters.")] = None,
        out: Annotated[Path | None, typer.Option(
            "--out", "-o", help="Output folder (default reports/<log stem>/).")] = None,
        clock: Annotated[str | None, typer.Option(help="header (default) or log.")] = None,
        stages: Annotated[str | None, typer.Option(
            help="Comma-separated enabled stages (default: all available).")] = None,
        set_: Annotated[list[str] | None, typer.Option(
            "--set", help="Override one parameter, KEY=VALUE (repeatable), e.g. "
            "friction.mode.margin=2.0.")] = None,
        quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
    ) -> None:
        """Replay LOG, score it, and write results.json, timeseries.parquet and the report."""
        overrides = [parse_override(s) for s in (set_ or [])]
        pipe: dict[str, object] = {}
        if profile is not None:
            pipe["profile"] = profile
        if shape is not None:
            pipe["shape"] = shape
        if clock is not None:
            pipe["clock"] = clock
        if stages is not None:
            pipe["stages"] = [s.strip() for s in stages.split(",") if s.strip()]
        if pipe:
            overrides.append({"pipeline": pipe})
        cfg = resolve_config(config, overrides)
        err = Console(stderr=True)
        cmd = ["ccr-replay", *sys.argv[1:]]
        try:
            if quiet:
                result = run_pipeline(log, out, cfg, command_line=cmd)
            else:
                with Progress(TextColumn("[bold]replaying[/] {task.description}"), BarColumn(),
                              TaskProgressColumn(), TimeElapsedColumn(), console=err,
                              transient=True) as bar:
                    task = bar.add_task(log.name, total=1.0)
                    result = run_pipeline(log, out, cfg, command_line=cmd,
                                          progress=lambda f: bar.update(task, completed=f))
        except KeyboardInterrupt:
            # typer's non-standalone mode would turn this into a return value (exit status 0);
            # exit 130 here, as a shell does for SIGINT. The archive was not written.
            print("ccr-replay: interrupted (no archive written)", file=sys.stderr)
            sys.exit(130)
        for note in result.results.get("notes") or []:
            err.print(f"note: {note}")
        for name, st in (result.results.get("stages") or {}).items():
            if st.get("status") != "ok":
                err.print(f"note: stage {name} {st.get('status')}: {st.get('reason')}")
        typer.echo(f"ccr-replay run: {result.summary_line}")
        typer.echo(f"report: {result.html}  pdf: {result.pdf}  archive: {result.out_dir}")
