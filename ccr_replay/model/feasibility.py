"""Quasi-static feasibility of motions (thesis App. D), solved as small LPs (scipy linprog).

Set-up (App. D, generalised to any convex polygon): the palm (length 2l) is flush with object
face ``hand_face``, the object touches a horizontal ground (y = 0) at the single vertex
``ground_vertex``. The state is (θ, s): θ = θ_h the palm angle (0: palm horizontal, facing
down; the object turns with it, θ_o = θ_h + π/2 − φ_c from the flush condition), s = s_h =
t̂_h·(r_h − r_o) (eq. 2.2). The constraints on w = (F_n, F_t, τ) are D.37–D.46:
hand and ground friction cones, the palm torque cone and the overhang torque cone, and torque
balance about the ground contact (an equality, with gravity through the area centroid).

A motion is feasible when a wrench exists that satisfies all constraints with **equality on
the constraint complementary to the motion and strict inequality on every other inequality**
(App. D). Strictness is tested by maximising a common slack t (rows scaled to unit norm,
t ≤ 1): feasible iff t* > ``tol``. ``static`` requires every inequality strict.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import linprog

from ccr_replay.model.errors import ModelError
from ccr_replay.model.hand import PALM_HALF_LENGTH, hand_normal, hand_tangent
from ccr_replay.model.polygon import ConvexPolygon
from ccr_replay.model.se2 import wrap_angle
from ccr_replay.model.wrench_constraints import (
    GRAVITY,
    WrenchConstraints,
    face_interval_on_palm,
    gravity_terms,
    ground_friction_rows,
    ground_point_torque_row,
    hand_friction_rows,
    hand_torque_rows,
    max_normal_force_row,
)

__all__ = [
    "APPD_MU_PAIRS",
    "MAP_MOTIONS",
    "FeasibilityMap",
    "FeasibilityParams",
    "PivotConfiguration",
    "appd_constraints",
    "feasibility_map",
    "motion_feasible",
    "pivot_configuration",
]

#: The motions of Figs. D-7/D-8, in the order of the maps.
MAP_MOTIONS = ("static", "hand_slide_left", "hand_slide_right", "object_slide_left",
               "object_slide_right")
#: The three (μ_h, μ_g) pairs of App. D.
APPD_MU_PAIRS = ((0.1, 0.5), (0.3, 0.3), (0.5, 0.1))


@dataclass(frozen=True)
class FeasibilityParams:
    """Parameters of the App. D analysis (defaults: App. D).

    Attributes:
        mu_hand: palm–object friction coefficient μ_h [-].
        mu_ground: object–ground friction coefficient μ_g [-].
        half_length: palm half-length l = a [m] (App. D: 2a = 10 cm).
        gravity: g [m/s²].
        theta_min_deg, theta_max_deg, n_theta: grid of θ [deg] (App. D: −60°…60°).
        s_min, s_max, n_s: grid of s [m] (App. D: −4…4 cm).
        max_normal_force: optional limit F_n ≤ f_max [N] (App. D: none → 0).
        tol: slack threshold for "strict" inequalities (unit-norm rows; N or N·m scale).
        hand_face: object face touched by the palm (−1: face 0).
        ground_vertex: object vertex on the ground (−1: the vertex farthest from the face,
            the lowest-index one on a tie).
    """

    mu_hand: float = 0.3
    mu_ground: float = 0.3
    half_length: float = PALM_HALF_LENGTH
    gravity: float = GRAVITY
    theta_min_deg: float = -60.0
    theta_max_deg: float = 60.0
    n_theta: int = 49
    s_min: float = -0.04
    s_max: float = 0.04
    n_s: int = 33
    max_normal_force: float = 0.0
    tol: float = 1e-7
    hand_face: int = -1
    ground_vertex: int = -1


@dataclass(frozen=True)
class PivotConfiguration:
    """The App. D geometry for one (θ, s): poses in P [m, m, rad] and contact data."""

    theta_h: float
    s_hand: float
    object_pose: NDArray[np.float64]
    hand_pose: NDArray[np.float64]
    hand_face: int
    ground_vertex: int
    ground_point: NDArray[np.float64]
    valid: bool  # False when another vertex would be below the ground


def _default_contacts(polygon: ConvexPolygon, hand_face: int, ground_vertex: int
                      ) -> tuple[int, int]:
    face = 0 if hand_face < 0 else hand_face % polygon.n
    if ground_vertex < 0:
        # the vertex farthest behind the face; on a tie (a face parallel to it) the first
        h = polygon.vertices @ polygon.normals[face]
        ground_vertex = int(np.flatnonzero(h <= h.min() + 1e-9)[0])
    return face, ground_vertex % polygon.n


def pivot_configuration(polygon: ConvexPolygon, theta_h: float, s_hand: float,
                        hand_face: int = -1, ground_vertex: int = -1) -> PivotConfiguration:
    """Place the object on its ground vertex at the origin and the palm flush on its face."""
    face, gv = _default_contacts(polygon, hand_face, ground_vertex)
    phi_c = float(polygon.phi[face])
    theta_o = float(wrap_angle(theta_h + np.pi / 2 - phi_c))
    c, s = np.cos(theta_o), np.sin(theta_o)
    R = np.array([[c, -s], [s, c]])
    r_o = -R @ polygon.vertices[gv]
    t_h, n_h = hand_tangent(theta_h), hand_normal(theta_h)
    r_h = r_o + s_hand * t_h - float(polygon.d[face]) * n_h
    world = polygon.vertices @ R.T + r_o
    valid = bool(np.all(world[:, 1] >= -1e-9))
    return PivotConfiguration(theta_h, s_hand, np.array([*r_o, theta_o]),
                              np.array([*r_h, theta_h]), face, gv, np.zeros(2), valid)


def _appd_rows_batch(polygon: ConvexPolygon, mass: float, theta_h: NDArray[np.float64],
                     s_hand: NDArray[np.float64], params: FeasibilityParams):
    """Vectorised `pivot_configuration` + `appd_constraints` for C cells: returns
    (A (C, k, 3), b (C, k), valid (C,)) with the rows in `appd_constraints`' order. A test
    checks it against the per-cell construction."""
    face, gv = _default_contacts(polygon, params.hand_face, params.ground_vertex)
    phi_c, d_c = float(polygon.phi[face]), float(polygon.d[face])
    th_o = theta_h + np.pi / 2 - phi_c
    co, so = np.cos(th_o), np.sin(th_o)
    R = np.stack([np.stack([co, -so], -1), np.stack([so, co], -1)], -2)  # (C, 2, 2)
    r_o = -np.einsum("cij,j->ci", R, polygon.vertices[gv])
    t_h = np.stack([np.cos(theta_h), np.sin(theta_h)], -1)
    n_h = np.stack([np.sin(theta_h), -np.cos(theta_h)], -1)
    r_h = r_o + s_hand[:, None] * t_h - d_c * n_h
    world_y = np.einsum("cj,nj->cn", R[:, 1, :], polygon.vertices) + r_o[:, 1:2]
    valid = np.all(world_y >= -1e-9, axis=1)
    ends = np.einsum("cij,nj->cni", R, np.stack(polygon.face(face))) + r_o[:, None, :]
    u = np.einsum("cni,ci->cn", ends - r_h[:, None, :], t_h)
    lo, hi = u.min(axis=1), u.max(axis=1)
    alpha, beta = gravity_terms(polygon.vertices[gv], polygon.centroid, mass, params.gravity)
    tau_g = alpha * co + beta * so
    C = theta_h.size
    zeros, ones = np.zeros(C), np.ones(C)
    mu_h, mu_g, l = params.mu_hand, params.mu_ground, params.half_length
    mg = mass * params.gravity

    def force_row(direction: tuple[float, float]) -> NDArray[np.float64]:
        dvec = np.asarray(direction)
        return np.stack([n_h @ dvec, t_h @ dvec, zeros], -1)

    cross = lambda a, b: a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]  # noqa: E731
    rows = [
        np.stack([-mu_h * ones, ones, zeros], -1),
        np.stack([-mu_h * ones, -ones, zeros], -1),
        force_row((1.0, mu_g)),
        force_row((-1.0, mu_g)),
        np.stack([-l * ones, zeros, ones], -1),
        np.stack([-l * ones, zeros, -ones], -1),
        np.stack([lo, zeros, ones], -1),
        np.stack([-hi, zeros, -ones], -1),
        np.stack([cross(r_h, n_h), cross(r_h, t_h), ones], -1),  # ground point at the origin
    ]
    bounds = [zeros, zeros, mu_g * mg * ones, mu_g * mg * ones, zeros, zeros, zeros, zeros,
              -tau_g]
    if params.max_normal_force > 0:
        rows.append(np.stack([ones, zeros, zeros], -1))
        bounds.append(params.max_normal_force * ones)
    return np.stack(rows, 1), np.stack(bounds, 1), valid


def appd_constraints(polygon: ConvexPolygon, mass: float, config: PivotConfiguration,
                     params: FeasibilityParams) -> WrenchConstraints:
    """The rows D.37–D.46 for one configuration (gravity acts at the area centroid)."""
    interval = face_interval_on_palm(polygon, config.object_pose, config.hand_pose,
                                     config.hand_face)
    alpha, beta = gravity_terms(polygon.vertices[config.ground_vertex], polygon.centroid,
                                mass, params.gravity)
    th_o = config.object_pose[2]
    tau_g = alpha * np.cos(th_o) + beta * np.sin(th_o)
    groups: list = [
        hand_friction_rows(params.mu_hand),
        ground_friction_rows(params.mu_ground, mass, config.theta_h, gravity=params.gravity),
        hand_torque_rows(params.half_length, interval),
        ground_point_torque_row(config.hand_pose, config.ground_point, tau_g),
    ]
    if params.max_normal_force > 0:
        groups.append(max_normal_force_row(params.max_normal_force))
    return WrenchConstraints.of(*groups)


def _unit_rows_batch(A: NDArray[np.float64], b: NDArray[np.float64]
                     ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    nrm = np.linalg.norm(A, axis=2)
    nrm[nrm == 0] = 1.0
    return A / nrm[..., None], b / nrm


def _unit_rows(A: NDArray[np.float64], b: NDArray[np.float64]
               ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    nrm = np.linalg.norm(A, axis=1)
    nrm[nrm == 0] = 1.0
    return A / nrm[:, None], b / nrm


def _split(constraints: WrenchConstraints, motion: str):
    rows = constraints.rows
    if motion != "static" and not any(r.motion == motion for r in rows):
        raise ModelError(f"motion '{motion}' has no complementary constraint here "
                         f"(known: {sorted({r.motion for r in rows if r.motion})})")
    eq = [r for r in rows if r.kind == "eq" or r.motion == motion]
    ineq = [r for r in rows if not (r.kind == "eq" or r.motion == motion)]
    A_ub, b_ub = _unit_rows(np.array([r.coeffs for r in ineq]).reshape(-1, 3),
                            np.array([r.bound for r in ineq]))
    A_eq, b_eq = _unit_rows(np.array([r.coeffs for r in eq]).reshape(-1, 3),
                            np.array([r.bound for r in eq]))
    return A_ub, b_ub, A_eq, b_eq


def _max_slack_linprog(A_ub, b_ub, A_eq, b_eq):
    """max t s.t. A_ub w + t ≤ b_ub, A_eq w = b_eq, t ≤ 1 with scipy's HiGHS."""
    res = linprog(
        np.array([0.0, 0.0, 0.0, -1.0]),
        A_ub=np.hstack([A_ub, np.ones((len(b_ub), 1))]) if len(b_ub) else None,
        b_ub=b_ub if len(b_ub) else None,
        A_eq=np.hstack([A_eq, np.zeros((len(b_eq), 1))]) if len(b_eq) else None,
        b_eq=b_eq if len(b_eq) else None,
        bounds=[(None, None)] * 3 + [(None, 1.0)],
        method="highs",
    )
    if res.status != 0:
        return -np.inf, None
    return float(-res.fun), np.asarray(res.x[:3])


