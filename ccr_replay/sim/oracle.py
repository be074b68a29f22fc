"""The simulator's oracle: true state, contacts and wrenches from MuJoCo (DESIGN §3.3).

Everything is in the plane frame P. Forces come from MuJoCo's contacts (`mj_contactForce`,
summed per environment body); geometry (which object vertices / palm ends touch what) is decided
geometrically with `SolverSpec.contact_tolerance`, and the mode from the relative tangential
velocity at the contact against `SolverSpec.slip_speed`, signed as in ContactState.msg:
hand → relative motion of the hand along +t̂_h; ground → object along +x; walls → object along +y.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ccr_replay.sim.scene import Scene

__all__ = ["CONTACT_NAMES", "ContactInfo", "OracleSample", "observe"]

#: Contact names of the oracle, in publishing order.
CONTACT_NAMES: tuple[str, ...] = ("hand", "ground", "wall_left", "wall_right")


@dataclass
class ContactInfo:
    """One contact of the object (fields of ccr_msgs/ContactState)."""

    name: str
    geometry: str = "none"
    mode: str = "none"
    points: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 2)))
    object_vertices: list[int] = field(default_factory=list)
    normal: NDArray[np.float64] = field(default_factory=lambda: np.zeros(2))
    f_normal: float = 0.0
    f_tangent: float = 0.0
    slip_velocity: float = 0.0
    force: NDArray[np.float64] = field(default_factory=lambda: np.zeros(2))  #: on the object


@dataclass
class OracleSample:
    """The true state at one instant (fields of ccr_msgs/SimState, plus helpers).

    hand_pose, object_pose: (x, y, θ) in P (θ wrapped); vertices (N, 2) in P;
    wrench: noise-free hand-on-object wrench (F_x, F_y, τ about the TCP) [N, N, N m];
    hand_env_wrench: environment-on-hand wrench in P about the TCP (what the F/T feels);
    ground_x: x of the ground contact point (vertex, or centre of the contact edge, or the
    lowest vertex while off the ground) [m]; net_torque: torque about the object's COM of all
    contact forces on it (gravity has none there) [N m].
    """

    t: float
    hand_pose: NDArray[np.float64]
    object_pose: NDArray[np.float64]
    s_hand: float
    ground_x: float
    vertices: NDArray[np.float64]
    wrench: NDArray[np.float64]
    hand_env_wrench: NDArray[np.float64]
    contacts: dict[str, ContactInfo]
    com: NDArray[np.float64]
    net_torque: float = 0.0  #: N m, torque of all contact forces on the object about its COM


def _wrap(a: float) -> float:
    return float(np.arctan2(np.sin(a), np.cos(a)))


def _point_velocity(pose: NDArray[np.float64], vel: NDArray[np.float64],
                    p: NDArray[np.float64]) -> NDArray[np.float64]:
    d = p - pose[:2]
    return vel[:2] + vel[2] * np.array([-d[1], d[0]])


def _faces(scene: Scene) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Outward unit face normals (N, 2) and offsets (N,) of the polygon in the object frame."""
    cached = getattr(scene, "_faces_cache", None)
    if cached is None:
        V = scene.vertices
        E = np.roll(V, -1, axis=0) - V
        N = np.column_stack([E[:, 1], -E[:, 0]]) / np.linalg.norm(E, axis=1)[:, None]
        cached = (N, np.sum(N * V, axis=1))
        scene._faces_cache = cached  # type: ignore[attr-defined]
    return cached


def _static(scene: Scene) -> dict:
    """Per-scene constants of `observe` (body ids, geom → environment map), computed once."""
    st = getattr(scene, "_observe_static", None)
    if st is None:
        m = scene.model
        env = {int(scene.ground_geom): "ground",
               **{int(g): w for w, g in scene.wall_geoms.items()}}
        st = {
            "bodyid": m.geom_bodyid.copy(),
            "obj_body": int(m.geom_bodyid[scene.object_mesh_geom]),
            "palm_body": int(m.geom_bodyid[scene.palm_geom]),
            "env": env,
            "oq": int(scene.object_qpos[0]), "pq": int(scene.palm_qpos[0]),
            "od": int(scene.object_dof[0]), "pd": int(scene.palm_dof[0]),
            "contiguous": bool(np.all(np.diff(scene.object_qpos) == 1)
                               and np.all(np.diff(scene.palm_qpos) == 1)
                               and np.all(np.diff(scene.object_dof) == 1)
                               and np.all(np.diff(scene.palm_dof) == 1)),
        }
        scene._observe_static = st  # type: ignore[attr-defined]
    return st


