"""Run the friction stage alone over a whole wrench table (the `ccr-replay friction` command).

Pure: takes DataFrames as `PlanarLog.wrench()` / `.commands()` return them (times in s, forces
in N, P frame / hand components), feeds `FrictionEstimator` in log-time order and collects one
row per wrench sample. Reading the log is the caller's job.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from ccr_replay.friction.errors import FrictionError
from ccr_replay.friction.params import FrictionParams
from ccr_replay.friction.stage import FrictionEstimate, FrictionEstimator, WrenchSample
from ccr_replay.model.hull import HullStages

__all__ = ["TIMESERIES_COLUMNS", "FrictionRun", "replay_friction", "replay_log"]

_REQUIRED = ("t", "f_x", "f_y", "f_normal", "f_tangent")

#: Columns of `FrictionRun.timeseries` (units: s, N, rad, -).
TIMESERIES_COLUMNS = (
    "t",
    "f_x",
    "f_y",
    "f_normal",
    "f_tangent",
    "mu_hand",
    "theta_hand",
    "hand_trusted",
    "hand_mode",
    "ground_mode",
    "walls_allowed",
    "wall_left",
    "wall_right",
    "hand_slack_pos",
    "hand_slack_neg",
    "ground_slack_pos",
    "ground_slack_neg",
    "ground_n_edges",
)


@dataclass
class _Command:
    primitive: str
    event: str


@dataclass
class FrictionRun:
    """Result of `replay_friction`.

    timeseries: one row per wrench sample (`TIMESERIES_COLUMNS`).
    final: the last estimate.
    stages: the App. A intermediates rebuilt on the final ground-filter state.
    polygons: (t [s], ground polygon (k, 2) [N]) at every successful rebuild.
    setup_discarded: the set-up's ground cone was dropped because the first primitive was a
        wall primitive (`FrictionParams.provisional_setup`).
    """

    params: FrictionParams
    timeseries: pd.DataFrame
    final: FrictionEstimate
    stages: HullStages
    polygons: list[tuple[float, NDArray[np.float64]]] = field(default_factory=list)
    setup_discarded: bool = False


def _column(df: pd.DataFrame, name: str, what: str) -> NDArray[np.float64]:
    if name not in df.columns:
        have = ", ".join(map(str, df.columns))
        raise FrictionError(f"{what}: missing column '{name}' (have: {have})")
    try:
        return df[name].to_numpy(dtype=float)
    except (TypeError, ValueError):
        raise FrictionError(f"{what}: column '{name}' is not numeric") from None


def replay_friction(
    wrench: pd.DataFrame,
    commands: pd.DataFrame | None = None,
    params: FrictionParams | None = None,
) -> FrictionRun:
    """Feed every wrench sample (and the commands, interleaved by time) to a fresh stage.

    wrench needs columns t, f_x, f_y, f_normal, f_tangent (tau optional); commands (optional)
    t, primitive, event. A command at the same time as a wrench sample is applied first.
    """
    params = params or FrictionParams()
    cols = {c: _column(wrench, c, "wrench table") for c in _REQUIRED}
    tau = wrench["tau"].to_numpy(dtype=float) if "tau" in wrench.columns else np.zeros(len(wrench))
    if len(cols["t"]) == 0:
        raise FrictionError("wrench table: no samples")
    order = np.argsort(cols["t"], kind="stable")
    cmd_t = np.zeros(0)
    cmds: list[_Command] = []
    if commands is not None and len(commands):
        cmd_t = _column(commands, "t", "command table")
        for c in ("primitive", "event"):
            if c not in commands.columns:
                raise FrictionError(f"command table: missing column '{c}'")
        cmds = [
            _Command(str(p), str(e))
            for p, e in zip(commands["primitive"], commands["event"], strict=True)
        ]
        corder = np.argsort(cmd_t, kind="stable")
        cmd_t = cmd_t[corder]
        cmds = [cmds[i] for i in corder]

    est = FrictionEstimator(params)
    n = len(order)
    out = {name: np.empty(n, dtype=object if name.endswith("_mode") else float)
           for name in TIMESERIES_COLUMNS}
    polygons: list[tuple[float, NDArray[np.float64]]] = []
    last_poly = None
    ci = 0
    for row, i in enumerate(order):
        t = cols["t"][i]
        while ci < len(cmds) and cmd_t[ci] <= t:
            est.update(cmds[ci])
            ci += 1
        e = est.update(
            WrenchSample(t, cols["f_x"][i], cols["f_y"][i], tau[i], cols["f_normal"][i],
                         cols["f_tangent"][i])
        )
        poly = e.ground.polygon
        if poly is not None and poly is not last_poly:
            polygons.append((float(t), poly))
            last_poly = poly
        out["t"][row] = t
        out["f_x"][row] = cols["f_x"][i]
        out["f_y"][row] = cols["f_y"][i]
        out["f_normal"][row] = cols["f_normal"][i]
        out["f_tangent"][row] = cols["f_tangent"][i]
        out["mu_hand"][row] = e.mu_hand
        out["theta_hand"][row] = e.theta_hand
        out["hand_trusted"][row] = e.hand_trusted
        out["hand_mode"][row] = e.hand_mode
        out["ground_mode"][row] = e.ground_mode
        out["walls_allowed"][row] = e.walls_allowed
        out["wall_left"][row] = e.wall_left
        out["wall_right"][row] = e.wall_right
        out["hand_slack_pos"][row], out["hand_slack_neg"][row] = e.hand_slack
        out["ground_slack_pos"][row], out["ground_slack_neg"][row] = e.ground_slack
        out["ground_n_edges"][row] = 0 if poly is None else len(poly)
    ts = pd.DataFrame(out, columns=list(TIMESERIES_COLUMNS))
    for c in ("hand_trusted", "walls_allowed", "wall_left", "wall_right"):
        ts[c] = ts[c].astype(bool)
    ts["ground_n_edges"] = ts["ground_n_edges"].astype(np.int64)
    for c in ("hand_mode", "ground_mode"):
        ts[c] = ts[c].astype(str)
    return FrictionRun(params, ts, est.estimate, est.ground.stages(), polygons,
                       est.setup_discarded)


def replay_log(planar: Any, params: FrictionParams | None = None) -> FrictionRun:
    """`replay_friction` on an opened `ccr_replay.io.PlanarLog` (its wrench and commands).

    The log object does the reading; this function only asks it for its two tables.
    """
    return replay_friction(planar.wrench(), planar.commands(), params)
