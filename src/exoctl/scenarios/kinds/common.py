"""What the scenario kinds share: the Kind each module declares, the plant and supervisor a
configuration makes, running it, metric helpers, and seed 000's pipeline and parameter tables.

Below every kind module (exoctl.scenarios.kinds.*) and above nothing of exoctl.scenarios but
admittance_design.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from exoctl import _core, models, sim
from exoctl.core_params import safety_params, task_space_pipeline
from exoctl.design import admittance
from exoctl.errors import ConfigError
from exoctl.params import CB, CF, B, F, Field, S, V
from exoctl.safety import FaultSpec
from exoctl.safety.faults import LEVELS
from exoctl.scenarios.admittance_design import human_impedance, scenario_gains

#: The task frame every kind uses: a site of that name on the robot.
TASK_FRAME = "end_effector"
#: A run's metrics (metrics.json): a JSON object, numbers, lists and nested objects by name.
Metrics = dict[str, Any]


@dataclass(frozen=True)
class Kind:
    """One scenario kind: everything exoctl knows of it, in one object (a module of
    exoctl.scenarios.kinds declares it as KIND; the registry exoctl.scenarios.kinds lists them).

    name: the value of scenario.kind. schema: its own parameter tables (task, controller,
    targets), beside the shared scenario, plant and safety ones. run(config, progress,
    execute=simulate) -> {"logs", "metrics", "recorded_faults", ...} or None (a device run that
    ended early); a kind that does not run on a device takes no `execute`. draw(logs, metrics,
    config, reference_path, save): its figures, save(fig, stem) writing stem.png; figures: the
    figure names it can draw, per_run_figures: one of each per log (<figure>_<label>.png when
    there are several logs) or one for the whole run. key_results(config, metrics) -> (columns,
    rows of (quantity, unit, values, target, verdict)); paper_notes(config, metrics) -> lines;
    section(metrics) -> (title, HTML) or None: a section of its own in report.html. check(config):
    its rules between fields, at load (ConfigError). extra_metrics(config) -> dict: metrics it
    adds from its configuration alone. on_device: its runner takes a device's `execute`.
    robot: scenario.robot's default; task_frame and cuffs ((sensor site, human segment)): what
    it needs of any robot, checked at load.
    """

    name: str
    schema: dict
    run: Callable
    draw: Callable
    figures: tuple[str, ...]
    key_results: Callable
    paper_notes: Callable
    per_run_figures: bool = True
    section: Callable | None = None
    check: Callable = field(default=lambda config: None)
    extra_metrics: Callable = field(default=lambda config: {})
    on_device: bool = False
    robot: str = "exo-ul7"
    task_frame: str = TASK_FRAME
    cuffs: tuple[tuple[str, str], ...] = ()


def robot_of(config: dict):
    """The scenario's robot (scenario.robot: a shipped name or a file), its models.RobotModel."""
    return models.load(config["scenario"]["robot"])


