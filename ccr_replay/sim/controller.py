"""The contact configuration controller of thesis Ch. 4 (eqs. 4.3–4.5; DESIGN §4).

Per control step a QP over the wrench increment Δw = (ΔF_n, ΔF_t, Δτ) in hand components
(w is exerted by the hand on the object, torque about the TCP; DESIGN §2):

    min  Σ_i (c_i v_i·Δw + K_i ẽ_i)² + ρ‖Δw‖²,   ẽ_i = (2/π) atan(e_i / scale_i)
    s.t. a_j·Δw ≤ −γ_j s_j,   s_j = a_j·w_meas − b_j,   γ_j = tr0_j (s_j < 0) | tr1_j (s_j ≥ 0)

solved with OSQP (on failure Δw = 0); then the impedance target moves by
Δx_tar = g·K⁻¹·R(θ_h)·Δw (R: hand components → P), g = gain_per_second / control_hz
(the reference 25/200 = 0.125 at 200 Hz). The target accumulates; there is no other integrator.

Cost directions v_i (Table 4.1): object rotation about the pivot p, v = (−d_s, d_d, 1) with
d = r_h − p (v·w is the hand torque about p); hand sliding (0, 1, 0); ground sliding the
horizontal force direction (sin θ_h, cos θ_h, 0); normal force (1, 0, 0) with e = F_n − N_tar.
Errors: θ_o − θ_ref (wrapped); (s_h − s_h,start) − Δs_h,ref; (s_g − s_g,start) − Δs_g,ref, the
references ramping linearly from 0 to the commanded increment over `ramp`·duration.

Wrench constraints (Table 4.2), rows a in hand components: hand friction
(−sin φ, ±cos φ, 0)·w ≤ −margin (φ = atan μ_h); palm torque |τ| ≤ 0.84·l·F_n − 0.03;
F_n ≤ 32 N; F_n ≥ 1 N; ground contact F_y ≤ 0; ground friction |F_x| ≤ μ_g (mg − F_y) − margin
(unit rows, eqs. 2.46–2.47); ground flush torques about the two contact vertices.
The compositions of Table 4.3 are in `_COMPOSITION`. The simulator feeds the controller the
true object state and true parameters (a perfect estimator) with the conservative margins below.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
import osqp
from numpy.typing import NDArray
from scipy import sparse

__all__ = ["CcrController", "ControlState", "ControllerParams"]


@dataclass(frozen=True)
class ControllerParams:
    """Gains, constraints and margins of the CCR controller (defaults: DESIGN §4 reference).

    Each cost term has a gain K [1], an error scale and a weight c; each constraint a pair of
    slack gains (tr0 when satisfied, tr1 when violated).
    """

    gain_per_second: float = 25.0  #: g·control rate [1/s] (reference g = 25/200 at 200 Hz)
    regularisation: float = 1e-5  #: ρ on ‖Δw‖²
    theta_gain: float = 600.0
    theta_scale: float = 0.3  #: rad
    theta_weight: float = 60.0
    s_hand_gain: float = 1.0
    s_hand_scale: float = 0.0005  #: m
    s_hand_weight: float = 0.3
    s_ground_gain: float = 800.0
    s_ground_scale: float = 0.006  #: m
    s_ground_weight: float = 60.0
    normal_gain: float = 0.2
    normal_scale: float = 8.0  #: N
    normal_weight: float = 1.0
    normal_target: float = 20.0  #: N, N_tar
    normal_max: float = 32.0  #: N
    normal_min: float = 1.0  #: N
    mu_scale: float = 0.9  #: the true μ's are scaled by this (conservative)
    hand_friction_margin: float = 1.0  #: N (reference: 3 N on an estimated μ_h)
    ground_friction_margin: float = 1.8  #: N
    torque_ratio: float = 0.84  #: |COP| ≤ ratio·l
    torque_margin: float = 0.03  #: N m
    flush_torque_margin: float = 0.01  #: N m
    radial_force: tuple[float, float] = (8.0, 15.0)  #: N, corner–corner pivot bounds
    tr_hand_friction: tuple[float, float] = (0.5, 3.0)
    tr_torque: tuple[float, float] = (0.8, 6.0)
    tr_normal_max: tuple[float, float] = (0.3, 3.0)
    tr_normal_min: tuple[float, float] = (1.0, 1.0)
    tr_ground_contact: tuple[float, float] = (1.0, 1.0)
    tr_ground_friction: tuple[float, float] = (0.9, 1.0)
    tr_flush: tuple[float, float] = (0.9, 1.0)
    max_step: tuple[float, float, float] = (0.002, 0.002, 0.02)  #: m, m, rad per control step
    max_offset: tuple[float, float, float] = (0.025, 0.025, 0.05)  #: |x_tar − x_h| bound


@dataclass
class ControlState:
    """What the controller sees at one control step (P frame, DESIGN §2).

    wrench: measured hand-on-object wrench in hand components (F_n, F_t, τ) [N, N, N m];
    hand_pose: measured (x_h, y_h, θ_h); theta_o [rad], s_hand [m], s_ground [m];
    ground_vertices: (k, 2) object vertices in ground contact [m] (k = 0..2), left to right;
    com: object COM in P [m]; walls: wall face x in P by name; hand_segment: the flush
    palm–object contact segment as offsets (lo, hi) along t̂_h from the TCP [m] (None: the
    whole palm, −l..l).
    """

    wrench: NDArray[np.float64]
    hand_pose: NDArray[np.float64]
    theta_o: float
    s_hand: float
    s_ground: float
    ground_vertices: NDArray[np.float64]
    com: NDArray[np.float64]
    lowest_vertex: NDArray[np.float64]
    walls: dict[str, float] = field(default_factory=dict)
    hand_segment: tuple[float, float] | None = None


# Table 4.3 compositions: cost terms and constraint sets per primitive.
#   costs: "theta", "s_hand", "s_ground", "normal"
#   constraints: hand_pos / hand_neg (hand friction rows: F_t ≤ μF_n prevents the hand sliding
#   +t̂_h, −F_t ≤ μF_n prevents −t̂_h), torque, normal_max, normal_min, ground_contact,
#   ground_right / ground_left (ground friction: prevents the object sliding +x / −x),
#   flush (ground flush torques when the object sits on an edge), radial.
_ALL_STICK = ("hand_pos", "hand_neg", "torque", "normal_max", "normal_min",
              "ground_right", "ground_left")
_COMPOSITION: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "hold": (("theta", "normal"), (*_ALL_STICK, "flush")),
    "pivot": (("theta", "normal"), _ALL_STICK),
    "slide_object_left": (("theta", "s_ground"),
                          ("hand_pos", "hand_neg", "torque", "normal_max", "normal_min",
                           "ground_right", "ground_contact", "flush")),
    "slide_object_right": (("theta", "s_ground"),
                           ("hand_pos", "hand_neg", "torque", "normal_max", "normal_min",
                            "ground_left", "ground_contact", "flush")),
    "slide_hand_left": (("theta", "s_hand", "normal"),
                        ("hand_pos", "torque", "normal_max", "normal_min", "ground_right",
                         "ground_left", "flush")),
    "slide_hand_right": (("theta", "s_hand", "normal"),
                         ("hand_neg", "torque", "normal_max", "normal_min", "ground_right",
                          "ground_left", "flush")),
    "wall_pivot": (("theta", "normal"),
                   ("hand_pos", "hand_neg", "torque", "normal_max", "normal_min",
                    "ground_contact", "wall_ground")),
    "slide_hand_wall_left": (("s_hand", "normal"),
                             ("hand_pos", "torque", "normal_max", "normal_min", "wall_ground",
                              "flush")),
    "slide_hand_wall_right": (("s_hand", "normal"),
                              ("hand_neg", "torque", "normal_max", "normal_min", "wall_ground",
                               "flush")),
    "corner_pivot": (("theta",), ("normal_max", "radial")),
}
_MAX_ROWS = 12


def _shape(e: float, scale: float) -> float:
    return (2.0 / math.pi) * math.atan(e / scale)


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


class CcrController:
    """The QP controller; `start` a primitive, then call `step` at the control rate.

    Args:
        params: gains and margins.
        stiffness: impedance K (x, y, θ) [N/m, N/m, N m/rad].
        control_hz: control rate [Hz].
        mu_hand, mu_ground: true friction coefficients (scaled by `params.mu_scale`).
        weight: object weight m·g [N].
        palm_half_length: l [m].
    """

    def __init__(self, params: ControllerParams, stiffness: tuple[float, float, float],
                 control_hz: float, mu_hand: float, mu_ground: float, weight: float,
                 palm_half_length: float) -> None:
        self.params = params
        self.K = np.asarray(stiffness, dtype=float)
        self.g = params.gain_per_second / control_hz
        self.mu_hand = mu_hand * params.mu_scale
        self.mu_ground = mu_ground * params.mu_scale
        self.weight = weight
        self.l = palm_half_length
        self.primitive = "hold"
        self._costs: tuple[str, ...] = ()
        self._cons: tuple[str, ...] = ()
        self.failures = 0  #: QP steps with no solution at all (Δw = 0)
        self.relaxed = 0  #: QP steps solved only after relaxing violated constraints
        self._solver: osqp.OSQP | None = None

    # Primitive --------------------------------------------------------------------------------

    def start(self, name: str, state: ControlState, *, delta_theta_o: float = 0.0,
              delta_s_ground: float = 0.0, delta_s_hand: float = 0.0, duration: float = 1.0,
              ramp: float = 0.6, normal_target: float | None = None) -> None:
        """Begin primitive `name` (a key of the Table 4.3 compositions) from `state`."""
        if name not in _COMPOSITION:
            raise ValueError(f"the controller has no composition for primitive {name!r}")
        self.primitive = name
        self._costs, self._cons = _COMPOSITION[name]
        self.theta0 = state.theta_o
        self.s_hand0 = state.s_hand
        self.s_ground0 = state.s_ground
        self.d_theta = delta_theta_o
        self.d_s_ground = delta_s_ground
        self.d_s_hand = delta_s_hand
        self.ramp_time = max(ramp * duration, 1e-6)
        self.normal_target = (normal_target if normal_target is not None
                              else self.params.normal_target)
        if name == "corner_pivot":
            self.normal_target = 0.5 * sum(self.params.radial_force)
        self.pivot_side = int(np.sign(delta_theta_o))  # +1: CCW, pivot on the left vertex

    def reference(self, t: float) -> float:
        """Fraction of the commanded increment reached by the reference at time `t` [s]."""
        return min(max(t / self.ramp_time, 0.0), 1.0)

    # Geometry helpers -------------------------------------------------------------------------

    def pivot_point(self, state: ControlState) -> NDArray[np.float64]:
        """Pivot p of the rotation cost: the ground contact vertex (left for CCW, right for CW)
        of a flush contact, else the single contact vertex, else the lowest vertex."""
        gv = state.ground_vertices
        if len(gv) == 0:
            return state.lowest_vertex
        if len(gv) == 1 or self.pivot_side == 0:
            return gv.mean(axis=0) if self.pivot_side == 0 else gv[0]
        return gv[0] if self.pivot_side > 0 else gv[-1]

    @staticmethod
    def _torque_row(hand_pose: NDArray[np.float64], p: NDArray[np.float64]
                    ) -> NDArray[np.float64]:
        """v with v·w = torque about p of the hand wrench (hand components)."""
        th = hand_pose[2]
        t = np.array([math.cos(th), math.sin(th)])
        n = np.array([math.sin(th), -math.cos(th)])
        d = hand_pose[:2] - p
        return np.array([-float(d @ t), float(d @ n), 1.0])

    # One step ---------------------------------------------------------------------------------

    def _rows(self, state: ControlState
              ) -> list[tuple[str, NDArray[np.float64], float, tuple[float, float]]]:
        """Constraint rows (key, a, b, (tr0, tr1)) of the current primitive, a·w ≤ b."""
        pr = self.params
        th = float(state.hand_pose[2])
        s, c = math.sin(th), math.cos(th)
        # P rows → hand components: a_hand = Rᵀ a_P, R = [[n_x, t_x, 0], [n_y, t_y, 0], [0,0,1]]
        R = np.array([[s, c, 0.0], [-c, s, 0.0], [0.0, 0.0, 1.0]])
        rows = []
        phi = math.atan(self.mu_hand)
        mu_g = self.mu_ground
        ng = math.hypot(1.0, mu_g)
        for key in self._cons:
            if key == "hand_pos":
                rows.append((key, np.array([-math.sin(phi), math.cos(phi), 0.0]),
                             -pr.hand_friction_margin, pr.tr_hand_friction))
            elif key == "hand_neg":
                rows.append((key, np.array([-math.sin(phi), -math.cos(phi), 0.0]),
                             -pr.hand_friction_margin, pr.tr_hand_friction))
            elif key == "torque":
                # COP c = −τ/F_n inside the contact segment shrunk to `torque_ratio` of it
                # (the whole palm: |τ| ≤ 0.84·l·F_n − margin, DESIGN §4)
                lo, hi = -self.l, self.l
                if state.hand_segment is not None:
                    lo = max(lo, state.hand_segment[0])
                    hi = min(hi, state.hand_segment[1])
                mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo) * pr.torque_ratio
                rows.append((key, np.array([mid - half, 0.0, 1.0]), -pr.torque_margin,
                             pr.tr_torque))
                rows.append((key, np.array([-(mid + half), 0.0, -1.0]), -pr.torque_margin,
                             pr.tr_torque))
            elif key == "normal_max":
                rows.append((key, np.array([1.0, 0.0, 0.0]), pr.normal_max, pr.tr_normal_max))
            elif key == "normal_min":
                rows.append((key, np.array([-1.0, 0.0, 0.0]), -pr.normal_min, pr.tr_normal_min))
            elif key == "ground_contact":
                rows.append((key, R.T @ np.array([0.0, 1.0, 0.0]), 0.0, pr.tr_ground_contact))
            elif key in ("ground_right", "ground_left", "wall_ground"):
                sides = {"ground_right": (1.0,), "ground_left": (-1.0,)}.get(key)
                if sides is None:  # wall support: keep only the side away from the wall
                    sides = tuple(sd for sd, w in ((1.0, "wall_right"), (-1.0, "wall_left"))
                                  if w not in state.walls)
                for sd in sides:
                    a_p = np.array([sd, mu_g, 0.0]) / ng
                    b = mu_g * self.weight / ng - pr.ground_friction_margin
                    rows.append((key, R.T @ a_p, b, pr.tr_ground_friction))
            elif key == "flush" and len(state.ground_vertices) >= 2:
                pl, prt = state.ground_vertices[0], state.ground_vertices[-1]
                xc = float(state.com[0])
                vR = self._torque_row(state.hand_pose, prt)
                vL = self._torque_row(state.hand_pose, pl)
                rows.append((key, -vR, (prt[0] - xc) * self.weight - pr.flush_torque_margin,
                             pr.tr_flush))
                rows.append((key, vL, (xc - pl[0]) * self.weight - pr.flush_torque_margin,
                             pr.tr_flush))
            elif key == "radial":
                p = self.pivot_point(state)
                d = p - state.hand_pose[:2]
                dn = d / max(np.linalg.norm(d), 1e-9)
                a_p = np.array([dn[0], dn[1], 0.0])
                lo, hi = pr.radial_force
                rows.append((key, R.T @ a_p, hi, pr.tr_normal_max))
                rows.append((key, -(R.T @ a_p), -lo, pr.tr_normal_min))
        return rows

    def step(self, t: float, state: ControlState) -> NDArray[np.float64]:
        """Solve the QP at time `t` since the primitive start; return Δx_tar in P (x, y, θ)."""
        pr = self.params
        w = np.asarray(state.wrench, dtype=float)
        frac = self.reference(t)
        terms: list[tuple[NDArray[np.float64], float, float, float]] = []
        th = float(state.hand_pose[2])
        for key in self._costs:
            if key == "theta":
                v = self._torque_row(state.hand_pose, self.pivot_point(state))
                e = _wrap(state.theta_o - (self.theta0 + frac * self.d_theta))
                terms.append((v, pr.theta_weight, pr.theta_gain, _shape(e, pr.theta_scale)))
            elif key == "s_hand":
                e = (state.s_hand - self.s_hand0) - frac * self.d_s_hand
                terms.append((np.array([0.0, 1.0, 0.0]), pr.s_hand_weight, pr.s_hand_gain,
                              _shape(e, pr.s_hand_scale)))
            elif key == "s_ground":
                e = (state.s_ground - self.s_ground0) - frac * self.d_s_ground
                terms.append((np.array([math.sin(th), math.cos(th), 0.0]), pr.s_ground_weight,
                              pr.s_ground_gain, _shape(e, pr.s_ground_scale)))
            elif key == "normal":
                e = float(w[0]) - self.normal_target
                terms.append((np.array([1.0, 0.0, 0.0]), pr.normal_weight, pr.normal_gain,
                              _shape(e, pr.normal_scale)))
        H = pr.regularisation * np.eye(3)
        q = np.zeros(3)
        for v, c, k, et in terms:
            H += c * c * np.outer(v, v)
            q += c * k * et * v
        rows = self._rows(state)
        A = np.zeros((_MAX_ROWS, 3))
        u = np.full(_MAX_ROWS, np.inf)
        for j, (_key, a, b, (tr0, tr1)) in enumerate(rows[:_MAX_ROWS]):
            slack = float(a @ w) - b
            gamma = tr0 if slack < 0 else tr1
            A[j] = a
            u[j] = -gamma * slack
        dw = self._solve(2.0 * H, 2.0 * q, A, u)
        if dw is None:
            # Several violated constraints can contradict each other (the reference controller
            # then returns Δw = 0 and can stay stuck). Ask for a smaller share of each violated
            # row's correction (down to "no violation grows"), then keep only the normal-force
            # bounds.
            self.relaxed += 1
            for share in (0.5, 0.2, 0.0):
                u_share = np.where(u < 0.0, share * np.minimum(u, 0.0), u)
                dw = self._solve(2.0 * H, 2.0 * q, A, u_share)
                if dw is not None:
                    break
            if dw is None:
                keep = np.zeros(_MAX_ROWS, dtype=bool)
                for j, r in enumerate(rows[:_MAX_ROWS]):
                    keep[j] = r[0] in ("normal_max", "normal_min")
                dw = self._solve(2.0 * H, 2.0 * q, A, np.where(keep, np.maximum(u, 0.0),
                                                               np.inf))
            if dw is None:
                self.failures += 1
                dw = np.zeros(3)
        return self.target_increment(dw, th)

    def target_increment(self, dw: NDArray[np.float64], theta_h: float) -> NDArray[np.float64]:
        """Δx_tar = g·K⁻¹·R(θ_h)·Δw in P (x, y, θ), clipped to `max_step`."""
        s, c = math.sin(theta_h), math.cos(theta_h)
        dF = np.array([dw[0] * s + dw[1] * c, -dw[0] * c + dw[1] * s])
        dx = self.g * np.array([dF[0] / self.K[0], dF[1] / self.K[1], dw[2] / self.K[2]])
        lim = np.asarray(self.params.max_step)
        return np.clip(dx, -lim, lim)

    def _solve(self, P: NDArray[np.float64], q: NDArray[np.float64], A: NDArray[np.float64],
               u: NDArray[np.float64]) -> NDArray[np.float64] | None:
        # Fixed sparsity (dense 3×3 upper triangle, dense A) so that OSQP is set up once and
        # then only updated; rows not in use have u = +inf (1e20 for OSQP).
        Px = np.array([P[0, 0], P[0, 1], P[1, 1], P[0, 2], P[1, 2], P[2, 2]])
        l = np.full(len(u), -1e20)
        u_fin = np.where(np.isfinite(u), u, 1e20)
        Ax = A.T.reshape(-1)  # column-major values of the dense A
        if self._solver is None:
            P_pat = sparse.csc_matrix((Px, np.array([0, 0, 1, 0, 1, 2]),
                                       np.array([0, 1, 3, 6])), shape=(3, 3))
            nr = A.shape[0]
            A_pat = sparse.csc_matrix((Ax.copy(), np.tile(np.arange(nr), 3),
                                       np.arange(0, A.size + 1, nr)), shape=A.shape)
            self._solver = osqp.OSQP()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                self._solver.setup(P_pat, q, A_pat, l, u_fin, verbose=False, eps_abs=1e-7,
                                   eps_rel=1e-7, polishing=False, max_iter=4000,
                                   warm_starting=True)
        else:
            self._solver.update(Px=Px, q=q, Ax=Ax, l=l, u=u_fin)
        res = self._solver.solve(raise_error=False)
        status = str(getattr(res.info, "status", ""))
        if res.x is None or "solved" not in status.lower() or "inaccurate" in status.lower() \
                or not np.all(np.isfinite(res.x)):
            return None
        return np.asarray(res.x, dtype=float)
