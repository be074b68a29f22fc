"""Regression suite: the pipeline's metrics on every fixture (datasets/manifest.toml) and on the
scripted log match the golden values committed in golden/, within the tolerances justified in
regression_metrics.py; and a perturbed parameter demonstrably breaks the comparison.

Refresh on purpose: `.venv/bin/python tests/regression/refresh.py [NAME ...]`.
"""

from __future__ import annotations

import pytest
from regression_metrics import (
    SCRIPTED,
    compare,
    fixtures,
    golden_path,
    load_golden,
    run_log,
    select_metrics,
)
from scripted_log import write_scripted_log

FIXTURES = fixtures()


@pytest.fixture(scope="module")
def scripted_log(tmp_path_factory):
    return write_scripted_log(tmp_path_factory.mktemp("reg") / "scripted.mcap")


@pytest.fixture(scope="module")
def scripted_results(scripted_log, tmp_path_factory):
    return run_log(scripted_log, tmp_path_factory.mktemp("reg_out") / "scripted")


def _check(name, results):
    assert golden_path(name).is_file(), (
        f"no golden metrics for {name}: run tests/regression/refresh.py {name}")
    golden = load_golden(name)
    problems = compare(select_metrics(results), golden["metrics"])
    if problems and golden["sha256"] != results["provenance"]["input"]["sha256"]:
        problems.insert(0, f"the log itself changed since the golden file was written "
                           f"(sha256 {golden['sha256'][:12]}…); refresh on purpose")
    assert not problems, f"{name}: metrics drifted:\n  " + "\n  ".join(problems)


def test_scripted_log_matches_golden(scripted_results):
    _check(SCRIPTED, scripted_results)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(FIXTURES))
def test_fixture_matches_golden(name, tmp_path, monkeypatch):
    monkeypatch.setenv("CCR_REPLAY_CACHE", str(tmp_path / "cache"))
    _check(name, run_log(FIXTURES[name], tmp_path / name))


def test_perturbed_parameter_is_caught(scripted_log, tmp_path):
    # ε of eq. 3.1 from 3 N to 6 N: μ_h at the scripted slide goes from 5/13 = 0.385 to
    # 5/16 = 0.313, far outside the ±0.005 friction tolerance. The suite must say so.
    res = run_log(scripted_log, tmp_path / "perturbed", ["friction.hand.epsilon=6.0"])
    problems = compare(select_metrics(res), load_golden(SCRIPTED)["metrics"])
    assert any(p.startswith("friction.mu_hand_estimate") for p in problems), problems


def test_compare_tolerances():
    g = {"scores.a_vs_b.errors.s_hand.rmse": 0.002, "friction.mu_hand_estimate": 0.4,
         "scores.a_vs_b.modes.hand.n": 1000}
    ok = {"scores.a_vs_b.errors.s_hand.rmse": 0.002 * 1.05 + 0.9e-4,
          "friction.mu_hand_estimate": 0.404, "scores.a_vs_b.modes.hand.n": 1021}
    assert compare(ok, g) == []
    bad = dict(ok, **{"scores.a_vs_b.errors.s_hand.rmse": 0.0023})
    assert [p.split(":")[0] for p in compare(bad, g)] == ["scores.a_vs_b.errors.s_hand.rmse"]
    assert compare({}, g)[0].endswith("missing (golden 0.002)")
