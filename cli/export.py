"""`ccr-replay export LOG --to parquet|csv --out DIR [--profile P]`: planar signals as files."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from ccr_replay_cli._common import LOG_HELP, print_warnings

from ccr_replay.io import export_log, open_log


def register(app: typer.Typer) -> None:
    """Register the `export` command."""

    @app.command()
    def export(
        log: Annotated[Path, typer.Argument(help=LOG_HELP)],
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
            print_warnings(planar.warnings)
        for f in files:
            print(f)
