"""The MuJoCo scene of a scenario: ground, walls, object prism and impedance palm (DESIGN §4).

Frames: the MuJoCo world is `base` (REP-103, z up, gravity −z). The plane P is the base x–z
plane: x_P = x_base, y_P = z_base, z_P = −y_base (DESIGN §3.3); the camera sits at y_base < 0.

Both bodies move on planar joints: slide x_base, slide z_base and a hinge about −y_base (= z_P),
so their joint coordinates *are* their poses in P: object (x_o, y_o, θ_o) at the polygon's area
centroid, palm (x_h, y_h, θ_h) at the TCP (palm contact-face centre). In the palm body frame the
tangent t̂_h is +x and the normal n̂_h (into the object) is −z.

Impedance (eq. 4.1): MuJoCo `position` actuators with kp = K and kv = B on the three palm joints
give w = −K(x_h − x_tar) − B ẋ_h exactly in P coordinates (joint space = P), integrated
implicitly (`implicitfast`); the palm body is gravity-compensated (`gravcomp`). `data.ctrl` is
the impedance target x_tar (θ unwrapped, continuous with the hinge angle).

Contacts (all explicit `<pair>`s with per-pair friction, elliptic cones, DESIGN §12 settings):
small spheres at the object's vertices touch the ground, the walls and the palm face; small
spheres at the palm's two ends touch the object prism (a convex mesh). So a palm flush against a
face longer than the palm touches at the palm ends, a shorter face at its vertices; vertex–ground
and vertex–wall contacts are point (one vertex) or flush (two). The sphere centres are set back
by their radius so that their outermost points are the true vertices / palm ends.

Rendering: the object's mesh has the shape's uniform face colour; a thin box on the front face
(−y_base) carries the shape's tag36h11 texture (`cv2.aruco.generateImageMarker`, upright image
in the tag frame: image right = tag x, image up = tag y, one white quiet cell); the palm carries
tag id 10 (42 mm) likewise. Ground, walls and palm have distinct grey/blue colours.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import mujoco
import numpy as np
from numpy.typing import NDArray

from ccr_replay.shapes import Shape, ShapeError, load_shape
from ccr_replay.sim.errors import ScenarioError, SimError
from ccr_replay.sim.scenario import Scenario

__all__ = [
    "PALM_TAG_ID",
    "PALM_TAG_SIZE",
    "Scene",
    "build_scene",
    "palm_tag_in_ee",
    "polygon_inertia",
]

#: The palm's calibration tag (DESIGN §4): id and black-square size [m].
PALM_TAG_ID = 10
PALM_TAG_SIZE = 0.042
_GROUND_RGBA = "0.55 0.55 0.52 1"
_WALL_RGBA = "0.30 0.42 0.62 1"
_PALM_RGBA = "0.18 0.18 0.20 1"
_DEPTH = 0.15  # m, half extent of ground and walls along y_base


def palm_tag_in_ee(palm_thickness: float = 0.01) -> tuple[NDArray[np.float64],
                                                           NDArray[np.float64]]:
    """True pose of the palm tag (id 10) in the `ee` frame: centre (3,) [m] and axes (3×3).

    The tag sits on a plate behind the palm, its centre `palm_thickness` + 0.032 m behind the
    contact face (along −x_ee = −n̂_h) and 0.0308 m in front of the mid-plane (+z_ee, towards
    the camera). Columns of the rotation: tag x = t̂_h = y_ee, tag y = −n̂_h = −x_ee (away from
    the object), tag z = z_ee (out of the printed face, towards the camera). The texture is the
    upright image of `cv2.aruco.generateImageMarker` in that tag frame.
    """
    centre = np.array([-(palm_thickness + 0.032), 0.0, 0.0308])
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    return centre, R


def polygon_inertia(vertices: NDArray[np.float64]) -> float:
    """Polar second moment of area ∫(x² + y²) dA of a CCW polygon about the origin [m⁴]."""
    x, y = vertices[:, 0], vertices[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cr = x * yn - xn * y
    ixx = np.sum(cr * (y * y + y * yn + yn * yn)) / 12.0
    iyy = np.sum(cr * (x * x + x * xn + xn * xn)) / 12.0
    return float(ixx + iyy)


def _area(vertices: NDArray[np.float64]) -> float:
    x, y = vertices[:, 0], vertices[:, 1]
    return float(0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _tag_png(tag_id: int, cell_px: int = 24) -> bytes:
    """PNG of tag36h11 `tag_id`: the 8-cell black-bordered marker plus one white quiet cell."""
    d = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)
    img = cv2.aruco.generateImageMarker(d, int(tag_id), 8 * cell_px, borderBits=1)
    img = cv2.copyMakeBorder(img, cell_px, cell_px, cell_px, cell_px, cv2.BORDER_CONSTANT,
                             value=255)
    ok, buf = cv2.imencode(".png", cv2.cvtColor(img, cv2.COLOR_GRAY2BGR))
    if not ok:  # pragma: no cover - OpenCV always encodes PNG
        raise SimError(f"cannot encode the texture of tag {tag_id}")
    return buf.tobytes()


def _f(v: float) -> str:
    return f"{float(v):.9g}"


def _vec(*vals: float) -> str:
    return " ".join(_f(v) for v in vals)


def _quat_about_minus_y(theta: float) -> str:
    """MuJoCo quaternion (w x y z) of a rotation by θ about −y_base (= CCW about z_P)."""
    return _vec(np.cos(theta / 2), 0.0, -np.sin(theta / 2), 0.0)


@dataclass
class Scene:
    """A compiled scene and the indices the simulator needs.

    Attributes:
        model, data: the MuJoCo model and its data.
        shape: the library shape of the object.
        vertices: object-frame vertices (N, 2) [m], CCW, centroid origin (the shape's).
        mass: object mass including the added mass [kg]; com: its COM in the object frame [m].
        object_qpos, palm_qpos: qpos addresses of (x, y, θ) of object and palm.
        object_dof, palm_dof: the matching dof addresses.
        vertex_geoms: geom id of each vertex sphere; palm_end_geoms: the two palm-end spheres.
        palm_geom, object_mesh_geom, ground_geom: geom ids; wall_geoms: {"wall_left": id, ...}.
        palm_half_length: l [m]; ground_height [m]; walls: {"wall_left": x, ...} faces in P.
        camera_xml: the camera element inserted (or "").
    """

    model: mujoco.MjModel
    data: mujoco.MjData
    shape: Shape
    vertices: NDArray[np.float64]
    mass: float
    com: NDArray[np.float64]
    object_qpos: NDArray[np.int64]
    palm_qpos: NDArray[np.int64]
    object_dof: NDArray[np.int64]
    palm_dof: NDArray[np.int64]
    vertex_geoms: NDArray[np.int64]
    palm_end_geoms: NDArray[np.int64]
    palm_geom: int
    object_mesh_geom: int
    ground_geom: int
    wall_geoms: dict[str, int]
    palm_half_length: float
    ground_height: float
    walls: dict[str, float]
    camera_xml: str = ""

    def object_pose(self) -> NDArray[np.float64]:
        """True object pose (x_o, y_o, θ_o) in P [m, m, rad] (θ unwrapped)."""
        return np.array(self.data.qpos[self.object_qpos], dtype=float)

    def palm_pose(self) -> NDArray[np.float64]:
        """True TCP pose (x_h, y_h, θ_h) in P [m, m, rad] (θ unwrapped)."""
        return np.array(self.data.qpos[self.palm_qpos], dtype=float)

    def object_velocity(self) -> NDArray[np.float64]:
        """(ẋ_o, ẏ_o, θ̇_o) in P [m/s, m/s, rad/s]."""
        return np.array(self.data.qvel[self.object_dof], dtype=float)

    def palm_velocity(self) -> NDArray[np.float64]:
        """(ẋ_h, ẏ_h, θ̇_h) in P [m/s, m/s, rad/s]."""
        return np.array(self.data.qvel[self.palm_dof], dtype=float)

    def vertices_in_plane(self) -> NDArray[np.float64]:
        """Object vertices in P (N, 2) [m], CCW."""
        x, y, th = self.object_pose()
        c, s = np.cos(th), np.sin(th)
        v = self.vertices
        return np.column_stack([x + c * v[:, 0] - s * v[:, 1], y + s * v[:, 0] + c * v[:, 1]])

    @property
    def target(self) -> NDArray[np.float64]:
        """Impedance target x_tar in P (x, y, θ) [m, m, rad]."""
        return np.array(self.data.ctrl[:3], dtype=float)

    def set_target(self, target: NDArray[np.float64]) -> None:
        """Set the impedance target x_tar in P (x, y, θ) [m, m, rad]."""
        self.data.ctrl[:3] = target


def _resolve_shape(sc: Scenario) -> Shape:
    try:
        return load_shape(sc.object.shape)
    except ShapeError as exc:
        raise ScenarioError(f"{sc.source}: [object]: key 'shape': {exc}") from None


def _sphere_centres(V: NDArray[np.float64], r: float) -> NDArray[np.float64]:
    """Vertex-sphere centres: each vertex set back by r along its outward bisector."""
    n = len(V)
    out = np.empty_like(V)
    for i in range(n):
        e1 = V[i] - V[i - 1]
        e2 = V[(i + 1) % n] - V[i]
        n1 = np.array([e1[1], -e1[0]]) / np.linalg.norm(e1)
        n2 = np.array([e2[1], -e2[0]]) / np.linalg.norm(e2)
        b = (n1 + n2) / np.linalg.norm(n1 + n2)
        out[i] = V[i] - r * b
    return out


def _initial_poses(sc: Scenario, V: NDArray[np.float64], r: float
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64], int]:
    """Object pose resting on the ground (its lowest contact sphere touching it, so that
    nothing starts interpenetrated) and the palm flush on the most upward-facing face."""
    th = sc.object.theta
    c, s = np.cos(th), np.sin(th)
    Vr = np.column_stack([c * V[:, 0] - s * V[:, 1], s * V[:, 0] + c * V[:, 1]])
    C = _sphere_centres(V, r)
    Cr_y = s * C[:, 0] + c * C[:, 1]
    y_o = sc.environment.ground_height - float(min(Vr[:, 1].min(), Cr_y.min() - r))
    obj = np.array([sc.object.x, y_o, th])
    P = Vr + obj[:2]
    n = len(P)
    best, best_ny = 0, -2.0
    for i in range(n):
        e = P[(i + 1) % n] - P[i]
        normal = np.array([e[1], -e[0]]) / np.linalg.norm(e)  # outward for CCW
        if normal[1] > best_ny + 1e-9:
            best, best_ny = i, float(normal[1])
    if sc.palm.face is not None:
        if sc.palm.face >= n:
            raise ScenarioError(f"{sc.source}: [palm]: key 'face': the shape has {n} faces "
                                f"(0..{n - 1}), got {sc.palm.face}")
        best = int(sc.palm.face)
    a, b = P[best], P[(best + 1) % n]
    e = (b - a) / np.linalg.norm(b - a)
    normal = np.array([e[1], -e[0]])
    # palm: n̂_h = −normal  ⇒  θ_h = φ − π/2 (DESIGN §2); TCP on the face at offset s_hand
    phi = np.arctan2(normal[1], normal[0])
    theta_h = phi - np.pi / 2
    mid = 0.5 * (a + b)
    t_h = np.array([np.cos(theta_h), np.sin(theta_h)])
    # project the object centre on the face line, then offset by s_hand along t̂_h
    foot = mid + np.dot(obj[:2] - mid, t_h) * t_h
    # lift the palm by how far the face's vertex spheres stick out of the face line, so that
    # the palm starts touching, not interpenetrating
    Cw = np.column_stack([c * C[:, 0] - s * C[:, 1], s * C[:, 0] + c * C[:, 1]]) + obj[:2]
    k2 = (best + 1) % n
    out = max(float(normal @ (Cw[best] - a)), float(normal @ (Cw[k2] - a))) + r
    tcp = foot + sc.palm.s_hand * t_h + max(out, 0.0) * normal
    # unwrap θ_h to the object's branch so that hinge angles start continuous
    palm = np.array([tcp[0], tcp[1], float(np.arctan2(np.sin(theta_h), np.cos(theta_h)))])
    return obj, palm, best


def build_scene(sc: Scenario, camera_xml: str = "") -> Scene:
    """Compile the MuJoCo scene of scenario `sc` and put it in its initial state.

    `camera_xml` (from `ccr_replay.sim.camera.camera_mjcf`) is inserted in the worldbody.
    The palm starts flush on the object's most upward-facing face, its impedance target on the
    palm (the simulation then ramps the target `sc.palm.press` deeper, pressing with ~K·press).
    """
    shape = _resolve_shape(sc)
    V = np.asarray(shape.vertices, dtype=float)
    n = len(V)
    r = sc.solver.contact_radius
    half_t = 0.5 * sc.object.thickness
    m0 = float(sc.object.mass if sc.object.mass is not None else shape.mass)
    ma = float(sc.object.added_mass)
    off = np.asarray(sc.object.added_mass_offset, dtype=float)
    mass = m0 + ma
    com = ma * off / mass
    # plate inertia about its centroid, plus the point mass, moved to the COM (parallel axis)
    I0 = m0 * polygon_inertia(V) / _area(V)
    Izz = I0 - m0 * float(com @ com) + ma * float((off - com) @ (off - com))
    Izz = max(Izz, 1e-7)
    palm = sc.palm
    l = palm.half_length
    env = sc.environment
    fr = sc.friction
    so = sc.solver
    sref = _vec(*so.solref)
    simp = _vec(*so.solimp)

    # object vertex spheres, centres set back along the outward bisector by r
    vert_geoms = []
    for i, cpos in enumerate(_sphere_centres(V, r)):
        vert_geoms.append(
            f'<geom name="obj_v{i}" type="sphere" size="{_f(r)}" pos="{_vec(cpos[0], 0, cpos[1])}"'
            f' contype="0" conaffinity="0" group="3" rgba="1 1 1 0"/>'
        )
    mesh_vertices = " ".join(_vec(v[0], y, v[1]) for v in V for y in (-half_t, half_t))
    rgba = _vec(*(c / 255.0 for c in shape.face_colour_rgb), 1.0)
    tx, ty, tth = shape.tag_pose
    tag_half = 0.5 * shape.tag_size * 10.0 / 8.0
    palm_tag_half = 0.5 * PALM_TAG_SIZE * 10.0 / 8.0

    walls: dict[str, float] = {}
    wall_xml = []
    hw = 0.5 * env.wall_height
    # each wall a 4 cm thick box whose inner face is at x = wall_x (its centre 2 cm outside)
    for name, wall_x, outward in (("wall_left", env.wall_left, -1.0),
                                  ("wall_right", env.wall_right, 1.0)):
        if wall_x is None:
            continue
        walls[name] = float(wall_x)
        wall_xml.append(
            f'<geom name="{name}" type="box" size="{_vec(0.02, _DEPTH, hw)}" '
            f'pos="{_vec(wall_x + outward * 0.02, 0, env.ground_height + hw)}" '
            f'rgba="{_WALL_RGBA}" contype="0" conaffinity="0"/>')

    def pair(g1: str, g2: str, mu: float) -> str:
        fric = _vec(mu, mu, 0.005, 1e-4, 1e-4)
        return (f'<pair geom1="{g1}" geom2="{g2}" condim="3" friction="{fric}" '
                f'solref="{sref}" solimp="{simp}"/>')

    pairs = []
    for i in range(n):
        pairs.append(pair(f"obj_v{i}", "ground", fr.mu_ground))
        pairs.append(pair(f"obj_v{i}", "palm", fr.mu_hand))
        pairs.extend(pair(f"obj_v{i}", w, fr.mu_wall) for w in walls)
    for k in (0, 1):
        pairs.append(pair(f"palm_end{k}", "obj_mesh", fr.mu_hand))
    pairs.append(pair("palm", "ground", fr.mu_palm_environment))
    pairs.extend(pair("palm", w, fr.mu_palm_environment) for w in walls)

    K = palm.stiffness
    B = palm.damping
    ground_top = env.ground_height
    xml = f"""
<mujoco model="ccr_sim">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{_f(sc.rates.timestep)}" cone="elliptic" impratio="{_f(so.impratio)}"
          noslip_iterations="{so.noslip_iterations}" integrator="implicitfast" gravity="0 0 -9.81"/>
  <visual><global offwidth="640" offheight="480"/></visual>
  <asset>
    <mesh name="poly" vertex="{mesh_vertices}"/>
    <texture name="obj_tag" type="2d" file="obj_tag.png"/>
    <material name="obj_tag" texture="obj_tag"/>
    <texture name="palm_tag" type="2d" file="palm_tag.png"/>
    <material name="palm_tag" texture="palm_tag"/>
  </asset>
  <worldbody>
    <light name="top" pos="0 -0.4 0.8" dir="0 0.4 -0.8" diffuse="0.4 0.4 0.4" castshadow="false"/>
    {camera_xml}
    <geom name="ground" type="box" size="{_vec(0.6, _DEPTH, 0.05)}"
          pos="{_vec(0, 0, ground_top - 0.05)}"
          rgba="{_GROUND_RGBA}" contype="0" conaffinity="0"/>
    {"".join(wall_xml)}
    <body name="object">
      <joint name="obj_x" type="slide" axis="1 0 0"/>
      <joint name="obj_y" type="slide" axis="0 0 1"/>
      <joint name="obj_theta" type="hinge" axis="0 -1 0"/>
      <inertial pos="{_vec(com[0], 0, com[1])}" mass="{_f(mass)}"
                diaginertia="{_vec(Izz, Izz, Izz)}"/>
      <geom name="obj_mesh" type="mesh" mesh="poly" rgba="{rgba}" contype="0" conaffinity="0"/>
      {"".join(vert_geoms)}
      <geom name="obj_tag" type="box" size="{_vec(tag_half, 0.0004, tag_half)}"
            pos="{_vec(tx, -half_t - 0.0004, ty)}" quat="{_quat_about_minus_y(tth)}"
            material="obj_tag" contype="0" conaffinity="0"/>
    </body>
    <body name="palm" gravcomp="1">
      <joint name="palm_x" type="slide" axis="1 0 0"/>
      <joint name="palm_y" type="slide" axis="0 0 1"/>
      <joint name="palm_theta" type="hinge" axis="0 -1 0"/>
      <inertial pos="{_vec(0, 0, 0.5 * palm.thickness)}" mass="{_f(palm.mass)}"
                diaginertia="{_vec(palm.inertia, palm.inertia, palm.inertia)}"/>
      <geom name="palm" type="box" size="{_vec(l, 0.03, 0.5 * palm.thickness)}"
            pos="{_vec(0, 0, 0.5 * palm.thickness)}" rgba="{_PALM_RGBA}"
            contype="0" conaffinity="0"/>
      <geom name="palm_end0" type="sphere" size="{_f(r)}" pos="{_vec(-(l - r), 0, r)}"
            contype="0" conaffinity="0" group="3" rgba="1 1 1 0"/>
      <geom name="palm_end1" type="sphere" size="{_f(r)}" pos="{_vec(l - r, 0, r)}"
            contype="0" conaffinity="0" group="3" rgba="1 1 1 0"/>
      <geom name="palm_plate" type="box" size="{_vec(0.032, 0.005, 0.032)}"
            pos="{_vec(0, -0.025, palm.thickness + 0.032)}" rgba="{_PALM_RGBA}"
            contype="0" conaffinity="0" mass="0"/>
      <geom name="palm_tag" type="box" size="{_vec(palm_tag_half, 0.0004, palm_tag_half)}"
            pos="{_vec(0, -0.0304, palm.thickness + 0.032)}"
            material="palm_tag" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <contact>
    {"".join(pairs)}
  </contact>
  <actuator>
    <position name="imp_x" joint="palm_x" kp="{_f(K[0])}" kv="{_f(B[0])}"/>
    <position name="imp_y" joint="palm_y" kp="{_f(K[1])}" kv="{_f(B[1])}"/>
    <position name="imp_theta" joint="palm_theta" kp="{_f(K[2])}" kv="{_f(B[2])}"/>
  </actuator>
</mujoco>
"""
    assets = {"obj_tag.png": _tag_png(shape.tag_id), "palm_tag.png": _tag_png(PALM_TAG_ID)}
    try:
        model = mujoco.MjModel.from_xml_string(xml, assets)
    except ValueError as exc:
        raise SimError(f"{sc.source}: MuJoCo cannot compile the scene ({exc})") from None
    data = mujoco.MjData(model)

    def jid(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)

    def gid(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)

    oj = [jid(f"obj_{a}") for a in ("x", "y", "theta")]
    pj = [jid(f"palm_{a}") for a in ("x", "y", "theta")]
    scene = Scene(
        model=model, data=data, shape=shape, vertices=V, mass=mass, com=com,
        object_qpos=np.array([model.jnt_qposadr[j] for j in oj]),
        palm_qpos=np.array([model.jnt_qposadr[j] for j in pj]),
        object_dof=np.array([model.jnt_dofadr[j] for j in oj]),
        palm_dof=np.array([model.jnt_dofadr[j] for j in pj]),
        vertex_geoms=np.array([gid(f"obj_v{i}") for i in range(n)]),
        palm_end_geoms=np.array([gid("palm_end0"), gid("palm_end1")]),
        palm_geom=gid("palm"), object_mesh_geom=gid("obj_mesh"), ground_geom=gid("ground"),
        wall_geoms={w: gid(w) for w in walls}, palm_half_length=l,
        ground_height=float(env.ground_height), walls=walls, camera_xml=camera_xml,
    )
    obj, palm_pose, _ = _initial_poses(sc, V, r)
    data.qpos[scene.object_qpos] = obj
    data.qpos[scene.palm_qpos] = palm_pose
    # the impedance target starts at the palm; `Simulation` ramps it `press` deeper
    data.ctrl[:3] = palm_pose
    mujoco.mj_forward(model, data)
    Vp = scene.vertices_in_plane()
    if "wall_left" in walls and Vp[:, 0].min() < walls["wall_left"] - 1e-9:
        raise ScenarioError(f"{sc.source}: [object]: key 'x': the object starts inside the "
                            f"left wall")
    if "wall_right" in walls and Vp[:, 0].max() > walls["wall_right"] + 1e-9:
        raise ScenarioError(f"{sc.source}: [object]: key 'x': the object starts inside the "
                            f"right wall")
    return scene
