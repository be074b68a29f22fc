"""The streaming (scalar) projector agrees with the vectorised DataFrame path."""

from __future__ import annotations

import dataclasses

import numpy as np

from ccr_replay.io.planar import (
    PlanarProjector,
    WrenchChain,
    hand_components_to_plane,
    project_poses,
    remove_hand_weight,
    sensor_to_hand_components,
)
from ccr_replay.io.profile import HandConfig, Transform, WrenchConfig, load_profile
from ccr_replay.io.tf import make_transform


def test_scalar_projector_matches_vectorised_functions():
    rng = np.random.default_rng(7)
    prof = dataclasses.replace(
        load_profile("sim"),
        hand=HandConfig(
            tcp_in_pose=Transform((0.01, -0.02, 0.03), (0.1, 0.2, -0.1, 0.97)),
            normal_axis="-y",
            tangent_axis="x",
        ),
        wrench=WrenchConfig(hand_mass=0.4, hand_com=(0.01, 0.02)),
    )
    T_pp = make_transform((0.1, -0.2, 0.3), (0.3, -0.1, 0.2, 0.9))
    T_ts = make_transform((0.02, 0.0, -0.05), (0.0, 0.3, 0.1, 0.95))
    chain = WrenchChain.from_profile(prof, T_ts)
    bias = np.array([0.3, -0.1, 0.02])
    pos, q = rng.normal(size=(20, 3)), rng.normal(size=(20, 4))
    f, m = rng.normal(size=(20, 3)) * 5, rng.normal(size=(20, 3)) * 0.1
    planar = project_poses(pos, q, T_pp, prof)
    th = planar[:, 2]
    hand = remove_hand_weight(sensor_to_hand_components(f, m, chain), th, 0.4, (0.01, 0.02), 9.81)
    want = hand_components_to_plane(hand - bias, th)
    proj = PlanarProjector(prof, T_pp, chain, bias)
    got_pose = np.array([proj.pose(pos[k], q[k]) for k in range(20)])
    got_w = np.array([proj.wrench(f[k], m[k], th[k]) for k in range(20)])
    # two float64 evaluation orders of the same products: agreement to ~1e-15 relative
    np.testing.assert_allclose(got_pose, planar, atol=1e-12)
    np.testing.assert_allclose(got_w, want, atol=1e-12)
