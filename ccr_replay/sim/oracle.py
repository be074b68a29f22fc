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
    n_h = np.array([sn, -ct])
    rhx, rhy = float(hpose[0]), float(hpose[1])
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
    # Geometry with plain floats: the polygons have a handful of vertices.
    Vl = V.tolist()
    oxv, oyv, wov = float(ovel[0]), float(ovel[1]), float(ovel[2])
    ox, oy = float(opose[0]), float(opose[1])

    def obj_vel(px: float, py: float) -> tuple[float, float]:
        return oxv - wov * (py - oy), oyv + wov * (px - ox)

    # hand: object vertices on the palm face, palm ends on the object
    l = scene.palm_half_length
    locs: list[tuple[float, float, float]] = []  # (offset along t_h, x, y)
    verts = []
    for i, (vx, vy) in enumerate(Vl):
        dx, dy = vx - rhx, vy - rhy
        along = dx * ct + dy * sn
        if dx * sn - dy * ct <= tolerance and abs(along) <= l:
            locs.append((along, vx, vy))
            verts.append(i)
    FN, FD = _faces(scene)
    FNl, FDl = FN.tolist(), FD.tolist()
    for sgn in (-1.0, 1.0):
        ex, ey = rhx + sgn * l * ct, rhy + sgn * l * sn
        dx, dy = ex - ox, ey - oy
        px, py = co * dx + so * dy, -so * dx + co * dy
        if max(nx * px + ny * py - dd for (nx, ny), dd in zip(FNl, FDl, strict=True)) \
                <= tolerance:
            locs.append((sgn * l, ex, ey))
    hand = ContactInfo("hand", normal=n_h.copy(), force=forces["hand"].copy())
    if locs:
        locs.sort()
        a, b = locs[0], locs[-1]
        if len(locs) >= 2 and math.hypot(b[1] - a[1], b[2] - a[2]) > 2 * tolerance:
            hand.geometry, hand.points = "flush", np.array([a[1:], b[1:]])
            cx, cy = 0.5 * (a[1] + b[1]), 0.5 * (a[2] + b[2])
        else:
            cx = sum(p[1] for p in locs) / len(locs)
            cy = sum(p[2] for p in locs) / len(locs)
            hand.geometry, hand.points = "point", np.array([[cx, cy]])
        hand.object_vertices = verts
        hvx = float(hvel[0]) - float(hvel[2]) * (cy - rhy)
        hvy = float(hvel[1]) + float(hvel[2]) * (cx - rhx)
        ovx, ovy = obj_vel(cx, cy)
        hand.slip_velocity = (hvx - ovx) * ct + (hvy - ovy) * sn
    contacts["hand"] = hand

    # ground and walls: object vertices; (name, normal, signed distance, axis along surface)
    h = scene.ground_height
    specs: list[tuple[str, tuple[float, float], int]] = [("ground", (0.0, 1.0), 0)]
    dists = {"ground": [vy - h for _vx, vy in Vl]}
    if "wall_left" in scene.walls:
        xl = scene.walls["wall_left"]
        specs.append(("wall_left", (1.0, 0.0), 1))
        dists["wall_left"] = [vx - xl for vx, _vy in Vl]
    if "wall_right" in scene.walls:
        xr = scene.walls["wall_right"]
        specs.append(("wall_right", (-1.0, 0.0), 1))
        dists["wall_right"] = [xr - vx for vx, _vy in Vl]
    for name, normal, axis in specs:
        ci = ContactInfo(name, normal=np.array(normal), force=forces[name].copy())
        idx = [i for i, dv in enumerate(dists[name]) if dv <= tolerance]
        if idx:
            idx.sort(key=lambda i: Vl[i][1 - axis])  # along the surface: x ground, y walls
            ci.object_vertices = idx
            if len(idx) >= 2:
                p0, p1 = Vl[idx[0]], Vl[idx[-1]]
                ci.geometry, ci.points = "flush", np.array([p0, p1])
                cx, cy = 0.5 * (p0[0] + p1[0]), 0.5 * (p0[1] + p1[1])
            else:
                cx, cy = Vl[idx[0]]
                ci.geometry, ci.points = "point", np.array([[cx, cy]])
            ci.slip_velocity = obj_vel(cx, cy)[axis]
        contacts[name] = ci
    for name in CONTACT_NAMES:
        ci = contacts.setdefault(name, ContactInfo(name))
        nx, ny = float(ci.normal[0]), float(ci.normal[1])
        fx, fy = float(ci.force[0]), float(ci.force[1])
        ci.f_normal = fx * nx + fy * ny
        ci.f_tangent = fx * ny - fy * nx  # tangent = normal rotated by −90°: (n_y, −n_x)
        if ci.geometry != "none":
            if abs(ci.slip_velocity) < slip_speed:
                ci.mode = "stick"
            else:
                ci.mode = "slide_positive" if ci.slip_velocity > 0 else "slide_negative"

    g = contacts["ground"]
    if g.geometry != "none":
        ground_x = float(g.points[:, 0].mean())
    else:
        ground_x = min(Vl, key=lambda v: v[1])[0]
    com = np.array([comx, comy])
    return OracleSample(
        t=t,
        hand_pose=np.array([hpose[0], hpose[1], _wrap(hpose[2])]),
        object_pose=np.array([opose[0], opose[1], _wrap(opose[2])]),
        s_hand=(rhx - ox) * ct + (rhy - oy) * sn,
        ground_x=ground_x, vertices=V, wrench=wrench, hand_env_wrench=env_on_hand,
        contacts=contacts, com=com, net_torque=net_torque,
    )
