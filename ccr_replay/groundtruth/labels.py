"""Ground-truth labels from the smoothed object pose and the logged hand pose (DESIGN §5).

Per camera frame: θ_o, s_h = t̂_h·(r_h − r_o) (eq. 2.2), s_g (x of the ground contact point —
the vertex, or the centre of the contact edge — relative to its first value), and per contact
c ∈ {hand, ground, wall_left, wall_right} a geometry ("none" | "point" | "flush") and a mode
("none" | "stick" | "slide_positive" | "slide_negative", the vocabulary of ContactState.msg).

Slip velocity at a contact is the relative velocity of the two *material points* at the
contact point p, from the smoothed velocities (ω × r = ω (−r_y, r_x)):
  hand:   t̂_h · [(v_h + ω_h × (p − r_h)) − (v_o + ω_o × (p − r_o))]  (hand moving along +t̂_h
          relative to the object → positive, as in ContactState.msg);
  ground: x of (v_o + ω_o × (p − r_o)) (object moving +x → positive);
  walls:  y of the same (object moving +y → positive).
All quantities in P, SI units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ccr_replay.model import PALM_HALF_LENGTH, ConvexPolygon, hand_normal, hand_tangent

__all__ = ["CONTACTS", "LabelParams", "compute_labels"]

#: Contact names, as in ContactState.msg.
CONTACTS = ("hand", "ground", "wall_left", "wall_right")


@dataclass(frozen=True)
class LabelParams:
    """Thresholds of the GT labels. Defaults are derived from the measured GT noise.

    Measured GT noise (synthetic rendered frames, `tests/unit/groundtruth/test_labels.py`
    re-measures it): smoothed position σ ≈ 0.1 mm, θ_o σ ≈ 0.1°, smoothed material-point speed
    of a *static* object |v| ≤ ~1 mm/s (99.9th percentile). Each threshold is several times the
    noise of the quantity it tests, and well below the signal it must detect.

    Attributes:
        h_ground: ground height y in P [m]; None → estimated as the median over frames of the
            lowest vertex height (the object rests on the ground almost always).
        ground_contact_margin: lowest vertex within this of h_ground → ground contact [m]
            (20× the vertex-height noise; MuJoCo penetration is ~0.1 mm).
        flush_margin: further vertices within this height of the lowest one are also in
            contact → flush [m]. 1 mm over a 7–19 cm face is a 0.3–0.8° tilt, 3–8× the θ_o
            noise; a commanded 7.2° pivot crosses it in its first 5–10 %.
        hand_contact_margin: a vertex (or palm endpoint) within this distance of the palm
            line (or object) touches the palm [m]. The palm pose is proprioceptive (~0.1 mm)
            but the object pose carries the extrinsics error of the camera (a /tf_static off
            by 0.2° puts the object ~2 mm off at 0.55 m): 4 mm covers the 3 mm p95 budget
            of the GT position plus MuJoCo's ~0.5 mm contact penetration.
        hand_flush_angle: palm and the face most opposite to n̂_h parallel within this and
            touching → flush [rad]. 0.35°: measured on the pentagon fixture, the simulator
            calls the palm contact flush while palm and face are parallel within 0.04° and
            point from ~0.4° on (MuJoCo's contact softness), and the GT relative angle of
            flush frames has a 95th percentile of 0.23° (θ_o and θ_h noise).
        palm_half_length: l, half the palm length [m] (DESIGN §2).
        wall_left_x, wall_right_x: wall positions x in P [m]; None = no such wall.
        wall_contact_margin: extreme vertex within this of a wall → wall contact [m].
        slip_speed: |slip velocity| above this → slide, else stick [m/s]. 2.5 mm/s: above the
            99.9th percentile (~1.1 mm/s) of a static object's smoothed material-point speed
            at the MuJoCo fixtures' noise level, and 2/3 of the slowest commanded slide
            (10 mm in 2.6 s ≈ 3.8 mm/s; test_gt_labels.py checks both).
        slip_window: the slip velocity is averaged over this centred window [s] before the
            threshold (≈ 7 frames at 30 Hz: √7 ≈ 2.6× less noise; its ±0.1 s lag stays inside
            the 0.15 s transition window). On the fixtures it lifts the hand-mode agreement
            with the oracle, e.g. wall_c 90.4 % → 95.3 % (docs/groundtruth.md).
    """

    h_ground: float | None = None
    ground_contact_margin: float = 0.002
    flush_margin: float = 0.001
    hand_contact_margin: float = 0.004
    hand_flush_angle: float = 0.0061
    palm_half_length: float = PALM_HALF_LENGTH
    wall_left_x: float | None = None
    wall_right_x: float | None = None
    wall_contact_margin: float = 0.002
    slip_speed: float = 0.0025
    slip_window: float = 0.2


def _mode(geometry: str, v: float, thr: float) -> str:
    if geometry == "none" or not np.isfinite(v):
        return "none"
    if abs(v) <= thr:
        return "stick"
    return "slide_positive" if v > 0 else "slide_negative"


def _window_mean(t: np.ndarray, v: np.ndarray, geometry: list[str], half: float) -> np.ndarray:
    """Centred moving average of v over |t' − t| ≤ half, over frames of the same geometry."""
    if half <= 0:
        return v.copy()
    out = np.full(len(v), np.nan)
    lo = np.searchsorted(t, t - half - 1e-9, side="left")
    hi = np.searchsorted(t, t + half + 1e-9, side="right")
    for k in range(len(v)):
        if not np.isfinite(v[k]):
            continue
        seg = v[lo[k]:hi[k]]
        same = np.array([g == geometry[k] for g in geometry[lo[k]:hi[k]]])
        vals = seg[same & np.isfinite(seg)]
        out[k] = float(np.mean(vals)) if vals.size else v[k]
    return out


def _cross_w(omega: float, r: np.ndarray) -> np.ndarray:
    return omega * np.array([-r[1], r[0]])


def _point_to_polygon(p: np.ndarray, verts: np.ndarray) -> float:
    """Distance from p to a CCW convex polygon's boundary (0 inside or on it)."""
    n = len(verts)
    inside = True
    best = np.inf
    for i in range(n):
        a, b = verts[i], verts[(i + 1) % n]
        e = b - a
        if e[0] * (p[1] - a[1]) - e[1] * (p[0] - a[0]) < 0:
            inside = False
        u = np.clip(np.dot(p - a, e) / np.dot(e, e), 0.0, 1.0)
        best = min(best, float(np.linalg.norm(p - (a + u * e))))
    return 0.0 if inside else best


def estimate_ground_height(vertices_y: np.ndarray) -> float:
    """Median over frames of the lowest vertex height [m] (NaN frames ignored)."""
    low = np.nanmin(vertices_y, axis=1) if len(vertices_y) else np.array([])
    low = low[np.isfinite(low)]
    return float(np.median(low)) if low.size else float("nan")


def compute_labels(
    t: np.ndarray,
    object_pose: np.ndarray,
    object_velocity: np.ndarray,
    hand_pose: np.ndarray,
    hand_velocity: np.ndarray,
    polygon: ConvexPolygon,
    params: LabelParams | None = None,
) -> pd.DataFrame:
    """Labels per frame (rows with a NaN object pose get geometry/mode "unknown").

    Args: times (N,) [s]; object pose (x_o, y_o, θ_o) and velocity (N, 3) in P; hand pose
    (x_h, y_h, θ_h) and velocity (N, 3) in P at the same times; the object polygon (object
    frame). Returns a DataFrame with columns t, x_o, y_o, theta_o, s_hand, s_ground, h_ground,
    vertices_x, vertices_y (arrays) and c_geometry, c_mode, c_slip_velocity per contact c.
    """
    p = params or LabelParams()
    n = len(t)
    verts_local = polygon.vertices
    nv = len(verts_local)
    vx = np.full((n, nv), np.nan)
    vy = np.full((n, nv), np.nan)
    valid = np.all(np.isfinite(object_pose), axis=1)
    for k in np.flatnonzero(valid):
        w = polygon.world_vertices(object_pose[k])
        vx[k], vy[k] = w[:, 0], w[:, 1]
    h_ground = p.h_ground if p.h_ground is not None else estimate_ground_height(vy[valid])

    cols: dict[str, list] = {f"{c}_{f}": [] for c in CONTACTS for f in ("geometry", "mode")}
    slip = {c: np.full(n, np.nan) for c in CONTACTS}
    s_hand = np.full(n, np.nan)
    ground_x = np.full(n, np.nan)

    for k in range(n):
        if not valid[k]:
            for c in CONTACTS:
                cols[f"{c}_geometry"].append("unknown")
                cols[f"{c}_mode"].append("unknown")
            continue
        ro = object_pose[k, :2]
        wo = object_velocity[k, 2]
        vo = object_velocity[k, :2]
        V = np.column_stack([vx[k], vy[k]])

        def obj_point_velocity(pt: np.ndarray, ro=ro, vo=vo, wo=wo) -> np.ndarray:
            return vo + _cross_w(wo, pt - ro)

        # ---- ground
        low = float(np.min(V[:, 1]))
        geom, pt = "none", None
        if low - h_ground <= p.ground_contact_margin:
            idx = np.flatnonzero(V[:, 1] - low <= p.flush_margin)
            if len(idx) >= 2:
                idx = idx[np.argsort(V[idx, 1])[:2]]
                geom, pt = "flush", V[idx].mean(axis=0)
            else:
                geom, pt = "point", V[int(np.argmin(V[:, 1]))]
            ground_x[k] = pt[0]
            slip["ground"][k] = obj_point_velocity(pt)[0]
        cols["ground_geometry"].append(geom)
        cols["ground_mode"].append("")

        # ---- walls
        for name, wx, sign in (("wall_left", p.wall_left_x, -1.0), ("wall_right", p.wall_right_x,
                                                                     1.0)):
            geom = "none"
            if wx is not None:
                gap = sign * (wx - V[:, 0])  # distance from each vertex to the wall (≥ 0 free)
                g0 = float(np.min(gap))
                if g0 <= p.wall_contact_margin:
                    idx = np.flatnonzero(gap - g0 <= p.flush_margin)
                    if len(idx) >= 2:
                        idx = idx[np.argsort(gap[idx])[:2]]
                        geom, pt = "flush", V[idx].mean(axis=0)
                    else:
                        geom, pt = "point", V[int(np.argmin(gap))]
                    slip[name][k] = obj_point_velocity(pt)[1]
            cols[f"{name}_geometry"].append(geom)
            cols[f"{name}_mode"].append("")

        # ---- hand
        hp = hand_pose[k]
        geom = "none"
        if np.all(np.isfinite(hp)):
            rh = hp[:2]
            th = hand_tangent(hp[2])
            nh = hand_normal(hp[2])
            s_hand[k] = float(th @ (rh - ro))
            rel = V - rh
            depth = rel @ nh
            along = rel @ th
            l = p.palm_half_length
            m = p.hand_contact_margin
            touching = (depth <= m) & (np.abs(along) <= l + m)
            pt = None
            face = polygon.face_most_opposite(
                _rotate_into_object(nh, object_pose[k, 2])
            )
            i0, i1 = face, (face + 1) % nv
            n_face = polygon.normals[face]
            c_o, s_o = np.cos(object_pose[k, 2]), np.sin(object_pose[k, 2])
            n_face_P = np.array([c_o * n_face[0] - s_o * n_face[1],
                                 s_o * n_face[0] + c_o * n_face[1]])
            ang = float(np.arccos(np.clip(-n_face_P @ nh, -1.0, 1.0)))
            face_touch = min(depth[i0], depth[i1]) <= p.hand_contact_margin
            lo = max(min(along[i0], along[i1]), -l)
            hi = min(max(along[i0], along[i1]), l)
            if ang <= p.hand_flush_angle and face_touch and hi > lo:
                geom = "flush"
                mid = 0.5 * (lo + hi)
                pt = rh + mid * th
            elif np.any(touching):
                geom = "point"
                pt = V[int(np.argmin(np.where(touching, depth, np.inf)))]
            else:
                for e in (-l, l):
                    q = rh + e * th
                    if _point_to_polygon(q, V) <= p.hand_contact_margin:
                        geom, pt = "point", q
                        break
            if pt is not None and np.all(np.isfinite(hand_velocity[k])):
                vh = hand_velocity[k, :2] + _cross_w(hand_velocity[k, 2], pt - rh)
                slip["hand"][k] = float(th @ (vh - obj_point_velocity(pt)))
        cols["hand_geometry"].append(geom)
        cols["hand_mode"].append("")

    # modes from the slip velocity averaged over ±slip_window/2 (same contact geometry only)
    for c in CONTACTS:
        geo = cols[f"{c}_geometry"]
        avg = _window_mean(t, slip[c], geo, 0.5 * p.slip_window)
        cols[f"{c}_mode"] = [
            "unknown" if g == "unknown" else _mode(g, float(v), p.slip_speed)
            for g, v in zip(geo, avg, strict=True)
        ]
        slip[c] = avg

    first = np.flatnonzero(np.isfinite(ground_x))
    s_ground = ground_x - (ground_x[first[0]] if first.size else np.nan)
    df = pd.DataFrame(
        {
            "t": t,
            "x_o": object_pose[:, 0],
            "y_o": object_pose[:, 1],
            "theta_o": object_pose[:, 2],
            "s_hand": s_hand,
            "s_ground": s_ground,
            "h_ground": np.full(n, h_ground),
        }
    )
    df["vertices_x"] = list(vx)
    df["vertices_y"] = list(vy)
    for c in CONTACTS:
        df[f"{c}_geometry"] = cols[f"{c}_geometry"]
        df[f"{c}_mode"] = cols[f"{c}_mode"]
        df[f"{c}_slip_velocity"] = slip[c]
    return df


def _rotate_into_object(v: np.ndarray, theta_o: float) -> np.ndarray:
    c, s = np.cos(theta_o), np.sin(theta_o)
    return np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1]])
