"""Field access that works on ROS 2, ROS 1 and json-decoded messages alike."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["array", "field", "quat", "stamp_seconds", "vec3"]


def field(msg: Any, name: str, default: Any = None) -> Any:
    """`msg.name`, trying the ROS 1 upper-case spelling (CameraInfo `K`, `D`, `P`) too."""
    if hasattr(msg, name):
        return getattr(msg, name)
    up = name.upper()
    if hasattr(msg, up):
        return getattr(msg, up)
    return default


def stamp_seconds(msg: Any) -> float | None:
    """Header stamp [s] of a message with a `header`, None when it has none."""
    header = getattr(msg, "header", None)
    if header is None:
        return None
    st = getattr(header, "stamp", None)
    if st is None:
        return None
    sec = getattr(st, "sec", None)
    if sec is None:
        sec = getattr(st, "secs", 0)
    nsec = getattr(st, "nanosec", None)
    if nsec is None:
        nsec = getattr(st, "nsecs", 0)
    return float(sec) + float(nsec) * 1e-9


def vec3(v: Any) -> tuple[float, float, float]:
    """(x, y, z) of a Vector3/Point."""
    return float(v.x), float(v.y), float(v.z)


def quat(q: Any) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a Quaternion."""
    return float(q.x), float(q.y), float(q.z), float(q.w)


def array(v: Any, dtype=float) -> np.ndarray:
    """A numeric sequence field as a numpy array."""
    return np.asarray(v if v is not None else [], dtype=dtype)
