"""Run a scenario: physics, controller, sensors, oracle, and the log (DESIGN §3.3, §4).

Time base: the log's clock starts at ``start_ns`` (default 0) at simulation time 0, so log
seconds = simulation seconds + start_ns·1e−9. The loop advances MuJoCo in ticks of the finest
of the sensor / control / oracle periods (`mj_step(..., nstep)`); the impedance law runs inside
MuJoCo at every physics step (position actuators, see `scene`). Per tick, as due:
F/T + hand pose (`/ccr/ft_wrench`, `/ccr/ee_pose`), the controller (a QP, then a new impedance
target), the oracle (`/ccr/sim/state`), the camera, and `/ccr/command` start/stop events.

The output is written to a temporary sibling folder and renamed into place when the writer has
closed — also after a `SimFailureError`, whose log (everything up to the failure) stays valid.
"""

from __future__ import annotations

import math
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from ccr_replay.io import LogWriter
from ccr_replay.sim import messages as msgs
from ccr_replay.sim.controller import CcrController, ControlState
from ccr_replay.sim.errors import SimError, SimFailureError
from ccr_replay.sim.oracle import CONTACT_NAMES, OracleSample, observe
from ccr_replay.sim.scenario import PrimitiveSpec, Scenario
from ccr_replay.sim.scene import Scene, build_scene
from ccr_replay.sim.sensors import FTSensor, PoseSensor, StampClock

__all__ = ["CommandRecord", "OracleTrace", "SimResult", "Simulation", "simulate"]

_GEOMETRY = {"none": 0, "point": 1, "flush": 2}
#: s over which the initial press of the palm is ramped in.
PRESS_TIME = 0.1
_MODE = {"none": 0, "stick": 1, "slide_positive": 2, "slide_negative": 3}
#: Variables commanded by each primitive (for the summary's commanded/realized maps).
_VARS = {"delta_theta_o": "theta_o", "delta_s_ground": "s_ground", "delta_s_hand": "s_hand"}
#: Contacts that must stick in each primitive (for the summary's sticking drift).
_STICKING = {
    "pivot": ("ground", "hand"),
    "slide_object_left": ("hand",),
    "slide_object_right": ("hand",),
    "slide_hand_left": ("ground",),
    "slide_hand_right": ("ground",),
    "wall_pivot": ("ground", "hand", "wall"),
    "slide_hand_wall_left": ("ground", "wall"),
    "slide_hand_wall_right": ("ground", "wall"),
    "corner_pivot": ("ground",),
    "hold": ("ground", "hand"),
}


@dataclass
class OracleTrace:
    """The oracle samples of a run as arrays (one row per `/ccr/sim/state` message).

    t [s, sim time]; hand, obj: (x, y, θ) [m, m, rad] (θ wrapped); s_hand, s_ground [m];
    wrench: noise-free hand-on-object (F_x, F_y, τ) [N, N, N m]; force[c]: (F_x, F_y) of
    contact c on the object [N]; geometry[c] (0 none, 1 point, 2 flush); mode[c] (0 none,
    1 stick, 2 slide +, 3 slide −); slip[c] [m/s]; f_normal[c], f_tangent[c] [N];
    command: index of the executing primitive (−1 idle); vertices: (n, N, 2) in P [m];
    weight: m·g [N]; net_torque: torque of all contact forces about the COM [N m].
    """

    t: NDArray[np.float64]
    hand: NDArray[np.float64]
    obj: NDArray[np.float64]
    s_hand: NDArray[np.float64]
    s_ground: NDArray[np.float64]
    wrench: NDArray[np.float64]
    force: dict[str, NDArray[np.float64]]
    geometry: dict[str, NDArray[np.int64]]
    mode: dict[str, NDArray[np.int64]]
    slip: dict[str, NDArray[np.float64]]
    f_normal: dict[str, NDArray[np.float64]]
    f_tangent: dict[str, NDArray[np.float64]]
    command: NDArray[np.int64]
    vertices: NDArray[np.float64]
    weight: float
    net_torque: NDArray[np.float64] | None = None


@dataclass
class CommandRecord:
    """One executed primitive: times [s, sim time], commanded and realized increments,
    and the largest sticking drift [m] per contact that should stick."""

    index: int
    primitive: str
    t_start: float
    t_end: float
    commanded: dict[str, float]
    realized: dict[str, float]
    drift: dict[str, float]

    def to_json(self) -> dict:
        """The summary-JSON entry (DESIGN/issue format)."""
        return {"primitive": self.primitive, "t_start": self.t_start, "t_end": self.t_end,
                "commanded": dict(self.commanded), "realized": dict(self.realized)}


