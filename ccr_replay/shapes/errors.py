"""Errors of the shape library."""

from ccr_replay.model.errors import ModelError


class ShapeError(ModelError):
    """A shape name that is not in the library, or a shape file that is invalid."""
