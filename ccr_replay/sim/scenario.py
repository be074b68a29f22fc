"""Scenario files: the simulated world and the primitive sequence (DESIGN §4, thesis §5.1).

A scenario is a TOML file (``datasets/scenarios/*.toml``). Every table is optional except
``[object]`` and at least one ``[[primitive]]``; unknown keys are refused with an error naming
the file and the key. Units are SI (m, rad, kg, N, s); poses in the plane frame P (DESIGN §2).

.. code-block:: toml

    [scenario]
    name = "triangle_mixed"     # default: the file stem
    seed = 7                    # master seed of every noise source (same seed -> same log)
    settle = 1.0                # s of "hold" before the first primitive
    duration = 60.0             # s, optional cap (default: settle + sum of durations + tail)
    tail = 0.5                  # s of "hold" after the last primitive

    [object]
    shape = "triangle"          # shape library name or a shape JSON file
    mass = 0.25                 # kg, optional (default: the library's)
    added_mass = 0.0            # kg, point mass at added_mass_offset (object frame)
    added_mass_offset = [0.0, 0.0]
    thickness = 0.06            # m, extrusion along z_P
    x = 0.0                     # m, initial x_o; y_o puts the lowest vertex on the ground
    theta = 3.14159265          # rad, initial theta_o (pi: the triangle stands on a vertex)

    [friction]                  # true coefficients, MuJoCo <pair> frictions
    mu_hand = 0.5
    mu_ground = 0.8
    mu_wall = 0.5

    [environment]
    ground_height = 0.0         # m (a raised ground is a block of that height)
    wall_left = -0.2            # m, x of a wall face on the left (omit: no wall)
    wall_right = 0.2            # m, x of a wall face on the right (omit: no wall)

    [palm]                      # the impedance-controlled palm (eq. 4.1)
    s_hand = 0.0                # m, initial s_h on the object's upper face
    press = 0.004               # m, initial impedance-target depth into the object

    [rates] / [noise] / [solver] / [controller] / [camera]   # see the dataclasses below

    [[primitive]]
    name = "pivot"              # PrimitiveCommand.msg names
    delta_theta_o = 0.12566     # rad (thesis: 7.2 deg)
    duration = 2.5              # s
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ccr_replay.config import ConfigError, load_toml, override
from ccr_replay.sim.controller import ControllerParams
from ccr_replay.sim.errors import ScenarioError

__all__ = [
    "PRIMITIVES",
    "EnvironmentSpec",
    "FrictionSpec",
    "NoiseSpec",
    "ObjectSpec",
    "PalmSpec",
    "PrimitiveSpec",
    "RatesSpec",
    "Scenario",
    "SolverSpec",
    "load_scenario",
    "scenario_from_dict",
]

#: Primitive names (ccr_msgs/PrimitiveCommand.msg).
PRIMITIVES: tuple[str, ...] = (
    "pivot",
    "slide_object_left",
    "slide_object_right",
    "slide_hand_left",
    "slide_hand_right",
    "wall_pivot",
    "slide_hand_wall_left",
    "slide_hand_wall_right",
    "corner_pivot",
    "jog",
    "hold",
)


@dataclass(frozen=True)
class ObjectSpec:
    """The manipulated object (a prism of a library polygon)."""

    shape: str = "triangle"  #: library name or shape JSON path
    mass: float | None = None  #: kg; None: the library's mass
    added_mass: float = 0.0  #: kg, extra point mass
    added_mass_offset: tuple[float, float] = (0.0, 0.0)  #: m, object frame
    thickness: float = 0.06  #: m, extrusion along z_P
    x: float = 0.0  #: m, initial x_o in P
    theta: float = 0.0  #: rad, initial theta_o


@dataclass(frozen=True)
class FrictionSpec:
    """True Coulomb coefficients (MuJoCo contact pairs)."""

    mu_hand: float = 0.5  #: palm–object
    mu_ground: float = 0.8  #: object–ground
    mu_wall: float = 0.5  #: object–wall
    mu_palm_environment: float = 0.3  #: palm–ground/wall (should not touch)


@dataclass(frozen=True)
class EnvironmentSpec:
    """Ground and walls in P."""

    ground_height: float = 0.0  #: m, y of the ground line
    wall_left: float | None = None  #: m, x of the left wall's face (object to its right)
    wall_right: float | None = None  #: m, x of the right wall's face (object to its left)
    wall_height: float = 0.3  #: m above the ground


@dataclass(frozen=True)
class PalmSpec:
    """Palm geometry, inertia and impedance (eq. 4.1; DESIGN §4)."""

    half_length: float = 0.05  #: m, l (palm 2l = 0.10 m)
    thickness: float = 0.01  #: m, behind the contact face
    mass: float = 0.5  #: kg (gravity-compensated)
    inertia: float = 0.002  #: kg m^2 about z_P
    stiffness: tuple[float, float, float] = (2000.0, 2000.0, 60.0)  #: N/m, N/m, N m/rad
    damping: tuple[float, float, float] = (22.0, 22.0, 4.0)  #: N s/m, N s/m, N m s/rad
    s_hand: float = 0.0  #: m, initial s_h along the upper face
    press: float = 0.004  #: m, initial target depth into the object
    face: int | None = None  #: object face (vertex i → i+1) the palm starts on; None: the
    #: most upward-facing one


@dataclass(frozen=True)
class RatesSpec:
    """Physics step and the rates of sensors, controller and oracle."""

    timestep: float = 0.0005  #: s, MuJoCo step (DESIGN §12)
    sensor_hz: float = 200.0  #: F/T sensor
    pose_hz: float = 200.0  #: hand pose (proprioception)
    control_hz: float = 100.0  #: QP controller
    oracle_hz: float = 200.0  #: /ccr/sim/state


@dataclass(frozen=True)
class NoiseSpec:
    """Sensor noise (DESIGN §4: ATI Gamma quantisation 1/160 N, 1/2000 N m; §2.1)."""

    force_std: float = 0.06  #: N, white noise per axis
    torque_std: float = 0.001  #: N m
    force_quantum: float = 1.0 / 160.0  #: N
    torque_quantum: float = 1.0 / 2000.0  #: N m
    force_bias_std: float = 0.15  #: N, initial bias per axis
    torque_bias_std: float = 0.002  #: N m
    force_bias_walk: float = 0.01  #: N/sqrt(s), bias random walk
    torque_bias_walk: float = 0.0002  #: N m/sqrt(s)
    position_std: float = 1e-4  #: m, hand pose
    angle_std: float = 8.7e-4  #: rad (0.05 deg)
    stamp_jitter_std: float = 1e-4  #: s, header stamp jitter (clipped at 3 sigma)
    latency: tuple[float, float] = (0.0005, 0.0015)  #: s, log-time delay range (uniform)


@dataclass(frozen=True)
class SolverSpec:
    """MuJoCo contact and solver settings that make sticking stick (DESIGN §12)."""

    impratio: float = 50.0
    noslip_iterations: int = 10
    solref: tuple[float, float] = (0.004, 1.0)
    solimp: tuple[float, float, float] = (0.95, 0.99, 0.001)
    contact_radius: float = 0.0005  #: m, collision spheres at object vertices and palm ends
    contact_tolerance: float = 0.0005  #: m, oracle: a vertex closer than this is in contact
    slip_speed: float = 0.0005  #: m/s, oracle: faster relative tangential speed is a slide


@dataclass(frozen=True)
class PrimitiveSpec:
    """One command of the sequence. Increments are relative to the state at the start."""

    name: str
    delta_theta_o: float = 0.0  #: rad, CCW
    delta_s_ground: float = 0.0  #: m, along +x_P
    delta_s_hand: float = 0.0  #: m, along t_h
    duration: float = 2.5  #: s
    ramp: float = 0.6  #: fraction of the duration over which the reference ramps
    jog: tuple[float, float, float] = (0.0, 0.0, 0.0)  #: jog only: target move (x, y, theta)
    normal_target: float | None = None  #: N, overrides the controller's N_tar


@dataclass(frozen=True)
class Scenario:
    """A resolved scenario (see the module documentation for the file format)."""

    name: str
    seed: int
    object: ObjectSpec
    friction: FrictionSpec
    environment: EnvironmentSpec
    palm: PalmSpec
    rates: RatesSpec
    noise: NoiseSpec
    solver: SolverSpec
    controller: ControllerParams
    primitives: tuple[PrimitiveSpec, ...]
    settle: float = 1.0
    tail: float = 0.5
    duration: float | None = None
    camera: Mapping[str, Any] | None = None
    source: str = "<scenario>"
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def planned_duration(self) -> float:
        """settle + primitive durations + tail [s] (before any ``duration`` cap)."""
        return self.settle + sum(p.duration for p in self.primitives) + self.tail

    @property
    def end_time(self) -> float:
        """Simulated time [s]: ``duration`` if given, else `planned_duration`."""
        return self.duration if self.duration is not None else self.planned_duration


_TABLES = {
    "object": ObjectSpec,
    "friction": FrictionSpec,
    "environment": EnvironmentSpec,
    "palm": PalmSpec,
    "rates": RatesSpec,
    "noise": NoiseSpec,
    "solver": SolverSpec,
    "controller": ControllerParams,
}
_TOP = {"scenario", "primitive", "camera", *_TABLES}
_SCENARIO_KEYS = {"name", "seed", "settle", "tail", "duration", "description"}


def _table(data: Mapping[str, Any], key: str, origin: str) -> Mapping[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, Mapping):
        raise ScenarioError(f"{origin}: '{key}' must be a table")
    return value


def _num(value: Any, where: str, *, positive: bool = False, nonneg: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ScenarioError(f"{where}: expected a finite number, got {value!r}")
    if positive and value <= 0:
        raise ScenarioError(f"{where}: must be > 0, got {value!r}")
    if nonneg and value < 0:
        raise ScenarioError(f"{where}: must be >= 0, got {value!r}")
    return float(value)


def _primitive(item: Any, k: int, origin: str) -> PrimitiveSpec:
    where = f"{origin}: [[primitive]] #{k}"
    if not isinstance(item, Mapping):
        raise ScenarioError(f"{where}: must be a table")
    if "name" not in item:
        raise ScenarioError(f"{where}: missing key 'name'")
    name = item["name"]
    if name not in PRIMITIVES:
        raise ScenarioError(f"{where}: key 'name': unknown primitive {name!r} "
                            f"(known: {', '.join(PRIMITIVES)})")
    try:
        spec = override(PrimitiveSpec(name=name), {k2: v for k2, v in item.items()
                                                   if k2 != "name"})
    except ConfigError as exc:
        raise ScenarioError(f"{where}: {exc}") from None
    for key in ("delta_theta_o", "delta_s_ground", "delta_s_hand"):
        _num(getattr(spec, key), f"{where}: key '{key}'")
    _num(spec.duration, f"{where}: key 'duration'", positive=True)
    if not 0.0 < spec.ramp <= 1.0:
        raise ScenarioError(f"{where}: key 'ramp' must be in (0, 1], got {spec.ramp!r}")
    sign_rules = {
        "slide_object_left": ("delta_s_ground", -1), "slide_object_right": ("delta_s_ground", 1),
        "slide_hand_left": ("delta_s_hand", -1), "slide_hand_right": ("delta_s_hand", 1),
        "slide_hand_wall_left": ("delta_s_hand", -1),
        "slide_hand_wall_right": ("delta_s_hand", 1),
    }
    if name in sign_rules:
        key, sign = sign_rules[name]
        value = getattr(spec, key)
        if value * sign <= 0:
            want = "< 0" if sign < 0 else "> 0"
            raise ScenarioError(f"{where}: key '{key}' must be {want} for '{name}', got {value!r}")
    return spec


def scenario_from_dict(data: Mapping[str, Any], origin: str = "<scenario>",
                       name: str = "scenario") -> Scenario:
    """Validate a parsed scenario mapping and build a `Scenario` (errors name origin and key)."""
    unknown = sorted(set(data) - _TOP)
    if unknown:
        raise ScenarioError(f"{origin}: unknown table(s) {', '.join(unknown)} "
                            f"(known: {', '.join(sorted(_TOP))})")
    head = _table(data, "scenario", origin)
    bad = sorted(set(head) - _SCENARIO_KEYS)
    if bad:
        raise ScenarioError(f"{origin}: [scenario]: unknown key(s) {', '.join(bad)} "
                            f"(known: {', '.join(sorted(_SCENARIO_KEYS))})")
    if "object" not in data:
        raise ScenarioError(f"{origin}: missing table [object]")
    resolved: dict[str, Any] = {}
    for key, cls in _TABLES.items():
        table = _table(data, key, origin)
        try:
            resolved[key] = override(cls(), table)
        except ConfigError as exc:
            raise ScenarioError(f"{origin}: [{key}]: {exc}") from None
    seed = head.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ScenarioError(f"{origin}: [scenario]: key 'seed' must be an integer >= 0")
    settle = _num(head.get("settle", 1.0), f"{origin}: [scenario]: key 'settle'", nonneg=True)
    tail = _num(head.get("tail", 0.5), f"{origin}: [scenario]: key 'tail'", nonneg=True)
    duration = head.get("duration")
    if duration is not None:
        duration = _num(duration, f"{origin}: [scenario]: key 'duration'", positive=True)
    items = data.get("primitive", [])
    if not isinstance(items, list) or not items:
        raise ScenarioError(f"{origin}: needs at least one [[primitive]] table")
    prims = tuple(_primitive(it, k, origin) for k, it in enumerate(items))
    camera = data.get("camera")
    if camera is not None and not isinstance(camera, Mapping):
        raise ScenarioError(f"{origin}: 'camera' must be a table")
    _check_physical(resolved, origin)
    sc_name = head.get("name", name)
    if not isinstance(sc_name, str) or not sc_name:
        raise ScenarioError(f"{origin}: [scenario]: key 'name' must be a non-empty string")
    return Scenario(
        name=sc_name, seed=seed, object=resolved["object"], friction=resolved["friction"],
        environment=resolved["environment"], palm=resolved["palm"], rates=resolved["rates"],
        noise=resolved["noise"], solver=resolved["solver"], controller=resolved["controller"],
        primitives=prims, settle=settle, tail=tail, duration=duration,
        camera=dict(camera) if camera is not None else None, source=origin,
    )


def _check_physical(r: Mapping[str, Any], origin: str) -> None:
    obj: ObjectSpec = r["object"]
    fr: FrictionSpec = r["friction"]
    env: EnvironmentSpec = r["environment"]
    palm: PalmSpec = r["palm"]
    rates: RatesSpec = r["rates"]
    if obj.mass is not None:
        _num(obj.mass, f"{origin}: [object]: key 'mass'", positive=True)
    _num(obj.added_mass, f"{origin}: [object]: key 'added_mass'", nonneg=True)
    _num(obj.thickness, f"{origin}: [object]: key 'thickness'", positive=True)
    for key in ("mu_hand", "mu_ground", "mu_wall", "mu_palm_environment"):
        _num(getattr(fr, key), f"{origin}: [friction]: key '{key}'", positive=True)
    if env.wall_left is not None and env.wall_right is not None and \
            env.wall_left >= env.wall_right:
        raise ScenarioError(f"{origin}: [environment]: 'wall_left' must be < 'wall_right'")
    _num(palm.half_length, f"{origin}: [palm]: key 'half_length'", positive=True)
    _num(palm.mass, f"{origin}: [palm]: key 'mass'", positive=True)
    if palm.face is not None and palm.face < 0:
        raise ScenarioError(f"{origin}: [palm]: key 'face' must be >= 0, got {palm.face}")
    for k, v in zip(("x", "y", "theta"), palm.stiffness, strict=True):
        _num(v, f"{origin}: [palm]: key 'stiffness' ({k})", positive=True)
    _num(rates.timestep, f"{origin}: [rates]: key 'timestep'", positive=True)
    for key in ("sensor_hz", "pose_hz", "control_hz", "oracle_hz"):
        hz = _num(getattr(rates, key), f"{origin}: [rates]: key '{key}'", positive=True)
        steps = 1.0 / (hz * rates.timestep)
        if abs(steps - round(steps)) > 1e-6 or round(steps) < 1:
            raise ScenarioError(f"{origin}: [rates]: key '{key}': 1/{key} must be a whole "
                                f"number of timesteps ({rates.timestep} s)")


def load_scenario(path: str | Path, seed: int | None = None) -> Scenario:
    """Read and validate a scenario TOML file; ``seed`` overrides ``[scenario] seed``."""
    path = Path(path)
    try:
        data = load_toml(path)
    except ConfigError as exc:
        raise ScenarioError(str(exc)) from None
    sc = scenario_from_dict(data, origin=str(path), name=path.stem)
    if seed is not None:
        if seed < 0:
            raise ScenarioError(f"{path}: seed must be >= 0, got {seed}")
        from dataclasses import replace

        sc = replace(sc, seed=int(seed))
    return sc
