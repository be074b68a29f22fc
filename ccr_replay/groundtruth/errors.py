"""Error types of the ground-truth stage."""

from __future__ import annotations

from ccr_replay.errors import CcrReplayError


class GroundTruthError(CcrReplayError):
    """Ground truth cannot be computed from the given input (named in the message)."""


class CalibrationError(GroundTruthError):
    """Camera extrinsics cannot be estimated (too few palm-tag observations, degenerate motion)."""
