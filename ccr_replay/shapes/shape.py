"""One shape-library entry: polygon, AprilTag, mass and face colour (DESIGN §5).

JSON format (one object per file, ``ccr_replay/shapes/data/<name>.json``, or a user file)::

    {
      "name": "square_100",                      # unique, [a-z0-9_]+
      "description": "...",                      # free text (optional)
      "source": "...",                           # where the numbers come from (optional)
      "vertices": [[x, y], ...],                 # m, any frame, CCW or CW (CW is fixed)
      "mass": 0.244,                             # kg
      "tag": {"id": 3, "family": "tag36h11",
              "size": 0.04,                      # m, edge of the black square
              "pose": [x, y, theta]},            # m, m, rad: tag centre/axes, same frame as
                                                 #   the vertices; tag x right, y up on the face
      "face_colour_rgb": [r, g, b]               # 0..255, uniform colour of the front face
    }

The loader moves the origin to the polygon's area centroid (DESIGN §2) and expresses the tag
pose in that object frame. The tag with its white quiet zone (one cell: the printed square is
``size · 10/8`` for tag36h11) plus a ``QUIET_MARGIN`` must lie inside the front face.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ccr_replay.model.errors import ModelError
from ccr_replay.model.polygon import ConvexPolygon
from ccr_replay.model.se2 import transform_points, wrap_angle
from ccr_replay.shapes.errors import ShapeError

__all__ = ["QUIET_MARGIN", "Shape", "shape_from_dict"]

#: Extra clearance [m] between the tag's white quiet zone and the face outline.
QUIET_MARGIN = 0.002
#: Printed tag36h11 square (with 1-cell white border) over the black-square edge: 10/8.
_QUIET_FACTOR = 10.0 / 8.0
_NAME_RE = re.compile(r"^[a-z0-9_]+$")


@dataclass(frozen=True, eq=False)
class Shape:
    """A library object.

    Attributes:
        name: unique name.
        polygon: the object outline, CCW, origin at the area centroid [m].
        mass: object mass [kg].
        tag_id: AprilTag id (family ``tag_family``).
        tag_size: edge of the tag's black square [m].
        tag_pose: (x, y, θ) of the tag centre and axes in the object frame [m, m, rad]
            (tag x to the right, y up, as printed on the front face that the camera sees).
        face_colour_rgb: uniform front-face colour, **RGB** order, 0–255 (use
            `face_colour_bgr` for OpenCV images).
        description, source: free text.
    """

    name: str
    polygon: ConvexPolygon
    mass: float
    tag_id: int
    tag_size: float
    tag_pose: tuple[float, float, float]
    face_colour_rgb: tuple[int, int, int]
    tag_family: str = "tag36h11"
    description: str = ""
    source: str = ""

    @property
    def face_colour_bgr(self) -> tuple[int, int, int]:
        """Face colour in OpenCV's BGR order (0–255)."""
        r, g, b = self.face_colour_rgb
        return (b, g, r)

    @property
    def vertices(self) -> NDArray[np.float64]:
        """Object-frame vertices (N, 2) [m], CCW, centroid origin."""
        return self.polygon.vertices

    def tag_corners(self, quiet_zone: bool = False) -> NDArray[np.float64]:
        """Tag corners in the object frame (4, 2) [m].

        Order: tag-frame (−,−), (+,−), (+,+), (−,+), i.e. bottom-left, bottom-right,
        top-right, top-left as printed (CCW). With ``quiet_zone`` the corners of the white
        border square (size · 10/8) instead of the black square.
        """
        h = 0.5 * self.tag_size * (_QUIET_FACTOR if quiet_zone else 1.0)
        sq = np.array([[-h, -h], [h, -h], [h, h], [-h, h]])
        return transform_points(self.tag_pose, sq)

    def to_dict(self) -> dict[str, Any]:
        """The entry as JSON-friendly data (vertices and tag pose in the object frame)."""
        return {
            "name": self.name,
            "description": self.description,
            "source": self.source,
            "vertices": self.polygon.to_list(),
            "mass": self.mass,
            "tag": {"id": self.tag_id, "family": self.tag_family, "size": self.tag_size,
                    "pose": list(self.tag_pose)},
            "face_colour_rgb": list(self.face_colour_rgb),
        }