def plant_config(config: dict, q0, cuffs=(), human: bool = True, plane=None, **overrides):
    """The PlantConfig of the scenario's robot in `q0`; with the human, strapped to the robot at
    each cuff of `cuffs` ((sensor site, human segment): the body the site is on holds it)."""
    robot = config["scenario"]["robot"]
    p, h, s = config["plant"], config["plant"]["human"], config["plant"]["sensors"]
    tremor = None
    if h["tremor_amplitude_nm"] > 0:
        tremor = sim.TremorConfig(
            frequency_hz=h["tremor_hz"],
            amplitude_nm=h["tremor_amplitude_nm"],
            wander_hz=h["tremor_wander_hz"],
        )
    human_config = (
        sim.HumanConfig(
            height_m=h["height_m"],
            mass_kg=h["mass_kg"],
            sex=h["sex"],
            mode=h["mode"],
            joint_stiffness=h["joint_stiffness"],
            joint_damping=h["joint_damping"],
            endpoint_damping=h["endpoint_damping"],
            K_m=h["K_m"],
            T_m=h["T_m"],
            xi_m=h["xi_m"],
            tremor=tremor,
            shoulder_offset_m=tuple(np.array(h["shoulder_offset_mm"]) / 1000.0),
            yaw_deg=sim.plant.DEFAULT_HUMAN_YAW_DEG.get(robot, 0.0) + h["heading_offset_deg"],
        )
        if human
        else None
    )
    couplings = None
    if human:
        model = models.load(robot)
        couplings = tuple(
            sim.CouplingConfig(
                model.sensor(site).body,
                segment,
                stiffness=p["coupling_stiffness"],
                damping=p["coupling_damping"],
            )
            for site, segment in cuffs
        )
    sensors = sim.SensorConfig(
        noise=s["noise"],
        noise_std=tuple(s["noise_scale"] * np.array(sim.plant.MINI40_NOISE_STD)),
        bias=(*s["force_bias_n"], 0.0, 0.0, 0.0),
        adc_bits=s["adc_bits"],
        tare=s["tare"],
        counts_per_revolution=s["counts_per_revolution"],
        gear_ratio=s["gear_ratio"],
        velocity_cutoff_hz=s["velocity_cutoff_hz"],
        velocity_filter_order=s["velocity_filter_order"],
        delay_samples=s["delay_samples"],
    )
    return sim.PlantConfig(
        robot=robot,
        control_period=p["control_period_s"],
        timestep=p["timestep_s"],
        q0=tuple(q0),
        human=human_config,
        couplings=couplings,
        sensors=sensors,
        coulomb_friction=p["coulomb_friction_nm"],
        plane=plane,
        seed=config["scenario"]["seed"],
        **overrides,
    )


def safety_setup(config: dict):
    """(whether the run is supervised, [FaultSpec]) of a validated configuration."""
    faults = [
        FaultSpec(f["kind"], f["time_s"], f.get("param"), f.get("duration_s"), f["index"])
        for f in config.get("faults", [])
    ]
    return config["safety"]["enabled"] == "on", faults


def supervise(plant, config: dict):
    supervised, faults = safety_setup(config)
    if supervised or faults:
        safety = (
            safety_params(config, plant.robot, plant.actuated, plant.config.sensors.full_scale)
            if supervised
            else None
        )
        plant.supervise(safety, faults)


def simulate(config: dict, label: str, plant, controller, duration: float, progress):
    """Runs one plant and its controller in this process, supervised as the configuration says:
    (log, the supervisor's recorded faults). The scenario runners take another such `execute`
    to run the controller on a device, or to serve the plant as one (exoctl.device)."""
    supervise(plant, config)
    log = run_in_chunks(plant, controller, duration, progress)
    return log, plant.safety_faults()


def measured_task_position(robot, log) -> np.ndarray:
    """The end effector's position by forward kinematics of the measured joint angles, (N, 3) m:
    what a device run knows of it (the log's task/position_measured; a simulation's task/position
    is the plant's truth)."""
    kinematics = robot.kinematics([TASK_FRAME])
    state = _core.KinematicsState(kinematics)
    out = np.empty((len(log.time), 3))
    for row, q in enumerate(log["q_measured"]):
        kinematics.update(q, state)
        out[row] = state.position(0)
    return out


def run_in_chunks(plant, controller, duration, progress):
    """Run `duration` s in chunks of about a second so that the progress bar moves; one log
    (joined once at the end: joining each chunk to the log so far copied it again every second)."""
    dt = plant.config.control_period
    total = int(round(duration / dt))
    chunk = max(1, int(round(1.0 / dt)))
    parts, done = [], 0
    while done < total:
        steps = min(chunk, total - done)
        parts.append(plant.run(controller, steps * dt))
        done += steps
        progress(done / total)
    return sim.Log.joined(parts)


def rms_of(x) -> float | None:
    return float(np.sqrt(np.mean(x**2))) if len(x) else None


def peak_of(x) -> float | None:
    return float(np.abs(x).max()) if len(x) else None


def peak_time_of(t, x) -> float | None:
    return float(t[np.argmax(np.abs(x))]) if len(x) else None


