"""Wrench constraints as labelled rows on the hand wrench (thesis §2.3.1–2.3.3, App. D).

Every constraint is a row ``a · w ≤ b`` (or ``= b``) on the hand-frame wrench
``w = (F_n, F_t, τ)`` exerted by the hand on the object [N, N, N·m, torque about the TCP]
(DESIGN §2). Each row carries a label, the thesis equation, and the motion it is
*complementary* to (the motion that becomes possible when the row is active, App. D's ⊥).

Motion names, used across the project (signs as in ccr_msgs/ContactState):
- ``hand_slide_right`` / ``hand_slide_left``: the hand slides along +t̂_h / −t̂_h relative to
  the object (d s_h/dt > 0 / < 0). ``right`` = +t̂_h follows App. D (D.2–D.5).
- ``object_slide_right`` / ``object_slide_left``: the object slides along +t̂_g / −t̂_g on
  the ground (+x of P for a horizontal ground, d s_g/dt > 0 / < 0).
- ``hand_pivot_left`` / ``hand_pivot_right``: the hand rotates about the −t̂_h / +t̂_h end of
  the contact patch (D.24–D.32).
- ``ground_pivot_left`` / ``ground_pivot_right``: flush ground contact opens by pivoting
  about the left / right end of the ground patch (2.53).
- ``hand_contact_break`` / ``ground_contact_break``: contact lost (2.63–2.65).
- ``""``: not complementary to a motion (equalities, the force limit).

Physics used (our sign conventions; the thesis' figures use other local frames):
- hand friction: hand sliding +t̂_h drags the object along +t̂_h, F_t = +μ_h F_n, so
  ``(−μ_h, +1, 0)·w ≤ 0 ⊥ hand_slide_right``;
- ground friction: the ground wrench on the object is F_g = −F_h + m g ĵ (quasi-static,
  eq. 2.45); sliding along +t̂_g needs F_g·t̂_g = −μ_g F_g·n̂_g, so
  ``(t̂_g + μ_g n̂_g)·F_h ≤ m g (ĵ·t̂_g + μ_g ĵ·n̂_g) ⊥ object_slide_right`` — for a
  horizontal ground |F_x| ≤ μ_g (m g − F_y) (eqs. 2.46–2.47, D.13–D.14).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ccr_replay.model.errors import ModelError
from ccr_replay.model.hand import PALM_HALF_LENGTH, hand_normal, hand_tangent
from ccr_replay.model.polygon import ConvexPolygon
from ccr_replay.model.se2 import cross2, transform_points

__all__ = [
    "GRAVITY",
    "MOTIONS",
    "WrenchConstraints",
    "WrenchRow",
    "basic_contact_rows",
    "face_interval_on_palm",
    "gravity_terms",
    "ground_flush_torque_rows",
    "ground_friction_rows",
    "ground_point_torque_row",
    "ground_rows_world",
    "hand_friction_rows",
    "hand_point_contact_row",
    "hand_torque_rows",
    "max_normal_force_row",
    "torque_row_about",
]

#: Standard gravity [m/s²].
GRAVITY = 9.81

#: Complementary motion names (see the module doc).
MOTIONS = (
    "hand_slide_right", "hand_slide_left", "object_slide_right", "object_slide_left",
    "hand_pivot_left", "hand_pivot_right", "ground_pivot_left", "ground_pivot_right",
    "hand_contact_break", "ground_contact_break",
)


@dataclass(frozen=True)
class WrenchRow:
    """One constraint ``coeffs · (F_n, F_t, τ)  ≤ bound`` (``kind="le"``) or ``= bound``.

    ``label`` names the constraint (e.g. ``hand_stick_right``), ``equation`` the thesis
    equation, ``motion`` the complementary motion ("" if none). Units of ``bound``: those of
    the row (N for force rows, N·m for torque rows).
    """

    coeffs: tuple[float, float, float]
    bound: float
    label: str
    motion: str = ""
    kind: Literal["le", "eq"] = "le"
    equation: str = ""

    def value(self, w: ArrayLike) -> NDArray[np.float64] | float:
        """``coeffs · w − bound`` (≤ 0 when satisfied for "le"); ``w`` (…, 3)."""
        out = np.asarray(w, dtype=float) @ np.asarray(self.coeffs) - self.bound
        return float(out) if np.ndim(out) == 0 else out


def _row(coeffs: ArrayLike, bound: float, label: str, motion: str = "",
         kind: Literal["le", "eq"] = "le", equation: str = "") -> WrenchRow:
    c = np.asarray(coeffs, dtype=float)
    return WrenchRow((float(c[0]), float(c[1]), float(c[2])), float(bound), label, motion,
                     kind, equation)


@dataclass(frozen=True)
class WrenchConstraints:
    """An ordered set of `WrenchRow`s, viewed as matrices (A, b) on (F_n, F_t, τ)."""

    rows: tuple[WrenchRow, ...]

    @classmethod
    def of(cls, *groups: WrenchRow | Iterable[WrenchRow]) -> WrenchConstraints:
        """Concatenate rows and groups of rows."""
        out: list[WrenchRow] = []
        for g in groups:
            if isinstance(g, WrenchRow):
                out.append(g)
            else:
                out.extend(g)
        return cls(tuple(out))

    def __len__(self) -> int:
        return len(self.rows)

    def __iter__(self) -> Iterator[WrenchRow]:
        return iter(self.rows)

    @property
    def A(self) -> NDArray[np.float64]:  # noqa: N802 (the thesis' name)
        """Coefficient matrix (k, 3) on (F_n, F_t, τ)."""
        return np.array([r.coeffs for r in self.rows], dtype=float).reshape(-1, 3)

    @property
    def b(self) -> NDArray[np.float64]:
        """Bounds (k,)."""
        return np.array([r.bound for r in self.rows], dtype=float)

    @property
    def labels(self) -> list[str]:
        """Row labels."""
        return [r.label for r in self.rows]

    @property
    def motions(self) -> list[str]:
        """Complementary motion per row ("" if none)."""
        return [r.motion for r in self.rows]

    @property
    def is_equality(self) -> NDArray[np.bool_]:
        """Mask of equality rows."""
        return np.array([r.kind == "eq" for r in self.rows], dtype=bool)

    def in_world(self, theta_h: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(A_P, b): the same rows on the world wrench (F_x, F_y, τ) for palm angle θ_h.

        Uses w_hand = J w_P with J = [[sin θ, −cos θ, 0], [cos θ, sin θ, 0], [0, 0, 1]].
        """
        c, s = np.cos(theta_h), np.sin(theta_h)
        J = np.array([[s, -c, 0.0], [c, s, 0.0], [0.0, 0.0, 1.0]])
        return self.A @ J, self.b

    def residuals(self, w: ArrayLike) -> NDArray[np.float64]:
        """``A w − b`` per row, (…, k)."""
        return np.asarray(w, dtype=float) @ self.A.T - self.b

    def satisfied(self, w: ArrayLike, tol: float = 1e-9) -> NDArray[np.bool_] | bool:
        """Whether ``w`` (…, 3) satisfies every row (inequalities ≤ tol, equalities |·| ≤ tol)."""
        r = self.residuals(w)
        eq = self.is_equality
        ok = np.where(eq, np.abs(r) <= tol, r <= tol)
        out = np.all(ok, axis=-1)
        return bool(out) if np.ndim(out) == 0 else out

    def select(self, motions: Sequence[str] | None = None, labels: Sequence[str] | None = None
               ) -> WrenchConstraints:
        """The rows whose motion or label is in the given lists."""
        return WrenchConstraints(tuple(
            r for r in self.rows
            if (motions is not None and r.motion in motions)
            or (labels is not None and r.label in labels)))


