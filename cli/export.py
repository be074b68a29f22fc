"""`ccr-replay export LOG --to parquet|csv --out DIR [--profile P]`: planar signals as files."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from ccr_replay.io import export_log, open_log

_LOG_HELP = "Log: .bag file, rosbag2 directory or .mcap file."


def register(app: typer.Typer) -> None:
    """Register the `export` command."""

    @app.command()
    def export(
        log: Annotated[Path, typer.Argument(help=_LOG_HELP)],
        out: Annotated[Path, typer.Option("--out", help="Output folder (must not exist).")],
        to: Annotated[str, typer.Option("--to", help="parquet or csv.")] = "parquet",
        profile: Annotated[str, typer.Option("--profile", help="Bundled name or TOML.")] = "sim",
        clock: Annotated[
            str | None, typer.Option("--clock", help="header or log (default: the profile's).")
        ] = None,
    ) -> None:
        """Write hand pose, wrench, commands, frame list, camera info, TF (and oracle)."""
        with open_log(log, profile=profile, clock=clock) as planar:
            files = export_log(planar, out, to)
            for w in planar.warnings:
                print(f"ccr-replay: warning: {w}", file=sys.stderr)
        for f in files:
            print(f)