def _max_slack_vertices(A_ub, b_ub, A_eq, b_eq):
    """The same LP solved exactly by enumerating the vertices of the (λ, t) polyhedron,
    with w = w₀ + N λ parametrising the equalities. Returns None when the polyhedron has no
    vertex (rank deficient), so that the caller falls back to linprog."""
    if len(b_eq):
        _, sv, vt = np.linalg.svd(A_eq)
        rank = int(np.sum(sv > 1e-12 * max(1.0, sv[0])))
        w0 = np.linalg.lstsq(A_eq, b_eq, rcond=None)[0]
        if np.linalg.norm(A_eq @ w0 - b_eq) > 1e-9 * max(1.0, np.linalg.norm(b_eq)):
            return -np.inf, None  # inconsistent equalities
        N = vt[rank:].T
    else:
        w0, N = np.zeros(3), np.eye(3)
    k = N.shape[1]
    # rows on z = (λ, t): [A_ub N, 1] z ≤ b_ub − A_ub w₀, and t ≤ 1
    M = np.vstack([np.hstack([A_ub @ N, np.ones((len(b_ub), 1))]), np.eye(k + 1)[-1:]])
    h = np.concatenate([b_ub - A_ub @ w0, [1.0]])
    if np.linalg.matrix_rank(M) < k + 1:
        return None
    combos = np.array(list(itertools.combinations(range(M.shape[0]), k + 1)))
    sub = M[combos]  # (n_combo, k+1, k+1)
    det = np.linalg.det(sub)
    ok = np.abs(det) > 1e-12
    if not np.any(ok):
        return None
    z = np.linalg.solve(sub[ok], h[combos[ok]][..., None])[..., 0]
    feas = np.all(z @ M.T <= h + 1e-9, axis=1)
    if not np.any(feas):
        return -np.inf, None
    zf = z[feas]
    best = int(np.argmax(zf[:, -1]))
    return float(zf[best, -1]), w0 + N @ zf[best, :k]


