"""`ccr-replay groundtruth LOG`: AprilTag ground truth of a log (object pose, s_h, s_g, contact
geometry and stick/slip per contact), its accuracy against the simulator oracle, Parquet out.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer
from ccr_replay_cli._common import (
    LOG_HELP,
    params_from_config,
    print_json,
    record_config,
    write_folder_atomically,
)

from ccr_replay.config import load_toml, override
from ccr_replay.groundtruth import DetectionCache, GroundTruthError, GroundTruthParams
from ccr_replay.groundtruth.runner import run_groundtruth
from ccr_replay.io import open_log
from ccr_replay.model.rotation import make_transform


def resolve_params(
    log: Any,
    *,
    backend: str,
    config: Path | None,
    tag_frame: str,
    tag_plane_z: float | None,
    h_ground: float | None,
    wall_left: float | None,
    wall_right: float | None,
) -> GroundTruthParams:
    """GroundTruthParams from defaults, a TOML file's [groundtruth] table, and the options."""
    p = params_from_config(GroundTruthParams(), config, "groundtruth",
                           whole_table_fallback=True)
    frame = tag_frame
    if frame == "auto":
        # Our simulator textures the tags with cv2.aruco.generateImageMarker placed upright,
        # which is the official tag rotated by opencv_rotation_steps() quarter turns.
        frame = "opencv-texture" if log.profile.name == "sim" else "official"
    det = {"backend": backend, "corner_frame": frame}
    p = override(p, {"detector": det})
    if tag_plane_z is not None:
        p = override(p, {"tag_plane_z": tag_plane_z})
    labels = {k: v for k, v in (("h_ground", h_ground), ("wall_left_x", wall_left),
                                ("wall_right_x", wall_right)) if v is not None}
    if labels:
        p = override(p, {"labels": labels})
    return p


def read_extrinsics(path: Path) -> np.ndarray:
    """T_P←camera from a TOML file with `[camera] plane_to_camera = {translation, rotation}`
    (what `ccr-replay calibrate` writes)."""
    table = load_toml(path)
    try:
        pc = table["camera"]["plane_to_camera"]
        t = [float(v) for v in pc["translation"]]
        q = [float(v) for v in pc["rotation"]]
        if len(t) != 3 or len(q) != 4:
            raise ValueError
    except (KeyError, TypeError, ValueError):
        raise GroundTruthError(
            f"{path}: needs [camera] plane_to_camera = {{ translation = [x, y, z], "
            "rotation = [qx, qy, qz, qw] }"
        ) from None
    return make_transform(t, q)


def _write_outputs(out: Path, summary: dict[str, Any], table: Any) -> None:
    """groundtruth.json + groundtruth.parquet into `out`, via a temporary folder and rename."""
    def fill(tmp: Path) -> None:
        (tmp / "groundtruth.json").write_text(json.dumps(summary, indent=2) + "\n")
        t = table.copy()
        t["vertices_x"] = [np.asarray(v, float).tolist() for v in t["vertices_x"]]
        t["vertices_y"] = [np.asarray(v, float).tolist() for v in t["vertices_y"]]
        t.to_parquet(tmp / "groundtruth.parquet", index=False)

    write_folder_atomically(out, fill, GroundTruthError)


def _fmt(d: dict[str, Any] | None, key: str, unit: str) -> str:
    if not d or d.get(key) is None:
        return "-"
    return f"{d[key]:.3f} {unit}"


def _print_human(s: dict[str, Any]) -> None:
    c = s["counts"]
    typer.echo(f"frames {s['frames']}: ok {c['ok']}, no tag {c['no_tag']}, rejected "
               f"{c['rejected']}, no image {c['no_image']}; detected {s['detected_fraction']:.1%}")
    typer.echo(f"shape {s['shape']}, backend {s['backend']}, detections {s['detections']}, "
               f"detector calls {s['detection_calls']}, cache hits {s['cache_hits']}")
    b = s["backend_corner_disagreement_px"]
    if b and b.get("median") is not None:
        typer.echo(f"backend corner disagreement: median {b['median']:.3f} px, "
                   f"max {b['max']:.3f} px ({b['corners']} corners)")
    if s.get("position_error_mm"):
        for name, key, unit in (("position", "position_error_mm", "mm"),
                                ("theta_o", "angle_error_deg", "deg"),
                                ("s_hand", "s_hand_error_mm", "mm"),
                                ("s_ground", "s_ground_error_mm", "mm")):
            d = s.get(key)
            typer.echo(f"{name:9s} error vs oracle: median {_fmt(d, 'median', unit)}, "
                       f"p95 {_fmt(d, 'p95', unit)}, max {_fmt(d, 'max', unit)}")
        agree = s.get("label_agreement") or {}
        parts = [f"{k} {v:.1%}" for k, v in agree.items() if v is not None]
        typer.echo(f"label agreement (outside ±{s['transition_window_s']} s of oracle "
                   f"changes): " + ", ".join(parts))
    else:
        typer.echo("no oracle in this log: accuracy not measured")


