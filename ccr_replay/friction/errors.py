"""Errors of the friction estimator."""

from ccr_replay.errors import CcrReplayError

__all__ = ["FrictionError"]


class FrictionError(CcrReplayError):
    """Bad input or parameters for the friction estimator (the message names the field)."""