def _batch_max_slack(A_ub, b_ub, A_eq, b_eq):
    """Vectorised `_max_slack_vertices` over C cells with the same row structure:
    A_ub (C, m, 3), b_ub (C, m), A_eq (C, r, 3), b_eq (C, r). Returns t* (C,), NaN where a
    cell needs the linprog fallback (rank-deficient equalities or polyhedron)."""
    C, m = b_ub.shape
    r = b_eq.shape[1]
    t_best = np.full(C, -np.inf)
    if r:
        _, sv, vt = np.linalg.svd(A_eq)
        bad = np.any(sv < 1e-12 * np.maximum(1.0, sv[:, :1]), axis=1)
        w0 = np.einsum("cij,cj->ci", np.linalg.pinv(A_eq), b_eq)
        N = np.transpose(vt[:, r:, :], (0, 2, 1))  # (C, 3, k)
    else:
        bad = np.zeros(C, dtype=bool)
        w0 = np.zeros((C, 3))
        N = np.broadcast_to(np.eye(3), (C, 3, 3))
    k = N.shape[2]
    M = np.concatenate([np.einsum("cmi,cik->cmk", A_ub, N), np.ones((C, m, 1))], axis=2)
    M = np.concatenate([M, np.broadcast_to(np.eye(k + 1)[-1], (C, 1, k + 1))], axis=1)
    h = np.concatenate([b_ub - np.einsum("cmi,ci->cm", A_ub, w0), np.ones((C, 1))], axis=1)
    combos = np.array(list(itertools.combinations(range(m + 1), k + 1)))
    sub = M[:, combos]  # (C, n_combo, k+1, k+1)
    det = np.linalg.det(sub)
    ok = np.abs(det) > 1e-12
    safe = np.where(ok[..., None, None], sub, np.eye(k + 1))
    z = np.linalg.solve(safe, h[:, combos][..., None])[..., 0]  # (C, n_combo, k+1)
    feas = ok & np.all(np.einsum("cnk,cmk->cnm", z, M) <= h[:, None, :] + 1e-9, axis=2)
    t_cand = np.where(feas, z[..., -1], -np.inf)
    t_best = t_cand.max(axis=1)
    rank_ok = np.linalg.matrix_rank(M) == k + 1
    t_best[bad | ~rank_ok] = np.nan
    return t_best


