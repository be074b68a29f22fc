"""`ccr-replay feasibility` and `ccr-replay shapes` end to end.

One run goes through the installed console script (a real process); the others call the same
entry point, `ccr_replay_cli.main.run`, in-process with a patched argv, because every process
start imports all command modules (~8 s on the shared machine).
"""

import json
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from ccr_replay_cli.main import run

EXE = shutil.which("ccr-replay", path=str(Path(sys.executable).parent))


def _inproc(monkeypatch, capsys, *args):
    monkeypatch.setattr(sys, "argv", ["ccr-replay", *args])
    code = 0
    try:
        run()
    except SystemExit as exc:
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


def test_feasibility_json_and_images_console_script(tmp_path):
    out = tmp_path / "maps"
    r = subprocess.run(
        [
            EXE,
            "feasibility",
            "--shape",
            "appd_triangle",
            "--mu-hand",
            "0.1",
            "--mu-ground",
            "0.5",
            "--n-theta",
            "7",
            "--n-s",
            "5",
            "--out",
            str(out),
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    np.testing.assert_allclose(data["theta_deg"], [-60, -40, -20, 0, 20, 40, 60])
    np.testing.assert_allclose(data["s_m"], [-0.04, -0.02, 0, 0.02, 0.04])
    for motion in (
        "static",
        "hand_slide_left",
        "hand_slide_right",
        "object_slide_left",
        "object_slide_right",
    ):
        grid = np.array(data[motion], dtype=bool)
        assert grid.shape == (7, 5)
        assert data["fraction"][motion] == grid.mean()
    # the upright centre cell (θ = 0, s = 0): static and hand slides feasible for μ_h = 0.1,
    # object slides not (μ_h < μ_g), see test_model_feasibility's hand derivation
    assert data["static"][3][2] and data["hand_slide_left"][3][2]
    assert not data["object_slide_right"][3][2]
    png = out / "feasibility_appd_triangle_muh0.1_mug0.5.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    ET.parse(png.with_suffix(".svg"))  # well-formed SVG
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temp files left


def test_default_pairs_json(monkeypatch, capsys):
    code, out, _ = _inproc(
        monkeypatch, capsys, "feasibility", "--n-theta", "5", "--n-s", "3", "--no-plot", "--json"
    )
    assert code == 0
    data = json.loads(out)
    assert [(m["mu_hand"], m["mu_ground"]) for m in data["maps"]] == [
        (0.1, 0.5),
        (0.3, 0.3),
        (0.5, 0.1),
    ]
    assert data["shape"] == "appd_triangle" and data["mass_kg"] == 0.22


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("feasibility", "--mu-hand", "-1", "--mu-ground", "0.3", "--no-plot"), "μh=-1"),
        (("feasibility", "--mu-hand", "0.3", "--no-plot"), "given together"),
        (("feasibility", "--shape", "nope", "--no-plot"), "unknown shape 'nope'"),
    ],
)
def test_bad_options_one_line_exit_2(monkeypatch, capsys, args, needle):
    code, _, err = _inproc(monkeypatch, capsys, *args)
    assert code == 2 and err.count("\n") == 1 and needle in err


def test_bad_shape_file_and_listing(monkeypatch, capsys, tmp_path):
    bad = tmp_path / "concave.json"
    bad.write_text(
        json.dumps(
            {
                "name": "concave",
                "vertices": [[0, 0], [0.1, 0], [0.05, 0.02], [0.1, 0.1], [0, 0.1]],
                "mass": 0.3,
                "tag": {"id": 1, "size": 0.02, "pose": [0.05, 0.05, 0]},
                "face_colour_rgb": [200, 40, 40],
            }
        )
    )
    code, _, err = _inproc(monkeypatch, capsys, "shapes", str(bad))
    assert code == 2 and str(bad) in err and "not convex" in err and "Traceback" not in err
    code, out, _ = _inproc(monkeypatch, capsys, "shapes", "--json")
    assert code == 0
    names = {s["name"] for s in json.loads(out)}
    assert {"appd_triangle", "pbal_rectangle", "hexagon"} <= names
    code, out, _ = _inproc(monkeypatch, capsys, "shapes")
    assert code == 0 and "pbal_triangle" in out
