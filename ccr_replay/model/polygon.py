"""Convex polygons in the object frame (thesis §2.1.3).

The object is a convex polygon with vertices v_i listed counter-clockwise, in the object frame
whose origin is the polygon's area centroid. Face i runs from v_i to v_{i+1}; its outward
normal is n̂_i = (cos φ_i, sin φ_i) and its offset d_i = n̂_i · v_i (the distance from the
origin to the face line, > 0 for a polygon around its centroid). Lengths in metres, angles in
radians.

Validation (`ConvexPolygon.from_vertices`), documented behaviour:
- a clockwise list is **fixed** (reversed to CCW, keeping the first vertex first);
- with ``recentre=True`` (default) the vertices are shifted so that the area centroid is the
  origin (the applied shift is returned by `ConvexPolygon.centring_offset`);
- fewer than 3 vertices, non-finite values, repeated (closer than ``tol``) or collinear
  (zero-angle corner) vertices, zero area, or a non-convex list are **refused** with a
  `ModelError` that names the offending vertex.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ccr_replay.model.errors import ModelError
from ccr_replay.model.se2 import transform_points, wrap_angle

__all__ = ["ConvexPolygon", "polygon_area_centroid", "regular_polygon"]

# Geometric tolerance [m]: vertices closer than this are "repeated"; a corner whose
# cross product (normalised by both edge lengths) is below _COLLINEAR_SIN is "collinear".
_DEFAULT_TOL = 1e-6
_COLLINEAR_SIN = 1e-6


def polygon_area_centroid(vertices: ArrayLike) -> tuple[float, NDArray[np.float64]]:
    """Signed area [m²] (> 0 for CCW) and area centroid [m] of a simple polygon (shoelace)."""
    v = np.asarray(vertices, dtype=float)
    x, y = v[:, 0], v[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cr = x * yn - xn * y
    area = 0.5 * float(cr.sum())
    if area == 0.0:
        return 0.0, v.mean(axis=0)
    cx = float(((x + xn) * cr).sum()) / (6.0 * area)
    cy = float(((y + yn) * cr).sum()) / (6.0 * area)
    return area, np.array([cx, cy])


@dataclass(frozen=True, eq=False)
class ConvexPolygon:
    """A validated convex polygon, vertices CCW (N, 2) [m] in the object frame.

    Build it with `from_vertices` (which validates); the constructor trusts its input.
    """

    vertices: NDArray[np.float64]
    centring_offset: NDArray[np.float64] = field(default_factory=lambda: np.zeros(2))

    def __post_init__(self) -> None:
        v = np.array(self.vertices, dtype=float)
        v.setflags(write=False)
        off = np.array(self.centring_offset, dtype=float)
        off.setflags(write=False)
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "centring_offset", off)

    @classmethod
    def from_vertices(
        cls, vertices: ArrayLike, recentre: bool = True, tol: float = _DEFAULT_TOL,
        name: str = "polygon",
    ) -> ConvexPolygon:
        """Validate a vertex list and build the polygon (see the module doc for the rules).

        ``name`` prefixes error messages (e.g. the shape file). With ``recentre`` the origin is
        moved to the area centroid: ``vertices_new = vertices − centring_offset``.
        """
        try:
            v = np.array(vertices, dtype=float)
        except (TypeError, ValueError):
            raise ModelError(f"{name}: vertices must be a list of [x, y] numbers") from None
        if v.ndim != 2 or v.shape[1] != 2:
            raise ModelError(f"{name}: vertices must be a list of [x, y] pairs, got shape "
                             f"{v.shape}")
        n = v.shape[0]
        if n < 3:
            raise ModelError(f"{name}: a polygon needs at least 3 vertices, got {n}")
        if not np.all(np.isfinite(v)):
            raise ModelError(f"{name}: vertices contain NaN or infinite values")
        for i in range(n):
            j = (i + 1) % n
            if np.linalg.norm(v[j] - v[i]) < tol:
                raise ModelError(f"{name}: vertices {i} and {j} are repeated "
                                 f"({v[i].tolist()})")
        area, _ = polygon_area_centroid(v)
        if abs(area) < tol**2:
            raise ModelError(f"{name}: degenerate polygon (zero area)")
        if area < 0.0:  # clockwise: fix by reversing, keeping vertex 0 first
            v = np.vstack([v[:1], v[:0:-1]])
        e = np.roll(v, -1, axis=0) - v
        lengths = np.linalg.norm(e, axis=1)
        e_prev = np.roll(e, 1, axis=0)
        l_prev = np.roll(lengths, 1)
        turn = (e_prev[:, 0] * e[:, 1] - e_prev[:, 1] * e[:, 0]) / (l_prev * lengths)
        for i in range(n):
            if abs(turn[i]) < _COLLINEAR_SIN:
                raise ModelError(f"{name}: vertex {i} {v[i].tolist()} is collinear with its "
                                 "neighbours (degenerate corner)")
            if turn[i] < 0.0:
                raise ModelError(f"{name}: polygon is not convex at vertex {i} "
                                 f"{v[i].tolist()}")
        # A convex polygon turns once: the sum of exterior angles is 2π (rejects star shapes).
        ext = np.arctan2(turn, (e_prev * e).sum(axis=1) / (l_prev * lengths))
        if abs(ext.sum() - 2.0 * np.pi) > 1e-6:
            raise ModelError(f"{name}: polygon is self-intersecting (winds more than once)")
        offset = np.zeros(2)
        if recentre:
            _, c = polygon_area_centroid(v)
            offset = c
            v = v - c
        return cls(vertices=v, centring_offset=offset)

    # ---- basic properties -------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of vertices (= number of faces)."""
        return int(self.vertices.shape[0])

    @property
    def edges(self) -> NDArray[np.float64]:
        """Edge vectors v_{i+1} − v_i (N, 2) [m]."""
        return np.roll(self.vertices, -1, axis=0) - self.vertices

    @property
    def face_lengths(self) -> NDArray[np.float64]:
        """Face lengths |v_{i+1} − v_i| (N,) [m]."""
        return np.linalg.norm(self.edges, axis=1)

    @property
    def normals(self) -> NDArray[np.float64]:
        """Outward unit face normals n̂_i (N, 2), object frame (edge rotated by −90°)."""
        e = self.edges / self.face_lengths[:, None]
        return np.stack([e[:, 1], -e[:, 0]], axis=1)

    @property
    def phi(self) -> NDArray[np.float64]:
        """Face normal angles φ_i (N,) [rad] in (−π, π], n̂_i = (cos φ_i, sin φ_i)."""
        nrm = self.normals
        return np.asarray(wrap_angle(np.arctan2(nrm[:, 1], nrm[:, 0])), dtype=float)

    @property
    def d(self) -> NDArray[np.float64]:
        """Face offsets d_i = n̂_i · v_i (N,) [m]."""
        return np.einsum("ij,ij->i", self.normals, self.vertices)

    @property
    def area(self) -> float:
        """Area [m²]."""
        return polygon_area_centroid(self.vertices)[0]

    @property
    def centroid(self) -> NDArray[np.float64]:
        """Area centroid in the object frame [m] (≈ 0 for a recentred polygon)."""
        return polygon_area_centroid(self.vertices)[1]

    @property
    def perimeter(self) -> float:
        """Perimeter [m]."""
        return float(self.face_lengths.sum())

    def face(self, i: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The endpoints (v_i, v_{i+1}) of face i in the object frame [m]."""
        i %= self.n
        return self.vertices[i].copy(), self.vertices[(i + 1) % self.n].copy()

    def world_vertices(self, pose: ArrayLike) -> NDArray[np.float64]:
        """Vertices (N, 2) [m] in P for the object pose (x_o, y_o, θ_o)."""
        return transform_points(pose, self.vertices)

    def contains(self, points: ArrayLike, margin: float = 0.0) -> NDArray[np.bool_]:
        """Whether object-frame points (…, 2) lie inside, at least ``margin`` [m] from faces."""
        p = np.asarray(points, dtype=float)
        dist = p @ self.normals.T - self.d  # signed distance to each face line, < 0 inside
        return np.all(dist <= -margin, axis=-1)

    def face_most_opposite(self, direction: ArrayLike) -> int:
        """Index of the face whose outward normal is most opposite a unit ``direction``
        (object frame), e.g. the face touched by a palm whose normal n̂_h points into it."""
        return int(np.argmin(self.normals @ np.asarray(direction, dtype=float)))

    def lowest_vertices(self, theta_o: float, k: int = 1) -> NDArray[np.int64]:
        """Indices of the ``k`` lowest vertices (smallest y in P) at orientation θ_o."""
        y = self.world_vertices((0.0, 0.0, theta_o))[:, 1]
        return np.argsort(y, kind="stable")[:k]

    def to_list(self) -> list[list[float]]:
        """Vertices as a JSON-friendly list of [x, y]."""
        return self.vertices.tolist()


def regular_polygon(n: int, side: float, rotation: float = 0.0) -> ConvexPolygon:
    """A regular n-gon with the given side length [m], centred on its centroid.

    With ``rotation = 0`` face 0 is at the bottom (outward normal −y, φ_0 = −π/2), so the
    polygon rests flat on face 0 at θ_o = 0. ``rotation`` [rad] turns it CCW.
    """
    if n < 3 or not side > 0:
        raise ModelError(f"regular_polygon: need n ≥ 3 and side > 0, got n={n}, side={side}")
    r = side / (2.0 * np.sin(np.pi / n))  # circumradius
    # Vertex 0 at the bottom-left so that face 0 (v0→v1) is horizontal at the bottom.
    start = -np.pi / 2 - np.pi / n + rotation
    ang = start + 2.0 * np.pi * np.arange(n) / n
    return ConvexPolygon.from_vertices(np.stack([r * np.cos(ang), r * np.sin(ang)], axis=1))
