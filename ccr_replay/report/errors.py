"""Error types of the report package."""

from __future__ import annotations

from ccr_replay.errors import CcrReplayError

__all__ = ["ArchiveError", "ReportError"]


class ReportError(CcrReplayError):
    """A report that cannot be built."""


class ArchiveError(ReportError):
    """A results archive that is missing, incomplete or malformed (names the file)."""
