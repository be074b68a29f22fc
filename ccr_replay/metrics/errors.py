"""Error types of the metrics package."""

from __future__ import annotations

from ccr_replay.errors import CcrReplayError

__all__ = ["MetricsError"]


class MetricsError(CcrReplayError):
    """Inputs that cannot be scored (mismatched lengths, unsorted times, unknown labels)."""
