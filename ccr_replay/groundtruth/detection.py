"""AprilTag (tag36h11) detection with two backends, normalised to one corner convention.

Normalised convention (every `TagDetection` of this package):

* **Pixel coordinates**: OpenCV/ROS — integer coordinates are pixel centres, (0, 0) is the
  centre of the top-left pixel. The AprilTag algorithm (pupil-apriltags, and OpenCV's
  `CORNER_REFINE_APRILTAG`, which runs the same quad fitting) reports coordinates whose integer
  values are pixel *corners*, i.e. +0.5 px relative to ours: we subtract 0.5. Measured on exact
  synthetic frames (`synthetic.render_tags`, 20 random poses, 640x480): raw bias +0.45 px
  (OpenCV, apriltag refinement) and +0.50 px (pupil); after the shift both are within 0.05 px
  of the truth on average. OpenCV's other refinement methods already use pixel centres.
* **Corner order**: the four corners of the black square in the *official* AprilTag tag frame
  (x to the right and y up of the upright tag image as published by the AprilTag project;
  tag size s = side of the black square): index 0 = (−s/2, −s/2) bottom-left, 1 = (+s/2, −s/2)
  bottom-right, 2 = (+s/2, +s/2) top-right, 3 = (−s/2, +s/2) top-left — counter-clockwise in the
  tag frame. This is pupil-apriltags' own order ("lb, rb, rt, lt").
* OpenCV returns corners clockwise from the top-left of *its own* marker image
  (`cv2.aruco.generateImageMarker`), and that image is the official tag rotated by a multiple of
  90° that depends on the OpenCV version (180° in 4.x; DESIGN §12 says fixed in 5.x, but the
  installed opencv-python 5.1.0 still generates the 180°-rotated image). We do not trust the
  version number: `opencv_rotation_steps()` compares OpenCV's generated image of tag 0 with the
  official bit pattern of tag 0 (tag36h11 codeword 0x0000000d7e00984b and the AprilTag 3
  bit layout, public facts of the AprilTag family) and the corners are re-indexed accordingly.

`corner_frame="opencv-texture"` (the default, see `DetectorParams`) instead names the corners in
the frame of the upright image of the installed OpenCV's `generateImageMarker` (scenes whose tag
textures were made with it and placed as if that image were upright: our simulator). The
corner order and pixel convention stay the same; only which printed corner is "bottom-left"
changes.
"""

from __future__ import annotations

import atexit
import functools
from dataclasses import dataclass
from typing import Any, Literal, Protocol

import cv2
import numpy as np

from ccr_replay.groundtruth.errors import GroundTruthError

__all__ = [
    "DetectorParams",
    "TagDetection",
    "TagDetector",
    "make_detector",
    "official_tag_bits",
    "opencv_rotation_steps",
]

Backend = Literal["opencv", "pupil"]

# tag36h11, tag id 0 codeword (AprilTag family definition, a published constant).
_TAG36H11_ID0 = 0x0000000D7E00984B
# AprilTag 3 bit layout of tag36h11: the first quadrant's 9 cells (x, y) inside the border,
# image axes (x right, y down), cells 0..7 with the black border at 0 and 7; the other three
# quadrants follow by successive 90° rotations (x, y) -> (7 - y, x).
_QUADRANT = ((1, 1), (2, 1), (3, 1), (4, 1), (5, 1), (2, 2), (3, 2), (4, 2), (3, 3))


@dataclass(frozen=True)
class DetectorParams:
    """Tag-detection parameters (part of the detection-cache key).

    Attributes:
        backend: "opencv" (cv2.aruco.ArucoDetector, DICT_APRILTAG_36h11; default) or "pupil"
            (pupil_apriltags.Detector, tag36h11).
        opencv_corner_refine: OpenCV corner refinement; "apriltag" (CORNER_REFINE_APRILTAG,
            default, median corner error 0.10 px on synthetic frames), "subpix", "contour", "none".
        opencv_quad_decimate: OpenCV `aprilTagQuadDecimate` (0 = none; 2 is ~4x faster but
            measured 3x less accurate, 0.29 px median).
        pupil_quad_decimate: pupil `quad_decimate` (2.0: median corner error 0.045 px measured,
            same as 1.0 and ~3x faster).
        pupil_quad_sigma: pupil `quad_sigma` [px] (Gaussian blur before quad detection).
        pupil_decode_sharpening: pupil `decode_sharpening`.
        max_hamming: reject pupil decodes with more corrected bits than this.
        roi_tracking: OpenCV only — detect in a crop around the previous frame's tags (all
            of them, grown by `roi_margin` × their extent, at least 24 px), with a full-frame
            detection every `roi_full_every` frames and whenever the crop finds fewer tags
            than the last full frame. Measured on the fixture: 21 → 5.3 ms per 640x480 frame
            in the crop (benchmarks/bench_groundtruth.py reports the mix).
        roi_margin: crop growth, as a fraction of the tags' bounding-box size.
        roi_full_every: frames between forced full-frame detections.
        corner_frame: "opencv-texture" (default: the frame of the upright
            `cv2.aruco.generateImageMarker` image, which is how our simulator textures its tags —
            checked on the fixture logs: θ_o is off by 180° with "official") or "official"
            (tags printed from the AprilTag project's images, e.g. the pbal set-up; the CLI's
            `--tag-frame auto` picks it for non-sim profiles).
    """

    backend: Backend = "opencv"
    opencv_corner_refine: Literal["apriltag", "subpix", "contour", "none"] = "apriltag"
    opencv_quad_decimate: float = 0.0
    pupil_quad_decimate: float = 2.0
    pupil_quad_sigma: float = 0.0
    pupil_decode_sharpening: float = 0.25
    max_hamming: int = 1
    roi_tracking: bool = True
    roi_margin: float = 0.6
    roi_full_every: int = 15
    corner_frame: Literal["official", "opencv-texture"] = "opencv-texture"


