"""Kinematic constraints and admissible motion directions (thesis §2.2.4, §2.3.4, Table 4.1).

The system state is the object pose x_o = (x_o, y_o, θ_o) and the hand pose
x_h = (x_h, y_h, θ_h) in P, the ground height h_grnd (ground y = h_grnd) and, with a wall, its
x position. A `ContactConfiguration` states which object features touch the hand, the ground
and a wall, and whether each contact sticks or may slide.

- `constraint_residuals` — holonomic contact constraints (2.66, 2.67, 2.73, 2.74, 2.78, wall
  contact), zero when the configuration holds [m or rad].
- `sticking_coordinates` — the tangential coordinates that sticking keeps constant
  (2.68, 2.69, 2.71, 2.75, 2.76) [m or rad].
- `velocity_constraints` — both as rows J q̇ = 0 on q̇ = (ẋ_o, ẏ_o, θ̇_o, ẋ_h, ẏ_h, θ̇_h).
- `configuration_wrench_constraints` — the wrench rows that keep the configuration (Table 4.2).
- `admissible_motions` — the motion directions of Table 4.1 for the configuration, each with
  the hand-pose displacement Δq (what the controller commands, eqs. 2.70, 2.72, 2.77, 2.79,
  2.80) and the object-pose rate that goes with it.

Flush hand contact in our conventions (DESIGN §2): the face's outward normal is −n̂_h, so
θ_o + φ_c = θ_h + π/2 (the thesis writes θ_o − φ_c = θ_h with its own face/hand angle zeros).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ccr_replay.model.errors import ModelError
from ccr_replay.model.hand import PALM_HALF_LENGTH, hand_normal, hand_tangent
from ccr_replay.model.polygon import ConvexPolygon
from ccr_replay.model.se2 import transform_points, wrap_angle
from ccr_replay.model.wrench_constraints import (
    GRAVITY,
    WrenchConstraints,
    basic_contact_rows,
    face_interval_on_palm,
    gravity_terms,
    ground_flush_torque_rows,
    ground_friction_rows,
    ground_point_torque_row,
    hand_friction_rows,
    hand_point_contact_row,
    hand_torque_rows,
    max_normal_force_row,
)

__all__ = [
    "AdmissibleMotion",
    "ContactConfiguration",
    "SystemState",
    "admissible_motions",
    "configuration_wrench_constraints",
    "constraint_residuals",
    "hand_flush_angle",
    "hand_relative_rotation",
    "hand_translation",
    "object_rotation",
    "object_translation",
    "sticking_coordinates",
    "velocity_constraints",
    "wall_icr",
    "wall_rotation",
]

Geometry = Literal["none", "point", "flush"]
Mode = Literal["stick", "slide"]


@dataclass(frozen=True)
class ContactConfiguration:
    """Which contacts exist, their geometry and mode.

    Attributes:
        hand_geometry: "none", "point" (object vertex ``hand_vertex`` on the palm line,
            Fig. 2-3c) or "flush" (object face ``hand_face`` on the palm).
        hand_mode: "stick" or "slide" (either direction).
        ground_geometry: "none", "point" (vertex ``ground_vertices[0]``) or "flush"
            (the two vertices of a face, ``ground_vertices``).
        ground_mode: "stick" or "slide".
        wall: "none", "left" or "right"; ``wall_vertex`` touches the wall line x = x_wall.
        wall_mode: "stick" or "slide" (along the wall).
    """

    hand_geometry: Geometry = "flush"
    hand_mode: Mode = "stick"
    hand_face: int = 0
    hand_vertex: int = 0
    ground_geometry: Geometry = "point"
    ground_mode: Mode = "stick"
    ground_vertices: tuple[int, ...] = (0,)
    wall: Literal["none", "left", "right"] = "none"
    wall_vertex: int = 0
    wall_mode: Mode = "slide"

    def __post_init__(self) -> None:
        for name, val, allowed in (
            ("hand_geometry", self.hand_geometry, ("none", "point", "flush")),
            ("ground_geometry", self.ground_geometry, ("none", "point", "flush")),
            ("hand_mode", self.hand_mode, ("stick", "slide")),
            ("ground_mode", self.ground_mode, ("stick", "slide")),
            ("wall_mode", self.wall_mode, ("stick", "slide")),
            ("wall", self.wall, ("none", "left", "right")),
        ):
            if val not in allowed:
                raise ModelError(f"ContactConfiguration.{name}: {val!r} is not one of {allowed}")
        need = {"none": 0, "point": 1, "flush": 2}[self.ground_geometry]
        if len(self.ground_vertices) < need:
            raise ModelError(f"ContactConfiguration.ground_vertices: {self.ground_geometry} "
                             f"ground contact needs {need} vertices, got {self.ground_vertices}")


@dataclass(frozen=True)
class SystemState:
    """Poses in P [m, m, rad], ground height [m] and wall line x [m] (if any)."""

    object_pose: tuple[float, float, float]
    hand_pose: tuple[float, float, float]
    h_ground: float = 0.0
    wall_x: float = 0.0

    def displaced(self, object_rate: ArrayLike, hand_rate: ArrayLike, eps: float
                  ) -> SystemState:
        """First-order (Euler) step: poses + eps · rates (angles wrapped)."""
        o = np.asarray(self.object_pose) + eps * np.asarray(object_rate, dtype=float)
        h = np.asarray(self.hand_pose) + eps * np.asarray(hand_rate, dtype=float)
        return SystemState((o[0], o[1], float(wrap_angle(o[2]))),
                           (h[0], h[1], float(wrap_angle(h[2]))), self.h_ground, self.wall_x)


@dataclass(frozen=True)
class AdmissibleMotion:
    """A motion direction of Table 4.1.

    ``hand`` is the hand-pose displacement Δq = (Δx_h, Δy_h, Δθ_h) per unit of the motion's
    parameter (rad for rotations, m for translations); ``object`` the matching object-pose
    rate (Δx_o, Δy_o, Δθ_o). ``name`` e.g. ``object_rotation``, ``symbol`` the thesis' symbol.
    """

    name: str
    symbol: str
    equation: str
    hand: NDArray[np.float64]
    object: NDArray[np.float64]


def _zcross(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """ê_Z × a for a planar vector a."""
    return np.array([-a[1], a[0]])


def _rotation_about(point: ArrayLike, pose: ArrayLike) -> NDArray[np.float64]:
    p = np.asarray(pose, dtype=float)
    return np.array([*_zcross(p[:2] - np.asarray(point, dtype=float)), 1.0])


def object_rotation(hand_pose: ArrayLike, object_pose: ArrayLike, pivot: ArrayLike
                    ) -> AdmissibleMotion:
    """Object (and the sticking hand) rotating about the ground contact (eq. 2.72)."""
    return AdmissibleMotion("object_rotation", "Δq_θ", "2.72",
                            _rotation_about(pivot, hand_pose),
                            _rotation_about(pivot, object_pose))


def object_translation(sign: float = 1.0) -> AdmissibleMotion:
    """Object (and hand) translating along ±ê_X (eq. 2.70); +: right."""
    d = np.array([np.sign(sign), 0.0, 0.0])
    return AdmissibleMotion("object_translate_right" if sign > 0 else "object_translate_left",
                            "+Δq_x" if sign > 0 else "−Δq_x", "2.70", d, d.copy())


def hand_translation(theta_h: float, sign: float = 1.0) -> AdmissibleMotion:
    """The hand sliding along ±t̂_h while the object stays (eq. 2.77); +: right (+t̂_h)."""
    d = np.array([*(np.sign(sign) * hand_tangent(theta_h)), 0.0])
    return AdmissibleMotion("hand_translate_right" if sign > 0 else "hand_translate_left",
                            "+Δq_t" if sign > 0 else "−Δq_t", "2.77", d, np.zeros(3))


def hand_relative_rotation(hand_pose: ArrayLike, contact_point: ArrayLike
                           ) -> AdmissibleMotion:
    """The hand pivoting about the object vertex it touches, object fixed (eq. 2.79)."""
    return AdmissibleMotion("hand_relative_rotation", "Δq_ψ", "2.79",
                            _rotation_about(contact_point, hand_pose), np.zeros(3))


def wall_icr(ground_point: ArrayLike, wall_point: ArrayLike) -> NDArray[np.float64]:
    """Instantaneous centre of rotation of an object sliding on a horizontal ground and a
    vertical wall: the intersection of the contact normals, (x_ground, y_wall) [m]."""
    g = np.asarray(ground_point, dtype=float)
    w = np.asarray(wall_point, dtype=float)
    return np.array([g[0], w[1]])


def wall_rotation(hand_pose: ArrayLike, object_pose: ArrayLike, icr: ArrayLike
                  ) -> AdmissibleMotion:
    """Object rotation with simultaneous sliding on ground and wall, about the ICR (2.80)."""
    return AdmissibleMotion("object_rotation_wall", "Δq_θ", "2.80",
                            _rotation_about(icr, hand_pose), _rotation_about(icr, object_pose))


def hand_flush_angle(theta_o: float, phi_c: float) -> float:
    """The palm angle θ_h [rad] flush with a face of normal angle φ_c at object angle θ_o
    (eq. 2.78 in our conventions: θ_h = θ_o + φ_c − π/2)."""
    return float(wrap_angle(theta_o + phi_c - np.pi / 2))


# ---- constraints ---------------------------------------------------------------------
def _hand_vertices(cfg: ContactConfiguration, polygon: ConvexPolygon) -> list[int]:
    if cfg.hand_geometry == "point":
        return [cfg.hand_vertex % polygon.n]
    if cfg.hand_geometry == "flush":
        f = cfg.hand_face % polygon.n
        return [f, (f + 1) % polygon.n]
    return []


def _ground_vertices(cfg: ContactConfiguration, polygon: ConvexPolygon) -> list[int]:
    k = {"none": 0, "point": 1, "flush": 2}[cfg.ground_geometry]
    return [v % polygon.n for v in cfg.ground_vertices[:k]]


def constraint_residuals(cfg: ContactConfiguration, polygon: ConvexPolygon,
                         state: SystemState) -> dict[str, float]:
    """Holonomic contact constraints, each 0 when satisfied (labels name the equation)."""
    vw = transform_points(state.object_pose, polygon.vertices)
    hp = np.asarray(state.hand_pose, dtype=float)
    n_h = hand_normal(hp[2])
    out: dict[str, float] = {}
    for v in _ground_vertices(cfg, polygon):
        out[f"ground_contact_v{v} (2.66/2.67)"] = float(vw[v, 1] - state.h_ground)
    for v in _hand_vertices(cfg, polygon):
        out[f"hand_contact_v{v} (2.73/2.74)"] = float((vw[v] - hp[:2]) @ n_h)
    if cfg.hand_geometry == "flush":
        phi_c = float(polygon.phi[cfg.hand_face % polygon.n])
        out["hand_flush_angle (2.78)"] = float(
            wrap_angle(hand_flush_angle(state.object_pose[2], phi_c) - hp[2]))
    if cfg.wall != "none":
        out[f"wall_contact_v{cfg.wall_vertex} (wall)"] = float(
            vw[cfg.wall_vertex % polygon.n, 0] - state.wall_x)
    return out


def sticking_coordinates(cfg: ContactConfiguration, polygon: ConvexPolygon,
                         state: SystemState) -> dict[str, float]:
    """Coordinates that the sticking contacts keep constant (their rates must vanish)."""
    vw = transform_points(state.object_pose, polygon.vertices)
    hp = np.asarray(state.hand_pose, dtype=float)
    t_h = hand_tangent(hp[2])
    out: dict[str, float] = {}
    if cfg.ground_mode == "stick":
        for v in _ground_vertices(cfg, polygon):
            out[f"ground_stick_v{v} (2.68/2.69)"] = float(vw[v, 0])
    if cfg.ground_geometry == "flush":
        out["ground_flush_theta (2.71)"] = float(state.object_pose[2])
    if cfg.hand_mode == "stick":
        for v in _hand_vertices(cfg, polygon):
            out[f"hand_stick_v{v} (2.75/2.76)"] = float((vw[v] - hp[:2]) @ t_h)
    if cfg.wall != "none" and cfg.wall_mode == "stick":
        out[f"wall_stick_v{cfg.wall_vertex}"] = float(vw[cfg.wall_vertex % polygon.n, 1])
    return out


def velocity_constraints(cfg: ContactConfiguration, polygon: ConvexPolygon,
                         state: SystemState) -> tuple[NDArray[np.float64], list[str]]:
    """Rows J (k, 6) with J q̇ = 0 for every active constraint: the rates of
    `constraint_residuals` and of `sticking_coordinates`, q̇ = (ẋ_o, ẏ_o, θ̇_o, ẋ_h, ẏ_h, θ̇_h).
    """
    op = np.asarray(state.object_pose, dtype=float)
    hp = np.asarray(state.hand_pose, dtype=float)
    vw = transform_points(op, polygon.vertices)
    n_h, t_h = hand_normal(hp[2]), hand_tangent(hp[2])
    rows: list[NDArray[np.float64]] = []
    labels: list[str] = []

    def vertex_rate(v: int) -> NDArray[np.float64]:
        # d v_w / d q (2×6): ṙ_o + θ̇_o ê_Z × (v_w − r_o)
        r = vw[v] - op[:2]
        J = np.zeros((2, 6))
        J[:, 0:2] = np.eye(2)
        J[:, 2] = _zcross(r)
        return J

    def along(v: int, axis: NDArray[np.float64], d_axis: NDArray[np.float64]
              ) -> NDArray[np.float64]:
        # d/dt ((v_w − r_h)·axis(θ_h)) with d axis/dθ_h = d_axis
        row = axis @ vertex_rate(v)
        row[3:5] -= axis
        row[5] += (vw[v] - hp[:2]) @ d_axis
        return row

    res = constraint_residuals(cfg, polygon, state)
    for label in res:
        if label.startswith("ground_contact_v"):
            v = int(label.split("_v")[1].split()[0])
            rows.append(vertex_rate(v)[1])
        elif label.startswith("hand_contact_v"):
            v = int(label.split("_v")[1].split()[0])
            rows.append(along(v, n_h, t_h))
        elif label.startswith("hand_flush_angle"):
            rows.append(np.array([0, 0, 1.0, 0, 0, -1.0]))
        elif label.startswith("wall_contact_v"):
            rows.append(vertex_rate(cfg.wall_vertex % polygon.n)[0])
        labels.append(label)
    for label in sticking_coordinates(cfg, polygon, state):
        if label.startswith("ground_stick_v"):
            v = int(label.split("_v")[1].split()[0])
            rows.append(vertex_rate(v)[0])
        elif label.startswith("ground_flush_theta"):
            rows.append(np.array([0, 0, 1.0, 0, 0, 0]))
        elif label.startswith("hand_stick_v"):
            v = int(label.split("_v")[1].split()[0])
            rows.append(along(v, t_h, -n_h))
        elif label.startswith("wall_stick_v"):
            rows.append(vertex_rate(cfg.wall_vertex % polygon.n)[1])
        labels.append(label)
    return np.array(rows, dtype=float).reshape(-1, 6), labels


def admissible_motions(cfg: ContactConfiguration, polygon: ConvexPolygon,
                       state: SystemState) -> list[AdmissibleMotion]:
    """The motion directions of Table 4.1 available in this configuration.

    Ground point contact: object rotation about the contact (2.72), plus ±ê_X translation
    (2.70) when the ground may slide. Ground flush: ±ê_X only when sliding. With a wall
    contact (and a ground point contact, both sliding): the rotation about the ICR (2.80)
    instead. Hand: ±t̂_h translation (2.77) when the hand may slide; hand rotation about the
    touching vertex (2.79) in object-point/hand-line contact. Without any ground or wall
    contact the object is not constrained by the environment and nothing is returned for it.
    """
    hp = np.asarray(state.hand_pose, dtype=float)
    op = np.asarray(state.object_pose, dtype=float)
    vw = transform_points(op, polygon.vertices)
    out: list[AdmissibleMotion] = []
    g = _ground_vertices(cfg, polygon)
    if cfg.wall != "none":
        if (cfg.ground_geometry == "point" and cfg.ground_mode == "slide"
                and cfg.wall_mode == "slide"):
            icr = wall_icr(vw[g[0]], vw[cfg.wall_vertex % polygon.n])
            out.append(wall_rotation(hp, op, icr))
    elif cfg.ground_geometry == "point":
        out.append(object_rotation(hp, op, vw[g[0]]))
        if cfg.ground_mode == "slide":
            out += [object_translation(-1.0), object_translation(+1.0)]
    elif cfg.ground_geometry == "flush" and cfg.ground_mode == "slide":
        out += [object_translation(-1.0), object_translation(+1.0)]
    if cfg.hand_geometry != "none" and cfg.hand_mode == "slide":
        out += [hand_translation(float(hp[2]), -1.0), hand_translation(float(hp[2]), +1.0)]
    if cfg.hand_geometry == "point":
        out.append(hand_relative_rotation(hp, vw[cfg.hand_vertex % polygon.n]))
    return out


def configuration_wrench_constraints(
    cfg: ContactConfiguration, polygon: ConvexPolygon, state: SystemState, mu_hand: float,
    mu_ground: float, mass: float = 0.0, half_length: float = PALM_HALF_LENGTH,
    max_normal_force: float | None = None, gravity: float = GRAVITY,
) -> WrenchConstraints:
    """The wrench rows (on w = (F_n, F_t, τ)) that keep the configuration ``cfg``
    (Table 4.2): contact conditions, friction cones of the sticking contacts, torque cones.

    - hand contact: F_n ≥ 0 (2.63); flush: palm and overhang torque cone (2.50–2.51);
      point: τ = −x_cop F_n at the touching vertex (2.52); sticking: hand cone (2.42–2.43);
    - ground contact: 2.64 (2.65 when ``mass`` = 0); sticking: ground cone (2.46–2.49);
      point: torque balance about the vertex with gravity at the area centroid (2.62);
      flush: τ_B ≤ 0 ≤ τ_A about the face ends (2.53, gravity included when ``mass`` > 0);
    - walls add no rows here (the friction estimator handles wall contact, DESIGN §6).
    """
    hp = np.asarray(state.hand_pose, dtype=float)
    op = np.asarray(state.object_pose, dtype=float)
    vw = transform_points(op, polygon.vertices)
    theta_h = float(hp[2])
    groups: list = []
    if cfg.hand_geometry != "none":
        groups.append(basic_contact_rows(theta_h, mass, gravity=gravity)[0])
        if cfg.hand_mode == "stick":
            groups.append(hand_friction_rows(mu_hand))
        if cfg.hand_geometry == "flush":
            groups.append(hand_torque_rows(half_length, face_interval_on_palm(
                polygon, op, hp, cfg.hand_face % polygon.n)))
        else:
            x_cop = float((vw[cfg.hand_vertex % polygon.n] - hp[:2]) @ hand_tangent(theta_h))
            groups.append(hand_point_contact_row(x_cop))
    g = _ground_vertices(cfg, polygon)
    if g:
        groups.append(basic_contact_rows(theta_h, mass, gravity=gravity)[1])
        if cfg.ground_mode == "stick":
            groups.append(ground_friction_rows(mu_ground, mass, theta_h, gravity=gravity))
        com_world = transform_points(op, polygon.centroid[None, :])[0]
        if len(g) == 1:
            alpha, beta = gravity_terms(polygon.vertices[g[0]], polygon.centroid, mass, gravity)
            tau_g = alpha * np.cos(op[2]) + beta * np.sin(op[2])
            groups.append(ground_point_torque_row(hp, vw[g[0]], tau_g))
        else:
            a, b = vw[g[0]], vw[g[1]]
            left, right = (a, b) if a[0] <= b[0] else (b, a)
            groups.append(ground_flush_torque_rows(hp, left, right, mass, com_world, gravity))
    if max_normal_force is not None:
        groups.append(max_normal_force_row(max_normal_force))
    return WrenchConstraints.of(*groups)