@dataclass
class SimResult:
    """What `simulate` returns: the log path, the executed commands and the oracle trace.

    qp_relaxed / qp_failures count control steps whose QP needed relaxing / had no solution.
    """

    path: Path
    fmt: str
    duration: float
    commands: list[CommandRecord]
    trace: OracleTrace
    messages: int
    wall_time: float = 0.0
    qp_failures: int = 0
    qp_relaxed: int = 0
    failure: SimFailureError | None = None

    def summary(self) -> dict:
        """The summary JSON: ``{"commands": [...], "sticking_drift_m": {prim: {contact: m}}}``."""
        drift: dict[str, dict[str, float]] = {}
        for c in self.commands:
            for contact, v in c.drift.items():
                d = drift.setdefault(c.primitive, {})
                d[contact] = max(d.get(contact, 0.0), v)
        return {"commands": [c.to_json() for c in self.commands], "sticking_drift_m": drift}


class _Recorder:
    def __init__(self) -> None:
        self.rows: list[tuple] = []

    def add(self, o: OracleSample, s_ground: float, command: int) -> None:
        cs = o.contacts
        self.rows.append((
            o.t, o.hand_pose, o.object_pose, o.s_hand, s_ground, o.wrench,
            {c: cs[c].force for c in CONTACT_NAMES},
            {c: _GEOMETRY[cs[c].geometry] for c in CONTACT_NAMES},
            {c: _MODE[cs[c].mode] for c in CONTACT_NAMES},
            {c: cs[c].slip_velocity for c in CONTACT_NAMES},
            {c: cs[c].f_normal for c in CONTACT_NAMES},
            {c: cs[c].f_tangent for c in CONTACT_NAMES},
            command, o.vertices, o.net_torque,
        ))

    def trace(self, weight: float) -> OracleTrace:
        r = self.rows
        if not r:
            z = np.zeros((0, 3))
            return OracleTrace(np.zeros(0), z, z, np.zeros(0), np.zeros(0), z,
                               {c: np.zeros((0, 2)) for c in CONTACT_NAMES},
                               {c: np.zeros(0, int) for c in CONTACT_NAMES},
                               {c: np.zeros(0, int) for c in CONTACT_NAMES},
                               {c: np.zeros(0) for c in CONTACT_NAMES},
                               {c: np.zeros(0) for c in CONTACT_NAMES},
                               {c: np.zeros(0) for c in CONTACT_NAMES},
                               np.zeros(0, int), np.zeros((0, 0, 2)), weight)

        def col(k):
            return [row[k] for row in r]

        def per(k, dtype=float):
            return {c: np.array([row[k][c] for row in r], dtype=dtype) for c in CONTACT_NAMES}

        return OracleTrace(
            t=np.array(col(0)), hand=np.array(col(1)), obj=np.array(col(2)),
            s_hand=np.array(col(3)), s_ground=np.array(col(4)), wrench=np.array(col(5)),
            force=per(6), geometry=per(7, int), mode=per(8, int), slip=per(9),
            f_normal=per(10), f_tangent=per(11), command=np.array(col(12), dtype=int),
            vertices=np.array(col(13)), weight=weight, net_torque=np.array(col(14)))


def _schedule(sc: Scenario) -> list[tuple[float, float, int, PrimitiveSpec | None]]:
    """(t_start, t_end, index, spec) for settle (idle), each primitive, and the tail."""
    out: list[tuple[float, float, int, PrimitiveSpec | None]] = []
    t = 0.0
    if sc.settle > 0:
        out.append((0.0, sc.settle, -1, None))
        t = sc.settle
    for k, p in enumerate(sc.primitives):
        out.append((t, t + p.duration, k, p))
        t += p.duration
    out.append((t, math.inf, -1, None))
    return out


