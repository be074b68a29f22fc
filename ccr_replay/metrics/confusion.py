"""Confusion matrices of contact mode and geometry against GT (DESIGN §9, §6).

Rows are GT labels, columns estimated labels (same label order). Samples where either label is
missing (None, NaN, "") are left out. Precision of label k = C[k,k] / Σ_i C[i,k] (how often an
estimated k is right); recall = C[k,k] / Σ_j C[k,j] (how often a true k is found).

The *conservative rate* P(GT slide | estimated stick) is the fraction of samples estimated as
"stick" whose GT mode is a slide (either direction). It is the costly error of §3.1: a controller
that believes a sliding contact sticks plans motions that cannot happen. Lower is better.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from ccr_replay.metrics.errors import MetricsError

__all__ = [
    "CONTACT_GEOMETRIES",
    "CONTACT_MODES",
    "SLIDE_MODES",
    "Confusion",
    "confusion",
]

#: Contact modes as in ContactState.msg.
CONTACT_MODES: tuple[str, ...] = ("none", "stick", "slide_positive", "slide_negative")
#: Contact geometries as in ContactState.msg.
CONTACT_GEOMETRIES: tuple[str, ...] = ("none", "point", "flush")
SLIDE_MODES: frozenset[str] = frozenset({"slide_positive", "slide_negative"})


def _nan_to_none(v: float) -> float | None:
    return None if math.isnan(v) else v


@dataclasses.dataclass(frozen=True)
class Confusion:
    """A confusion matrix (rows GT, columns estimate) with per-label precision and recall.

    `precision[k]`/`recall[k]` are NaN when their denominator is zero. `conservative_rate` is
    P(GT slide | estimated stick) (NaN when nothing was estimated as stick or for geometry).
    """

    labels: tuple[str, ...]
    matrix: np.ndarray
    precision: dict[str, float]
    recall: dict[str, float]
    accuracy: float
    conservative_rate: float
    n: int

    def to_dict(self) -> dict[str, object]:
        """JSON-friendly form (NaN → None)."""
        return {
            "labels": list(self.labels),
            "matrix": self.matrix.astype(int).tolist(),
            "precision": {k: _nan_to_none(v) for k, v in self.precision.items()},
            "recall": {k: _nan_to_none(v) for k, v in self.recall.items()},
            "accuracy": _nan_to_none(self.accuracy),
            "conservative_rate": _nan_to_none(self.conservative_rate),
            "n": self.n,
        }

    @classmethod
    def from_dict(cls, d: dict[str, object]) -> Confusion:
        """Inverse of `to_dict` (None → NaN)."""

        def f(v: object) -> float:
            return float("nan") if v is None else float(v)  # type: ignore[arg-type]

        labels = tuple(d["labels"])  # type: ignore[arg-type]
        return cls(
            labels=labels,
            matrix=np.asarray(d["matrix"], dtype=int).reshape(len(labels), len(labels)),
            precision={k: f(v) for k, v in d["precision"].items()},  # type: ignore[union-attr]
            recall={k: f(v) for k, v in d["recall"].items()},  # type: ignore[union-attr]
            accuracy=f(d["accuracy"]),
            conservative_rate=f(d["conservative_rate"]),
            n=int(d["n"]),  # type: ignore[arg-type]
        )


def _missing(v: object) -> bool:
    return v is None or v == "" or (isinstance(v, float) and math.isnan(v))


def confusion(
    gt: Sequence[object] | np.ndarray,
    est: Sequence[object] | np.ndarray,
    labels: Sequence[str] = CONTACT_MODES,
) -> Confusion:
    """Count (GT, estimate) label pairs; unknown labels raise `MetricsError` naming them."""
    gt_l = list(gt)
    est_l = list(est)
    if len(gt_l) != len(est_l):
        raise MetricsError(
            f"confusion: {len(gt_l)} GT labels but {len(est_l)} estimated labels"
        )
    labels = tuple(labels)
    index = {k: i for i, k in enumerate(labels)}
    m = np.zeros((len(labels), len(labels)), dtype=np.int64)
    for g, e in zip(gt_l, est_l, strict=True):
        if _missing(g) or _missing(e):
            continue
        if g not in index or e not in index:
            bad = g if g not in index else e
            raise MetricsError(f"confusion: unknown label {bad!r} (known: {', '.join(labels)})")
        m[index[g], index[e]] += 1
    n = int(m.sum())
    diag = np.diag(m).astype(float)
    col = m.sum(axis=0).astype(float)
    row = m.sum(axis=1).astype(float)
    with np.errstate(invalid="ignore", divide="ignore"):
        prec = np.where(col > 0, diag / np.where(col > 0, col, 1), np.nan)
        rec = np.where(row > 0, diag / np.where(row > 0, row, 1), np.nan)
    acc = float(diag.sum() / n) if n else float("nan")
    cons = float("nan")
    if "stick" in index:
        j = index["stick"]
        est_stick = m[:, j].sum()
        slides = sum(m[index[s], j] for s in SLIDE_MODES if s in index)
        if est_stick > 0:
            cons = float(slides / est_stick)
    return Confusion(
        labels=labels,
        matrix=m,
        precision={k: float(prec[i]) for k, i in index.items()},
        recall={k: float(rec[i]) for k, i in index.items()},
        accuracy=acc,
        conservative_rate=cons,
        n=n,
    )