def convergence_time(t, error, tolerance):
    """First time after which the error stays within tolerance (None if it never does)."""
    if len(t) == 0:
        return None
    outside = np.nonzero(error > tolerance)[0]
    if len(outside) == 0:
        return float(t[0])
    if outside[-1] == len(t) - 1:
        return None
    return float(t[outside[-1] + 1])


# ----------------------------------------------------------------------------- EXO-UL7 (seed 000)
#: The admittance kinds' cuffs: (sensor site, the person's segment strapped to its body).
ADMITTANCE_CUFFS = (
    ("upper_arm_sensor", "upper_arm"),
    ("forearm_sensor", "forearm"),
    ("handle_sensor", "hand"),
)
EXO_SENSORS = [site for site, _ in ADMITTANCE_CUFFS]
REFERENCE_KIND = {
    "pid-admittance": _core.ReferenceKind.pid_admittance,
    "impedance-filter": _core.ReferenceKind.impedance_filter,
    "position-hold": _core.ReferenceKind.fixed,
}


def exo_task(robot, gains):
    """The augmented pose task (frame, rows, b, passive joints) of a seed-000 scenario: the
    controller runs it and Theorem 1 is certified on it, one object for both."""
    from exoctl.design import theorem1

    task = theorem1.make_task(robot, b=gains["b"])
    assert task.kind == "pose" and task.augmented, (
        "the seed-000 pipeline runs the augmented pose task"
    )
    return task


def exo_pipeline_params(robot, gains, config, method):
    """The seed-000 pipeline's Params of a scenario (exoctl.core_params.task_space_pipeline) from
    the declarations of PIPELINE: its controller table `gains` (the configuration's, or a run's
    variant of it) on exo_task, with the reference generator of `method`."""
    task = exo_task(robot, gains)
    # A kind that declares part of the pipeline (exoul7-regulation: no reference generator, no
    # model choice) runs the rest at the declarations' defaults.
    controller = {key: field.default for key, field in PIPELINE["controller"].items()} | gains
    return task_space_pipeline(
        {**config, "controller": controller},
        PIPELINE,
        robot,
        task,
        EXO_SENSORS,
        EXO_SENSORS.index("handle_sensor"),  # Eq. (17)'s f: the end effector's
        REFERENCE_KIND[method],
    )


def exo_model_uses(gains) -> list[str]:
    """What of the plant's model a seed-000 controller uses (metrics.json plant_model_uses)."""
    if not gains["gravity_compensation"]:
        return []
    scale = gains["gravity_mass_scale"]
    if scale == 1.0:
        return ["gravity compensation g(q), Eq. (25) (the exact model)"]
    return [f"approximate gravity compensation, Remark 2 / Eq. (25): link masses x{scale:g}"]


def exo_pipeline(robot, gains, config, method):
    """The seed-000 pipeline of a scenario: its Params built from the gains, then the controller."""
    pipeline = _core.TaskSpacePipeline(
        str(robot.mjcf_path), exo_pipeline_params(robot, gains, config, method)
    )
    return _core.PipelineController(pipeline)


def exo_reach_targets(task: dict, hand, dt: float) -> np.ndarray:
    """The voluntary user's intended hand path, (N, 3) m: from `hand`, a minimum-jerk move of
    task.move_time_s to each of task.targets_mm (from the start), each followed by task.hold_s."""
    targets = [hand] + [hand + np.array(p) / 1000.0 for p in task["targets_mm"]]
    segment = int(round((task["move_time_s"] + task["hold_s"]) / dt))
    return np.vstack(
        [
            sim.minimum_jerk(a, b, task["move_time_s"], np.arange(segment) * dt)[0]
            for a, b in zip(targets[:-1], targets[1:], strict=True)
        ]
    )


# ------------------------------------------------------------- seed 000's admittance experiments
def method_loop(config: dict, method: str) -> dict:
    """The Fig. 4 loop (python-control) with the reference generator of `method`."""
    human, c = human_impedance(config), config["controller"]
    if method == "pid-admittance":
        return admittance.loop(human, scenario_gains(config))
    if method == "impedance-filter":
        return admittance.impedance_filter_loop(
            human, c["impedance_M"], c["impedance_B"], c["impedance_D"]
        )
    return admittance.impedance_filter_loop(human, 0.0, 0.0, 0.0)  # position hold: x_d never moves