class Simulation:
    """A scenario's scene, controller and sensors, stepped in ticks (no file I/O).

    `simulate` wraps this with the log writer; tests may drive it directly.
    """

    def __init__(self, sc: Scenario, *, with_camera: bool = True) -> None:
        self.sc = sc
        ss = np.random.SeedSequence(sc.seed)
        rng_ft, rng_pose, rng_stamp, rng_cam = (np.random.default_rng(s) for s in ss.spawn(4))
        self.camera = None
        self.camera_params = None
        camera_xml = ""
        if with_camera and sc.camera is not None and sc.camera.get("enabled", True):
            from ccr_replay.sim.camera import CameraParams, camera_mjcf

            self.camera_params = CameraParams.from_table(sc.camera)
            if self.camera_params.enabled:
                camera_xml = camera_mjcf(self.camera_params)
            else:
                self.camera_params = None
        self.scene: Scene = build_scene(sc, camera_xml=camera_xml)
        if self.camera_params is not None:
            from ccr_replay.sim.camera import CameraSensor

            self.camera = CameraSensor(self.scene.model, self.camera_params, rng_cam)
        r = sc.rates
        self.dt = r.timestep
        self.sensor_steps = round(1.0 / (r.sensor_hz * self.dt))
        self.pose_steps = round(1.0 / (r.pose_hz * self.dt))
        self.control_steps = round(1.0 / (r.control_hz * self.dt))
        self.oracle_steps = round(1.0 / (r.oracle_hz * self.dt))
        self.tick = math.gcd(math.gcd(self.sensor_steps, self.pose_steps),
                             math.gcd(self.control_steps, self.oracle_steps))
        self.ft = FTSensor(sc.noise, rng_ft, r.sensor_hz)
        self.pose_sensor = PoseSensor(sc.noise, rng_pose)
        self.clock = StampClock(sc.noise, rng_stamp)
        weight = self.scene.mass * 9.81
        self.controller = CcrController(
            sc.controller, sc.palm.stiffness, r.control_hz, sc.friction.mu_hand,
            sc.friction.mu_ground, weight, sc.palm.half_length)
        self.weight = weight
        self.steps = 0
        self.last_wrench_hand = np.zeros(3)  # measured, hand-on-object, hand components
        self.last_pose = self.scene.palm_pose()
        self.oracle = observe(self.scene, 0.0, sc.solver.contact_tolerance, sc.solver.slip_speed)
        self.ground_x0 = self.oracle.ground_x
        th_h = float(self.scene.palm_pose()[2])
        self.press_vector = sc.palm.press * np.array([math.sin(th_h), -math.cos(th_h), 0.0])

    @property
    def t(self) -> float:
        """Simulation time [s]."""
        return self.steps * self.dt

    def observe(self) -> OracleSample:
        """Refresh and return the oracle sample of the current state."""
        self.oracle = observe(self.scene, self.t, self.sc.solver.contact_tolerance,
                              self.sc.solver.slip_speed)
        return self.oracle

    def s_ground(self, o: OracleSample | None = None) -> float:
        """s_g of the oracle sample: ground contact x minus its value at trial start [m]."""
        return (o or self.oracle).ground_x - self.ground_x0

    def control_state(self) -> ControlState:
        """The controller's view: measured wrench and hand pose, true object state."""
        o = self.oracle
        g = o.contacts["ground"]
        gv = g.points if g.geometry != "none" else np.zeros((0, 2))
        low = o.vertices[int(np.argmin(o.vertices[:, 1]))]
        hand = o.contacts["hand"]
        segment = None
        if hand.geometry == "flush":
            th = o.hand_pose[2]
            t_h = np.array([math.cos(th), math.sin(th)])
            offs = (hand.points - o.hand_pose[:2]) @ t_h
            segment = (float(offs.min()), float(offs.max()))
        return ControlState(
            wrench=self.last_wrench_hand.copy(), hand_pose=self.last_pose.copy(),
            theta_o=float(self.scene.object_pose()[2]), s_hand=o.s_hand,
            s_ground=self.s_ground(o), ground_vertices=gv, com=o.com, lowest_vertex=low,
            walls=dict(self.scene.walls), hand_segment=segment)

    def read_ft(self) -> NDArray[np.float64]:
        """F/T reading (force xyz, torque xyz in `ee`, environment on hand, about the TCP)
        from the current oracle sample (call `observe` first)."""
        o = self.oracle
        th = o.hand_pose[2]
        n_h = np.array([math.sin(th), -math.cos(th)])
        t_h = np.array([math.cos(th), math.sin(th)])
        env = o.hand_env_wrench
        true_ee = np.array([env[:2] @ n_h, env[:2] @ t_h, 0.0, 0.0, 0.0, env[2]])
        ft = self.ft.measure(true_ee)
        self.last_wrench_hand = np.array([-ft[0], -ft[1], -ft[5]])
        return ft

    def read_pose(self) -> NDArray[np.float64]:
        """Hand pose reading (x_h, y_h, θ_h) in P."""
        pose = self.pose_sensor.measure(self.scene.palm_pose())
        self.last_pose = pose
        return pose

    def control(self, t_rel: float) -> None:
        """One controller step: QP, then move (and clip) the impedance target.

        During the first `PRESS_TIME` seconds the target is also moved `palm.press` into the
        object (along the initial n̂_h), so that the palm engages smoothly instead of starting
        with a force step.
        """
        st = self.control_state()
        dx = self.controller.step(t_rel, st)
        if self.t <= PRESS_TIME + 1e-9:
            dx = dx + self.press_vector * (self.control_steps * self.dt / PRESS_TIME)
        self.apply_target_increment(dx)

    def apply_target_increment(self, dx: NDArray[np.float64]) -> None:
        """Move the impedance target by dx (P), clipped to `max_offset` around the hand."""
        tgt = self.scene.target + dx
        hand = self.scene.palm_pose()
        lim = np.asarray(self.sc.controller.max_offset)
        tgt = np.clip(tgt, hand - lim, hand + lim)
        self.scene.set_target(tgt)

    def advance(self, nstep: int | None = None) -> None:
        """Advance the physics by one tick (or by `nstep` physics steps)."""
        n = self.tick if nstep is None else int(nstep)
        if n > 0:
            mujoco.mj_step(self.scene.model, self.scene.data, nstep=n)
            self.steps += n


