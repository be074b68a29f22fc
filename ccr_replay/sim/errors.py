"""Error types of the simulator (all `CcrReplayError`, so the CLI prints one line, exit 2)."""

from __future__ import annotations

from ccr_replay.errors import CcrReplayError

__all__ = ["CameraError", "DatasetError", "ScenarioError", "SimError", "SimFailureError"]


class SimError(CcrReplayError):
    """The simulator cannot run (bad model, unwritable output, ...)."""


class CameraError(SimError):
    """A bad `[camera]` table, or a renderer that cannot run (missing GL stack)."""


class DatasetError(SimError):
    """A fixture or manifest that is missing, corrupt, or does not match its checksum."""


class ScenarioError(SimError):
    """A scenario file or table that cannot be used; the message names the file and the key."""


class SimFailureError(SimError):
    """The controlled system failed during a run (object toppled, palm lost contact, ...).

    Attributes:
        primitive: name of the primitive being executed ("" while idle).
        index: its position in the scenario's sequence (−1 while idle).
        t: simulation time of the failure [s].
        reason: short description.
    """

    def __init__(self, primitive: str, index: int, t: float, reason: str) -> None:
        self.primitive = primitive
        self.index = index
        self.t = t
        self.reason = reason
        where = f"primitive #{index} '{primitive}'" if primitive else "idle"
        super().__init__(f"simulation failed during {where} at t = {t:.3f} s: {reason}")
