"""Metrics (DESIGN §9): time association, |error| statistics, confusion matrices, scoring.

Pure functions on arrays and DataFrames; no file access. Units follow DESIGN §2 (m, rad, s).
"""

from ccr_replay.metrics.association import (
    associate_angle,
    associate_labels,
    associate_scalar,
    associate_se2,
    estimate_clock_offset,
    wrap_angle,
)
from ccr_replay.metrics.confusion import (
    CONTACT_GEOMETRIES,
    CONTACT_MODES,
    SLIDE_MODES,
    Confusion,
    confusion,
)
from ccr_replay.metrics.control import COMMANDED, commanded_motions, summarise_motions
from ccr_replay.metrics.errors import MetricsError
from ccr_replay.metrics.geometry import nearest_vertex_error
from ccr_replay.metrics.scoring import CONTACTS, CONTINUOUS_QUANTITIES, score_source
from ccr_replay.metrics.stats import ErrorStats, error_stats
from ccr_replay.metrics.table51 import TABLE51_THESIS_CM, TABLE51_TRIALS, table51_errors

__all__ = [
    "COMMANDED",
    "CONTACTS",
    "CONTACT_GEOMETRIES",
    "CONTACT_MODES",
    "CONTINUOUS_QUANTITIES",
    "SLIDE_MODES",
    "TABLE51_THESIS_CM",
    "TABLE51_TRIALS",
    "Confusion",
    "ErrorStats",
    "MetricsError",
    "associate_angle",
    "associate_labels",
    "associate_scalar",
    "associate_se2",
    "commanded_motions",
    "confusion",
    "error_stats",
    "estimate_clock_offset",
    "nearest_vertex_error",
    "score_source",
    "summarise_motions",
    "table51_errors",
    "wrap_angle",
]
