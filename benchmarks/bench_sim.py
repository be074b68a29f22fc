"""Simulator speed (as a multiple of real time, no camera) and the issue-4 acceptance numbers
of the 60 s mixed triangle trial.

    .venv/bin/python benchmarks/bench_sim.py [--scenario PATH] [--duration S] [--format FMT]

Baseline, measured in the same run: the bare MuJoCo physics of the same scene (mj_step with the
impedance actuators, no controller, sensors, oracle or log). The full simulator (QP controller
at 100 Hz, F/T + pose + oracle at 200 Hz, log writing) is reported as a multiple of real time
in wall-clock and in CPU (process) time — on a shared machine the CPU figure is the stable one —
and as a ratio to the baseline. The acceptance block recomputes the issue's criteria from the
oracle trace of the run.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

from ccr_replay.sim import Simulation, load_scenario, simulate

REPO = Path(__file__).resolve().parents[1]


def _physics_only(sc, seconds: float) -> tuple[float, float]:
    sim = Simulation(sc, with_camera=False)
    n = round(seconds / sc.rates.timestep)
    w0, c0 = time.perf_counter(), time.process_time()
    mujoco.mj_step(sim.scene.model, sim.scene.data, nstep=n)
    return time.perf_counter() - w0, time.process_time() - c0


def _acceptance(sc, res) -> None:
    tr = res.trace
    moving = tr.command >= 0
    net = sum(tr.force[c] for c in tr.force) + np.array([0.0, -tr.weight])
    hand = np.linalg.norm(tr.wrench[:, :2], axis=1)
    ratio = np.linalg.norm(net, axis=1) / np.maximum(hand, 1e-9)
    print(f"quasi-static: net force < 5% of hand force in {np.mean(ratio[moving] < 0.05):.1%} "
          "of commanded-motion samples (need >= 95%)")
    radius = float(np.max(np.linalg.norm(tr.vertices[0] - tr.vertices[0].mean(axis=0), axis=1)))
    tq = np.abs(tr.net_torque) / np.maximum(hand * radius, 1e-9)
    print(f"quasi-static: net torque about the COM < 5% of |hand force| x object radius "
          f"({radius * 100:.1f} cm) in {np.mean(tq[moving] < 0.05):.1%} of those samples")
    realised = []
    for c in res.commands:
        for var, cmd in c.commanded.items():
            realised.append(c.realized[var] / cmd)
    realised = np.array(realised)
    inside = np.mean((realised >= 0.8) & (realised <= 1.2)) if len(realised) else math.nan
    print(f"commands: {len(res.commands)}; realized/commanded in [0.8, 1.2] for {inside:.1%} "
          f"(need >= 90%); min {realised.min():.3f}, median {np.median(realised):.3f}, "
          f"max {realised.max():.3f}")
    for prim, drift in res.summary()["sticking_drift_m"].items():
        txt = ", ".join(f"{k} {v * 1e3:.3f} mm" for k, v in drift.items())
        print(f"largest sticking drift in {prim}: {txt} (need < 1 mm)")
    contact_of = {"slide_hand_right": ("hand", 2, "mu_hand"),
                  "slide_hand_left": ("hand", 3, "mu_hand"),
                  "slide_object_right": ("ground", 2, "mu_ground"),
                  "slide_object_left": ("ground", 3, "mu_ground")}
    for prim, (contact, code, mu_key) in contact_of.items():
        m = np.zeros(len(tr.t), dtype=bool)
        for c in res.commands:
            if c.primitive == prim:
                m |= (tr.t >= c.t_start) & (tr.t <= c.t_start + 0.6 * (c.t_end - c.t_start))
        if not m.any():
            continue
        sl = m & (tr.mode[contact] == code)
        mu = getattr(sc.friction, mu_key)
        fn, ft = tr.f_normal[contact][sl], np.abs(tr.f_tangent[contact][sl])
        on = np.mean((fn > 0.1) & (np.abs(ft - mu * fn) <= 0.05 * mu * np.maximum(fn, 0.1)))
        print(f"{prim}: {contact} in slide mode {sl.sum() / m.sum():.1%} of the motion; "
              f"|f_t|/f_n within 5% of mu = {mu} in {on:.1%} of those samples")



def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", type=Path,
                    default=REPO / "datasets" / "scenarios" / "triangle_mixed.toml")
    ap.add_argument("--duration", type=float, default=None)
    ap.add_argument("--format", default="mcap")
    args = ap.parse_args()
    sc = load_scenario(args.scenario)
    seconds = args.duration or sc.end_time
    pw, pc = _physics_only(sc, seconds)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / ("run.mcap" if args.format == "mcap" else "run")
        w0, c0 = time.perf_counter(), time.process_time()
        res = simulate(sc, out, args.format, duration=args.duration, with_camera=False)
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        size = sum(p.stat().st_size for p in ([out] if out.is_file() else out.rglob("*")))
    sim_s = res.duration
    print(f"scenario {sc.name}: {sim_s:.1f} s simulated, {res.messages} messages, "
          f"{size / 1e6:.1f} MB ({args.format}); QP steps relaxed {res.qp_relaxed}, "
          f"unsolved {res.qp_failures}")
    print(f"baseline (bare MuJoCo physics): {seconds / pw:.1f}x real time wall, "
          f"{seconds / pc:.1f}x CPU")
    print(f"simulator (no camera):          {sim_s / wall:.1f}x real time wall, "
          f"{sim_s / cpu:.1f}x CPU  (goal >= 2x)")
    ratio = (cpu / sim_s) / (pc / seconds)
    print(f"ratio simulator / baseline (CPU time per simulated second): {ratio:.1f}")
    _acceptance(sc, res)


if __name__ == "__main__":
    main()
