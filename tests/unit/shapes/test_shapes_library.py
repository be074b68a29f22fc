"""Shape library: the reference lab's facts, §5.1 ranges, tags that fit, usable colours,
and user shape files (fixed or refused with a clear message)."""

import hashlib
import json
import math

import numpy as np
import pytest

from ccr_replay.shapes import ShapeError, list_shapes, load_shape, load_shape_file

SECTION_5_1 = ("triangle", "square", "rectangle", "pentagon", "hexagon")


def test_library_contents():
    names = set(list_shapes())
    assert names >= {
        *SECTION_5_1,
        "appd_triangle",
        "pbal_hexagon",
        "pbal_pentagon",
        "pbal_rectangle",
        "pbal_square",
        "pbal_triangle",
    }
    ids = [load_shape(n).tag_id for n in names]
    assert len(ids) == len(set(ids)), "tag ids must be unique in the library"


def test_reference_lab_facts():
    # facts from the issue (their public shape files)
    assert load_shape("pbal_hexagon").tag_id == 0 and load_shape("pbal_hexagon").polygon.n == 6
    assert load_shape("pbal_pentagon").tag_id == 1 and load_shape("pbal_pentagon").polygon.n == 5
    rect = load_shape("pbal_rectangle")
    assert (rect.tag_id, rect.mass) == (2, 0.445)
    np.testing.assert_allclose(
        sorted(rect.polygon.face_lengths), [0.11, 0.11, 0.18, 0.18], atol=1e-12
    )
    sq = load_shape("pbal_square")
    assert (sq.tag_id, sq.mass) == (3, 0.244)
    np.testing.assert_allclose(sq.polygon.face_lengths, [0.10] * 4, atol=1e-12)
    tri = load_shape("pbal_triangle")
    assert (tri.tag_id, tri.mass) == (4, 0.195)
    # their vertices (clockwise) minus the area centroid (0, (−.054 + .064 − .054)/3)
    c = np.array([0.0, -0.044 / 3])
    given = np.array([[-0.064, -0.054], [0.0, 0.064], [0.064, -0.054]]) - c
    got = tri.vertices
    assert {tuple(np.round(v, 9)) for v in got} == {tuple(np.round(v, 9)) for v in given}
    assert tri.polygon.area > 0  # stored CCW


def test_section_5_1_and_appd_ranges():
    for name in SECTION_5_1:
        s = load_shape(name)
        sides = s.polygon.face_lengths
        assert sides.min() >= 0.07 - 1e-9 and sides.max() <= 0.19 + 1e-9, name
        assert 0.2 <= s.mass <= 0.45, name
        if name != "rectangle":  # regular polygons: equal sides
            np.testing.assert_allclose(sides, sides[0], atol=1e-9)
    t = load_shape("appd_triangle")
    np.testing.assert_allclose(t.polygon.face_lengths, [0.13] * 3, atol=1e-9)
    assert t.mass == 0.22


@pytest.mark.parametrize("name", list_shapes())
def test_tag_with_quiet_zone_fits_and_colour_is_segmentable(name):
    s = load_shape(name)
    # independent half-plane test on the raw vertex list (CCW): every point of the printed
    # square (tag36h11: 10/8 of the black square) must be ≥ 2 mm inside every face
    v = s.vertices
    e = np.roll(v, -1, axis=0) - v
    n = np.stack([e[:, 1], -e[:, 0]], axis=1) / np.linalg.norm(e, axis=1)[:, None]
    d = np.einsum("ij,ij->i", n, v)
    h = 0.5 * s.tag_size * 10 / 8
    x, y, th = s.tag_pose
    R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    corners = np.array([[-h, -h], [h, -h], [h, h], [-h, h]]) @ R.T + [x, y]
    assert np.all(corners @ n.T <= d - 0.002), name
    assert 0.02 <= s.tag_size <= 0.06
    # face colour: far (> 3× the vision heuristic's colour distance 28, DESIGN §7) from a grey
    # background, a dark palm and light walls; and saturated
    rgb = np.array(s.face_colour_rgb, dtype=float)
    for other in ((128, 128, 128), (40, 40, 40), (220, 220, 220)):
        assert np.linalg.norm(rgb - other) > 84, (name, other)
    assert rgb.max() - rgb.min() >= 100, name
    assert s.face_colour_bgr == tuple(int(c) for c in rgb[::-1])


def _write(tmp_path, **over):
    data = {
        "name": "mine",
        "vertices": [[0, 0], [0, 0.1], [0.1, 0.1], [0.1, 0]],  # clockwise
        "mass": 0.3,
        "tag": {"id": 42, "size": 0.04, "pose": [0.05, 0.05, 0.0]},
        "face_colour_rgb": [200, 40, 40],
    }
    data.update(over)
    p = tmp_path / "mine.json"
    p.write_text(json.dumps(data))
    return p


def test_user_file_clockwise_is_fixed_and_tag_moves_with_origin(tmp_path):
    p = _write(tmp_path)
    s = load_shape_file(p)
    assert s.polygon.area > 0
    np.testing.assert_allclose(s.vertices[0], [-0.05, -0.05], atol=1e-12)
    np.testing.assert_allclose(s.tag_pose, [0, 0, 0], atol=1e-12)
    assert load_shape(str(p)).name == "mine"


@pytest.mark.parametrize(
    ("over", "message"),
    [
        ({"vertices": [[0, 0], [0.1, 0], [0.05, 0.02], [0.1, 0.1], [0, 0.1]]}, "not convex"),
        ({"tag": {"id": 1, "size": 0.09, "pose": [0.05, 0.05, 0]}}, "does not fit"),
        ({"mass": -1}, "mass"),
        ({"tag": {"id": 9999, "size": 0.04, "pose": [0.05, 0.05, 0]}}, "tag.id"),
        ({"face_colour_rgb": [300, 0, 0]}, "face_colour_rgb"),
        ({"colour": "red"}, "unknown field"),
    ],
)
def test_bad_user_files_are_refused_naming_file_and_field(tmp_path, over, message):
    p = _write(tmp_path, **over)
    before = hashlib.sha256(p.read_bytes()).hexdigest()
    with pytest.raises(ShapeError, match=message) as info:
        load_shape_file(p)
    assert str(p) in str(info.value) and "\n" not in str(info.value)
    assert hashlib.sha256(p.read_bytes()).hexdigest() == before  # input untouched


def test_missing_and_unknown(tmp_path):
    with pytest.raises(ShapeError, match=r"unknown shape 'nope'.*appd_triangle"):
        load_shape("nope")
    with pytest.raises(ShapeError, match="not found"):
        load_shape_file(tmp_path / "absent.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ShapeError, match="invalid JSON"):
        load_shape_file(bad)
    p = _write(tmp_path)
    data = json.loads(p.read_text())
    del data["tag"]
    p.write_text(json.dumps(data))
    with pytest.raises(ShapeError, match="missing field 'tag'"):
        load_shape_file(p)


def test_no_shape_uses_the_palm_tag_id_and_ids_are_unique() -> None:
    # DESIGN §4: the palm carries tag36h11 id 10 (camera calibration); an object tag with the
    # same id would make the ground truth confuse the palm with the object.
    ids = [load_shape(name).tag_id for name in list_shapes()]
    assert 10 not in ids
    assert len(ids) == len(set(ids))
