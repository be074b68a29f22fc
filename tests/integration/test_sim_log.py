"""Simulator logs: determinism, every writer format, failure handling and the CLI."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
from mcap.reader import make_reader

from ccr_replay.io import open_log
from ccr_replay.sim import SimError, SimFailureError, load_scenario, simulate

SCENARIOS = Path(__file__).resolve().parents[1] / "unit" / "sim" / "scenarios"
PIVOT = SCENARIOS / "test_pivot.toml"
TOPPLE = SCENARIOS / "test_topple.toml"


def _cli(monkeypatch, capsys, *args: str) -> tuple[int, str, str]:
    """Run the real console-script entry point in-process; (exit code, stdout, stderr)."""
    from ccr_replay_cli.main import run

    monkeypatch.setattr(sys, "argv", ["ccr-replay", *args])
    code = 0
    try:
        run()
    except SystemExit as exc:
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def _messages(path: Path) -> list[tuple[str, int, int, bytes]]:
    with path.open("rb") as fh:
        return [
            (ch.topic, m.log_time, m.publish_time, bytes(m.data))
            for _s, ch, m in make_reader(fh).iter_messages(log_time_order=True)
        ]


def test_same_seed_same_log_contents(tmp_path):
    sc = load_scenario(PIVOT)
    a = simulate(sc, tmp_path / "a.mcap", "mcap", duration=0.8)
    b = simulate(sc, tmp_path / "b.mcap", "mcap", duration=0.8)
    ma, mb = _messages(a.path), _messages(b.path)
    assert len(ma) == a.messages > 400
    assert ma == mb  # every topic, time and byte
    c = simulate(load_scenario(PIVOT, seed=sc.seed + 1), tmp_path / "c.mcap", "mcap", duration=0.8)
    ft = [m[3] for m in ma if m[0] == "/ccr/ft_wrench"]
    ft_c = [m[3] for m in _messages(c.path) if m[0] == "/ccr/ft_wrench"]
    assert ft != ft_c  # another seed, other sensor noise


@pytest.mark.parametrize("fmt", ["bag", "rosbag2-sqlite3", "rosbag2-mcap"])
def test_every_format_is_readable(tmp_path, fmt):
    out = tmp_path / ("run.bag" if fmt == "bag" else "run")
    res = simulate(load_scenario(PIVOT), out, fmt, duration=0.3)
    with open_log(out) as log:
        info = log.info()
        oracle = log.oracle()
        wrench = log.wrench()
    assert info.message_count == res.messages
    assert len(oracle) == round(0.3 * 200)
    assert len(wrench) == round(0.3 * 200)
    assert not list(tmp_path.glob(".run*"))  # no temporary folder left behind


def test_failure_names_primitive_and_time_and_keeps_a_valid_log(tmp_path):
    out = tmp_path / "topple.mcap"
    with pytest.raises(SimFailureError) as err:
        simulate(load_scenario(TOPPLE), out, "mcap")
    exc = err.value
    assert exc.primitive == "jog" and exc.index == 0
    assert 0.3 < exc.t < 2.3  # during the jog (settle 0.3 s, jog 2.0 s)
    assert "'jog'" in str(exc) and f"{exc.t:.3f} s" in str(exc) and "topple" in str(exc)
    with open_log(out) as log:  # the partial log is complete and readable
        oracle = log.oracle()
        commands = log.commands()
    assert oracle["t"].iloc[-1] == pytest.approx(exc.t, abs=0.01)
    assert list(commands["event"]) == ["start"]


def test_refuses_existing_output(tmp_path):
    out = tmp_path / "x.mcap"
    out.write_bytes(b"keep me")
    with pytest.raises(SimError, match="already exists"):
        simulate(load_scenario(PIVOT), out, "mcap", duration=0.1)
    assert out.read_bytes() == b"keep me"


def test_cli_simulate_writes_log_and_summary(tmp_path, monkeypatch, capsys):
    out, summ = tmp_path / "p.mcap", tmp_path / "s.json"
    code, stdout, err = _cli(monkeypatch, capsys, "simulate", str(PIVOT), "-o", str(out),
                             "--duration", "0.6", "--summary-json", str(summ), "--quiet")
    assert code == 0, err
    assert f"wrote {out}" in stdout
    data = json.loads(summ.read_text())
    assert set(data) == {"commands", "sticking_drift_m"}
    (cmd,) = data["commands"]  # the pivot started at 0.5 s and was cut at 0.6 s
    assert cmd["primitive"] == "pivot" and cmd["t_start"] == 0.5
    assert cmd["t_end"] == pytest.approx(0.6)
    assert set(cmd["commanded"]) == set(cmd["realized"]) == {"theta_o"}
    assert set(data["sticking_drift_m"]["pivot"]) == {"ground", "hand"}


def test_cli_failure_is_one_line_exit_2(tmp_path, monkeypatch, capsys):
    out = tmp_path / "t.mcap"
    code, _out, err = _cli(monkeypatch, capsys, "simulate", str(TOPPLE), "-o", str(out),
                           "--quiet")
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "'jog'" in lines[0] and "t = " in lines[0]
    assert "Traceback" not in err
    assert out.exists()


def test_cli_bad_scenario_key(tmp_path, monkeypatch, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(PIVOT.read_text().replace("mu_hand = 0.5", "mu_hands = 0.5"))
    code, _out, err = _cli(monkeypatch, capsys, "simulate", str(bad), "-o",
                           str(tmp_path / "o.mcap"))
    assert code == 2
    assert "mu_hands" in err and str(bad) in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o.mcap").exists()


def test_palm_losing_contact_is_a_failure(tmp_path):
    # a square resting flush on the ground (stable without the palm); a jog lifts the palm 5 cm
    # off, and the pivot that follows finds no contact: the min-normal constraint lowers the
    # target by ~0.125 mm per step, far too slowly to touch again within 0.25 s
    text = """
[scenario]
settle = 0.2
[object]
shape = "square"
[[primitive]]
name = "jog"
jog = [0.0, 0.05, 0.0]
duration = 0.5
ramp = 0.5
[[primitive]]
name = "pivot"
delta_theta_o = 0.1
duration = 2.0
"""
    path = tmp_path / "lift.toml"
    path.write_text(text)
    with pytest.raises(SimFailureError, match="lost contact") as err:
        simulate(load_scenario(path), tmp_path / "lift.mcap", "mcap")
    assert err.value.primitive == "pivot" and err.value.index == 1
    assert 0.7 < err.value.t < 1.1  # pivot starts at 0.7 s; the failure after 0.25 s of it
    with open_log(tmp_path / "lift.mcap") as log:
        assert len(log.oracle()) > 100


def test_sensor_rates_are_independent(tmp_path):
    text = PIVOT.read_text().replace("[friction]", "[rates]\npose_hz = 100.0\nsensor_hz = 400.0"
                                     "\n\n[friction]")
    path = tmp_path / "rates.toml"
    path.write_text(text)
    res = simulate(load_scenario(path), tmp_path / "rates.mcap", "mcap", duration=0.5)
    with open_log(res.path) as log:
        assert len(log.hand_pose()) == round(0.5 * 100)
        assert len(log.wrench()) == round(0.5 * 400)
        assert len(log.oracle()) == round(0.5 * 200)
