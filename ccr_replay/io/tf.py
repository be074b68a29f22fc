"""Static transform graph: 4×4 homogeneous transforms between named frames.

`T_a←b` maps coordinates in frame b to frame a. A TF edge parent→child with translation t and
rotation q (xyzw) is `T_parent←child` (the child's pose in the parent), as in ROS.
"""

from __future__ import annotations

from collections import deque

import numpy as np

# the rotation / transform helpers are the model's (one implementation); re-exported here
from ccr_replay.model.rotation import invert_transform as invert
from ccr_replay.model.rotation import make_transform, quat_to_matrix

__all__ = ["StaticTF", "invert", "make_transform", "quat_to_matrix"]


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
