"""Scoring of one source against a reference in a replay time series (DESIGN §9).

The pipeline's time series (`timeseries.parquet`) is one row per estimator step (time `t` [s])
with columns named `<source>_<quantity>`: sources are `gt` (camera ground truth), `oracle`
(simulator truth), `fr` (friction estimator), `vis` (vision heuristic), `kin` (kinematic
estimator) and whatever later stages add; quantities are

- `theta_o` [rad], `s_hand` [m], `s_ground` [m] (continuous; θ errors are wrapped),
- `<contact>_mode` ∈ CONTACT_MODES and `<contact>_geometry` ∈ CONTACT_GEOMETRIES for each contact
  of CONTACTS.

GT is already associated to the rows (NaN / None where there is none, see `association`), so
scoring is row-wise.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

from ccr_replay.metrics.association import wrap_angle
from ccr_replay.metrics.confusion import CONTACT_GEOMETRIES, CONTACT_MODES, confusion
from ccr_replay.metrics.stats import error_stats

__all__ = ["CONTACTS", "CONTINUOUS_QUANTITIES", "score_source"]

#: Contact names as in ContactState.msg.
CONTACTS: tuple[str, ...] = ("hand", "ground", "wall_left", "wall_right")
#: Continuous quantities and whether they are angles (errors wrapped to (−π, π]).
CONTINUOUS_QUANTITIES: dict[str, bool] = {"theta_o": True, "s_hand": False, "s_ground": False}


def _labels(col: pd.Series) -> list[object]:
    return [None if (v is None or (isinstance(v, float) and np.isnan(v))) else v for v in col]


def score_source(
    ts: pd.DataFrame,
    candidate: str,
    reference: str,
    mask: Sequence[bool] | np.ndarray | None = None,
    contacts: Sequence[str] = CONTACTS,
) -> dict[str, Any]:
    """Metrics of `candidate` columns against `reference` columns, on rows where `mask` holds.

    Returns a JSON-ready dict: `errors` {quantity: ErrorStats dict} for each continuous quantity
    both sources have, `modes` and `geometries` {contact: Confusion dict} for each contact label
    both have (with the conservative rate for modes), and `rows` (rows considered). Quantities
    that one side lacks are simply absent.
    """
    sel = np.ones(len(ts), dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
    sub = ts.loc[sel]
    out: dict[str, Any] = {"rows": int(sel.sum()), "errors": {}, "modes": {}, "geometries": {}}
    for q, is_angle in CONTINUOUS_QUANTITIES.items():
        c, r = f"{candidate}_{q}", f"{reference}_{q}"
        if c in sub.columns and r in sub.columns:
            e = sub[c].to_numpy(dtype=float) - sub[r].to_numpy(dtype=float)
            if is_angle:
                e = wrap_angle(e)
            out["errors"][q] = error_stats(e).to_dict()
    for contact in contacts:
        for kind, labels, key in (
            ("mode", CONTACT_MODES, "modes"),
            ("geometry", CONTACT_GEOMETRIES, "geometries"),
        ):
            c, r = f"{candidate}_{contact}_{kind}", f"{reference}_{contact}_{kind}"
            if c in sub.columns and r in sub.columns:
                cm = confusion(_labels(sub[r]), _labels(sub[c]), labels)
                if cm.n > 0:
                    out[key][contact] = cm.to_dict()
    return out
