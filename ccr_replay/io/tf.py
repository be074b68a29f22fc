"""Static transform graph: 4×4 homogeneous transforms between named frames.

`T_a←b` maps coordinates in frame b to frame a. A TF edge parent→child with translation t and
rotation q (xyzw) is `T_parent←child` (the child's pose in the parent), as in ROS.
"""

from __future__ import annotations

from collections import deque

import numpy as np

__all__ = ["StaticTF", "invert", "make_transform", "quat_to_matrix"]


def quat_to_matrix(q) -> np.ndarray:
    """Rotation matrices from quaternions xyzw, shape (..., 4) → (..., 3, 3); normalised.

    A zero quaternion (unset) is read as the identity.
    """
    q = np.asarray(q, dtype=float)
    flat = q.reshape(-1, 4).copy()
    norm = np.linalg.norm(flat, axis=1)
    flat[norm == 0] = (0.0, 0.0, 0.0, 1.0)
    x, y, z, w = (flat / np.linalg.norm(flat, axis=1, keepdims=True)).T
    out = np.empty((flat.shape[0], 3, 3))
    out[:, 0, 0] = 1 - 2 * (y * y + z * z)
    out[:, 0, 1] = 2 * (x * y - z * w)
    out[:, 0, 2] = 2 * (x * z + y * w)
    out[:, 1, 0] = 2 * (x * y + z * w)
    out[:, 1, 1] = 1 - 2 * (x * x + z * z)
    out[:, 1, 2] = 2 * (y * z - x * w)
    out[:, 2, 0] = 2 * (x * z - y * w)
    out[:, 2, 1] = 2 * (y * z + x * w)
    out[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return out.reshape(*q.shape[:-1], 3, 3)


def make_transform(translation=(0.0, 0.0, 0.0), rotation=(0.0, 0.0, 0.0, 1.0)) -> np.ndarray:
    """4×4 `T_parent←child` from a translation [m] and a quaternion xyzw."""
    T = np.eye(4)
    T[:3, :3] = quat_to_matrix(rotation)
    T[:3, 3] = np.asarray(translation, dtype=float)
    return T


def invert(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid 4×4 transform."""
    R, t = T[:3, :3], T[:3, 3]
    out = np.eye(4)
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ t
    return out


class StaticTF:
    """An undirected graph of static transforms; `lookup(target, source)` → `T_target←source`."""

    def __init__(self) -> None:
        self._edges: dict[str, dict[str, np.ndarray]] = {}

    def add(self, parent: str, child: str, T_parent_child: np.ndarray) -> None:
        """Add the edge parent→child (and its inverse)."""
        parent, child = parent.lstrip("/"), child.lstrip("/")
        self._edges.setdefault(parent, {})[child] = T_parent_child
        self._edges.setdefault(child, {})[parent] = invert(T_parent_child)

    def has_edge(self, parent: str, child: str) -> bool:
        """Whether parent→child (either direction) is known."""
        return child.lstrip("/") in self._edges.get(parent.lstrip("/"), {})

    @property
    def frames(self) -> list[str]:
        """Every frame name seen."""
        return sorted(self._edges)

    def edges(self) -> list[tuple[str, str, np.ndarray]]:
        """Every (parent, child, T) once (as added or its inverse)."""
        seen, out = set(), []
        for a, nbrs in self._edges.items():
            for b, T in nbrs.items():
                if (b, a) not in seen:
                    seen.add((a, b))
                    out.append((a, b, T))
        return out

    def lookup(self, target: str, source: str) -> np.ndarray | None:
        """`T_target←source` through the graph (breadth first), or None if not connected."""
        target, source = target.lstrip("/"), source.lstrip("/")
        if target == source:
            return np.eye(4)
        if target not in self._edges or source not in self._edges:
            return None
        prev: dict[str, str] = {target: target}
        queue = deque([target])
        while queue:
            a = queue.popleft()
            for b in self._edges[a]:
                if b not in prev:
                    prev[b] = a
                    queue.append(b)
        if source not in prev:
            return None
        T = np.eye(4)
        node = source
        chain = []
        while node != target:
            chain.append((prev[node], node))
            node = prev[node]
        for a, b in reversed(chain):
            T = T @ self._edges[a][b]
        return T
