"""The simulator: MuJoCo planar physics, impedance palm, sensors, the Ch. 4 controller,
scenarios and the oracle (DESIGN §3.3, §4).

>>> from ccr_replay.sim import load_scenario, simulate
>>> result = simulate(load_scenario("datasets/scenarios/triangle_mixed.toml"), "out.mcap", "mcap")
>>> result.summary()["commands"][0]["realized"]
"""

from ccr_replay.sim.controller import CcrController, ControllerParams, ControlState
from ccr_replay.sim.errors import (
    CameraError,
    DatasetError,
    ScenarioError,
    SimError,
    SimFailureError,
)
from ccr_replay.sim.oracle import CONTACT_NAMES, ContactInfo, OracleSample, observe
from ccr_replay.sim.runner import CommandRecord, OracleTrace, SimResult, Simulation, simulate
from ccr_replay.sim.scenario import (
    PRIMITIVES,
    EnvironmentSpec,
    FrictionSpec,
    NoiseSpec,
    ObjectSpec,
    PalmSpec,
    PrimitiveSpec,
    RatesSpec,
    Scenario,
    SolverSpec,
    load_scenario,
    scenario_from_dict,
)
from ccr_replay.sim.scene import PALM_TAG_ID, PALM_TAG_SIZE, Scene, build_scene, palm_tag_in_ee

__all__ = [
    "CONTACT_NAMES",
    "PALM_TAG_ID",
    "PALM_TAG_SIZE",
    "PRIMITIVES",
    "CameraError",
    "CcrController",
    "CommandRecord",
    "ContactInfo",
    "ControlState",
    "ControllerParams",
    "DatasetError",
    "EnvironmentSpec",
    "FrictionSpec",
    "NoiseSpec",
    "ObjectSpec",
    "OracleSample",
    "OracleTrace",
    "PalmSpec",
    "PrimitiveSpec",
    "RatesSpec",
    "Scenario",
    "ScenarioError",
    "Scene",
    "SimError",
    "SimFailureError",
    "SimResult",
    "Simulation",
    "SolverSpec",
    "build_scene",
    "load_scenario",
    "observe",
    "palm_tag_in_ee",
    "scenario_from_dict",
    "simulate",
]
