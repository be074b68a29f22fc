"""Errors of the planar contact-mechanics model."""

from ccr_replay.errors import CcrReplayError


class ModelError(CcrReplayError):
    """Invalid geometry or parameters given to the model (e.g. a non-convex polygon)."""
