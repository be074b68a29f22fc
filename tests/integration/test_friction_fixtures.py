"""Issue 7 acceptance on the simulated fixture logs (datasets/fixtures, MuJoCo, oracle inside).

Checked per log: μ_h never above the truth at any time; ≥ 70% of it where the log has hand
slides (without slides the cone is only seen from inside — triangle_mixed reaches ~68%); every
ground polygon over the run ≥ 95% inside the true cone; slides called stick ≤ 2% per contact.
The numbers on all seven fixtures are in docs/friction.md (wall detection cannot be checked
here: see there).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from ccr_replay.friction import replay_friction, score_against_oracle
from ccr_replay.io import open_log

FIXTURES = Path(__file__).resolve().parents[2] / "datasets" / "fixtures"


@pytest.mark.parametrize(
    "name",
    ["agnostic_01_triangle_short.bag", "agnostic_08_pentagon_short", "triangle_mixed_short.mcap"],
)
def test_friction_acceptance_on_fixture(name: str) -> None:
    path = FIXTURES / name
    assert path.exists(), f"fixture {path} missing (python -m ccr_replay.sim.datasets)"
    with open_log(path) as log:
        wrench, commands, oracle = log.wrench(), log.commands(), log.oracle()
    run = replay_friction(wrench, commands)
    s = score_against_oracle(run, oracle)
    assert s["mu_hand_max"] <= s["mu_hand_true"]
    if s["mode_counts"]["hand"]["n_true_slide"] > 100:
        assert s["mu_hand_final"] >= 0.7 * s["mu_hand_true"]
    assert s["ground_cone_contained_min"] >= 0.95
    for contact in ("hand", "ground"):
        rate = s["slide_called_stick_rate"][contact]
        assert rate is None or rate <= 0.02
