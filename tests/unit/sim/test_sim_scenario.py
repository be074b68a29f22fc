"""Scenario parsing: defaults, overrides, and one-line errors that name the file and the key."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from ccr_replay.errors import CcrReplayError
from ccr_replay.sim import ScenarioError, load_scenario

SCENARIOS = Path(__file__).parent / "scenarios"
REPO = Path(__file__).resolve().parents[3]

MINIMAL = """
[object]
shape = "triangle"
[[primitive]]
name = "pivot"
delta_theta_o = 0.1
"""


def _write(tmp_path: Path, text: str, name: str = "sc.toml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def test_minimal_scenario_gets_documented_defaults(tmp_path):
    sc = load_scenario(_write(tmp_path, MINIMAL))
    assert sc.name == "sc"  # the file stem
    assert sc.seed == 0
    assert sc.palm.stiffness == (2000.0, 2000.0, 60.0)  # DESIGN §4
    assert sc.palm.damping == (22.0, 22.0, 4.0)
    assert sc.noise.force_quantum == pytest.approx(1 / 160)  # ATI Gamma (thesis §2.1)
    assert sc.noise.torque_quantum == pytest.approx(1 / 2000)
    assert sc.solver.impratio >= 10 and sc.solver.noslip_iterations >= 10  # DESIGN §12
    assert sc.rates.timestep == 0.0005
    assert sc.primitives[0].duration == 2.5
    assert sc.end_time == pytest.approx(1.0 + 2.5 + 0.5)


def test_seed_override_and_tables(tmp_path):
    text = MINIMAL.replace('[object]', '[scenario]\nseed = 4\nduration = 3.0\n\n'
                           '[controller]\nnormal_target = 15.0\n[object]')
    sc = load_scenario(_write(tmp_path, text), seed=9)
    assert sc.seed == 9
    assert sc.controller.normal_target == 15.0
    assert sc.end_time == 3.0


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        (MINIMAL.replace('shape = "triangle"', 'shape = "triangle"\ncolour = 3'), "'colour'"),
        (MINIMAL.replace('name = "pivot"', 'name = "spin"'), "'spin'"),
        (MINIMAL.replace("[[primitive]]", "[frictoin]\nmu_hand = 1\n[[primitive]]"), "frictoin"),
        (MINIMAL.replace('delta_theta_o = 0.1', 'delta_theta_o = "big"'), "delta_theta_o"),
        (MINIMAL.replace('name = "pivot"\ndelta_theta_o = 0.1',
                         'name = "slide_hand_left"\ndelta_s_hand = 0.01'), "delta_s_hand"),
        (MINIMAL.replace("[[primitive]]\nname = \"pivot\"\ndelta_theta_o = 0.1", ""),
         "[[primitive]]"),
        ("[[primitive]]\nname = \"pivot\"\n", "[object]"),
        (MINIMAL + "[rates]\nsensor_hz = 300.0\n", "sensor_hz"),
        (MINIMAL + "[friction]\nmu_ground = -0.2\n", "mu_ground"),
        (MINIMAL.replace('shape = "triangle"', 'shape = "dodecagon"'), "shape"),
        ("[object\nshape=1", "invalid TOML"),
    ],
)
def test_bad_scenarios_name_the_key(tmp_path, text, needle):
    path = _write(tmp_path, text)
    with pytest.raises(ScenarioError) as err:
        sc = load_scenario(path)
        from ccr_replay.sim import build_scene  # unknown shapes surface when building

        build_scene(sc)
    msg = str(err.value)
    assert str(path) in msg
    assert needle in msg
    assert "\n" not in msg  # one line for the CLI
    assert isinstance(err.value, CcrReplayError)


def test_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match="not found"):
        load_scenario(tmp_path / "nope.toml")


def test_shipped_scenarios_parse():
    tri = load_scenario(REPO / "datasets" / "scenarios" / "triangle_mixed.toml")
    names = {p.name for p in tri.primitives}
    assert {"pivot", "slide_object_left", "slide_object_right", "slide_hand_left",
            "slide_hand_right"} <= names
    assert 55.0 <= tri.end_time <= 65.0  # "a ~60 s mixed trial" (issue 4)
    # thesis §5.1 increments: 7.2 deg, 10 mm, 10 mm
    for p in tri.primitives:
        if p.name == "pivot":
            assert abs(p.delta_theta_o) == pytest.approx(math.radians(7.2))
        elif p.name.startswith("slide_object"):
            assert abs(p.delta_s_ground) == pytest.approx(0.010)
        elif p.name.startswith("slide_hand"):
            assert abs(p.delta_s_hand) == pytest.approx(0.010)
    for path in SCENARIOS.glob("test_*.toml"):
        load_scenario(path)
