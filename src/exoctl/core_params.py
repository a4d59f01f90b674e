"""The C++ Params structs of a run, filled from a validated configuration: one path from each
declaration of exoctl.params (its `fills`, `convert` and `per`) to its C++ field.

`fill` sets every field a declaration names; what is not a scenario parameter is set by the
struct's builder here, from the robot's model or from another declaration (BUILDER), or is
deliberately left at the struct's C++ value (INTERNAL). tests/test_core_params.py checks that
every field of each struct below is one of the three, so a new C++ field cannot be left at its
default unnoticed.
"""

from __future__ import annotations

import math

import numpy as np

from exoctl import _core
from exoctl.errors import ConfigError
from exoctl.params import PLANT, SAFETY, by_sensor, walk

#: The tables every scenario has, whose declarations fill the structs of every run (the control
#: period among them); a kind's own tables are given to `fill` by its module.
COMMON = {"plant": PLANT, "safety": SAFETY}

#: Per struct: its fields its builder below sets from the robot's model (or the sensors' data
#: sheets) or from another declaration, and from what.
BUILDER = {
    "SafetyParams": {
        "actuated": "the robot's actuated joints",
        "torque_limit": "each actuator's torque range (the MJCF's actuator ctrlrange x gear)",
        "robot_lower": "the robot's own joint range (MJCF)",
        "robot_upper": "the robot's own joint range (MJCF)",
        "full_scale": "each force sensor's full scale (its data sheet: the plant's SensorConfig)",
        "holding_brake_delay": "the drives' holding-brake delay (exoctl_holding_brake_delay_s in "
        "the MJCF)",
    },
    "SlidingModeParams": {
        "torque_limit": "each actuator's torque range (MJCF)",
        "use_time_base_generator": "controller.tbg_convergence_time_s > 0 (0: no TBG)",
        "time_base_generator": "the nested TimeBaseGeneratorParams, filled by its declarations",
    },
    "TimeBaseGeneratorParams": {},
    "LevantDifferentiatorParams": {},
}
#: Per struct: its fields deliberately left at the C++ value, and why.
INTERNAL = {
    "SafetyParams": {
        "workspace_lower": "the task-space reference box (+-1 m about the base): a bound on "
        "references, checked only when a controller gives one; no scenario sets it",
        "workspace_upper": "as workspace_lower",
        "fault_capacity": "the size of the supervisor's fault ring, not a limit",
    },
    "SlidingModeParams": {},
    "TimeBaseGeneratorParams": {},
    "LevantDifferentiatorParams": {},
}


#: The bound structs not built here yet, and where each is filled today (by hand, field by field,
#: from the named source): the issue-25 work left. tests/test_core_params.py checks that every
#: bound struct is built here or listed here, so a new one cannot go unnoticed.
ELSEWHERE = {
    "TaskSpacePipelineParams": "scenarios: exo_pipeline_params from the kind's controller table",
    "TaskSpacePidParams": "scenarios: exo_pipeline_params (its dt by fill)",
    "PidAdmittanceParams": "scenarios: exo_pipeline_params (its dt by fill)",
    "ImpedanceFilterParams": "scenarios: exo_pipeline_params (its dt by fill)",
    "ReferenceBounds": "scenarios: exo_pipeline_params",
    "WrenchFusionParams": "scenarios: exo_pipeline_params",
    "AugmentedTaskSpaceParams": "scenarios: exo_pipeline_params, b from design.theorem1's task",
    "SlidingModeSetup": "scenarios: the lexos kind's runner (references from IK, the law here)",
    "VelocityObserverParams": "C++: the sliding-mode factory, from SlidingModeSetup (dt = law's)",
    "JointPdGravityParams": "baseline laws: tests and benchmarks only, no scenario",
    "ModelImpedanceParams": "baseline laws: tests and benchmarks only, no scenario",
    "CertifierParams": "design.theorem1 (the certificate's own arguments)",
    "SimulationParams": "sim.Plant from sim.PlantConfig (scenarios' plant_config)",
    "Coupling": "sim.Plant from sim.CouplingConfig",
    "ForceSensorModel": "sim.Plant from sim.SensorConfig and the MJCF's sensors",
    "HumanModel": "sim.Plant from sim.HumanConfig",
    "FaultInjection": "safety.FaultSpec.injection ([[faults]] entries)",
    "RunnerParams": "device.OnDevice from the command line and the plant's period",
    "RealTimeParams": "device.OnDevice from the command line",
    "EndpointParams": "device.ServeAsDevice from the command line and the plant",
    "LinkFaults": "device.ServeAsDevice from --link",
    "BusConfig": "hardware.to_cpp from the hardware file",
    "DriveConfig": "hardware.to_cpp from the hardware file",
    "SensorConfig": "hardware.sensors_to_cpp from the hardware file",
}


