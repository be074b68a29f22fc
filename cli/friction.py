"""`ccr-replay friction LOG [--out DIR] [--json]`: the friction estimator alone on a log (thesis
§3.1, App. A), scored against the simulator oracle when the log has one.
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

from ccr_replay.config import override
from ccr_replay.friction import FrictionError, FrictionParams, friction_summary, replay_log
from ccr_replay.io import open_log


def _fmt(v: Any, spec: str = ".3f") -> str:
    return "-" if v is None else format(v, spec)


def _write_outputs(out: Path, result: dict[str, Any], run: Any, oracle: Any) -> None:
    """friction.json, friction_timeseries.parquet and the three figures into `out`, atomically
    (built in a temporary sibling folder, then renamed over `out`)."""
    import numpy as np

    from ccr_replay.report.friction_figures import (
        ground_cone_figure,
        hand_cone_figure,
        hull_steps_figure,
    )

    def fill(tmp: Path) -> None:
        (tmp / "friction.json").write_text(json.dumps(result, indent=2) + "\n")
        ts = run.timeseries
        ts.to_parquet(tmp / "friction_timeseries.parquet", index=False)
        hand_slide = ground_slide = None
        label = "estimated"
        if oracle is not None and len(oracle):
            t_or = oracle["t"].to_numpy(dtype=float)
            j = np.clip(np.searchsorted(t_or, ts["t"].to_numpy(dtype=float)), 0, len(t_or) - 1)
            hand_slide = oracle["hand_mode"].astype(str).str.startswith("slide").to_numpy()[j]
            ground_slide = oracle["ground_mode"].astype(str).str.startswith("slide").to_numpy()[j]
            label = "true"
        else:
            hand_slide = ts["hand_mode"].str.startswith("slide").to_numpy()
            ground_slide = ts["ground_mode"].str.startswith("slide").to_numpy()
        contact = ts["hand_mode"].to_numpy() != "none"
        fig = hand_cone_figure(ts["f_normal"][contact], ts["f_tangent"][contact],
                               result["mu_hand_final"], hand_slide[contact],
                               mu_true=result.get("mu_hand_true"), truth_label=label)
        fig.savefig(tmp / "hand_cone.png", dpi=110)
        g = run.final.ground
        rows = {"a_pos": g.a_pos, "b_pos": g.b_pos, "a_neg": g.a_neg, "b_neg": g.b_neg,
                "a_lift": g.a_lift, "b_lift": g.b_lift}
        fig = ground_cone_figure(ts["f_x"], ts["f_y"], g.polygon, rows, ground_slide,
                                 mu_true=result.get("mu_ground_true"),
                                 weight_true=result.get("weight_true"), truth_label=label)
        fig.savefig(tmp / "ground_cone.png", dpi=110)
        fed = ts[contact & ~ts["walls_allowed"].to_numpy()]
        pts = np.column_stack([fed["f_x"], fed["f_y"]])
        if run.params.ground.mirror:
            pts = np.vstack([pts, pts * [-1.0, 1.0]])
        fig = hull_steps_figure(pts, run.stages, title="App. A steps on the ground-cone forces")
        fig.savefig(tmp / "hull_steps.png", dpi=100)

    write_folder_atomically(out, fill, FrictionError)


def register(app: typer.Typer) -> None:
    """Register the `friction` command."""

    @app.command()
    def friction(
        log: Annotated[Path, typer.Argument(help=LOG_HELP)],
        out: Annotated[
            Path | None,
            typer.Option("--out", help="Folder for friction.json, friction_timeseries.parquet, "
                         "hand_cone.png, ground_cone.png and hull_steps.png."),
        ] = None,
        as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
        profile: Annotated[
            str, typer.Option("--profile", help="Topic profile (bundled name or TOML).")
        ] = "sim",
        clock: Annotated[
            str, typer.Option("--clock", help="Time base: header (stamps) or log (receive).")
        ] = "header",
        config: Annotated[
            Path | None,
            typer.Option("--config", help="TOML file; its [friction] table overrides defaults."),
        ] = None,
        walls: Annotated[
            str | None,
            typer.Option("--walls", help="When walls are allowed: never, always or commands "
                         "(during wall primitives; the default)."),
        ] = None,
    ) -> None:
        """Hand and ground friction cones, stick/slip per contact and wall contact (thesis §3.1,
        App. A); with the simulator oracle in the log, μ_h accuracy, ground-cone containment,
        stick precision/recall, slides called stick and wall detection."""
        params = params_from_config(FrictionParams(), config, "friction")
        if walls is not None:
            params = override(params, {"walls": walls}, prefix="friction.")
        if clock not in ("header", "log"):
            raise FrictionError(f"--clock must be header or log, got {clock!r}")
        with open_log(log, profile=profile, clock=clock) as planar:
            run = replay_log(planar, params)
            oracle = planar.oracle()
            warnings = list(planar.warnings)
        print_warnings(warnings)
        result = friction_summary(run, oracle)
        result["log"] = str(log)
        record_config(result, params)
        if out is not None:
            _write_outputs(out, result, run, oracle)
        if as_json:
            print_json(result)
            return
        print(f"log:        {log}  ({result['samples']} wrench samples, "
              f"{result['duration']:.1f} s)")
        trusted = "trusted" if result["mu_hand_trusted"] else "prior, not yet trusted"
        print(f"hand:       mu_h = {_fmt(result['mu_hand_final'])} ({trusted})"
              + (f", true {_fmt(result['mu_hand_true'])}" if result["scored"] else ""))
        poly = result["ground_polygon"]
        dropped = (" (set-up cone dropped at the first wall primitive)"
                   if result["ground_setup_discarded"] else "")
        print(f"ground:     {'prior only' if poly is None else f'{len(poly)}-gon hull'}{dropped}, "
              f"{result['ground_rebuilds']} rebuilds"
              + (f", {_fmt(result['ground_cone_contained'], '.1%')} inside the true cone"
                 if result["scored"] and result["ground_cone_contained"] is not None else ""))
        if result["scored"]:
            for c in ("hand", "ground"):
                print(f"{c + ':':<11} stick precision {_fmt(result['stick_precision'][c])}, "
                      f"recall {_fmt(result['stick_recall'][c])}, slides called stick "
                      f"{_fmt(result['slide_called_stick_rate'][c], '.2%')}")
            wd = result["wall_detection"]
            if wd is not None:
                print(f"walls:      precision {_fmt(wd['precision'])}, recall "
                      f"{_fmt(wd['recall'])} ({wd['n_true']} true, {wd['n_estimated']} "
                      "estimated samples)")
            wt = result.get("wall_detection_touching")
            if wt is not None:
                print(f"walls:      vs geometric contact (loaded or not): precision "
                      f"{_fmt(wt['precision'])}, recall {_fmt(wt['recall'])}")
        else:
            print("scores:     no oracle in this log: not scored")
        if out is not None:
            print(f"output:     {out}")
