"""Static TF chain and quaternion conversion."""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from ccr_replay.io.tf import StaticTF, make_transform, quat_to_matrix


def test_quat_to_matrix_matches_scipy():
    q = np.random.default_rng(1).normal(size=(50, 4))
    # both normalise; float64 rounding only
    np.testing.assert_allclose(quat_to_matrix(q), Rotation.from_quat(q).as_matrix(), atol=1e-12)


def test_chain_lookup_through_a_common_parent():
    s = math.sqrt(0.5)
    tf = StaticTF()
    tf.add("base", "plane", make_transform((0.1, 0, 0.05), (s, 0, 0, s)))
    tf.add("base", "cam", make_transform((0.3, -1.0, 0.1), (-s, 0, 0, s)))
    T = tf.lookup("plane", "cam")
    # the camera origin: base (0.3, -1, 0.1) -> relative to the plane origin (0.2, -1, 0.05)
    # -> in P (x_b, z_b, -y_b) = (0.2, 0.05, 1.0)
    np.testing.assert_allclose(T[:3, 3], [0.2, 0.05, 1.0], atol=1e-12)
    np.testing.assert_allclose(tf.lookup("cam", "plane") @ T, np.eye(4), atol=1e-12)
    assert tf.lookup("plane", "nowhere") is None
