"""ccr-replay: offline replay and scoring of contact configuration regulation estimators.

The package is a pure computational core (no printing, no argument parsing); the `ccr-replay`
command line lives in the separate `ccr_replay_cli` package. Conventions (frames, signs, units)
follow the project's DESIGN.md §2: SI units, plane frame P with y up, wrench exerted by the hand on
the object, torque about the palm contact-face centre (TCP).
"""

from ccr_replay.errors import CcrReplayError

__all__ = ["CcrReplayError", "__version__"]
__version__ = "0.1.0"