def register(app: typer.Typer) -> None:
    """Register the `groundtruth` command."""

    @app.command()
    def groundtruth(
        log: Annotated[Path, typer.Argument(help=LOG_HELP)],
        backend: Annotated[str, typer.Option(help="Tag detector: opencv | pupil.")] = "opencv",
        out: Annotated[Path | None, typer.Option(
            help="Folder for groundtruth.parquet and groundtruth.json.")] = None,
        as_json: Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")
                           ] = False,
        profile: Annotated[str | None, typer.Option(
            help="Profile name or TOML file (default: the first bundled one that matches).")
        ] = None,
        clock: Annotated[str | None, typer.Option(help="header | log")] = None,
        shape: Annotated[str | None, typer.Option(
            help="Object shape (library name); default: by the most frequent tag id.")] = None,
        detections: Annotated[str, typer.Option(
            help="redetect (run the detector) | recorded (apriltag_ros detections in the log)")
        ] = "redetect",
        extrinsics: Annotated[str | None, typer.Option(
            help="TOML with [camera] plane_to_camera (from `ccr-replay calibrate`), or "
                 "'palm' to calibrate from this log's palm tag first; default: the log's "
                 "/tf_static.")] = None,
        config: Annotated[Path | None, typer.Option(
            help="TOML whose [groundtruth] table overrides GroundTruthParams.")] = None,
        tag_frame: Annotated[str, typer.Option(
            help="Tag corner frame: auto | official | opencv-texture (auto: opencv-texture "
                 "for the sim profile).")] = "auto",
        tag_plane_z: Annotated[float | None, typer.Option(
            help="z_P of the object's tagged face [m].")] = None,
        h_ground: Annotated[float | None, typer.Option(help="Ground height y_P [m].")] = None,
        wall_left: Annotated[float | None, typer.Option(help="Left wall x_P [m].")] = None,
        wall_right: Annotated[float | None, typer.Option(help="Right wall x_P [m].")] = None,
        cross_check_every: Annotated[int, typer.Option(
            min=0, help="Run the other backend on every N-th frame (0: never).")] = 5,
        cache_dir: Annotated[Path | None, typer.Option(
            help="Detection cache folder (default $CCR_REPLAY_CACHE or ~/.cache/ccr-replay).")
        ] = None,
        no_cache: Annotated[bool, typer.Option("--no-cache", help="Do not cache detections.")
                            ] = False,
    ) -> None:
        """AprilTag ground truth of LOG; accuracy vs the simulator oracle when present."""
        if backend not in ("opencv", "pupil"):
            raise GroundTruthError(f"--backend must be opencv or pupil, got {backend!r}")
        if detections not in ("redetect", "recorded"):
            raise GroundTruthError(
                f"--detections must be redetect or recorded, got {detections!r}")
        if tag_frame not in ("auto", "official", "opencv-texture"):
            raise GroundTruthError(
                f"--tag-frame must be auto, official or opencv-texture, got {tag_frame!r}")
        T = None
        if extrinsics is not None and extrinsics != "palm":
            T = read_extrinsics(Path(extrinsics))
        with open_log(log, profile=profile, clock=clock) as lg:
            params = resolve_params(lg, backend=backend, config=config, tag_frame=tag_frame,
                                    tag_plane_z=tag_plane_z, h_ground=h_ground,
                                    wall_left=wall_left, wall_right=wall_right)
            cache = None if no_cache else DetectionCache(cache_dir)
            calibration = None
            if extrinsics == "palm":
                from ccr_replay.groundtruth.runner import run_calibration

                calibration = run_calibration(lg, params=params, cache=cache, evaluate=False)
                T = calibration.calibration.T_P_cam
            run = run_groundtruth(lg, shape=shape, params=params, cache=cache,
                                  detections=detections, T_P_cam=T,  # type: ignore[arg-type]
                                  cross_check_every=cross_check_every)
            summary = run.summary()
            summary["log"] = str(log)
            summary["profile"] = lg.profile.name
            summary["extrinsics_source"] = str(extrinsics) if extrinsics else "log"
            if calibration is not None:
                summary["calibration"] = calibration.summary()
            record_config(summary, params)
        if out is not None:
            _write_outputs(out, summary, run.result.table)
        if as_json:
            print_json(summary)
        else:
            _print_human(summary)
            if out is not None:
                typer.echo(f"wrote {out}/groundtruth.parquet and groundtruth.json")