def number(value):
    return "-" if value is None else f"{value:.4g}"


STOPPED_LEVELS = [
    LEVELS.index("safe_stop"),
    LEVELS.index("emergency_stop"),
]  # supervisor/level codes


# ------------------------------------------------------------------------ seed 000's parameters
_EXO_KP = [2000.0] * 3 + [60.0] * 3 + [30.0]
_EXO_KD = [60.0] * 3 + [1.5] * 3 + [0.5]
FUSION = {
    "force_weights": V(
        [1.0, 1.0, 1.0],
        3,
        0.0,
        unit="",
        doc="w_i of the wrench fusion (Sec. III), upper arm, forearm, handle",
        fills="WrenchFusionParams.force_weights",
    ),
    "torque_weights": V(
        [1.0, 1.0, 1.0],
        3,
        0.0,
        unit="",
        doc="v_i of the wrench fusion (Sec. III)",
        fills="WrenchFusionParams.torque_weights",
    ),
}
TASK_PID = {
    # One gain per task row: the augmented pose task has as many rows as actuated joints.
    "Kp": V(
        _EXO_KP,
        None,
        0.0,
        unit="N/m, N m/rad",
        doc="task PID proportional gains (x, y, z, rx, ry, rz, aug) [E]",
        per="actuator",
        fills="TaskSpacePidParams.Kp",
    ),
    "Ki": V(
        _EXO_KP,
        None,
        0.0,
        unit="N/(m s), N m/(rad s)",
        doc="task PID integral gains [E]",
        per="actuator",
        fills="TaskSpacePidParams.Ki",
    ),
    "Kd": V(
        _EXO_KD,
        None,
        0.0,
        unit="N s/m, N m s/rad",
        doc="task PID derivative gains [E]",
        per="actuator",
        fills="TaskSpacePidParams.Kd",
    ),
    "integral_limit": F(
        30.0,
        1e-9,
        1e6,
        "N, N m",
        "bound on each integral term",
        fills="TaskSpacePidParams.integral_limit",
        per="actuator",
    ),
    "anti_windup": CB(
        "TaskSpacePidParams.anti_windup",
        "not in seed 000: hold every integral while any joint's torque is saturated "
        "(Eq. (19) integrates always)",
    ),
    "b": V(
        [0.0] * 6 + [1.0],
        None,
        unit="",
        per="actuator",
        fills="AugmentedTaskSpaceParams.b",
        doc="b of Eq. (4), the augmented row hdot = (I - J_1^+ J_1) b "
        "(per joint); the controller and the Theorem 1 check read this one",
    ),
    "gains": S(
        "",
        doc="gains file written by `exoctl design theorem1` (path; relative: from the scenario's "
        "folder); its [task_pid] Kp, Ki, Kd and b replace "
        "the ones here, its [certificate] is checked",
    ),
}