@dataclass(frozen=True)
class TagDetection:
    """One detected tag in one frame.

    Attributes:
        tag_id: tag36h11 id.
        corners: (4, 2) float64 [px], normalised order and pixel convention (module docstring),
            distorted image coordinates (as seen in the image, not undistorted).
        backend: which backend produced it ("opencv", "pupil" or "recorded").
        quality: backend's confidence (pupil decision margin; OpenCV: NaN).
    """

    tag_id: int
    corners: np.ndarray
    backend: str
    quality: float = float("nan")


class TagDetector(Protocol):
    """Something that finds tags in an image."""

    params: DetectorParams

    def detect(self, image: np.ndarray) -> list[TagDetection]:
        """Detect tags in a BGR or grey uint8 image."""
        ...


def official_tag_bits(code: int = _TAG36H11_ID0) -> np.ndarray:
    """8x8 uint8 image (0 black, 255 white) of a tag36h11 codeword in the official orientation."""
    layout = []
    for r in range(4):
        for x, y in _QUADRANT:
            for _ in range(r):
                x, y = 7 - y, x
            layout.append((x, y))
    bits = np.zeros((8, 8), np.uint8)
    for i, (x, y) in enumerate(layout):
        if (code >> (35 - i)) & 1:
            bits[y, x] = 255
    return bits


@functools.cache
def opencv_rotation_steps() -> int:
    """k such that np.rot90(OpenCV's generated tag image, k) is the official tag image.

    Measured at run time on tag 0 (not guessed from the OpenCV version); 2 on OpenCV 4.x.
    """
    dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
    img = cv2.aruco.generateImageMarker(dictionary, 0, 8, borderBits=1)
    official = official_tag_bits()
    for k in range(4):
        if np.array_equal(np.rot90(img, k), official):
            return k
    raise GroundTruthError(  # pragma: no cover - would mean a broken OpenCV dictionary
        "OpenCV DICT_APRILTAG_36h11 tag 0 matches no rotation of the official tag36h11 tag 0"
    )


def _gray(image: np.ndarray) -> np.ndarray:
    img = np.asarray(image)
    if img.ndim == 3:
        img = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    if img.dtype != np.uint8:
        raise GroundTruthError(f"tag detection needs a uint8 image, got dtype {img.dtype}")
    return np.ascontiguousarray(img)


_REFINE = {
    "apriltag": cv2.aruco.CORNER_REFINE_APRILTAG,
    "subpix": cv2.aruco.CORNER_REFINE_SUBPIX,
    "contour": cv2.aruco.CORNER_REFINE_CONTOUR,
    "none": cv2.aruco.CORNER_REFINE_NONE,
}


class _OpenCVDetector:
    def __init__(self, params: DetectorParams) -> None:
        self.params = params
        p = cv2.aruco.DetectorParameters()
        p.cornerRefinementMethod = _REFINE[params.opencv_corner_refine]
        p.aprilTagQuadDecimate = float(params.opencv_quad_decimate)
        dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
        self._det = cv2.aruco.ArucoDetector(dictionary, p)
        # AprilTag quad fitting reports pixel-corner coordinates (+0.5 px), others pixel centres.
        self._shift = 0.5 if params.opencv_corner_refine == "apriltag" else 0.0
        # reversed OpenCV order = CCW from OpenCV-image bottom-left; roll to the wanted frame
        self._roll = opencv_rotation_steps() if params.corner_frame == "official" else 0

    def detect(self, image: np.ndarray) -> list[TagDetection]:
        corners, ids, _ = self._det.detectMarkers(_gray(image))
        out: list[TagDetection] = []
        if ids is None:
            return out
        for c, i in zip(corners, np.asarray(ids).ravel(), strict=True):
            pts = np.asarray(c, dtype=np.float64).reshape(4, 2)[::-1]
            pts = np.roll(pts, self._roll, axis=0) - self._shift
            out.append(TagDetection(int(i), np.ascontiguousarray(pts), "opencv"))
        return out


