"""Planar geometry and contact mechanics (thesis Ch. 2, App. D); SE(2) helpers.

Imports nothing of ccr-replay except `ccr_replay.errors` and `ccr_replay.config`.
Conventions: DESIGN §2 (plane frame P, hand t̂_h/n̂_h, wrench by the hand on the object).
"""

from ccr_replay.model.errors import ModelError
from ccr_replay.model.hand import (
    PALM_HALF_LENGTH,
    hand_normal,
    hand_tangent,
    hand_to_world_wrench,
    line_cop,
    palm_cop,
    palm_cop_point,
    palm_endpoints,
    transport_torque,
    world_to_hand_wrench,
)
from ccr_replay.model.polygon import ConvexPolygon, polygon_area_centroid, regular_polygon
from ccr_replay.model.se2 import (
    compose,
    cross2,
    interpolate,
    interpolate_poses,
    invert,
    rot,
    se2_exp,
    se2_log,
    transform_points,
    wrap_angle,
)

__all__ = [
    "PALM_HALF_LENGTH",
    "ConvexPolygon",
    "ModelError",
    "compose",
    "cross2",
    "hand_normal",
    "hand_tangent",
    "hand_to_world_wrench",
    "interpolate",
    "interpolate_poses",
    "invert",
    "line_cop",
    "palm_cop",
    "palm_cop_point",
    "palm_endpoints",
    "polygon_area_centroid",
    "regular_polygon",
    "rot",
    "se2_exp",
    "se2_log",
    "transform_points",
    "transport_torque",
    "world_to_hand_wrench",
    "wrap_angle",
]
