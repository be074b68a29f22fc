"""|error| statistics (DESIGN §9): rmse, mean, median, std, p95 and max of absolute errors."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

__all__ = ["ErrorStats", "error_stats"]


@dataclasses.dataclass(frozen=True)
class ErrorStats:
    """Statistics of the absolute error |e| over the samples where e is finite.

    Units are those of the error (m for s_hand, rad for theta_o, ...). `n` counts the finite
    samples; with n = 0 every statistic is NaN. `std` is the population standard deviation
    (ddof = 0) of |e|; `p95` the 95th percentile (linear interpolation between order statistics).
    """

    n: int
    rmse: float
    mean: float
    median: float
    std: float
    p95: float
    max: float

    def to_dict(self) -> dict[str, float | int | None]:
        """JSON-friendly: NaN becomes None."""
        out: dict[str, float | int | None] = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            out[f.name] = None if isinstance(v, float) and math.isnan(v) else v
        return out


def error_stats(errors: Sequence[float] | np.ndarray) -> ErrorStats:
    """Statistics of |errors|, ignoring NaN (samples without GT or without an estimate)."""
    e = np.abs(np.asarray(errors, dtype=float).ravel())
    e = e[np.isfinite(e)]
    if e.size == 0:
        nan = float("nan")
        return ErrorStats(0, nan, nan, nan, nan, nan, nan)
    return ErrorStats(
        n=int(e.size),
        rmse=float(np.sqrt(np.mean(e * e))),
        mean=float(np.mean(e)),
        median=float(np.median(e)),
        std=float(np.std(e)),
        p95=float(np.percentile(e, 95.0)),
        max=float(np.max(e)),
    )
