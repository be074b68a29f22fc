"""`ccr-replay feasibility`: the quasi-static feasibility maps of App. D (Figs. D-7/D-8)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import typer
from ccr_replay_cli._common import write_file_atomically

from ccr_replay.errors import CcrReplayError
from ccr_replay.model.feasibility import (
    APPD_MU_PAIRS,
    MAP_MOTIONS,
    FeasibilityMap,
    FeasibilityParams,
    feasibility_map,
)
from ccr_replay.shapes import load_shape

_TITLES = {
    "static": "static equilibrium",
    "hand_slide_left": "hand slides left (−t̂ₕ)",
    "hand_slide_right": "hand slides right (+t̂ₕ)",
    "object_slide_left": "object slides left (−x)",
    "object_slide_right": "object slides right (+x)",
}


class FeasibilityCliError(CcrReplayError):
    """Bad option values of `ccr-replay feasibility`."""


def _save_atomic(fig, path: Path) -> None:
    write_file_atomically(path, lambda tmp: fig.savefig(tmp, dpi=110), suffix=path.suffix,
                          mode=0o644)


def _plot(maps: list[FeasibilityMap], shape_name: str, mass: float, out_dir: Path,
          stem: str) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    cmap = ListedColormap(["#f2f2f2", "#2b6cb0"])
    n_rows, n_cols = len(maps), len(MAP_MOTIONS)
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(2.6 * n_cols, 2.3 * n_rows + 0.6),
                             squeeze=False, sharex=True, sharey=True)
    for r, fm in enumerate(maps):
        th = np.degrees(fm.theta)
        s_cm = fm.s * 100.0
        for c, motion in enumerate(MAP_MOTIONS):
            ax = axes[r][c]
            ax.pcolormesh(s_cm, th, fm.maps[motion].astype(float), cmap=cmap, vmin=0, vmax=1,
                          shading="nearest", rasterized=True)
            if r == 0:
                ax.set_title(_TITLES[motion], fontsize=9)
            if c == 0:
                ax.set_ylabel(f"μh={fm.mu_hand:g}, μg={fm.mu_ground:g}\nθ [deg]", fontsize=9)
            if r == n_rows - 1:
                ax.set_xlabel("s [cm]", fontsize=9)
            ax.text(0.03, 0.04, f"{100 * fm.fraction(motion):.0f}%", transform=ax.transAxes,
                    fontsize=8, color="#8a1c1c",
                    bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "none", "pad": 1})
            ax.tick_params(labelsize=8)
    fig.suptitle(f"Quasi-static feasibility (App. D): {shape_name}, {mass:g} kg; "
                 "blue = feasible", fontsize=10)
    fig.tight_layout()
    written = []
    for ext in ("png", "svg"):
        p = out_dir / f"{stem}.{ext}"
        _save_atomic(fig, p)
        written.append(p)
    plt.close(fig)
    return written


def register(app: typer.Typer) -> None:
    """Register the `feasibility` command."""

    @app.command("feasibility")
    def feasibility(
        shape: str = typer.Option("appd_triangle", "--shape",
                                  help="Library shape name or shape JSON file."),
        mu_hand: float = typer.Option(None, "--mu-hand", help="μ_h (default: App. D's 3 pairs)."),
        mu_ground: float = typer.Option(None, "--mu-ground", help="μ_g (default: App. D's)."),
        out: Path = typer.Option(".", "--out", help="Folder for the PNG and SVG maps."),  # noqa: B008
        as_json: bool = typer.Option(False, "--json", help="Print fractions and grids as JSON."),
        n_theta: int = typer.Option(49, "--n-theta", help="Grid points in θ (−60°…60°)."),
        n_s: int = typer.Option(33, "--n-s", help="Grid points in s (−4…4 cm)."),
        half_length: float = typer.Option(0.05, "--palm-half-length", help="Palm half-length, m."),
        mass: float = typer.Option(None, "--mass", help="Mass in kg (default: shape's)."),
        no_plot: bool = typer.Option(False, "--no-plot", help="Do not write images."),
    ) -> None:
        """Which of {static, hand slides left/right, object slides left/right} is feasible
        over (θ, s), for a palm flush on an object pivoting on one ground vertex (App. D)."""
        if (mu_hand is None) != (mu_ground is None):
            raise FeasibilityCliError("--mu-hand and --mu-ground must be given together")
        pairs = APPD_MU_PAIRS if mu_hand is None else ((mu_hand, mu_ground),)
        for mh, mg in pairs:
            if not (mh >= 0 and mg >= 0 and np.isfinite(mh) and np.isfinite(mg)):
                raise FeasibilityCliError(f"friction coefficients must be ≥ 0, got μh={mh}, "
                                          f"μg={mg}")
        if n_theta < 2 or n_s < 2:
            raise FeasibilityCliError("--n-theta and --n-s must be ≥ 2")
        if not half_length > 0:
            raise FeasibilityCliError(f"--palm-half-length must be > 0, got {half_length}")
        sh = load_shape(shape)
        m = sh.mass if mass is None else mass
        if not m > 0:
            raise FeasibilityCliError(f"--mass must be > 0 kg, got {m}")
        if not no_plot:
            if out.exists() and not out.is_dir():
                raise FeasibilityCliError(f"{out}: --out exists and is not a folder")
            out.mkdir(parents=True, exist_ok=True)
        maps = []
        for mh, mg in pairs:
            params = FeasibilityParams(mu_hand=mh, mu_ground=mg, half_length=half_length,
                                       n_theta=n_theta, n_s=n_s)
            maps.append(feasibility_map(sh.polygon, m, params))
        written: list[Path] = []
        if not no_plot:
            stem = f"feasibility_{sh.name}" + (
                "" if mu_hand is None else f"_muh{mu_hand:g}_mug{mu_ground:g}")
            written = _plot(maps, sh.name, m, out, stem)
        if as_json:
            payload = {"shape": sh.name, "mass_kg": m, "palm_half_length_m": half_length,
                       "images": [str(p) for p in written],
                       "maps": [fm.to_dict() for fm in maps]}
            if len(maps) == 1:  # a single pair: its keys also at the top level
                payload |= maps[0].to_dict()
            typer.echo(json.dumps(payload))
            return
        for fm in maps:
            fr = ", ".join(f"{k} {100 * fm.fraction(k):.0f}%" for k in MAP_MOTIONS)
            typer.echo(f"μh={fm.mu_hand:g} μg={fm.mu_ground:g}: {fr}")
        for p in written:
            typer.echo(f"wrote {p}")
