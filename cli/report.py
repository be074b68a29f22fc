"""`ccr-replay report ARCHIVE`: rebuild report.html, report.pdf and figures/ from an archive.

Example::

    ccr-replay report reports/triangle_mixed_short
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from ccr_replay.report import build_report, load_archive


def register(app: typer.Typer) -> None:
    """Register the `report` command."""

    @app.command("report")
    def report(
        archive: Annotated[Path, typer.Argument(help="Archive folder of `ccr-replay run`.")],
    ) -> None:
        """Rebuild the HTML and PDF report of a results archive (the log is not needed)."""
        try:
            outputs = build_report(load_archive(archive))
        except KeyboardInterrupt:
            # typer's non-standalone mode would report exit status 0; the previous report
            # files stay as they were (each output is written to a temporary name first).
            print("ccr-replay: interrupted", file=sys.stderr)
            sys.exit(130)
        typer.echo(f"report: {outputs.html}  pdf: {outputs.pdf}  "
                   f"figures: {len(outputs.figures)} in {archive / 'figures'}")