# ---- friction cones ------------------------------------------------------------------
def hand_friction_rows(mu_hand: float) -> tuple[WrenchRow, WrenchRow]:
    """Hand friction cone |F_t| ≤ μ_h F_n (eqs. 2.42–2.43, D.4–D.5)."""
    if not mu_hand >= 0:
        raise ModelError(f"mu_hand must be ≥ 0, got {mu_hand}")
    return (
        _row((-mu_hand, 1.0, 0.0), 0.0, "hand_stick_right", "hand_slide_right", equation="D.4"),
        _row((-mu_hand, -1.0, 0.0), 0.0, "hand_stick_left", "hand_slide_left", equation="D.5"),
    )


def _ground_axes(ground_angle: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    t_g = np.array([np.cos(ground_angle), np.sin(ground_angle)])
    n_g = np.array([-t_g[1], t_g[0]])  # into the object (up for a horizontal ground)
    return t_g, n_g


def _force_coeffs(direction: NDArray[np.float64], theta_h: float) -> NDArray[np.float64]:
    """Coefficients on (F_n, F_t) of ``direction · F_h`` for palm angle θ_h."""
    return np.array([direction @ hand_normal(theta_h), direction @ hand_tangent(theta_h)])


def ground_friction_rows(mu_ground: float, mass: float, theta_h: float,
                         ground_angle: float = 0.0, gravity: float = GRAVITY
                         ) -> tuple[WrenchRow, WrenchRow]:
    """Ground friction cone in hand-wrench terms (eqs. 2.46–2.49, D.20–D.22).

    ``ground_angle`` [rad] is the inclination of the ground tangent t̂_g (0: horizontal,
    t̂_g = +x); gravity is −ĵ. ``mass`` [kg] is the object's (0: massless).
    """
    if not mu_ground >= 0:
        raise ModelError(f"mu_ground must be ≥ 0, got {mu_ground}")
    t_g, n_g = _ground_axes(ground_angle)
    mg = mass * gravity
    rows = []
    for sign, side, eq in ((1.0, "right", "D.20"), (-1.0, "left", "D.21")):
        direction = sign * t_g + mu_ground * n_g
        bound = mg * (sign * t_g[1] + mu_ground * n_g[1])
        rows.append(_row((*_force_coeffs(direction, theta_h), 0.0), bound,
                         f"ground_stick_{side}", f"object_slide_{side}", equation=eq))
    return rows[0], rows[1]


# ---- torque cones -------------------------------------------------------------------
def face_interval_on_palm(polygon: ConvexPolygon, object_pose: ArrayLike,
                          hand_pose: ArrayLike, face: int) -> tuple[float, float]:
    """t̂_h coordinates (lo, hi) [m], relative to the TCP, of the ends of object face ``face``."""
    a, b = polygon.face(face)
    pts = transform_points(object_pose, np.stack([a, b]))
    hp = np.asarray(hand_pose, dtype=float)
    u = (pts - hp[:2]) @ hand_tangent(hp[2])
    return float(min(u)), float(max(u))


def hand_torque_rows(half_length: float = PALM_HALF_LENGTH,
                     face_interval: tuple[float, float] | None = None
                     ) -> tuple[WrenchRow, ...]:
    """Hand torque cone for flush contact: −l F_n ≤ τ ≤ l F_n (2.50, D.26–D.27), and with
    ``face_interval = (lo, hi)`` (t̂_h coordinates of the object face ends, see
    `face_interval_on_palm`) the overhang rows −hi F_n ≤ τ ≤ −lo F_n (2.51, D.31–D.32).

    The COP c = −τ/F_n must lie on the palm and on the face; the row that bounds c from
    below is complementary to pivoting about the −t̂_h end (``hand_pivot_left``).
    """
    rows = [
        _row((-half_length, 0.0, 1.0), 0.0, "hand_flush_left", "hand_pivot_left",
             equation="D.26"),
        _row((-half_length, 0.0, -1.0), 0.0, "hand_flush_right", "hand_pivot_right",
             equation="D.27"),
    ]
    if face_interval is not None:
        lo, hi = face_interval
        if not lo < hi:
            raise ModelError(f"face_interval must have lo < hi, got {face_interval}")
        rows += [
            _row((lo, 0.0, 1.0), 0.0, "hand_overhang_left", "hand_pivot_left",
                 equation="D.31"),
            _row((-hi, 0.0, -1.0), 0.0, "hand_overhang_right", "hand_pivot_right",
                 equation="D.32"),
        ]
    return tuple(rows)


def hand_point_contact_row(x_cop: float) -> WrenchRow:
    """Object-point/hand-line contact at signed offset ``x_cop`` [m] along t̂_h: τ = −x_cop F_n
    (eq. 2.52), as the equality ``(x_cop, 0, 1)·w = 0``."""
    return _row((x_cop, 0.0, 1.0), 0.0, "hand_point_contact", "", "eq", "2.52")


def torque_row_about(hand_pose: ArrayLike, point: ArrayLike) -> NDArray[np.float64]:
    """Coefficients q with τ_P = q · (F_n, F_t, τ): the hand's resultant torque about the
    world point ``point`` (eq. 2.29/2.34: τ_P = τ + (r_h − r_P) × F_h)."""
    hp = np.asarray(hand_pose, dtype=float)
    p = hp[:2] - np.asarray(point, dtype=float)
    return np.array([cross2(p, hand_normal(hp[2])), cross2(p, hand_tangent(hp[2])), 1.0])


def gravity_terms(vertex: ArrayLike, com: ArrayLike, mass: float, gravity: float = GRAVITY
                  ) -> tuple[float, float]:
    """(α_i, β_i) [N·m] with τ_g,i = α_i cos θ_o + β_i sin θ_o, the torque of gravity about
    object vertex i (eqs. 2.3, 2.60–2.61). ``vertex``, ``com`` in the object frame [m]."""
    u = np.asarray(com, dtype=float) - np.asarray(vertex, dtype=float)
    mg = mass * gravity
    # (R(θ) u) × (0, −mg) = −mg (u_x cos θ − u_y sin θ)
    return float(-mg * u[0]), float(mg * u[1])


def _gravity_torque_about(point: ArrayLike, com_world: ArrayLike | None, mass: float,
                          gravity: float) -> float:
    if com_world is None or mass == 0.0:
        return 0.0
    r = np.asarray(com_world, dtype=float) - np.asarray(point, dtype=float)
    return float(cross2(r, np.array([0.0, -mass * gravity])))


def ground_point_torque_row(hand_pose: ArrayLike, contact_point: ArrayLike,
                            gravity_torque: float = 0.0) -> WrenchRow:
    """Torque balance about the single ground contact Q (eq. 2.62, D.34–D.36):
    τ + (r_h − r_Q) × F_h + τ_g = 0, with τ_g = α_i cos θ_o + β_i sin θ_o [N·m]
    (see `gravity_terms`)."""
    q = torque_row_about(hand_pose, contact_point)
    return _row(q, -gravity_torque, "ground_torque_balance", "", "eq", "2.62")


def ground_flush_torque_rows(hand_pose: ArrayLike, left_point: ArrayLike,
                             right_point: ArrayLike, mass: float = 0.0,
                             com_world: ArrayLike | None = None, gravity: float = GRAVITY
                             ) -> tuple[WrenchRow, WrenchRow]:
    """Flush ground contact A (right end) – B (left end): τ_B ≤ 0 ≤ τ_A (eq. 2.53–2.58).

    τ_P is the resultant torque of the hand (plus gravity when ``mass`` > 0 and ``com_world``
    is given; the thesis assumes a massless object) about P. Row ``τ_A ≥ 0`` is complementary
    to pivoting about the right end, ``τ_B ≤ 0`` to pivoting about the left end.
    """
    qa = torque_row_about(hand_pose, right_point)
    qb = torque_row_about(hand_pose, left_point)
    ga = _gravity_torque_about(right_point, com_world, mass, gravity)
    gb = _gravity_torque_about(left_point, com_world, mass, gravity)
    return (
        _row(-qa, ga, "ground_flush_right", "ground_pivot_right", equation="2.53"),
        _row(qb, -gb, "ground_flush_left", "ground_pivot_left", equation="2.53"),
    )


# ---- basic contact conditions ----------------------------------------------------------
def basic_contact_rows(theta_h: float, mass: float = 0.0, ground_angle: float = 0.0,
                       gravity: float = GRAVITY) -> tuple[WrenchRow, WrenchRow]:
    """F_n ≥ 0 (2.63) and the ground normal force ≥ 0: m g cos γ − F_h·n̂_g ≥ 0 (2.64);
    with ``mass = 0`` the stricter massless form −F_hy ≥ 0 (2.65)."""
    _, n_g = _ground_axes(ground_angle)
    return (
        _row((-1.0, 0.0, 0.0), 0.0, "hand_contact", "hand_contact_break", equation="2.63"),
        _row((*_force_coeffs(n_g, theta_h), 0.0), mass * gravity * n_g[1], "ground_contact",
             "ground_contact_break", equation="2.64" if mass > 0 else "2.65"),
    )


def max_normal_force_row(f_max: float) -> WrenchRow:
    """F_n ≤ f_max [N] (the controller's normal-force limit)."""
    if not f_max > 0:
        raise ModelError(f"max normal force must be > 0, got {f_max}")
    return _row((1.0, 0.0, 0.0), f_max, "max_normal_force", "")


def ground_rows_world(mu_ground: float, mass: float, gravity: float = GRAVITY
                      ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Horizontal-ground cone on (F_x, F_y) in P: rows (±1, μ_g)·F ≤ μ_g m g (2.46–2.47);
    first row ⊥ object_slide_right."""
    A = np.array([[1.0, mu_ground], [-1.0, mu_ground]])
    return A, np.full(2, mu_ground * mass * gravity)



