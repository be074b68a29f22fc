"""Shape library: bundled convex objects with AprilTag, mass and face colour (DESIGN §5).

>>> from ccr_replay.shapes import load_shape, list_shapes
>>> tri = load_shape("appd_triangle")
>>> tri.polygon.vertices, tri.mass, tri.tag_id, tri.face_colour_bgr
"""

from ccr_replay.shapes.errors import ShapeError
from ccr_replay.shapes.library import list_shapes, load_shape, load_shape_file
from ccr_replay.shapes.shape import QUIET_MARGIN, Shape, shape_from_dict

__all__ = [
    "QUIET_MARGIN",
    "Shape",
    "ShapeError",
    "list_shapes",
    "load_shape",
    "load_shape_file",
    "shape_from_dict",
]
