"""Commanded vs realised motion (thesis Fig. 5-5, DESIGN §9): how much of each commanded
increment Δθ_o, Δs_h, Δs_g a primitive actually produced, measured on a truth trace.

For a primitive commanding a non-zero increment Δq of q ∈ {theta_o, s_hand, s_ground} over
[t_start, t_stop]: q0 = q(t_start), the target q0 + Δq, the control error e(t) = q0 + Δq − q(t)
inside the interval, and the realised ratio (q(t_stop) − q0) / Δq (1 = fully realised).
Times in s, θ in rad (differences wrapped), s in m.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ccr_replay.metrics.association import wrap_angle

__all__ = ["COMMANDED", "commanded_motions", "summarise_motions"]

#: Command field → quantity.
COMMANDED: dict[str, str] = {"delta_theta_o": "theta_o", "delta_s_hand": "s_hand",
                             "delta_s_ground": "s_ground"}


def _value_at(t: np.ndarray, v: np.ndarray, tq: float) -> float:
    """The finite sample of v nearest to tq within the samples' spacing, else NaN."""
    m = np.isfinite(v)
    if not m.any():
        return float("nan")
    tt, vv = t[m], v[m]
    k = int(np.clip(np.searchsorted(tt, tq), 0, len(tt) - 1))
    best = min((abs(tt[j] - tq), j) for j in (k - 1, k) if 0 <= j < len(tt))
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    return float(vv[best[1]]) if best[0] <= 2.0 * dt + 1e-9 else float("nan")


def commanded_motions(
    t: Sequence[float] | np.ndarray,
    traces: Mapping[str, Sequence[float] | np.ndarray],
    commands: Sequence[Mapping[str, Any]],
) -> list[dict[str, Any]]:
    """One record per (primitive, commanded quantity) with a truth value at both ends.

    `traces` maps quantity → values at times `t` (NaN = no truth); `commands` are the
    archive's intervals (t_start, t_stop, primitive, delta_*; those marked `truncated`, cut by
    the end of the log, are left out). Records: primitive, quantity,
    t_start, t_stop, commanded, realised, ratio, and `error_t`/`error` (the control error
    trace inside the interval, at the samples of `t`).
    """
    t = np.asarray(t, dtype=float)
    out = []
    for c in commands:
        t0, t1 = c.get("t_start"), c.get("t_stop")
        if t0 is None or t1 is None or t1 <= t0 or c.get("truncated"):
            continue  # a primitive cut by the end of the log did not get its full time
        for field, q in COMMANDED.items():
            delta = float(c.get(field) or 0.0)
            if delta == 0.0 or q not in traces:
                continue
            v = np.asarray(traces[q], dtype=float)
            q0, q1 = _value_at(t, v, float(t0)), _value_at(t, v, float(t1))
            if not (np.isfinite(q0) and np.isfinite(q1)):
                continue
            sel = (t >= t0) & (t <= t1)
            moved = v[sel] - q0
            realised = q1 - q0
            if q == "theta_o":
                moved = wrap_angle(moved)
                realised = float(wrap_angle(realised))
            out.append({
                "primitive": str(c.get("primitive", "")), "quantity": q,
                "t_start": float(t0), "t_stop": float(t1),
                "commanded": delta, "realised": float(realised),
                "ratio": float(realised / delta),
                "error_t": t[sel], "error": delta - moved,
            })
    return out


def summarise_motions(motions: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Per quantity: n, median and mean realised/commanded ratio, and the median |final
    control error| (units of the quantity). JSON-ready."""
    out: dict[str, Any] = {}
    for q in COMMANDED.values():
        ms = [m for m in motions if m["quantity"] == q]
        if not ms:
            continue
        r = np.array([m["ratio"] for m in ms])
        final = np.array([abs(m["commanded"] - m["realised"]) for m in ms])
        out[q] = {"n": len(ms), "ratio_median": float(np.median(r)),
                  "ratio_mean": float(np.mean(r)), "final_error_median": float(np.median(final))}
    return out
