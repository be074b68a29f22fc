"""`ccr-replay vision LOG [--every N] [--out DIR] [--json]`: the App. B vision heuristic
("V only") on a log's camera frames, scored against the simulator oracle when the log has one.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer
from ccr_replay_cli._common import (
    LOG_HELP,
    params_from_config,
    print_json,
    print_warnings,
    record_config,
    write_folder_atomically,
)

from ccr_replay.io import open_log
from ccr_replay.vision import VisionError, VisionParams
from ccr_replay.vision.replay import replay_log, score_frames


def _fmt(v: Any, spec: str = ".2f") -> str:
    return "-" if v is None else format(v, spec)


def _write_outputs(out: Path, result: dict[str, Any], replay: Any) -> None:
    """Write vision.json, vision_frames.parquet and vision_debug.png into `out`, atomically."""
    import pandas as pd

    from ccr_replay.report.vision_figures import vision_debug_figure

    def fill(tmp: Path) -> None:
        (tmp / "vision.json").write_text(json.dumps(result, indent=2) + "\n")
        by_index = {e.index: e for e in replay.estimates}
        table = replay.table.copy()
        table["vertices_x"] = [
            by_index[i].vertices[:, 0].tolist() if i in by_index else [] for i in table["index"]
        ]
        table["vertices_y"] = [
            by_index[i].vertices[:, 1].tolist() if i in by_index else [] for i in table["index"]
        ]
        pd.DataFrame(table).to_parquet(tmp / "vision_frames.parquet", index=False)
        if replay.debug is not None:
            d = replay.debug
            fig = vision_debug_figure(
                d.image, d.result, title=f"frame {d.index}, t = {d.t:.3f} s"
            )
            fig.savefig(tmp / "vision_debug.png", dpi=110)

    write_folder_atomically(out, fill, VisionError)


def register(app: typer.Typer) -> None:
    """Register the `vision` command."""

    @app.command()
    def vision(
        log: Annotated[Path, typer.Argument(help=LOG_HELP)],
        every: Annotated[
            int, typer.Option("--every", min=1, help="Process every N-th camera frame.")
        ] = 1,
        out: Annotated[
            Path | None,
            typer.Option(
                "--out",
                help="Folder for vision.json, vision_frames.parquet and vision_debug.png.",
            ),
        ] = None,
        as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
        profile: Annotated[
            str, typer.Option("--profile", help="Topic profile (bundled name or TOML).")
        ] = "sim",
        config: Annotated[
            Path | None,
            typer.Option("--config", help="TOML file whose `vision` table overrides the defaults."),
        ] = None,
        debug_frame: Annotated[
            int | None,
            typer.Option("--debug-frame", help="Frame index of the debug figure (default: "
                         "the first estimated frame)."),
        ] = None,
        max_frames: Annotated[
            int | None, typer.Option("--max-frames", min=1, help="Stop after this many frames.")
        ] = None,
    ) -> None:
        """Object vertices per camera frame (thesis App. B), with failure counts and, when the
        log carries the simulator oracle, vertex errors."""
        params = params_from_config(VisionParams(), config, "vision")
        params.validate()
        with open_log(log, profile=profile) as planar:
            replay = replay_log(
                planar, params, every=every, debug_index=debug_frame, max_frames=max_frames
            )
            oracle = planar.oracle()
            warnings = list(planar.warnings)
        print_warnings(warnings)
        result = score_frames(replay, oracle)
        result["log"] = str(log)
        result["every"] = every
        record_config(result, params)
        if out is not None:
            _write_outputs(out, result, replay)
        if as_json:
            print_json(result)
            return
        n = result["frames"]
        print(f"log:       {log}")
        print(f"frames:    {n} processed (every {every}), {result['estimated']} estimated "
              f"({_fmt(result['estimated_fraction'], '.1%')})")
        fails = ", ".join(f"{k} {v}" for k, v in result["failures"].items() if v) or "none"
        print(f"failures:  {fails}")
        print(f"speed:     {_fmt(result['ms_per_frame'])} ms/frame heuristic, "
              f"{_fmt(result['decode_ms_per_frame'])} ms/frame decode")
        if result["scored"]:
            e = result["vertex_error_mm"]
            print(f"in view:   {result['frames_in_view']} frames, estimated "
                  f"{_fmt(result['estimated_fraction_in_view'], '.1%')}")
            print(f"vertices:  nearest-vertex error median {_fmt(e['median'])} mm, "
                  f"p95 {_fmt(e['p95'])} mm; correct count "
                  f"{_fmt(result['vertex_count_correct'], '.1%')}")
        else:
            print("vertices:  no oracle in this log: not scored")
        if out is not None:
            print(f"output:    {out}")