def _drifts(trace_rows: _Recorder, i0: int, i1: int, names: tuple[str, ...]) -> dict[str, float]:
    rows = trace_rows.rows
    out: dict[str, float] = {}
    a, b = rows[i0], rows[i1]
    for name in names:
        if name == "hand":
            out["hand"] = abs(b[3] - a[3])
        elif name == "ground":
            V0, V1 = a[13], b[13]
            idx = np.argsort(V0[:, 1])[:2]
            idx = [i for i in idx if V0[i, 1] - V0[:, 1].min() < 1e-3]
            keep = [i for i in idx if V1[i, 1] - V1[:, 1].min() < 1e-3] or idx
            out["ground"] = max(abs(V1[i, 0] - V0[i, 0]) for i in keep)
        elif name == "wall":
            V0, V1 = a[13], b[13]
            cand = []
            for k in (np.argmin(V0[:, 0]), np.argmax(V0[:, 0])):
                cand.append(abs(V1[k, 1] - V0[k, 1]))
            out["wall"] = min(cand)
    return out


def _check_failure(sim: Simulation, o: OracleSample, state: dict, prim: PrimitiveSpec | None,
                   index: int) -> None:
    t = o.t
    name = prim.name if prim is not None else ""
    if not np.all(np.isfinite(o.object_pose)) or not np.all(np.isfinite(o.hand_pose)):
        raise SimFailureError(name, index, t, "physics diverged (non-finite state)")
    hand = o.contacts["hand"]
    if hand.f_normal < 0.3 and (prim is None or prim.name != "jog"):
        state.setdefault("lost_since", t)
        if t - state["lost_since"] > 0.25:
            raise SimFailureError(name, index, t, "the palm lost contact with the object "
                                             f"(hand normal force {hand.f_normal:.2f} N)")
    else:
        state.pop("lost_since", None)
    ref = state.get("theta_ref", o.object_pose[2])
    off = abs(math.atan2(math.sin(o.object_pose[2] - ref), math.cos(o.object_pose[2] - ref)))
    if off > 0.35:
        raise SimFailureError(name, index, t, f"the object toppled (theta_o {math.degrees(off):.1f}"
                                         " deg off its reference)")
    if o.vertices[:, 1].min() < sim.scene.ground_height - 0.01:
        raise SimFailureError(name, index, t, "the object fell through the ground")