def observe(scene: Scene, t: float, tolerance: float, slip_speed: float) -> OracleSample:
    """The oracle sample of the scene's current MuJoCo state at sim time `t` [s]."""
    d = scene.data
    st = _static(scene)
    if st["contiguous"]:
        qpos, qvel = d.qpos, d.qvel
        oq, pq, od, pd = st["oq"], st["pq"], st["od"], st["pd"]
        opose = np.array(qpos[oq:oq + 3])
        hpose = np.array(qpos[pq:pq + 3])
        ovel = np.array(qvel[od:od + 3])
        hvel = np.array(qvel[pd:pd + 3])
    else:  # pragma: no cover - our scenes always have contiguous planar joints
        opose, hpose = scene.object_pose(), scene.palm_pose()
        ovel, hvel = scene.object_velocity(), scene.palm_velocity()
    co, so = math.cos(opose[2]), math.sin(opose[2])
    Vo = scene.vertices
    V = np.column_stack([opose[0] + co * Vo[:, 0] - so * Vo[:, 1],
                         opose[1] + so * Vo[:, 0] + co * Vo[:, 1]])
    th = float(hpose[2])
    ct, sn = math.cos(th), math.sin(th)
    t_h = np.array([ct, sn])
    n_h = np.array([sn, -ct])
    rhx, rhy = float(hpose[0]), float(hpose[1])
    r_h = hpose[:2]
    obj_body, palm_body, env_of_geom = st["obj_body"], st["palm_body"], st["env"]
    bodyid = st["bodyid"]

    fsum = {name: [0.0, 0.0] for name in CONTACT_NAMES}
    c_o, s_o = math.cos(opose[2]), math.sin(opose[2])
    comx = float(opose[0]) + c_o * scene.com[0] - s_o * scene.com[1]
    comy = float(opose[1]) + s_o * scene.com[0] + c_o * scene.com[1]
    net_torque = 0.0
    hand_torque = 0.0  # torque about the TCP of the palm's forces on the object
    eh = [0.0, 0.0, 0.0]  # palm against ground / walls: environment on hand (F_x, F_y, τ)
    nc = d.ncon
    if nc:
        # Elliptic cones: efc_force at a contact's address holds (normal, tangent 1, tangent 2)
        # in the contact frame (what mj_contactForce returns); the normal points geom1 → geom2
        # and the force acts on geom2.
        con = d.contact
        geoms = np.asarray(con.geom[:nc]).tolist()
        addr = np.asarray(con.efc_address[:nc])
        frames = np.asarray(con.frame[:nc]).reshape(nc, 3, 3)
        pos = np.asarray(con.pos[:nc]).tolist()
        valid = addr >= 0
        f_c = np.zeros((nc, 3))
        f_c[valid] = d.efc_force[addr[valid, None] + np.arange(3)]
        f_world = np.einsum("kij,ki->kj", frames, f_c).tolist()
        valid_l = valid.tolist()
        for i in range(nc):
            if not valid_l[i]:
                continue
            g1, g2 = geoms[i]
            b1, b2 = int(bodyid[g1]), int(bodyid[g2])
            fx, fy = f_world[i][0], f_world[i][2]  # base (x, z) → P (x, y), on geom2
            px, py = pos[i][0] - rhx, pos[i][2] - rhy
            if obj_body in (b1, b2):
                if b1 == obj_body:
                    fx, fy, other = -fx, -fy, g2
                else:
                    other = g1
                net_torque += (pos[i][0] - comx) * fy - (pos[i][2] - comy) * fx
                if int(bodyid[other]) == palm_body:
                    acc = fsum["hand"]
                    acc[0] += fx
                    acc[1] += fy
                    hand_torque += px * fy - py * fx
                elif other in env_of_geom:
                    acc = fsum[env_of_geom[other]]
                    acc[0] += fx
                    acc[1] += fy
            elif palm_body in (b1, b2):
                if b1 == palm_body:
                    fx, fy = -fx, -fy
                eh[0] += fx
                eh[1] += fy
                eh[2] += px * fy - py * fx
    forces = {name: np.array(v) for name, v in fsum.items()}
    env_on_hand = np.array(eh)

    wrench = np.array([forces["hand"][0], forces["hand"][1], hand_torque])
    env_on_hand -= wrench

    contacts: dict[str, ContactInfo] = {}
    # hand: object vertices on the palm face, palm ends on the object
    rel_v = V - r_h
    on_palm = (rel_v @ n_h <= tolerance) & (np.abs(rel_v @ t_h) <= scene.palm_half_length)
    verts = [int(i) for i in np.flatnonzero(on_palm)]
    locs = [V[i] for i in verts]
    FN, FD = _faces(scene)
    for sgn in (-1.0, 1.0):
        end = r_h + sgn * scene.palm_half_length * t_h
        dp = end - opose[:2]
        p_obj = np.array([co * dp[0] + so * dp[1], -so * dp[0] + co * dp[1]])
        if float(np.max(FN @ p_obj - FD)) <= tolerance:
            locs.append(end)
    hand = ContactInfo("hand", normal=n_h.copy(), force=forces["hand"].copy())
    if locs:
        arr = np.array(locs)
        order = np.argsort(arr @ t_h)
        arr = arr[order]
        if len(arr) >= 2 and np.linalg.norm(arr[-1] - arr[0]) > 2 * tolerance:
            hand.geometry, hand.points = "flush", arr[[0, -1]]
        else:
            hand.geometry, hand.points = "point", arr.mean(axis=0, keepdims=True)
        hand.object_vertices = verts
        c = hand.points.mean(axis=0)
        rel = _point_velocity(hpose, hvel, c) - _point_velocity(opose, ovel, c)
        hand.slip_velocity = float(rel @ t_h)
    contacts["hand"] = hand

    # ground and walls: object vertices
    h = scene.ground_height
    env_specs = [("ground", np.array([0.0, 1.0]), lambda v: v[1] - h, 0)]
    if "wall_left" in scene.walls:
        xl = scene.walls["wall_left"]
        env_specs.append(("wall_left", np.array([1.0, 0.0]), lambda v, xl=xl: v[0] - xl, 1))
    if "wall_right" in scene.walls:
        xr = scene.walls["wall_right"]
        env_specs.append(("wall_right", np.array([-1.0, 0.0]), lambda v, xr=xr: xr - v[0], 1))
    for name, normal, dist, axis in env_specs:
        ci = ContactInfo(name, normal=normal, force=forces[name].copy())
        idx = [i for i, v in enumerate(V) if dist(v) <= tolerance]
        if idx:
            pts = V[idx]
            order = np.argsort(pts[:, 1 - axis])  # along the surface: x for ground, y for walls
            idx = [idx[k] for k in order]
            pts = pts[order]
            ci.object_vertices = idx
            if len(idx) >= 2:
                ci.geometry, ci.points = "flush", pts[[0, -1]]
            else:
                ci.geometry, ci.points = "point", pts
            c = ci.points.mean(axis=0)
            ci.slip_velocity = float(_point_velocity(opose, ovel, c)[axis])
        contacts[name] = ci
    for name in CONTACT_NAMES:
        ci = contacts.setdefault(name, ContactInfo(name))
        tangent = np.array([ci.normal[1], -ci.normal[0]])
        ci.f_normal = float(ci.force @ ci.normal)
        ci.f_tangent = float(ci.force @ tangent)
        if ci.geometry != "none":
            if abs(ci.slip_velocity) < slip_speed:
                ci.mode = "stick"
            else:
                ci.mode = "slide_positive" if ci.slip_velocity > 0 else "slide_negative"

    g = contacts["ground"]
    ground_x = float(g.points[:, 0].mean()) if g.geometry != "none" else \
        float(V[np.argmin(V[:, 1]), 0])
    c, s = np.cos(opose[2]), np.sin(opose[2])
    com = opose[:2] + np.array([c * scene.com[0] - s * scene.com[1],
                                s * scene.com[0] + c * scene.com[1]])
    return OracleSample(
        t=t,
        hand_pose=np.array([hpose[0], hpose[1], _wrap(hpose[2])]),
        object_pose=np.array([opose[0], opose[1], _wrap(opose[2])]),
        s_hand=float(t_h @ (r_h - opose[:2])),
        ground_x=ground_x, vertices=V, wrench=wrench, hand_env_wrench=env_on_hand,
        contacts=contacts, com=com, net_torque=net_torque,
    )
