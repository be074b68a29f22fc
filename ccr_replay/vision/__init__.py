"""Vision heuristic (thesis App. B, DESIGN §7): object vertices in P from one camera frame.

The "V only" estimator. `run_heuristic` is the algorithm on one image (pixels in, polygon in
pixels out, every intermediate kept for the debug figure); `VisionEstimator` is the streaming
stage of the pipeline (seed from the palm or the previous estimate, back-projection to the
object's face plane, failures counted by kind); `replay_log` runs it over an opened log and
`score_frames` scores it against the simulator oracle.
"""

from ccr_replay.vision.camera import PlaneCamera
from ccr_replay.vision.errors import VisionError
from ccr_replay.vision.estimator import VisionEstimate, VisionEstimator
from ccr_replay.vision.heuristic import FAILURE_KINDS, HeuristicResult, run_heuristic
from ccr_replay.vision.params import VisionParams

__all__ = [
    "FAILURE_KINDS",
    "HeuristicResult",
    "PlaneCamera",
    "VisionError",
    "VisionEstimate",
    "VisionEstimator",
    "VisionParams",
    "run_heuristic",
]