def simulate(sc: Scenario, out: str | Path, fmt: str = "mcap", *,
             duration: float | None = None,
             progress: Callable[[float, float], None] | None = None,
             start_ns: int = 0, with_camera: bool = True,
             compression: str | None = None) -> SimResult:
    """Run scenario `sc` and write its log to `out` in format `fmt` (see `ccr_replay.io`).

    Args:
        duration: simulated seconds (default: the scenario's end time).
        progress: called as ``progress(t, t_end)`` about every 0.1 s of sim time.
        start_ns: log clock at sim time 0 [ns].
        with_camera: render the camera when the scenario enables one.
        compression: the writer's compression for `fmt` (see `ccr_replay.io.LogWriter`).

    Returns the `SimResult` (commands, oracle trace). Raises `SimFailureError` (after closing and
    moving the valid partial log into place) when the controlled system fails.
    """
    import time

    out = Path(out)
    if out.exists():
        raise SimError(f"{out}: output already exists (remove it or choose another path)")
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        raise SimError(f"{out}: the output folder {parent} does not exist")
    t_end = float(duration) if duration is not None else sc.end_time
    if t_end <= 0:
        raise SimError(f"duration must be > 0, got {t_end}")
    sim = Simulation(sc, with_camera=with_camera)
    sim.clock.start_ns = int(start_ns)
    tmpdir = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=parent))
    tmp_out = tmpdir / out.name
    rec = _Recorder()
    commands: list[CommandRecord] = []
    failure: SimFailureError | None = None
    wall0 = time.perf_counter()
    n_msgs = 0
    try:
        with LogWriter(tmp_out, fmt, compression=compression) as w:
            try:
                _run(sim, w, rec, commands, t_end, progress)
            except SimFailureError as exc:
                failure = exc
            n_msgs = w.message_count
        tmp_out.rename(out)
    finally:
        shutil.rmtree(tmpdir, ignore_errors=True)
        if sim.camera is not None:
            sim.camera.close()
    result = SimResult(path=out, fmt=fmt, duration=min(sim.t, t_end), commands=commands,
                       trace=rec.trace(sim.weight), messages=n_msgs,
                       wall_time=time.perf_counter() - wall0,
                       qp_failures=sim.controller.failures,
                       qp_relaxed=sim.controller.relaxed, failure=failure)
    if failure is not None:
        failure.result = result  # type: ignore[attr-defined]
        raise failure
    return result


def _capture(sim: Simulation, w: LogWriter) -> None:
    """Render one camera frame now; write it (unless dropped) and its camera info."""
    jpeg = sim.camera.capture(sim.scene.data)
    ns = sim.clock.start_ns + round(sim.t * 1e9)
    if jpeg is not None:
        w.write("/ccr/camera/image/compressed", "sensor_msgs/msg/CompressedImage", ns,
                msgs.compressed_image_msg(ns, jpeg))
    w.write("/ccr/camera/camera_info", "sensor_msgs/msg/CameraInfo", ns,
            msgs.camera_info_msg(ns, sim.camera.camera_info_fields()))


