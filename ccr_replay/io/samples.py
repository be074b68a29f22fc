"""The planar stream's sample types (DESIGN §2): small frozen dataclasses, SI units, frame P.

Times `t` are float seconds of the chosen clock (header stamp or log time). Angles in rad,
CCW-positive, wrapped to (−π, π].
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "CameraFrame",
    "CameraInfo",
    "CommandSample",
    "OracleSample",
    "PoseSample",
    "WrenchSample",
]


@dataclass(frozen=True)
class PoseSample:
    """Hand (palm contact-face centre, TCP) pose in P: `x_h`, `y_h` [m], `theta_h` [rad]."""

    t: float
    x_h: float
    y_h: float
    theta_h: float


@dataclass(frozen=True)
class WrenchSample:
    """Wrench exerted by the hand on the object, in P, torque about the TCP.

    `f_x`, `f_y` [N] in P; `tau` [N m] about z_P; `f_normal` = F·n̂_h (≥ 0 pressing) and
    `f_tangent` = F·t̂_h [N] (DESIGN §2).
    """

    t: float
    f_x: float
    f_y: float
    tau: float
    f_normal: float
    f_tangent: float


@dataclass(frozen=True)
class CameraInfo:
    """Camera intrinsics from a CameraInfo message: image size [px], `K` (3×3), `D`
    (distortion coefficients, model `distortion_model`), `P` (3×4 projection), optical
    `frame_id`."""

    width: int
    height: int
    K: np.ndarray
    D: np.ndarray
    P: np.ndarray
    frame_id: str
    distortion_model: str = "plumb_bob"


@dataclass(frozen=True)
class CameraFrame:
    """One camera frame; the pixels are decoded only when `image()` is called.

    `index` counts frames from 0 in stream order; `t` [s]; `encoding` is the Image encoding
    (bgr8, rgb8, mono8) or the CompressedImage format (jpeg, png).
    """

    index: int
    t: float
    encoding: str
    frame_id: str
    _decode: Callable[[], np.ndarray] = field(repr=False, compare=False)

    def image(self) -> np.ndarray:
        """The frame as a BGR uint8 array of shape (height, width, 3)."""
        return self._decode()


@dataclass(frozen=True)
class CommandSample:
    """One PrimitiveCommand event (see `PrimitiveCommand.msg`): increments in rad and m,
    `duration` [s]."""

    t: float
    index: int
    primitive: str
    event: str
    delta_theta_o: float
    delta_s_ground: float
    delta_s_hand: float
    duration: float


@dataclass(frozen=True)
class OracleSample:
    """The simulator's true state at `t` (validation only): the SimState fields as a mapping
    (same names and units as `SimState.msg`, contacts flattened as in `PlanarLog.oracle()`)."""

    t: float
    values: dict[str, Any]
