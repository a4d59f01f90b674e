"""The C++ Params structs of a run, filled from a validated configuration: one path from each
declaration of exoctl.params (its `fills`, `convert` and `per`) to its C++ field.

`fill` (exoctl.params) sets every field a declaration names; what is not a parameter is set by
the struct's builder here (or exoctl.hardware's, for a hardware file's structs), from the robot's
model or from another declaration (BUILDER), or is deliberately left at the struct's C++ value
(INTERNAL). tests/test_core_params.py checks that every field of each struct below is one of the
three, so a new C++ field cannot be left at its default unnoticed.
"""

from __future__ import annotations

import math

import numpy as np

from exoctl import _core
from exoctl.errors import ConfigError
from exoctl.params import fill

#: Per struct: its fields its builder sets from the robot's model (or the sensors' data sheets)
#: or from another declaration, and from what.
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
    "TaskSpacePipelineParams": {
        "task_frame": "the task's frame (design.theorem1.make_task: the robot's end_effector site)",
        "sensor_frames": "the kind's cuffs: their force sensor sites",
        "contact_sensor": "the cuff at the end effector, the handle (Eq. (17)'s f)",
        "reference": "the reference generator of the method run (task.methods)",
        "fusion": "the nested WrenchFusionParams, filled by its declarations",
        "admittance": "the nested PidAdmittanceParams, filled by its declarations",
        "impedance_filter": "the nested ImpedanceFilterParams, filled by its declarations",
        "controller": "the nested TaskSpacePidParams, filled by its declarations",
    },
    "WrenchFusionParams": {
        "moment_arm": "every cuff's r_i x f_i but the contact sensor's (the end effector's)",
    },
    "ReferenceBounds": {},
    "PidAdmittanceParams": {"bounds": "the nested ReferenceBounds, filled by its declarations"},
    "ImpedanceFilterParams": {"bounds": "the nested ReferenceBounds, filled by its declarations"},
    "TaskSpacePidParams": {
        "task": "the task's kind (design.theorem1.make_task: pose for the pipeline)",
        "torque_limit": "each joint's torque range (MJCF)",
        "augmentation": "the nested AugmentedTaskSpaceParams, filled by its declarations",
    },
    "AugmentedTaskSpaceParams": {},
    # A hardware file's (exoctl.hardware.to_cpp and sensors_to_cpp, from its [bus], [[drive]] and
    # [[sensors]] declarations).
    "BusConfig": {},
    "DriveConfig": {
        "joint_index": "the robot's joint of that name (drive.joint)",
        "actuator": "the robot's actuator on that joint (-1: none)",
    },
    "SensorConfig": {
        "sensor": "the robot's force sensor of that name (sensors.name)",
        "ip": "sensors.address",
        "port": "sensors.address",
        "rotation": "sensors.frame_roll, frame_pitch and frame_yaw",
        "position": "sensors.frame_x, frame_y and frame_z",
    },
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
    "TaskSpacePipelineParams": {},
    "WrenchFusionParams": {},
    "ReferenceBounds": {
        "workspace_lower": "empty: the reference generators bound no workspace (the supervisor's "
        "joint range bounds the motion)",
        "workspace_upper": "as workspace_lower",
    },
    "PidAdmittanceParams": {},
    "ImpedanceFilterParams": {},
    "TaskSpacePidParams": {},
    "AugmentedTaskSpaceParams": {
        "manipulability_threshold": "w_0 of the damped inverse near a singularity: the C++ "
        "value, no scenario parameter",
        "damping_max": "lambda_max of that damped inverse: the C++ value",
    },
    "BusConfig": {
        "give_up": "how long a lockstep master waits for the TPDOs before the bus is gone: "
        "the C++ value (kLockstepGiveUp), no hardware key",
    },
    "DriveConfig": {},
    "SensorConfig": {
        "tolerance_cycles": "silent cycles in a row before a box's link is lost: the C++ value, "
        "no hardware key",
    },
}


#: The bound structs not built here yet, and where each is filled today (by hand, field by field,
#: from the named source): the issue-25 work left. tests/test_core_params.py checks that every
#: bound struct is built here or listed here, so a new one cannot go unnoticed.
ELSEWHERE = {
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
}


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


def task_space_pipeline(
    config: dict, tables: dict, robot, task, sensor_frames, contact_sensor: int, reference
) -> _core.TaskSpacePipelineParams:
    """Seed 000's pipeline (TaskSpacePipeline) of a validated configuration whose pipeline
    parameters `tables` declares: the augmented pose `task` (exoctl.design.theorem1.make_task) on
    `robot`, fusing the wrenches of the sensor sites `sensor_frames`, `contact_sensor` the index
    of the one at the end effector, `reference` its reference generator (_core.ReferenceKind).
    Every reference generator is filled; the pipeline builds the one `reference` names."""
    actuated = list(task.dof)
    p = fill(_core.TaskSpacePipelineParams(), config, tables)
    p.task_frame, p.sensor_frames = task.frame, list(sensor_frames)
    p.contact_sensor, p.reference = contact_sensor, reference
    fusion = fill(_core.WrenchFusionParams(), config, tables)
    fusion.moment_arm = [i != contact_sensor for i in range(len(sensor_frames))]
    p.fusion = fusion
    bounds = fill(_core.ReferenceBounds(), config, tables)
    admittance = fill(_core.PidAdmittanceParams(), config, tables)
    admittance.bounds = bounds
    p.admittance = admittance
    impedance_filter = fill(_core.ImpedanceFilterParams(), config, tables)
    impedance_filter.bounds = bounds
    p.impedance_filter = impedance_filter
    controller = fill(_core.TaskSpacePidParams(), config, tables, robot, actuated)
    controller.task = getattr(_core.TaskKind, task.kind)
    controller.torque_limit = np.asarray(robot.torque_limits, float)
    controller.augmentation = fill(
        _core.AugmentedTaskSpaceParams(), config, tables, robot, actuated
    )
    p.controller = controller
    return p