def _run(sim: Simulation, w: LogWriter, rec: _Recorder, commands: list[CommandRecord],
         t_end: float, progress: Callable[[float, float], None] | None) -> None:
    sc = sim.sc
    mu = (sc.friction.mu_hand, sc.friction.mu_ground, sc.friction.mu_wall)
    com_obj = sim.scene.com
    cam_true = sim.camera.true_pose_in_base() if sim.camera is not None else None
    cam_cal = sim.camera.calibrated_pose_in_base() if sim.camera is not None else None
    w.write("/tf_static", "tf2_msgs/msg/TFMessage", sim.clock.start_ns,
            msgs.tf_static_msg(sim.clock.start_ns, cam_cal))
    sched = _schedule(sc)
    seg = 0
    seg_start_row = 0
    fail_state: dict = {}

    def begin(k: int) -> None:
        nonlocal seg_start_row
        t0, _t1, idx, spec = sched[k]
        st = sim.control_state()
        if spec is None:
            sim.controller.start("hold", st)
        elif spec.name == "jog":
            sim.controller.start("hold", st)
            sim.jog_start = sim.scene.target.copy()
        else:
            sim.controller.start(spec.name, st, delta_theta_o=spec.delta_theta_o,
                                 delta_s_ground=spec.delta_s_ground,
                                 delta_s_hand=spec.delta_s_hand, duration=spec.duration,
                                 ramp=spec.ramp, normal_target=spec.normal_target)
        fail_state["theta0"] = float(sim.oracle.object_pose[2])
        if spec is not None:
            ns = sim.clock.start_ns + round(t0 * 1e9)
            w.write("/ccr/command", "ccr_msgs/msg/PrimitiveCommand", ns,
                    msgs.command_msg(ns, idx, spec.name, "start", spec.delta_theta_o,
                                  spec.delta_s_ground, spec.delta_s_hand, spec.duration))
        seg_start_row = len(rec.rows)

    def finish(k: int, t_stop: float | None = None) -> None:
        t0, t1, idx, spec = sched[k]
        if spec is None:
            return
        if t_stop is not None:
            t1 = min(t1, t_stop)
        ns = sim.clock.start_ns + round(t1 * 1e9)
        w.write("/ccr/command", "ccr_msgs/msg/PrimitiveCommand", ns,
                msgs.command_msg(ns, idx, spec.name, "stop", spec.delta_theta_o,
                              spec.delta_s_ground, spec.delta_s_hand, spec.duration))
        i0, i1 = max(seg_start_row - 1, 0), len(rec.rows) - 1
        if i1 < 0:
            return
        a, b = rec.rows[i0], rec.rows[i1]
        realized_all = {
            "theta_o": math.atan2(math.sin(b[2][2] - a[2][2]), math.cos(b[2][2] - a[2][2])),
            "s_ground": b[4] - a[4], "s_hand": b[3] - a[3]}
        commanded = {var: getattr(spec, key) for key, var in _VARS.items()
                     if getattr(spec, key) != 0.0}
        realized = {var: realized_all[var] for var in commanded}
        drift = _drifts(rec, i0, i1, _STICKING.get(spec.name, ()))
        commands.append(CommandRecord(idx, spec.name, t0, t1, commanded, realized, drift))

    # initial oracle sample at t = 0
    o = sim.observe()
    ns = sim.clock.start_ns
    begin(0)
    last_progress = -1.0
    cam_frame = 0
    cam_step = 0  # physics step of the next camera frame (frame k at k / rate, to 0.5 ms)
    while True:
        next_tick = sim.steps + sim.tick
        while sim.camera is not None and cam_step <= next_tick \
                and cam_step * sim.dt <= t_end + 1e-9:
            sim.advance(cam_step - sim.steps)
            _capture(sim, w)
            cam_frame += 1
            cam_step = round(cam_frame / (sim.camera.rate_hz * sim.dt))
        sim.advance(next_tick - sim.steps)
        t = sim.t
        if t > t_end + 1e-9:
            break
        while seg + 1 < len(sched) and t >= sched[seg][1] - 1e-9:
            finish(seg)
            seg += 1
            begin(seg)
        t0, _t1, idx, spec = sched[seg]
        sensor_due = sim.steps % sim.sensor_steps == 0
        pose_due = sim.steps % sim.pose_steps == 0
        oracle_due = sim.steps % sim.oracle_steps == 0
        if sensor_due or oracle_due or sim.steps % sim.control_steps == 0:
            o = sim.observe()
        if sensor_due:
            ft = sim.read_ft()
            h_ns, l_ns = sim.clock.stamps(t)
            w.write("/ccr/ft_wrench", "geometry_msgs/msg/WrenchStamped", l_ns,
                    msgs.wrench_msg(h_ns, ft[:3], ft[3:]))
        if pose_due:
            pose = sim.read_pose()
            h_ns, l_ns = sim.clock.stamps(t)
            w.write("/ccr/ee_pose", "geometry_msgs/msg/PoseStamped", l_ns,
                    msgs.pose_msg(h_ns, pose))
        if sim.steps % sim.control_steps == 0:
            if spec is not None and spec.name == "jog":
                frac = min((t - t0) / max(spec.ramp * spec.duration, 1e-6), 1.0)
                sim.scene.set_target(sim.jog_start + frac * np.asarray(spec.jog))
            else:
                sim.control(t - t0)
        if oracle_due:
            sg = sim.s_ground(o)
            rec.add(o, sg, idx)
            ns = sim.clock.start_ns + round(t * 1e9)
            w.write("/ccr/sim/state", "ccr_msgs/msg/SimState", ns,
                    msgs.sim_state_msg(ns, o, s_ground=sg, h_ground=sim.scene.ground_height,
                                    mu=mu, mass=sim.scene.mass, com=com_obj,
                                    primitive=spec.name if spec is not None else "",
                                    camera_in_base=cam_true))
            ctl = sim.controller
            fail_state["theta_ref"] = ctl.theta0 + ctl.reference(t - t0) * ctl.d_theta
            _check_failure(sim, o, fail_state, spec, idx)
        if progress is not None and t - last_progress >= 0.1:
            last_progress = t
            progress(t, t_end)
    # close the primitive running at the end (if the duration cut it, it is recorded too)
    finish(seg, t_stop=min(sim.t, t_end))
    if progress is not None:
        progress(min(sim.t, t_end), t_end)
