"""Table 5.1 of the thesis (§5.2, DESIGN §9): contact-location errors in the wall trials, where
the known ground line, wall line and object dimensions give ground truth for some coordinates.

Reference definitions, per camera frame in wall contact, on an estimated polygon (vertices in
P [m]):

- "wall_pivot" (Fig. 5-7a, rectangle against a ground/wall corner): e_y = (lowest vertex y −
  ground y) and e_x = (extreme vertex x towards the wall − wall x); RMSE per coordinate and of
  both together.
- "triangle_pivot" (Fig. 5-7b): the pivot vertex — the estimated vertex nearest the corner
  (wall x, ground y) — against that corner; 2D RMSE.
- "object_corner" (Fig. 5-7c, rectangle flush against a wall): the GT top corner away from the
  wall against the nearest estimated vertex; 2D RMSE.

Thesis values (V only / K+V / K only): (a) 3.28 / 1.68 / 1.66 cm, (b) 0.74 / 0.62 / 1.00 cm,
(c) 0.38 / 0.53 / 0.34 cm.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ccr_replay.metrics.errors import MetricsError

__all__ = ["TABLE51_THESIS_CM", "TABLE51_TRIALS", "table51_errors"]

TABLE51_TRIALS: tuple[str, ...] = ("wall_pivot", "triangle_pivot", "object_corner")
#: Thesis Table 5.1 [cm]: trial → (V only, K+V, K only).
TABLE51_THESIS_CM: dict[str, tuple[float, float, float]] = {
    "wall_pivot": (3.28, 1.68, 1.66),
    "triangle_pivot": (0.74, 0.62, 1.00),
    "object_corner": (0.38, 0.53, 0.34),
}


def _rms(a: list[float]) -> float:
    return float(np.sqrt(np.mean(np.square(a)))) if a else float("nan")


def table51_errors(
    trial: str,
    estimates: Sequence[np.ndarray],
    ground_y: float,
    wall_x: float,
    wall_side: str,
    gt_polygons: Sequence[np.ndarray | None] | None = None,
) -> dict[str, Any]:
    """RMSE [m] of one Table 5.1 trial over frames (already restricted to wall contact).

    `estimates`: per frame the estimated vertices (K×2, P); `wall_side`: "left" or "right"
    (where the wall is relative to the object); `gt_polygons`: per frame the GT vertices
    (needed by "object_corner"). Returns {"trial", "n", "rmse"} plus "rmse_x", "rmse_y" for
    "wall_pivot".
    """
    if trial not in TABLE51_TRIALS:
        raise MetricsError(f"table 5.1: unknown trial {trial!r} (known: {TABLE51_TRIALS})")
    if wall_side not in ("left", "right"):
        raise MetricsError(f"table 5.1: wall_side must be left or right, got {wall_side!r}")
    ex: list[float] = []
    ey: list[float] = []
    e2: list[float] = []
    for k, v in enumerate(estimates):
        v = np.asarray(v, dtype=float).reshape(-1, 2)
        if len(v) == 0 or not np.all(np.isfinite(v)):
            continue
        if trial == "wall_pivot":
            ey.append(float(v[:, 1].min() - ground_y))
            extreme = v[:, 0].max() if wall_side == "right" else v[:, 0].min()
            ex.append(float(extreme - wall_x))
        elif trial == "triangle_pivot":
            corner = np.array([wall_x, ground_y])
            e2.append(float(np.min(np.linalg.norm(v - corner, axis=1))))
        else:
            g = None if gt_polygons is None else gt_polygons[k]
            if g is None:
                continue
            g = np.asarray(g, dtype=float).reshape(-1, 2)
            top = g[g[:, 1] >= np.median(g[:, 1])]
            far = top[int(np.argmax(np.abs(top[:, 0] - wall_x)))]
            e2.append(float(np.min(np.linalg.norm(v - far, axis=1))))
    if trial == "wall_pivot":
        both = [x for pair in zip(ex, ey, strict=True) for x in pair]
        return {"trial": trial, "n": len(ex), "rmse": _rms(both), "rmse_x": _rms(ex),
                "rmse_y": _rms(ey)}
    return {"trial": trial, "n": len(e2), "rmse": _rms(e2)}
