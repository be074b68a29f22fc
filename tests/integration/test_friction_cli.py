"""`ccr-replay friction` end to end on a real MCAP log written here with `LogWriter`.

The log holds real-format `/ccr/ee_pose`, `/ccr/ft_wrench`, `/tf_static`, `/ccr/command` and
`/ccr/sim/state` messages (profile `sim`, DESIGN §3.3) from a scripted quasi-static trajectory
with known cones: μ_h = 0.5, μ_g = 0.6, m = 0.3 kg, flat ground. Phases (200 Hz, 2.5 s each):
hand sticking, hand sliding ±t̂_h (on the hand cone), object sliding ±x (on the ground cone, the
palm tilted along the force so the hand sticks), and a "wall_pivot" command during which a wall
on the right takes a horizontal force twice what ground friction could. Sensor noise σ = 0.05 N.

This is not the simulator: the acceptance numbers on simulated fixture logs are measured
separately (see docs/friction.md); here the expectations follow from the script's geometry.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ccr_replay.io import LogWriter, typestore

MU_H, MU_G, MASS = 0.5, 0.6, 0.3
WEIGHT = MASS * 9.81
RATE = 200.0


def _script(seed: int = 0) -> list[dict]:
    rng = np.random.default_rng(seed)
    rows = []
    t = 0.0
    phases = [
        "stick",
        "hand+",
        "hand-",
        "ground+",
        "ground-",
        "stick",
        "wall",
        "stick",
        "ground+",
        "hand-",
    ]
    for ph in phases:
        for _ in range(int(2.5 * RATE)):
            fn = rng.uniform(5.0, 25.0)
            th, ft = 0.0, 0.0
            hand, ground, wall = "stick", "stick", "none"
            if ph == "stick":
                ft = rng.uniform(-0.3, 0.3) * fn
            elif ph in ("hand+", "hand-"):
                ft = (1 if ph == "hand+" else -1) * MU_H * fn
                hand = "slide_positive" if ph == "hand+" else "slide_negative"
            else:
                k = {"ground+": MU_G, "ground-": -MU_G, "wall": 2 * MU_G}[ph]
                fx = k * (WEIGHT + fn)
                th = math.atan2(fx, fn)  # palm normal along the force: F_t = 0
                fn = math.hypot(fx, fn)
                if ph == "wall":
                    wall = "stick"
                else:
                    ground = "slide_positive" if k > 0 else "slide_negative"
            n = np.array([math.sin(th), -math.cos(th)])
            tt = np.array([math.cos(th), math.sin(th)])
            f_true = fn * n + ft * tt
            rows.append(dict(t=t, th=th, f=f_true, hand=hand, ground=ground, wall=wall, phase=ph))
            t += 1.0 / RATE
    return rows


def _header(T, ns: int, frame: str):
    stamp = T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
    return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)


def _contact(T, name: str, mode: str, f_normal: float = 0.0):
    return T["ccr_msgs/msg/ContactState"](
        name=name,
        geometry="none" if mode == "none" else "point",
        mode=mode,
        points_x=np.zeros(0),
        points_y=np.zeros(0),
        object_vertices=np.zeros(0, dtype=np.int32),
        normal_x=0.0,
        normal_y=1.0,
        f_normal=f_normal,
        f_tangent=0.0,
        slip_velocity=0.0,
    )


def _write_log(path: Path, rows: list[dict], seed: int = 1) -> None:
    rng = np.random.default_rng(seed)
    T = typestore().types
    V3 = T["geometry_msgs/msg/Vector3"]
    Q = T["geometry_msgs/msg/Quaternion"]
    t0 = 1_700_000_000 * 10**9
    with LogWriter(path, "mcap") as w:
        tf = T["geometry_msgs/msg/TransformStamped"](
            header=_header(T, t0, "base"),
            child_frame_id="plane",
            transform=T["geometry_msgs/msg/Transform"](
                translation=V3(x=0.0, y=0.0, z=0.0),
                rotation=Q(x=math.sin(math.pi / 4), y=0.0, z=0.0, w=math.cos(math.pi / 4)),
            ),
        )
        w.write(
            "/tf_static", "tf2_msgs/msg/TFMessage", t0, T["tf2_msgs/msg/TFMessage"](transforms=[tf])
        )
        prev = None
        for r in rows:
            ns = t0 + round(r["t"] * 1e9)
            if (r["phase"] == "wall") != (prev == "wall") and prev is not None:
                event = "start" if r["phase"] == "wall" else "stop"
                w.write(
                    "/ccr/command",
                    "ccr_msgs/msg/PrimitiveCommand",
                    ns,
                    T["ccr_msgs/msg/PrimitiveCommand"](
                        header=_header(T, ns, "plane"),
                        index=1,
                        primitive="wall_pivot",
                        event=event,
                        delta_theta_o=0.0,
                        delta_s_ground=0.0,
                        delta_s_hand=0.0,
                        duration=5.0,
                    ),
                )
            prev = r["phase"]
            th = r["th"]
            # R_base←ee: columns n̂_h = (sin θ, 0, −cos θ), t̂_h = (cos θ, 0, sin θ), z = −y_base
            R = np.array(
                [
                    [math.sin(th), math.cos(th), 0.0],
                    [0.0, 0.0, -1.0],
                    [-math.cos(th), math.sin(th), 0.0],
                ]
            )
            q = Rotation.from_matrix(R).as_quat()
            pose = T["geometry_msgs/msg/PoseStamped"](
                header=_header(T, ns, "base"),
                pose=T["geometry_msgs/msg/Pose"](
                    position=T["geometry_msgs/msg/Point"](x=0.1, y=0.0, z=0.05),
                    orientation=Q(x=q[0], y=q[1], z=q[2], w=q[3]),
                ),
            )
            w.write("/ccr/ee_pose", "geometry_msgs/msg/PoseStamped", ns, pose)
            f = r["f"] + rng.normal(0.0, 0.05, 2)
            n = np.array([math.sin(th), -math.cos(th)])
            tt = np.array([math.cos(th), math.sin(th)])
            # environment on the hand, in ee: F_n = −force.x, F_t = −force.y, τ = −torque.z
            wr = T["geometry_msgs/msg/WrenchStamped"](
                header=_header(T, ns, "ee"),
                wrench=T["geometry_msgs/msg/Wrench"](
                    force=V3(x=-float(f @ n), y=-float(f @ tt), z=0.0),
                    torque=V3(x=0.0, y=0.0, z=0.0),
                ),
            )
            w.write("/ccr/ft_wrench", "geometry_msgs/msg/WrenchStamped", ns, wr)
            state = T["ccr_msgs/msg/SimState"](
                header=_header(T, ns, "plane"),
                x_h=0.1,
                y_h=0.05,
                theta_h=th,
                x_o=0.1,
                y_o=0.0,
                theta_o=0.0,
                s_hand=0.0,
                s_ground=0.0,
                h_ground=0.0,
                mu_hand=MU_H,
                mu_ground=MU_G,
                mu_wall=0.5,
                mass=MASS,
                com_x=0.0,
                com_y=0.0,
                vertices_x=np.array([0.05, 0.05, -0.05]),
                vertices_y=np.array([0.0, 0.05, 0.0]),
                f_x=float(r["f"][0]),
                f_y=float(r["f"][1]),
                tau=0.0,
                primitive="wall_pivot" if r["phase"] == "wall" else "pivot",
                contacts=[
                    _contact(T, "hand", r["hand"]),
                    _contact(T, "ground", r["ground"]),
                    _contact(T, "wall_left", "none"),
                    # the wall takes what ground friction cannot: F_x − μ_g (W − F_y)
                    _contact(T, "wall_right", r["wall"],
                             max(0.0, r["f"][0] - MU_G * (WEIGHT - r["f"][1]))),
                ],
                camera_in_base=T["geometry_msgs/msg/Pose"](
                    position=T["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=0.0),
                    orientation=Q(x=0.0, y=0.0, z=0.0, w=1.0),
                ),
            )
            w.write("/ccr/sim/state", "ccr_msgs/msg/SimState", ns, state)


@pytest.fixture(scope="module")
def scripted_log(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("friction") / "scripted.mcap"
    _write_log(path, _script())
    return path


def _cli(monkeypatch, capsys, *args: str) -> tuple[int, str, str]:
    from ccr_replay_cli.main import run

    monkeypatch.setattr(sys, "argv", ["ccr-replay", *args])
    code = 0
    try:
        run()
    except SystemExit as exc:
        code = int(exc.code or 0)
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def test_friction_cli_scores_scripted_log(scripted_log, tmp_path, monkeypatch, capsys) -> None:
    before = scripted_log.stat().st_mtime_ns, scripted_log.stat().st_size
    out = tmp_path / "fr"
    code, stdout, stderr = _cli(
        monkeypatch, capsys, "friction", str(scripted_log), "--json", "--out", str(out)
    )
    assert code == 0, stderr
    res = json.loads(stdout)
    assert res["samples"] == 5000 and res["scored"]
    # μ_h: conservative by construction (ε = 3 N), and close: θ_meas max ≈ atan(12.5/28)
    assert res["mu_hand_true"] == pytest.approx(MU_H)
    assert 0.7 * MU_H <= res["mu_hand_final"] <= MU_H
    assert res["mu_hand_max"] <= MU_H
    # the hull of cone-boundary forces: all but a noise-thin sliver inside the true cone
    assert res["ground_cone_contained"] >= 0.95
    assert res["ground_cone_contained_min"] >= 0.9
    for c in ("hand", "ground"):
        # every scripted slide sits on its cone boundary: within the 1 N margin → never stick
        assert res["slide_called_stick_rate"][c] <= 0.02
        assert res["stick_precision"][c] >= 0.98
    # sticks far inside are recognised (the ground prior and the latch cost a little)
    assert res["stick_recall"]["hand"] > 0.6
    wd = res["wall_detection"]
    assert wd["n_true"] == 500
    assert wd["precision"] >= 0.9 and wd["recall"] >= 0.9
    # outputs: complete folder, no temporary leftovers, input untouched
    names = sorted(p.name for p in out.iterdir())
    assert names == [
        "friction.json",
        "friction_timeseries.parquet",
        "ground_cone.png",
        "hand_cone.png",
        "hull_steps.png",
    ]
    assert json.loads((out / "friction.json").read_text())["config_hash"] == res["config_hash"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
    assert (scripted_log.stat().st_mtime_ns, scripted_log.stat().st_size) == before
    import pandas as pd

    ts = pd.read_parquet(out / "friction_timeseries.parquet")
    assert len(ts) == 5000 and {"mu_hand", "hand_mode", "wall_right"} <= set(ts.columns)


def test_friction_cli_text_and_walls_never(scripted_log, monkeypatch, capsys) -> None:
    code, stdout, _ = _cli(monkeypatch, capsys, "friction", str(scripted_log), "--walls", "never")
    assert code == 0
    assert "mu_h = " in stdout and "stick precision" in stdout
    # walls never allowed: nothing is flagged, the scripted wall phase counts as missed
    assert "walls:      precision -, recall 0.000 (500 true, 0 estimated samples)" in stdout


def test_friction_cli_bad_input_one_line_exit_2(tmp_path, monkeypatch, capsys) -> None:
    code, stdout, stderr = _cli(monkeypatch, capsys, "friction", str(tmp_path / "missing.mcap"))
    assert code == 2 and stdout == ""
    assert len(stderr.strip().splitlines()) == 1 and "missing.mcap" in stderr
    bad = tmp_path / "bad.toml"
    bad.write_text("[friction]\nmargin = 1.0\n")  # not a key of FrictionParams
    log = tmp_path / "x.mcap"
    log.write_bytes(b"")
    code, _, stderr = _cli(monkeypatch, capsys, "friction", str(log), "--config", str(bad))
    assert code == 2 and "friction.margin" in stderr
    code, _, stderr = _cli(monkeypatch, capsys, "friction", str(log), "--walls", "sometimes")
    assert code == 2 and "walls" in stderr and len(stderr.strip().splitlines()) == 1
