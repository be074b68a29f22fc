"""The MuJoCo scene: frames, placement, inertia, frictions, impedance law and gravity comp."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np
import pytest

from ccr_replay.sim import build_scene, load_scenario, palm_tag_in_ee
from ccr_replay.sim.scene import polygon_inertia

PIVOT = Path(__file__).parent / "scenarios" / "test_pivot.toml"


@pytest.fixture(scope="module")
def sc():
    return load_scenario(PIVOT)


def test_polygon_inertia_by_hand():
    sq = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
    assert polygon_inertia(sq) == pytest.approx(1.0 / 6.0)  # 2 · ∫x² = 2 / 12


def test_initial_placement_and_frames(sc):
    s = build_scene(sc)
    V = s.vertices_in_plane()
    # the library triangle (side 0.15 m) at theta = pi stands on one vertex on the ground
    assert V[:, 1].min() == pytest.approx(sc.environment.ground_height, abs=1e-12)
    assert np.sum(V[:, 1] < 1e-9) == 1
    hand = s.palm_pose()
    assert hand[2] == pytest.approx(0.0, abs=1e-12)  # palm faces down (DESIGN §2)
    top = V[:, 1].max()
    # TCP on the upper face, lifted by how far the vertex contact spheres (radius r, centres
    # set back by r along the vertex bisector) stick out of it: r (1 − cos 60°) = r / 2
    r = sc.solver.contact_radius
    assert hand[1] == pytest.approx(top + r / 2, abs=1e-12)
    assert hand[0] == pytest.approx(s.object_pose()[0], abs=1e-12)
    # the impedance target starts on the palm (Simulation ramps the press in)
    assert s.target == pytest.approx(hand, abs=1e-12)
    # joint coordinates are P poses: the object body's world position is (x_o, 0, y_o)
    bid = s.model.geom_bodyid[s.object_mesh_geom]
    xo, yo, _ = s.object_pose()
    assert s.data.xpos[bid] == pytest.approx([xo, 0.0, yo], abs=1e-12)


def test_mass_inertia_and_added_mass(sc):
    s = build_scene(sc)
    bid = s.model.geom_bodyid[s.object_mesh_geom]
    a, m = 0.15, 0.25  # library triangle
    assert s.model.body_mass[bid] == pytest.approx(m)
    # uniform equilateral plate about its centroid: I = m a² / 12
    assert s.model.body_inertia[bid][1] == pytest.approx(m * a * a / 12.0, rel=1e-4)
    heavy = replace(sc, object=replace(sc.object, added_mass=0.5, added_mass_offset=(0.02, 0.0)))
    s2 = build_scene(heavy)
    assert s2.mass == pytest.approx(0.75)
    assert s2.com == pytest.approx([0.5 * 0.02 / 0.75, 0.0])
    assert s2.model.body_ipos[bid] == pytest.approx([0.5 * 0.02 / 0.75, 0.0, 0.0])


def test_pair_frictions(sc):
    s = build_scene(sc)
    m = s.model
    found = {}
    for k in range(m.npair):
        names = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, int(g))
                 for g in (m.pair_geom1[k], m.pair_geom2[k])}
        if "ground" in names and any(n.startswith("obj_v") for n in names):
            found.setdefault("ground", set()).add(float(m.pair_friction[k][0]))
        if names & {"palm", "obj_mesh"} and not names & {"ground", "wall_left", "wall_right"}:
            found.setdefault("hand", set()).add(float(m.pair_friction[k][0]))
    assert found == {"ground": {sc.friction.mu_ground}, "hand": {sc.friction.mu_hand}}
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert m.opt.impratio == 50.0 and m.opt.noslip_iterations == 10


def test_impedance_law_and_gravity_compensation(sc):
    s = build_scene(sc)
    d = s.data
    # lift the palm 5 cm clear of the object, target 5 mm to the right of it, at rest
    pose = s.palm_pose() + np.array([0.0, 0.05, 0.0])
    d.qpos[s.palm_qpos] = pose
    d.qvel[:] = 0.0
    s.set_target(pose + np.array([0.005, 0.0, 0.02]))
    mujoco.mj_forward(s.model, d)
    # eq. 4.1 at rest: w = −K (x_h − x_tar) = (2000·0.005, 0, 60·0.02)
    assert d.actuator_force[:3] == pytest.approx([10.0, 0.0, 1.2], abs=1e-9)
    for _ in range(2000):  # 1 s
        mujoco.mj_step(s.model, d)
    # gravity is compensated: the palm settles on the target (no sag), within 0.05 mm / 1e-4
    assert s.palm_pose() == pytest.approx(pose + np.array([0.005, 0.0, 0.02]), abs=5e-5)


def test_palm_tag_pose_matches_the_model(sc):
    s = build_scene(sc)
    m, d = s.model, s.data
    gid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "palm_tag")
    centre, R = palm_tag_in_ee(sc.palm.thickness)
    x_h, y_h, th = s.palm_pose()
    n = np.array([math.sin(th), 0.0, -math.cos(th)])  # ee axes in base (DESIGN §3.3)
    t = np.array([math.cos(th), 0.0, math.sin(th)])
    z = np.array([0.0, -1.0, 0.0])
    R_base_ee = np.column_stack([n, t, z])
    tcp = np.array([x_h, 0.0, y_h])
    front = R_base_ee @ centre + tcp
    # geom centre is half its thickness (0.4 mm) behind the printed face
    assert front + 0.0004 * np.array([0.0, 1.0, 0.0]) == pytest.approx(d.geom_xpos[gid],
                                                                       abs=1e-9)
    # tag axes: x = t̂_h, y = −n̂_h (the MuJoCo box's local x and z)
    geom_R = d.geom_xmat[gid].reshape(3, 3)
    assert geom_R[:, 0] == pytest.approx((R_base_ee @ R)[:, 0], abs=1e-9)
    assert geom_R[:, 2] == pytest.approx((R_base_ee @ R)[:, 1], abs=1e-9)


def test_palm_face_choice(sc):
    square = replace(sc, object=replace(sc.object, shape="square", theta=0.0))
    # default: the most upward-facing face, the top (face 2 of the CCW square)
    assert build_scene(square).palm_pose()[2] == pytest.approx(0.0, abs=1e-12)
    # face 1 is the right face (outward normal +x): n̂_h = −x̂ ⇒ θ_h = −90° (DESIGN §2)
    right = replace(square, palm=replace(square.palm, face=1))
    s = build_scene(right)
    assert s.palm_pose()[2] == pytest.approx(-math.pi / 2, abs=1e-12)
    assert s.palm_pose()[0] > s.vertices_in_plane()[:, 0].max()  # beside the right face
    from ccr_replay.sim import ScenarioError

    with pytest.raises(ScenarioError, match="'face'"):
        build_scene(replace(square, palm=replace(square.palm, face=4)))