ADMITTANCE_START = {
    "q0": V(
        [0.3, 0.4, 0.0, 1.2, 0.0, 0.0, 0.0],
        unit="rad",
        doc="initial joint configuration",
        per="joint",
    ),
    "methods": Field(
        "strs",
        ["pid-admittance", "impedance-filter", "position-hold"],
        doc="reference generators compared, one run each",
        choices=("pid-admittance", "impedance-filter", "position-hold"),
    ),
}
ADMITTANCE_CONTROLLER = {
    "B_translation": F(
        0.00354,
        0.0,
        10.0,
        "m/(N s)",
        "B_a, proportional admittance (Eq. 14)",
        fills="PidAdmittanceParams.B",
        per="translation",
    ),
    "D_translation": F(
        0.00988,
        0.0,
        100.0,
        "m/(N s^2)",
        "D_a, integral admittance",
        fills="PidAdmittanceParams.D",
        per="translation",
    ),
    "M_translation": F(
        1.45e-6,
        0.0,
        1.0,
        "m/N",
        "M_a, derivative admittance",
        fills="PidAdmittanceParams.M",
        per="translation",
    ),
    "B_rotation": F(
        0.2,
        0.0,
        100.0,
        "rad/(N m s)",
        "rotational B_a",
        fills="PidAdmittanceParams.B",
        per="rotation",
    ),
    "D_rotation": F(
        0.0,
        0.0,
        1000.0,
        "rad/(N m s^2)",
        "rotational D_a",
        fills="PidAdmittanceParams.D",
        per="rotation",
    ),
    "M_rotation": F(
        0.0, 0.0, 10.0, "rad/(N m)", "rotational M_a", fills="PidAdmittanceParams.M", per="rotation"
    ),
    "derivative_cutoff_hz": CF(
        "PidAdmittanceParams.derivative_cutoff_hz", 1e-3, 499.0, "Hz", "derivative filter cut-off"
    ),
    "deadband_n": F(
        0.0,
        0.0,
        100.0,
        "N",
        "force deadband of the reference generator",
        fills="ReferenceBounds.deadband",
        per="axis",
    ),
    "velocity_limit_m_s": F(
        0.5,
        1e-6,
        10.0,
        "m/s",
        "bound on the reference velocity",
        fills="ReferenceBounds.velocity_limit",
        per="axis",
    ),
    "impedance_M": F(
        1.0,
        1e-6,
        1e3,
        "kg",
        "M_i, Eq. (13) [E]",
        fills="ImpedanceFilterParams.M",
        per="translation",
    ),
    "impedance_B": F(
        20.0,
        0.0,
        1e5,
        "N s/m",
        "B_i, Eq. (13) [E]",
        fills="ImpedanceFilterParams.B",
        per="translation",
    ),
    "impedance_D": F(
        100.0,
        0.0,
        1e6,
        "N/m",
        "D_i, Eq. (13) [E]",
        fills="ImpedanceFilterParams.D",
        per="translation",
    ),
    "impedance_M_rotation": F(
        0.01,
        1e-6,
        1e3,
        "kg m^2",
        "rotational M_i [E]",
        fills="ImpedanceFilterParams.M",
        per="rotation",
    ),
    "impedance_B_rotation": F(
        0.5,
        0.0,
        1e5,
        "N m s/rad",
        "rotational B_i [E]",
        fills="ImpedanceFilterParams.B",
        per="rotation",
    ),
    "impedance_D_rotation": F(
        2.0,
        0.0,
        1e6,
        "N m/rad",
        "rotational D_i [E]",
        fills="ImpedanceFilterParams.D",
        per="rotation",
    ),
    **FUSION,
    **TASK_PID,
    "gravity_compensation": B(
        False,
        "Eq. (25): add g_hat(q) (off, the default: Eq. (19), no model, the paper's premise)",
        fills="TaskSpacePidParams.gravity_compensation",
    ),
    "gravity_mass_scale": CF(
        "TaskSpacePipelineParams.gravity_mass_scale",
        0.1,
        10.0,
        "",
        "Remark 2's approximate gravity: g_hat from the model with every link mass x this "
        "(1: the plant's own g, the exact model)",
    ),
    "force_feedthrough": CB(
        "TaskSpacePidParams.force_feedthrough",
        "Eq. (17)'s +f: the task command minus the user's wrench f_h (= +f) on the handle, the "
        "end effector's sensor (Eq. 2's f; not the fused f_d of the three sensors)",
    ),
    "torque_reference": S(
        "base",
        ("base", "task-frame"),
        doc="point the fused torque is taken about: the base origin (Sec. III's r_i) or the task "
        "frame",
        fills="TaskSpacePipelineParams.torque_reference",
        convert="enum",
    ),
}
#: The seed-000 pipeline's declarations (exo_pipeline_params): every kind that runs it declares
#: them, or part of them, as its controller table.
PIPELINE = {"controller": ADMITTANCE_CONTROLLER}


def require_voluntary_human(config: dict) -> None:
    """The admittance kinds: the user drives the motion; any other human would leave nothing to
    follow."""
    kind, mode = config["scenario"]["kind"], config["plant"]["human"]["mode"]
    if mode != "voluntary":
        raise ConfigError(f"plant.human.mode: {kind} needs a voluntary human, got '{mode}'")