def _struct_fields(tables: dict, struct: str):
    """(dotted key, Field, C++ field name) of every declaration in `tables` that fills a field of
    `struct`."""
    for key, field in walk(tables):
        for target in field.fills:
            owner, name = target.split(".")
            if owner == struct:
                yield key, field, name


def _value(config: dict, key: str):
    value = config
    for part in key.split("."):
        value = value[part]
    return value


def fill(params, config: dict, tables: dict | None = None, robot=None, actuated=()):
    """Sets every field of `params` (a bound C++ struct) that a declaration of COMMON or of
    `tables` (a kind's own) fills, from the validated `config`, converted and sized for `robot`
    (joints, `actuated`, sensors); returns `params`."""
    struct = type(params).__name__
    scale = None
    if robot is not None and len(actuated):
        limits = np.asarray(robot.torque_limits, float)[list(actuated)]
        scale = limits / limits.max()  # per actuator: its torque limit over the strongest one's
    for key, field, name in _struct_fields({**COMMON, **(tables or {})}, struct):
        value = _value(config, key)
        if field.per == "sensor":
            per = by_sensor(key, value, [s.name for s in robot.sensors])
            setattr(params, name, np.array([field.to_cpp(v) for v in per.values()], float))
            continue
        value = field.to_cpp(value)
        if value is None:  # unset and unused (e.g. a TBG's t_b with no TBG): the struct's own
            continue
        if field.per == "joint":
            value = np.full(robot.nq, value, float)
        elif field.per == "actuator":
            value = np.full(len(actuated), value, float)
        elif field.per == "actuator-scaled":
            value = value * scale
        setattr(params, name, value)
    return params


def safety_params(config: dict, robot, actuated, full_scale) -> _core.SafetyParams:
    """The supervisor's C++ parameters of a validated configuration for `robot`, driving
    `actuated` (joint index per actuator), its force sensors of `full_scale` (6 values, shared)."""
    p = _core.SafetyParams()
    actuated = list(actuated)
    lower, upper = np.asarray(robot.joint_lower, float), np.asarray(robot.joint_upper, float)
    p.actuated = actuated
    p.torque_limit = np.asarray(robot.torque_limits, float)[actuated]
    p.robot_lower, p.robot_upper = lower, upper
    p.full_scale = np.tile(np.asarray(full_scale, float)[:, None], (1, len(robot.sensors)))
    p.holding_brake_delay = robot.safety.holding_brake_delay_s
    # The patient's range: the robot's narrowed by safety.rom_margin_deg (unset: the robot's own).
    margin_deg = config["safety"]["rom_margin_deg"]
    if margin_deg is None:
        config = {
            **config,
            "safety": {**config["safety"], "rom_margin_deg": robot.safety.rom_margin_deg},
        }
        margin_deg = robot.safety.rom_margin_deg
    if np.any(upper - lower <= 2 * math.radians(margin_deg)):
        raise ConfigError(f"safety.rom_margin_deg: {margin_deg} deg leaves no range of motion")
    fill(p, config, robot=robot, actuated=actuated)
    # rom_margin_deg filled joint_lower and joint_upper with the margin, rad per joint: the
    # patient's range is the robot's narrowed by it on each side.
    p.joint_lower, p.joint_upper = lower + p.joint_lower, upper - p.joint_upper
    try:  # the supervisor's own checks across fields (a band's corners), before any run
        _core.SafetySupervisor(p)
    except ValueError as e:
        raise ConfigError(f"safety: {e}") from None
    return p


def sliding_mode_law(config: dict, tables: dict, robot, actuated) -> _core.SlidingModeParams:
    """Seed 003's law (SlidingModeForcePosition) of a validated configuration whose kind declares
    `tables`, on `robot`'s `actuated` joints."""
    actuated = list(actuated)
    p = fill(_core.SlidingModeParams(), config, tables, robot, actuated)
    p.torque_limit = np.asarray(robot.torque_limits, float)[actuated]
    p.time_base_generator = fill(_core.TimeBaseGeneratorParams(), config, tables)
    p.use_time_base_generator = config["controller"]["tbg_convergence_time_s"] > 0
    return p