def _number(value: Any, where: str, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ShapeError(f"{where}: expected a finite number, got {value!r}")
    if positive and value <= 0:
        raise ShapeError(f"{where}: must be > 0, got {value!r}")
    return float(value)


def shape_from_dict(data: Mapping[str, Any], origin: str = "<shape>") -> Shape:
    """Validate a JSON mapping (format in the module doc) and build a `Shape`.

    ``origin`` (a file name) prefixes every error message. Raises `ShapeError`.
    """
    if not isinstance(data, Mapping):
        raise ShapeError(f"{origin}: a shape must be a JSON object")
    known = {"name", "description", "source", "vertices", "mass", "tag", "face_colour_rgb"}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ShapeError(f"{origin}: unknown field(s) {', '.join(unknown)}")
    for key in ("name", "vertices", "mass", "tag", "face_colour_rgb"):
        if key not in data:
            raise ShapeError(f"{origin}: missing field '{key}'")
    name = data["name"]
    if not isinstance(name, str) or not _NAME_RE.match(name):
        raise ShapeError(f"{origin}: field 'name' must match [a-z0-9_]+, got {name!r}")
    try:
        polygon = ConvexPolygon.from_vertices(data["vertices"], name=f"{origin}: vertices")
    except ModelError as exc:
        raise ShapeError(str(exc)) from None
    mass = _number(data["mass"], f"{origin}: field 'mass'", positive=True)
    tag = data["tag"]
    if not isinstance(tag, Mapping):
        raise ShapeError(f"{origin}: field 'tag' must be an object")
    for key in ("id", "size", "pose"):
        if key not in tag:
            raise ShapeError(f"{origin}: missing field 'tag.{key}'")
    tag_id = tag["id"]
    if isinstance(tag_id, bool) or not isinstance(tag_id, int) or not 0 <= tag_id <= 586:
        raise ShapeError(f"{origin}: field 'tag.id' must be a tag36h11 id 0..586, got "
                         f"{tag_id!r}")
    family = tag.get("family", "tag36h11")
    if family != "tag36h11":
        raise ShapeError(f"{origin}: field 'tag.family' must be 'tag36h11', got {family!r}")
    tag_size = _number(tag["size"], f"{origin}: field 'tag.size'", positive=True)
    pose = tag["pose"]
    if not isinstance(pose, list | tuple) or len(pose) != 3:
        raise ShapeError(f"{origin}: field 'tag.pose' must be [x, y, theta]")
    px, py, pth = (_number(p, f"{origin}: field 'tag.pose'") for p in pose)
    off = polygon.centring_offset
    tag_pose = (px - float(off[0]), py - float(off[1]), float(wrap_angle(pth)))
    colour = data["face_colour_rgb"]
    if (not isinstance(colour, list | tuple) or len(colour) != 3
            or not all(isinstance(c, int) and not isinstance(c, bool) and 0 <= c <= 255
                       for c in colour)):
        raise ShapeError(f"{origin}: field 'face_colour_rgb' must be [r, g, b] integers "
                         f"0..255, got {colour!r}")
    shape = Shape(
        name=name, polygon=polygon, mass=mass, tag_id=tag_id, tag_size=tag_size,
        tag_pose=tag_pose, face_colour_rgb=(colour[0], colour[1], colour[2]),
        tag_family=family, description=str(data.get("description", "")),
        source=str(data.get("source", "")),
    )
    corners = shape.tag_corners(quiet_zone=True)
    if not np.all(polygon.contains(corners, margin=QUIET_MARGIN)):
        raise ShapeError(f"{origin}: the tag (size {tag_size} m, with its white quiet zone and "
                         f"{QUIET_MARGIN} m margin) does not fit inside the face")
    return shape