def motion_feasible(constraints: WrenchConstraints, motion: str, tol: float = 1e-7,
                    solver: str = "vertices") -> tuple[bool, NDArray[np.float64] | None]:
    """Whether ``motion`` ("static" or a complementary motion name) is quasi-statically
    feasible, and a witness wrench (F_n, F_t, τ) when it is (App. D's test, see module doc).

    ``solver``: "linprog" (scipy HiGHS, the reference) or "vertices" (exact vertex
    enumeration of the same LP, ~30× faster for these 3-variable problems; falls back to
    linprog when the polyhedron has no vertex). A test checks that both agree.
    """
    A_ub, b_ub, A_eq, b_eq = _split(constraints, motion)
    if solver == "linprog":
        t, w = _max_slack_linprog(A_ub, b_ub, A_eq, b_eq)
    elif solver == "vertices":
        out = _max_slack_vertices(A_ub, b_ub, A_eq, b_eq)
        t, w = out if out is not None else _max_slack_linprog(A_ub, b_ub, A_eq, b_eq)
    else:
        raise ModelError(f"unknown solver '{solver}' (use 'vertices' or 'linprog')")
    if t <= tol:
        return False, None
    return True, w


@dataclass(frozen=True)
class FeasibilityMap:
    """Feasible regions over the (θ, s) grid for one (μ_h, μ_g).

    ``theta`` [rad] (n_theta,), ``s`` [m] (n_s,), ``maps[motion]`` boolean (n_theta, n_s);
    ``valid`` marks grid cells where the geometry is possible (no vertex below the ground).
    """

    theta: NDArray[np.float64]
    s: NDArray[np.float64]
    mu_hand: float
    mu_ground: float
    maps: dict[str, NDArray[np.bool_]] = field(default_factory=dict)
    valid: NDArray[np.bool_] | None = None

    def fraction(self, motion: str) -> float:
        """Fraction of grid cells in which ``motion`` is feasible."""
        return float(np.mean(self.maps[motion]))

    def to_dict(self) -> dict:
        """JSON-friendly: theta_deg, s_m, mu_hand, mu_ground, fraction, one matrix per motion
        (rows: θ, columns: s)."""
        out: dict = {
            "mu_hand": self.mu_hand,
            "mu_ground": self.mu_ground,
            "theta_deg": np.degrees(self.theta).round(9).tolist(),
            "s_m": self.s.round(12).tolist(),
            "fraction": {m: self.fraction(m) for m in self.maps},
        }
        for m, grid in self.maps.items():
            out[m] = grid.astype(bool).tolist()
        return out


