"""`ccr-replay calibrate LOG`: camera extrinsics from the palm tag against the logged hand poses;
writes a profile TOML whose [camera] extrinsics the io profiles accept.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer
from ccr_replay_cli._common import LOG_HELP, print_json, write_text_atomically
from ccr_replay_cli.groundtruth import resolve_params

from ccr_replay.config import to_dict
from ccr_replay.groundtruth import CalibrationParams, DetectionCache, GroundTruthError
from ccr_replay.groundtruth.runner import run_calibration
from ccr_replay.io import open_log


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise GroundTruthError(f"cannot write {v!r} to TOML")


def profile_toml(profile: dict[str, Any], header: str) -> str:
    """A profile (as `config.to_dict` data) as TOML text, tables for the top-level sections."""
    lines = [f"# {line}" for line in header.splitlines()]
    statics = profile.pop("static_transforms", [])
    for k, v in profile.items():
        if not isinstance(v, dict):
            lines.append(f"{k} = {_toml_value(v)}")
    for k, v in profile.items():
        if isinstance(v, dict):
            lines.append(f"\n[{k}]")
            lines.extend(f"{kk} = {_toml_value(vv)}" for kk, vv in v.items())
    for s in statics:
        lines.append("\n[[static_transforms]]")
        lines.extend(f"{kk} = {_toml_value(vv)}" for kk, vv in s.items())
    return "\n".join(lines) + "\n"


def register(app: typer.Typer) -> None:
    """Register the `calibrate` command."""

    @app.command()
    def calibrate(
        log: Annotated[Path, typer.Argument(help=LOG_HELP)],
        out: Annotated[Path | None, typer.Option(
            help="Profile TOML to write (the log's profile with the calibrated extrinsics).")
        ] = None,
        as_json: Annotated[bool, typer.Option("--json", help="Print the result as JSON.")
                           ] = False,
        backend: Annotated[str, typer.Option(help="Tag detector: opencv | pupil.")] = "opencv",
        profile: Annotated[str | None, typer.Option(help="Profile name or TOML file.")] = None,
        clock: Annotated[str | None, typer.Option(help="header | log")] = None,
        palm_tag_id: Annotated[int, typer.Option(help="Palm tag id.")] = 10,
        palm_tag_size: Annotated[float, typer.Option(help="Palm tag black square [m].")
                                 ] = 0.042,
        palm_tag_offset: Annotated[float, typer.Option(
            help="Palm tag centre behind the contact face, along -n_h [m].")] = 0.042,
        palm_tag_z: Annotated[float, typer.Option(help="z_P of the palm tag surface [m].")
                              ] = 0.0308,
        ransac_px: Annotated[float, typer.Option(help="RANSAC inlier threshold [px].")] = 2.0,
        evaluate: Annotated[bool, typer.Option(
            help="Also measure the object GT error before/after (needs an oracle).")] = True,
        tag_frame: Annotated[str, typer.Option(
            help="Object tag corner frame: auto | official | opencv-texture.")] = "auto",
        cache_dir: Annotated[Path | None, typer.Option(help="Detection cache folder.")] = None,
        no_cache: Annotated[bool, typer.Option("--no-cache")] = False,
    ) -> None:
        """Estimate the camera extrinsics T_P<-camera from the palm tag seen in LOG."""
        if backend not in ("opencv", "pupil"):
            raise GroundTruthError(f"--backend must be opencv or pupil, got {backend!r}")
        cp = CalibrationParams(tag_id=palm_tag_id, tag_size=palm_tag_size,
                               tag_pose_in_hand=(0.0, palm_tag_offset, 0.0), tag_z=palm_tag_z,
                               ransac_px=ransac_px)
        with open_log(log, profile=profile, clock=clock) as lg:
            params = resolve_params(lg, backend=backend, config=None, tag_frame=tag_frame,
                                    tag_plane_z=None, h_ground=None, wall_left=None,
                                    wall_right=None)
            cache = None if no_cache else DetectionCache(cache_dir)
            run = run_calibration(lg, params=params, calibration=cp, cache=cache,
                                  evaluate=evaluate)
            summary = run.summary()
            summary["log"] = str(log)
            summary["profile"] = lg.profile.name
            prof = to_dict(lg.profile)
        if out is not None:
            prof["camera"]["use_profile_extrinsics"] = True
            prof["camera"]["plane_to_camera"] = summary["plane_to_camera"]
            r = summary["residual_px"]
            header = (f"Profile '{summary['profile']}' with camera extrinsics calibrated by "
                      f"`ccr-replay calibrate {log}`\nfrom {summary['frames']} palm-tag frames, "
                      f"{summary['inlier_corners']}/{summary['corners']} inlier corners, "
                      f"reprojection median {r['median']:.3f} px.")
            write_text_atomically(out, profile_toml(prof, header))
            summary["out"] = str(out)
        if as_json:
            print_json(summary)
            return
        r, m = summary["residual_px"], summary["residual_mm"]
        typer.echo(f"palm tag {palm_tag_id}: {summary['frames']} frames, "
                   f"{summary['inlier_corners']}/{summary['corners']} inlier corners")
        typer.echo(f"residual: median {r['median']:.3f} px / {m['median']:.3f} mm, "
                   f"p95 {r['p95']:.3f} px / {m['p95']:.3f} mm, max {r['max']:.3f} px")
        if summary["initial_residual_px"]:
            ir, im = summary["initial_residual_px"], summary["initial_residual_mm"]
            typer.echo(f"with the log's extrinsics: median {ir['median']:.3f} px / "
                       f"{im['median']:.3f} mm")
        pc = summary["plane_to_camera"]
        typer.echo(f"plane_to_camera: translation {pc['translation']}, rotation (xyzw) "
                   f"{pc['rotation']}")
        for name in ("initial", "calibrated"):
            g = summary[f"gt_error_{name}"]
            if g and g["position_error_mm"]["median"] is not None:
                typer.echo(f"object GT error vs oracle, {name} extrinsics: position median "
                           f"{g['position_error_mm']['median']:.3f} mm, p95 "
                           f"{g['position_error_mm']['p95']:.3f} mm; theta_o median "
                           f"{g['angle_error_deg']['median']:.3f} deg")
        if out is not None:
            typer.echo(f"wrote {out} (use it with --profile {out}, or "
                       f"`ccr-replay groundtruth --extrinsics {out}`)")
