"""Camera extrinsics from the palm tag seen by the camera against the logged hand poses.

Every frame in which the palm tag (id 10, 42 mm in the simulator, DESIGN §4) is detected gives
four 2D–3D correspondences: the detected corners (pixels) and the corners' positions in P,
predicted from the logged hand pose (interpolated to the frame time) and the palm tag's known
pose on the palm. All of them go into one RANSAC PnP (outlier rejection: mis-synchronised or
mis-detected frames), refined by Levenberg–Marquardt on the inliers → T_cam←P, inverted to
T_P←camera_optical. The palm tag's in-plane rotation convention is not assumed: the four cyclic
corner orders (0°, 90°, 180°, 270°) are tried and the one with the most inliers is kept.

Residuals: reprojection [px] and, on the palm-tag plane, the distance between each corner's
back-projected ray hit and its predicted position [mm] — for the calibrated and for the initial
(e.g. /tf_static) extrinsics.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ccr_replay.groundtruth.camera import CameraModel, invert_transform
from ccr_replay.groundtruth.detection import TagDetection
from ccr_replay.groundtruth.errors import CalibrationError
from ccr_replay.groundtruth.planar_pose import intersect_plane, tag_corner_layout
from ccr_replay.model import compose, interpolate_poses, transform_points
from ccr_replay.model.rotation import rotation_to_quaternion  # re-exported (old import path)

__all__ = [
    "CalibrationParams",
    "CalibrationResult",
    "calibrate_extrinsics",
    "extrinsics_residuals",
    "rotation_to_quaternion",
]


@dataclass(frozen=True)
class CalibrationParams:
    """Palm-tag geometry and fit settings.

    Defaults: the simulator's palm (ccr_replay/sim/scene.py): tag id 10, 42 mm black square,
    centred on the palm's back plate 0.042 m behind the contact face (0.01 m palm + 0.032 m),
    its outer surface 0.0308 m in front of the plane z_P = 0.

    Attributes:
        tag_id: palm tag id.
        tag_size: palm tag black-square side [m].
        tag_pose_in_hand: (x, y, θ) of the palm tag in the hand frame [m, m, rad]; hand frame:
            origin at the TCP, x = t̂_h, y = −n̂_h (away from the object).
        tag_z: z_P of the palm tag's surface [m].
        ransac_px: RANSAC inlier threshold [px] (corner noise ≈ 0.1 px; 2 px tolerates the
            hand-pose noise of ~0.1 mm ≈ 0.1 px and small time-sync errors).
        min_frames: fewer palm-tag frames than this is an error.
        corner_sigma_px: corner noise of the MAP refinement [px] (detector ~0.15 px and hand
            pose ~0.1 mm ≈ 0.1 px, measured on the fixtures: residual median 0.16 px).
        prior_rotation_deg, prior_translation_m: σ of the prior on the deviation from the
            initial (/tf_static) extrinsics, a typical hand–eye calibration's accuracy; 0 turns
            the prior off (pure reprojection fit). Without an initial guess there is no prior.
        hand_max_gap: longest hand-pose interval interpolated over [s].
    """

    tag_id: int = 10
    tag_size: float = 0.042
    tag_pose_in_hand: tuple[float, float, float] = (0.0, 0.042, 0.0)
    tag_z: float = 0.0308
    ransac_px: float = 2.0
    min_frames: int = 8
    hand_max_gap: float = 0.05
    corner_sigma_px: float = 0.2
    prior_rotation_deg: float = 0.5
    prior_translation_m: float = 0.005


@dataclass(frozen=True)
class CalibrationResult:
    """Calibrated extrinsics and residual statistics ({median, p95, max} dicts).

    Attributes:
        T_P_cam: 4x4 T_P←camera_optical.
        corner_shift: cyclic corner shift (quarter turns) of the palm tag that fitted best.
        frames: palm-tag frames with a hand pose; inlier_corners / corners: RANSAC inliers.
        residual_px, residual_mm: of the calibrated extrinsics on the inliers.
        initial_residual_px, initial_residual_mm: of the initial extrinsics (None if none).
    """

    T_P_cam: np.ndarray
    corner_shift: int
    frames: int
    corners: int
    inlier_corners: int
    residual_px: dict[str, float]
    residual_mm: dict[str, float]
    initial_residual_px: dict[str, float] | None
    initial_residual_mm: dict[str, float] | None


def _stats(x: np.ndarray) -> dict[str, float]:
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return {"median": float("nan"), "p95": float("nan"), "max": float("nan")}
    return {"median": float(np.median(x)), "p95": float(np.percentile(x, 95)),
            "max": float(np.max(x))}


def _correspondences(
    detections: list[tuple[float, TagDetection]],
    hand_t: np.ndarray,
    hand_poses: np.ndarray,
    p: CalibrationParams,
) -> tuple[np.ndarray, np.ndarray, int]:
    mine = [(t, d) for t, d in detections if d.tag_id == p.tag_id]
    if not mine:
        return np.zeros((0, 4, 3)), np.zeros((0, 4, 2)), 0
    t = np.array([m[0] for m in mine])
    ht = np.asarray(hand_t, float)
    hp = np.asarray(hand_poses, float)
    order = np.argsort(ht, kind="stable")
    ht, hp = ht[order], hp[order]
    keep = np.concatenate([[True], np.diff(ht) > 0])
    hand = interpolate_poses(ht[keep], hp[keep], t, p.hand_max_gap)
    layout = tag_corner_layout(p.tag_size)
    obj, img = [], []
    for (_, d), h in zip(mine, hand, strict=True):
        if not np.all(np.isfinite(h)):
            continue
        tag = compose(h, np.asarray(p.tag_pose_in_hand, float))
        xy = transform_points(tag, layout)
        obj.append(np.column_stack([xy, np.full(4, p.tag_z)]))
        img.append(np.asarray(d.corners, float))
    return np.array(obj).reshape(-1, 4, 3), np.array(img).reshape(-1, 4, 2), len(obj)


def extrinsics_residuals(
    T_P_cam: np.ndarray, camera: CameraModel, obj: np.ndarray, img: np.ndarray, z: float
) -> tuple[np.ndarray, np.ndarray]:
    """Per-corner residuals of extrinsics: reprojection [px] and on the plane z_P = z [mm]."""
    o = obj.reshape(-1, 3)
    i = img.reshape(-1, 2)
    px = np.linalg.norm(camera.project_from_plane(o, T_P_cam) - i, axis=1)
    hit = intersect_plane(camera, T_P_cam, i, z)
    mm = 1000.0 * np.linalg.norm(hit - o[:, :2], axis=1)
    return px, mm


def calibrate_extrinsics(
    detections: list[tuple[float, TagDetection]],
    hand_t: np.ndarray,
    hand_poses: np.ndarray,
    camera: CameraModel,
    initial_T_P_cam: np.ndarray | None = None,
    params: CalibrationParams | None = None,
) -> CalibrationResult:
    """Estimate T_P←camera_optical from palm-tag detections `(frame time [s], detection)`.

    `hand_t` (M,) [s], `hand_poses` (M, 3) (x_h, y_h, θ_h) in P. Raises `CalibrationError`
    when there are too few palm-tag frames or no consistent fit.
    """
    p = params or CalibrationParams()
    obj, img, n = _correspondences(detections, hand_t, hand_poses, p)
    if n < p.min_frames:
        raise CalibrationError(
            f"palm tag id {p.tag_id} seen with a hand pose in {n} frames; at least "
            f"{p.min_frames} are needed to calibrate the camera extrinsics"
        )
    dist = camera.dist_coeffs
    img_flat = img.reshape(-1, 1, 2).astype(np.float64)
    best = None
    for k in range(4):
        o = np.roll(obj, k, axis=1).reshape(-1, 1, 3).astype(np.float64)
        kwargs = {}
        if initial_T_P_cam is not None:
            T0 = invert_transform(initial_T_P_cam)
            rvec0, _ = cv2.Rodrigues(T0[:3, :3])
            kwargs = {"rvec": rvec0.copy(), "tvec": T0[:3, 3].reshape(3, 1).copy(),
                      "useExtrinsicGuess": True}
        ok, rvec, tvec, inl = cv2.solvePnPRansac(
            o, img_flat, camera.K, dist, iterationsCount=300,
            reprojectionError=float(p.ransac_px), confidence=0.999,
            flags=cv2.SOLVEPNP_ITERATIVE, **kwargs,
        )
        if not ok or inl is None or len(inl) < 6:
            continue
        inl = inl.ravel()
        rvec, tvec = cv2.solvePnPRefineLM(o[inl], img_flat[inl], camera.K, dist, rvec, tvec)
        # re-select inliers with the refined pose, refine once more
        proj, _ = cv2.projectPoints(o, rvec, tvec, camera.K, dist)
        err = np.linalg.norm(proj.reshape(-1, 2) - img_flat.reshape(-1, 2), axis=1)
        inl = np.flatnonzero(err <= p.ransac_px)
        if len(inl) < 6:
            continue
        rvec, tvec = cv2.solvePnPRefineLM(o[inl], img_flat[inl], camera.K, dist, rvec, tvec)
        score = (len(inl), -float(np.median(err[inl])))
        if best is None or score > best[0]:
            best = (score, k, rvec, tvec, inl)
    if best is None:
        raise CalibrationError(
            f"palm tag id {p.tag_id}: no consistent camera pose from {n} frames "
            f"(RANSAC threshold {p.ransac_px} px)"
        )
    _, k, rvec, tvec, inl = best
    if initial_T_P_cam is not None and p.prior_rotation_deg > 0 and p.prior_translation_m > 0:
        o = np.roll(obj, k, axis=1).reshape(-1, 3)
        rvec, tvec = _map_refine(o[inl], img.reshape(-1, 2)[inl], camera, dist, rvec, tvec,
                                 invert_transform(np.asarray(initial_T_P_cam, float)), p)
    R, _ = cv2.Rodrigues(rvec)
    T_cam_P = np.eye(4)
    T_cam_P[:3, :3] = R
    T_cam_P[:3, 3] = np.asarray(tvec).ravel()
    T_P_cam = invert_transform(T_cam_P)
    obj_k = np.roll(obj, k, axis=1)
    px, mm = extrinsics_residuals(T_P_cam, camera, obj_k, img, p.tag_z)
    init_px = init_mm = None
    if initial_T_P_cam is not None:
        ipx, imm = extrinsics_residuals(np.asarray(initial_T_P_cam, float), camera, obj_k, img,
                                        p.tag_z)
        init_px, init_mm = _stats(ipx[inl]), _stats(imm[inl])
    return CalibrationResult(
        T_P_cam=T_P_cam, corner_shift=int(k), frames=n, corners=int(obj.size // 3),
        inlier_corners=len(inl), residual_px=_stats(px[inl]), residual_mm=_stats(mm[inl]),
        initial_residual_px=init_px, initial_residual_mm=init_mm,
    )


def _map_refine(obj: np.ndarray, img: np.ndarray, camera: CameraModel, dist: np.ndarray,
                rvec: np.ndarray, tvec: np.ndarray, T0_cam_P: np.ndarray,
                p: CalibrationParams) -> tuple[np.ndarray, np.ndarray]:
    """MAP refinement: reprojection residuals (σ = `corner_sigma_px`) plus a Gaussian prior
    on the deviation from the initial extrinsics. A palm tag moving in one plane pins down the
    plane-to-image mapping but leaves a weakly observed direction (tilt vs. translation along
    the plane); the prior keeps that direction at the initial value instead of letting noise
    choose it."""
    from scipy.optimize import least_squares

    r0, _ = cv2.Rodrigues(T0_cam_P[:3, :3])
    r0 = r0.ravel()
    t0 = T0_cam_P[:3, 3]
    sr = np.radians(p.prior_rotation_deg)
    st = p.prior_translation_m

    def residuals(x: np.ndarray) -> np.ndarray:
        proj, _ = cv2.projectPoints(obj, x[:3], x[3:], camera.K, dist)
        rep = (proj.reshape(-1, 2) - img).ravel() / p.corner_sigma_px
        return np.concatenate([rep, (x[:3] - r0) / sr, (x[3:] - t0) / st])

    x0 = np.concatenate([np.asarray(rvec, float).ravel(), np.asarray(tvec, float).ravel()])
    sol = least_squares(residuals, x0, method="lm")
    return sol.x[:3].reshape(3, 1), sol.x[3:].reshape(3, 1)
