"""`ccr-replay info LOG [--json]`: describe a log (format, duration, topics, profile match)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from ccr_replay_cli._common import LOG_HELP, print_json, print_warnings

from ccr_replay.io import open_log


def _fmt(v: float | None, spec: str) -> str:
    return "-" if v is None else format(v, spec)


def register(app: typer.Typer) -> None:
    """Register the `info` command."""

    @app.command()
    def info(
        log: Annotated[Path, typer.Argument(help=LOG_HELP)],
        as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
        profile: Annotated[
            str | None,
            typer.Option("--profile", help="Also check this profile (bundled name or TOML)."),
        ] = None,
    ) -> None:
        """Format, duration, per-topic type/count/rate/gaps, and which profile matches."""
        with open_log(log, profile=profile, strict=False) as planar:
            summary = planar.info()
        print_warnings(summary.warnings)
        if as_json:
            data = summary.to_dict()
            if profile is not None:
                data["profile_checked"] = planar.profile.name
            print_json(data)
            return
        print(f"log:      {summary.path}")
        print(f"format:   {summary.format} ({len(summary.storage_files)} storage file(s))")
        print(
            f"duration: {summary.duration_s:.3f} s  (start {_fmt(summary.start_s, '.3f')}, "
            f"end {_fmt(summary.end_s, '.3f')}; {summary.message_count} messages)"
        )
        print("topics:")
        width = max(len(t.name) for t in summary.topics)
        for t in summary.topics:
            extra = ""
            if t.backwards:
                extra += f"  stamps backwards {t.backwards}x (worst {t.worst_backwards_s:.4f} s)"
            if t.index_count is not None and t.index_count != t.count:
                extra += f"  index says {t.index_count}"
            print(
                f"  {t.name:<{width}}  {t.type:<36} {t.count:>8}  {_fmt(t.rate_hz, '8.2f')} Hz"
                f"  gaps {t.gaps} (max {_fmt(t.max_gap_s, '.3f')} s){extra}"
            )
        print(f"profile:  {summary.profile or 'none of the bundled profiles matches'}")
        for m in summary.profiles:
            if m.matches:
                opt = (
                    f" (absent optional: {', '.join(m.missing_optional)})"
                    if m.missing_optional
                    else ""
                )
                print(f"  {m.name}: matches{opt}")
            else:
                why = "; ".join([*(f"missing {x}" for x in m.missing), *m.wrong_type])
                print(f"  {m.name}: does not match: {why}")