def feasibility_map(polygon: ConvexPolygon, mass: float, params: FeasibilityParams,
                    theta: ArrayLike | None = None, s: ArrayLike | None = None,
                    motions: tuple[str, ...] = MAP_MOTIONS, solver: str = "vertices"
                    ) -> FeasibilityMap:
    """Evaluate `motion_feasible` for every motion over the (θ, s) grid (App. D, Figs. D-7,
    D-8). ``theta`` [rad] and ``s`` [m] default to the grid of ``params``."""
    if not mass > 0:
        raise ModelError(f"mass must be > 0 kg, got {mass}")
    th = (np.radians(np.linspace(params.theta_min_deg, params.theta_max_deg, params.n_theta))
          if theta is None else np.asarray(theta, dtype=float))
    ss = (np.linspace(params.s_min, params.s_max, params.n_s) if s is None
          else np.asarray(s, dtype=float))
    maps = {m: np.zeros((th.size, ss.size), dtype=bool) for m in motions}
    TH, SS = np.meshgrid(th, ss, indexing="ij")
    if solver == "vertices":
        A, b, ok = _appd_rows_batch(polygon, mass, TH.ravel(), SS.ravel(), params)
        valid = ok.reshape(TH.shape)
        # row roles from the per-cell reference construction (same order)
        ref = appd_constraints(polygon, mass, pivot_configuration(
            polygon, float(th[0]), float(ss[0]), params.hand_face, params.ground_vertex), params)
        idx = np.flatnonzero(ok)
        for m in motions if idx.size else ():
            if m != "static" and m not in ref.motions:
                raise ModelError(f"motion '{m}' has no complementary constraint here")
            is_eq = np.array([r.kind == "eq" or r.motion == m for r in ref.rows])
            A_ub, b_ub = _unit_rows_batch(A[idx][:, ~is_eq], b[idx][:, ~is_eq])
            A_eq, b_eq = _unit_rows_batch(A[idx][:, is_eq], b[idx][:, is_eq])
            t = _batch_max_slack(A_ub, b_ub, A_eq, b_eq)
            for n in np.flatnonzero(np.isnan(t)):  # rank-deficient cells: reference LP
                t[n] = _max_slack_linprog(A_ub[n], b_ub[n], A_eq[n], b_eq[n])[0]
            flat = np.zeros(TH.size, dtype=bool)
            flat[idx] = t > params.tol
            maps[m] = flat.reshape(TH.shape)
        return FeasibilityMap(th, ss, params.mu_hand, params.mu_ground, maps, valid)
    valid = np.zeros(TH.shape, dtype=bool)
    for i, t in enumerate(th):
        for j, sj in enumerate(ss):
            cfg = pivot_configuration(polygon, float(t), float(sj), params.hand_face,
                                      params.ground_vertex)
            valid[i, j] = cfg.valid
            if cfg.valid:
                rows = appd_constraints(polygon, mass, cfg, params)
                for m in motions:
                    maps[m][i, j] = motion_feasible(rows, m, params.tol, solver)[0]
    return FeasibilityMap(th, ss, params.mu_hand, params.mu_ground, maps, valid)
