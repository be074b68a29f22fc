"""Errors of the vision stage."""

from ccr_replay.errors import CcrReplayError

__all__ = ["VisionError"]


class VisionError(CcrReplayError):
    """Unusable vision input or configuration (bad parameter, camera model, image array).

    A frame on which the heuristic simply finds nothing is *not* an error: it is a counted
    "no estimate" (see `ccr_replay.vision.FAILURE_KINDS`).
    """