# pupil-apriltags 1.0.4's Detector.__del__ frees the tag family before the detector, whose
# destruction then reads the freed family: a use-after-free that segfaults now and then when a
# Detector is garbage-collected (seen in our test runs). So we create one Detector per setting,
# keep it for the whole process, and disarm the destructor at exit (the OS frees the memory).
_PUPIL_DETECTORS: dict[tuple[float, float, float], Any] = {}


def _disarm_pupil_detectors() -> None:
    for det in _PUPIL_DETECTORS.values():
        det.tag_detector_ptr = None  # __del__ then does nothing


def _pupil_detector(params: DetectorParams) -> Any:
    import pupil_apriltags

    key = (float(params.pupil_quad_decimate), float(params.pupil_quad_sigma),
           float(params.pupil_decode_sharpening))
    det = _PUPIL_DETECTORS.get(key)
    if det is None:
        if not _PUPIL_DETECTORS:
            atexit.register(_disarm_pupil_detectors)
        det = pupil_apriltags.Detector(
            families="tag36h11", nthreads=1, quad_decimate=key[0], quad_sigma=key[1],
            refine_edges=1, decode_sharpening=key[2],
        )
        _PUPIL_DETECTORS[key] = det
    return det


class _PupilDetector:
    def __init__(self, params: DetectorParams) -> None:
        self.params = params
        self._det = _pupil_detector(params)
        # pupil is in the official frame; the OpenCV-texture frame is rotated back by -k
        self._roll = 0 if params.corner_frame == "official" else -opencv_rotation_steps()

    def detect(self, image: np.ndarray) -> list[TagDetection]:
        out: list[TagDetection] = []
        for d in self._det.detect(_gray(image)):
            if d.hamming > self.params.max_hamming:
                continue
            pts = np.roll(np.asarray(d.corners, dtype=np.float64).reshape(4, 2), self._roll, 0)
            out.append(
                TagDetection(int(d.tag_id), pts - 0.5, "pupil", float(d.decision_margin))
            )
        return out


class _RoiTracker:
    """Detect in a crop around the previous frame's tags; full frame now and then."""

    def __init__(self, inner: _OpenCVDetector, params: DetectorParams) -> None:
        self.params = params
        self._inner = inner
        self._box: tuple[int, int, int, int] | None = None
        self._since_full = 0
        self._full_count = 0
        self.full_frames = 0
        self.roi_frames = 0

    def _update_box(self, dets: list[TagDetection], shape: tuple[int, ...]) -> None:
        if not dets:
            self._box = None
            return
        pts = np.vstack([d.corners for d in dets])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        grow = np.maximum(self.params.roi_margin * (hi - lo), 24.0)
        x0, y0 = np.floor(lo - grow).astype(int)
        x1, y1 = np.ceil(hi + grow).astype(int)
        h, w = shape[:2]
        self._box = (max(x0, 0), max(y0, 0), min(x1, w), min(y1, h))

    def _full(self, gray: np.ndarray) -> list[TagDetection]:
        dets = self._inner.detect(gray)
        self.full_frames += 1
        self._since_full = 0
        self._full_count = len(dets)
        self._update_box(dets, gray.shape)
        return dets

    def detect(self, image: np.ndarray) -> list[TagDetection]:
        gray = _gray(image)
        self._since_full += 1
        if self._box is None or self._since_full >= self.params.roi_full_every:
            return self._full(gray)
        x0, y0, x1, y1 = self._box
        crop = np.ascontiguousarray(gray[y0:y1, x0:x1])
        dets = [TagDetection(d.tag_id, np.add(d.corners, (x0, y0)), d.backend, d.quality)
                for d in self._inner.detect(crop)]
        if len(dets) < self._full_count:
            return self._full(gray)
        self.roi_frames += 1
        self._update_box(dets, gray.shape)
        return dets


def make_detector(params: DetectorParams | None = None) -> TagDetector:
    """The detector of `params.backend` (default OpenCV, with ROI tracking)."""
    params = params or DetectorParams()
    if params.backend == "opencv":
        det = _OpenCVDetector(params)
        return _RoiTracker(det, params) if params.roi_tracking else det
    if params.backend == "pupil":
        return _PupilDetector(params)
    raise GroundTruthError(f"unknown tag-detection backend {params.backend!r} (opencv, pupil)")
