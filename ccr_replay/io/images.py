"""Lazy decoding of Image (bgr8, rgb8, mono8, bgra8, rgba8) and CompressedImage (jpeg, png)
messages into BGR uint8 arrays."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ccr_replay.io.errors import LogError

__all__ = ["image_decoder"]

_CHANNELS = {"bgr8": 3, "rgb8": 3, "mono8": 1, "8uc1": 1, "8uc3": 3, "bgra8": 4, "rgba8": 4}


def image_decoder(msg: Any, msgtype: str, topic: str) -> tuple[str, Callable[[], np.ndarray]]:
    """(encoding, decode) for one image message; `decode()` returns BGR uint8 (H, W, 3).

    The message's pixel buffer is kept (no copy of the pixels until decode is called).
    """
    import cv2  # imported on first use: the CLI should not pay for it when no frame is read

    if msgtype.endswith("CompressedImage"):
        fmt = str(msg.format)
        data = np.asarray(msg.data, dtype=np.uint8)

        def decode_compressed() -> np.ndarray:
            img = cv2.imdecode(data, cv2.IMREAD_COLOR)
            if img is None:
                raise LogError(f"topic '{topic}': cannot decode CompressedImage ({fmt!r})")
            return img

        label = "png" if "png" in fmt.lower() else "jpeg" if "jp" in fmt.lower() else fmt
        return label, decode_compressed
    enc = str(msg.encoding).lower()
    if enc not in _CHANNELS:
        raise LogError(
            f"topic '{topic}': unsupported Image encoding '{msg.encoding}' "
            "(bgr8, rgb8, mono8, bgra8, rgba8)"
        )
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    ch = _CHANNELS[enc]
    data = np.asarray(msg.data, dtype=np.uint8)
    if step < w * ch or data.size < h * step:
        raise LogError(f"topic '{topic}': Image data too short for {w}x{h} {enc}")

    def decode_raw() -> np.ndarray:
        rows = data[: h * step].reshape(h, step)[:, : w * ch]
        img = rows.reshape(h, w, ch) if ch > 1 else rows.reshape(h, w)
        if enc in ("bgr8", "8uc3"):
            return np.ascontiguousarray(img)
        if enc == "rgb8":
            return np.ascontiguousarray(img[..., ::-1])
        if enc in ("mono8", "8uc1"):
            return cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
        if enc == "bgra8":
            return cv2.cvtColor(img, cv2.COLOR_BGRA2BGR)
        return cv2.cvtColor(img, cv2.COLOR_RGBA2BGR)

    return enc, decode_raw
