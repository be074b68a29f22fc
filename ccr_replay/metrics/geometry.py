"""Polygon vertex errors (DESIGN §9): nearest-vertex distances between estimated and GT polygons."""

from __future__ import annotations

import numpy as np

from ccr_replay.metrics.errors import MetricsError

__all__ = ["nearest_vertex_error"]


def nearest_vertex_error(gt_vertices: np.ndarray, est_vertices: np.ndarray) -> float:
    """Mean over GT vertices of the distance [m] to the nearest estimated vertex, both in P.

    Inputs are K×2 and M×2 arrays. NaN when either polygon is empty or holds non-finite values
    (no estimate at that step). Callers count it only while F_n > 2 N (hand in contact).
    """
    g = np.asarray(gt_vertices, dtype=float).reshape(-1, 2)
    e = np.asarray(est_vertices, dtype=float).reshape(-1, 2)
    if g.shape[0] == 0 or e.shape[0] == 0:
        return float("nan")
    if not (np.all(np.isfinite(g)) and np.all(np.isfinite(e))):
        return float("nan")
    d = np.linalg.norm(g[:, None, :] - e[None, :, :], axis=2)
    if d.size == 0:
        raise MetricsError("nearest_vertex_error: empty distance matrix")
    return float(np.mean(d.min(axis=1)))
