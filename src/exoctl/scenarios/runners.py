"""What each scenario kind simulates, and the metrics it reports."""

from __future__ import annotations

import numpy as np

from exoctl import _core, ik, models, sim
from exoctl.params import make
from exoctl.safety import FaultSpec, SafetyConfig
from exoctl.scenarios.schema import lexos_plane_normal, moves


def plant_config(config: dict, robot: str, q0, human: bool = True, plane=None, **overrides):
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
        couplings = tuple(
            sim.CouplingConfig(
                c.robot_body,
                c.human_body,
                stiffness=p["coupling_stiffness"],
                damping=p["coupling_damping"],
            )
            for c in sim.plant.DEFAULT_COUPLINGS[robot]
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


def safety_config(config: dict) -> SafetyConfig:
    """The configuration's safety limits, whether the supervisor is on or not."""
    return SafetyConfig(**{k: v for k, v in config["safety"].items() if k != "enabled"})


def safety_setup(config: dict):
    """(SafetyConfig or None, [FaultSpec]) of a validated configuration."""
    faults = [
        FaultSpec(f["kind"], f["time_s"], f.get("param"), f.get("duration_s"), f["index"])
        for f in config.get("faults", [])
    ]
    safety = safety_config(config) if config["safety"]["enabled"] == "on" else None
    return safety, faults


def supervise(plant, config: dict):
    safety, faults = safety_setup(config)
    if safety is not None or faults:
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
    kinematics = robot.kinematics(["end_effector"])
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


# ----------------------------------------------------------------------------- L-Exos (seed 003)
def lexos_plane(start, end):
    """(normal, offset) of the plane of Eq. (21) through the reaching line, in m."""
    normal = np.array(lexos_plane_normal(start, end))
    return normal, float(normal @ start)


def lexos_task_time(steps: int, start_steps: int, dt: float) -> np.ndarray:
    """Each cycle's task time, s: 0 when the task's law engages after the start's start_steps;
    the metrics count from task.settle_s of it."""
    return (np.arange(steps) - start_steps) * dt


def run_lexos(config: dict, progress, execute=simulate) -> dict | None:
    task, gains = config["task"], config["controller"]
    robot = models.load("l-exos")
    dt = config["plant"]["control_period_s"]
    start, end = np.array(task["start_mm"]) / 1000.0, np.array(task["end_mm"]) / 1000.0
    t, path, _ = sim.back_and_forth(
        start, end, task["move_time_s"], moves(task), dt, hold=task["hold_s"]
    )
    q_path = ik.solve_path(robot, "end_effector", path)
    dq_path = np.gradient(q_path, dt, axis=0)
    normal, offset = lexos_plane(start, end)
    force_control = task["force_control"]
    # A start away from X(t0) shows the convergence of the position error (time-base generator).
    start_offset = np.array(task["initial_offset_mm"]) / 1000.0
    if force_control:
        start_offset -= (
            start_offset @ normal
        ) * normal  # exactly on it (checked within 0.05 mm at load)
    q0 = q_path[0]
    if start_offset.any():
        q0 = ik.solve_path(robot, "end_effector", [path[0] + start_offset], q0=q_path[0])[0]
    start_path = (
        approach_path(path[0] + start_offset, normal, gains, dt)
        if gains["engage"] == "approach"
        else None
    )
    if start_path is not None:
        # Solved from the task's start backwards: the arm is redundant, and the start must end in q0
        # itself, not in another posture with the same handle position.
        q_start = ik.solve_path(robot, "end_effector", start_path[::-1], q0=q0)[::-1]
        dq_start = np.gradient(q_start, dt, axis=0)
    plane = sim.PlaneConfig(tuple(normal), offset) if force_control else None
    # With a start above the surface the user is fitted in q0 first: the posture of a run
    # starting there.
    plant = sim.Plant(
        plant_config(config, "l-exos", q0, plane=plane)
        if start_path is None
        else plant_config(config, "l-exos", q_start[0], plane=plane, human_fit_q0=tuple(q0))
    )
    actuated = [i for i, j in enumerate(robot.joints) if j.actuated]
    n = len(actuated)
    lambda_desired = (
        sim.sinusoidal_force(
            task["force_constant_n"], task["force_amplitude_n"], task["force_period_s"], t
        )
        if force_control
        else np.zeros_like(t)
    )
    smc_fields = dict(
        dt=dt,
        Kd=np.full(n, gains["Kd"]),
        alpha1=np.full(n, gains["alpha1"]),
        gamma1=np.full(n, gains["gamma1"]),
        alpha2=gains["alpha2"],
        gamma2=gains["gamma2"],
        rho_position=gains["rho_position"],
        rho_force=gains["rho_force"],
        eta=gains["eta"],
        beta=gains["beta"],
        mu=gains["mu"],
        force_control=force_control,
        torque_limit=robot.torque_limits[actuated],
        use_time_base_generator=gains["tbg_convergence_time_s"] > 0,
        time_base_generator=make(
            _core.TimeBaseGeneratorParams,
            alpha0=gains["tbg_alpha0"],
            delta=gains["tbg_delta"],
            **(
                {"convergence_time": gains["tbg_convergence_time_s"]}
                if gains["tbg_convergence_time_s"] > 0
                else {}
            ),
        ),
    )
    law = make(_core.SlidingModeParams, **smc_fields)
    # The robot's dynamic model (the plant's own MJCF) in the controller: seed 003's law is
    # regressor-free, so each use is a departure from its premise, stated. model_* make it wrong.
    mass_scale, com_shift = (
        gains["model_mass_scale"],
        np.array(gains["model_com_shift_mm"]) / 1000.0,
    )
    wrong = (
        ""
        if mass_scale == 1.0 and not com_shift.any()
        else (
            f", made wrong: link masses x{mass_scale:g}, centres "
            f"of mass moved by {gains['model_com_shift_mm']} mm"
        )
    )
    model_uses = []
    estimate = dict(velocity_estimate=gains["velocity_estimate"])
    if gains["velocity_estimate"] == "differentiator":
        estimate["differentiator"] = make(
            _core.LevantDifferentiatorParams,
            order=gains["differentiator_order"],
            lipschitz=gains["differentiator_lipschitz"],
        )
    elif gains["velocity_estimate"] == "model-observer":
        estimate.update(
            velocity_observer_hz=gains["velocity_observer_hz"],
            model_mass_scale=mass_scale,
            model_com_shift=com_shift,
        )
        model_uses.append(
            f"model-based velocity observer (pinocchio ABA on the plant's model{wrong})"
        )
    # The start (engage): the push with lambda_d along J_phi needs the kinematics alone; the
    # gravity hold g(q0) needs the dynamic model.
    engage_torque = np.zeros(n)
    if gains["engage"] == "model-gravity":
        engage_torque = _core.model_gravity(str(robot.mjcf_path), q0, mass_scale, com_shift)[
            actuated
        ]
        model_uses.append(f"g(q0) from the plant's model for the bumpless start (engage{wrong})")
    start = {}
    if start_path is not None:
        # The law itself, position-only (Sec. VI-A), brings the handle from free space onto the
        # surface; the task's law engages from the torque the drives report over the dwell there.
        start = dict(
            start_q_desired=np.ascontiguousarray(q_start[:, actuated].T),
            start_dq_desired=np.ascontiguousarray(dq_start[:, actuated].T),
            start_average_steps=int(round(gains["approach_dwell_s"] / dt)),
            engage_torque=np.zeros(0),
        )
    setup = make(
        _core.SlidingModeSetup,
        law=law,
        task_frame="end_effector",
        sensor_frame="handle_sensor",
        actuated=actuated,
        sensor=0,
        plane_normal=normal,
        plane_offset=offset,
        q_desired=np.ascontiguousarray(q_path[:, actuated].T),
        dq_desired=np.ascontiguousarray(dq_path[:, actuated].T),
        lambda_desired=lambda_desired,
        **{"engage_torque": engage_torque, **estimate, **start},
    )
    controller = _core.SlidingModeController(str(robot.mjcf_path), setup)
    controller.setup = setup  # what `exoctl controller export` writes for a C++ program
    start_steps = 0 if start_path is None else len(start_path)
    start_s = start_steps * dt
    log, faults = execute(config, "run", plant, controller, start_s + t[-1] + dt, progress)
    if log is None:
        return None
    recorded = {"run": faults}

    steps = len(log.time)
    reference_path = path if start_path is None else np.vstack([start_path, path])
    position = log["task/position" if "task/position" in log else "task/position_measured"]
    error = np.linalg.norm(position - reference_path[:steps], axis=1)
    task_time = lexos_task_time(steps, start_steps, dt)
    # A log that ends before them (an interrupted device run) has no task metrics: None.
    engaged, settled = task_time >= 0, task_time >= task["settle_s"]
    metrics = {
        "position_rmse_m": _rms(error[settled]),
        "position_max_error_m": _peak(error[settled]),
        "interaction_force_max_n": {
            "handle_sensor": float(
                np.linalg.norm(log["sensors/handle_sensor/wrench_measured"][:, :3], axis=1).max()
            )
        },
    }
    if "couplings/handle/wrench_on_robot" in log:
        # The force the user exerts on the handle, during the task (after the start-up transient).
        user = np.linalg.norm(log["couplings/handle/wrench_on_robot"][:, :3], axis=1)
        # Peaks over the whole run and without its start (before settle_s of task time), each with
        # its task time (negative: in the start before the task's law engages).
        metrics["user_force_max_n"] = _peak(user[settled])
        metrics["user_force_max_time_s"] = _peak_time(task_time[settled], user[settled])
        metrics["user_force_rms_n"] = _rms(user[settled])
        metrics["user_force_max_with_startup_n"] = float(user.max())
        metrics["user_force_max_with_startup_time_s"] = _peak_time(task_time, user)
        metrics["user_force_max_from_engage_n"] = _peak(user[engaged])
        metrics["user_force_max_from_engage_time_s"] = _peak_time(task_time[engaged], user[engaged])
    if force_control:
        force_error = log["controller/lambda"] - log["controller/lambda_desired"]
        phi = log["controller/phi"]
        metrics.update(
            {
                "force_rmse_n": _rms(force_error[settled]),
                "force_max_error_n": _peak(force_error[settled]),
                "constraint_rms_m": _rms(phi[settled]),
                "constraint_max_m": _peak(phi[settled]),
                # Sensor noise alone exceeds the force target in single samples: converged is the
                # 0.1 s moving average of the error (its bias) staying within it.
                "convergence_time_s": _convergence_time(
                    task_time[engaged],
                    np.abs(_moving_average(force_error[engaged], 0.1, dt)),
                    config["targets"]["force_rmse_n"],
                ),
                "force_sliding_regime": _sliding_regime(
                    task_time[engaged],
                    log["controller/S_qF"][engaged].ravel(),
                    dt,
                    surface_band=1.0 / gains["mu"],
                    rate_band=config["targets"]["force_rmse_n"],
                ),
            }
        )
    position_tolerance = task["position_tolerance_mm"] / 1000.0
    key = "position_convergence_time_s" if force_control else "convergence_time_s"
    metrics[key] = _convergence_time(task_time[engaged], error[engaged], position_tolerance)
    if start_path is not None:
        metrics["start_s"] = start_s
    metrics.update(uses_plant_model=bool(model_uses), plant_model_uses=model_uses)
    return {
        "logs": {"run": log},
        "metrics": metrics,
        "reference_path": reference_path[:steps],
        "recorded_faults": recorded,
    }


def approach_path(surface_point, normal, gains, dt) -> np.ndarray:
    """The task frame's path of engage = "approach", (steps, 3) m: held approach_clearance_mm above
    the surface point (along the normal, in free space) for approach_hold_s, a minimum-jerk move
    of approach_time_s onto it, and approach_dwell_s at rest there."""
    above = surface_point + normal * gains["approach_clearance_mm"] / 1000.0
    hold = np.repeat(above[None], int(round(gains["approach_hold_s"] / dt)), axis=0)
    move = sim.minimum_jerk(
        above,
        surface_point,
        gains["approach_time_s"],
        np.arange(int(round(gains["approach_time_s"] / dt))) * dt,
    )[0]
    dwell = np.repeat(surface_point[None], int(round(gains["approach_dwell_s"] / dt)), axis=0)
    return np.vstack([hold, move, dwell])


def _rms(x) -> float | None:
    return float(np.sqrt(np.mean(x**2))) if len(x) else None


def _peak(x) -> float | None:
    return float(np.abs(x).max()) if len(x) else None


def _peak_time(t, x) -> float | None:
    return float(t[np.argmax(np.abs(x))]) if len(x) else None


REGIME_WINDOW_S = 0.1


def _sliding_regime(t, surface, dt, surface_band, rate_band, window_s=REGIME_WINDOW_S) -> dict:
    """Theorem 3.1's second-order sliding regime on S_qF, measured.

    The regime time is the first time after which |S_qF| <= surface_band and |dS_qF/dt| <=
    rate_band for the rest of the run (None if they never both stay). dS_qF/dt is estimated by
    the central difference over window_s, the mean derivative over the window: the per-sample
    difference is dt (lambda - lambda_d + ...), sensor noise included. The chattering after the
    regime time: the largest |S_qF| and |dS_qF/dt|, S_qF's peak to peak and mean (its offset
    from 0), and its sign changes per second.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Task time, s, one entry per control period dt.
    surface : ndarray, shape (N,)
        S_qF, N s.
    surface_band : float
        N s; the runner uses 1 / mu, the layer where tanh(mu S_qF) is not saturated.
    rate_band : float
        N; dS_qF/dt = (lambda - lambda_d) + alpha_2 Delta_F - dS_dF/dt, so the force target.
    """
    half = max(1, int(round(window_s / dt / 2)))
    regime = {
        "surface_band_n_s": surface_band,
        "rate_band_n": rate_band,
        "rate_window_s": 2 * half * dt,
        "time_s": None,
    }
    if len(surface) <= 2 * half:
        return regime
    rate = np.empty_like(surface)
    rate[half:-half] = (surface[2 * half :] - surface[: -2 * half]) / (2 * half * dt)
    rate[:half], rate[-half:] = rate[half], rate[-half - 1]
    outside = np.nonzero((np.abs(surface) > surface_band) | (np.abs(rate) > rate_band))[0]
    if len(outside) and outside[-1] == len(surface) - 1:
        return regime
    first = outside[-1] + 1 if len(outside) else 0
    after, rate_after = surface[first:], rate[first:]
    duration = (len(after) - 1) * dt
    regime.update(
        time_s=float(t[first]),
        surface_max_n_s=float(np.abs(after).max()),
        surface_peak_to_peak_n_s=float(after.max() - after.min()),
        surface_mean_n_s=float(after.mean()),
        rate_max_n=float(np.abs(rate_after).max()),
        sign_changes_per_s=(
            float(np.count_nonzero(np.diff(np.sign(after)))) / duration if duration > 0 else None
        ),
    )
    return regime


def _moving_average(x, window_s, dt):
    if len(x) == 0:
        return x
    n = max(1, int(round(window_s / dt)))
    return np.convolve(x, np.ones(n) / n, mode="same")


def _convergence_time(t, error, tolerance):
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
EXO_SENSORS = ["upper_arm_sensor", "forearm_sensor", "handle_sensor"]
TORQUE_REFERENCE = {
    "base": _core.TorqueReference.base,
    "task-frame": _core.TorqueReference.task_frame,
}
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


def exo_pipeline_params(robot, gains, dt, method):
    """The seed-000 pipeline's Params of a scenario, built from its gains and exo_task."""
    task = exo_task(robot, gains)
    tr, rot = np.ones(3), np.ones(3)
    bounds = (
        make(
            _core.ReferenceBounds,
            deadband=np.full(6, gains["deadband_n"]),
            velocity_limit=np.full(6, gains["velocity_limit_m_s"]),
        )
        if method != "position-hold"
        else None
    )
    params = make(
        _core.TaskSpacePipelineParams,
        task_frame=task.frame,
        sensor_frames=EXO_SENSORS,
        contact_sensor=EXO_SENSORS.index("handle_sensor"),  # Eq. (17)'s f: the end effector's
        fusion=make(
            _core.WrenchFusionParams,
            force_weights=np.array(gains["force_weights"]),
            torque_weights=np.array(gains["torque_weights"]),
            moment_arm=[True, True, False],
        ),
        reference=REFERENCE_KIND[method],
        torque_reference=TORQUE_REFERENCE[gains.get("torque_reference", "base")],
        gravity_mass_scale=gains.get("gravity_mass_scale", 1.0),
        controller=make(
            _core.TaskSpacePidParams,
            dt=dt,
            Kp=np.array(gains["Kp"]),
            Ki=np.array(gains["Ki"]),
            Kd=np.array(gains["Kd"]),
            torque_limit=robot.torque_limits,
            integral_limit=np.full(7, gains["integral_limit"]),
            gravity_compensation=gains.get("gravity_compensation", True),
            anti_windup=gains["anti_windup"],
            force_feedthrough=gains.get("force_feedthrough", False),
            augmentation=make(_core.AugmentedTaskSpaceParams, b=task.b),
        ),
    )
    if method == "pid-admittance":
        params.admittance = make(
            _core.PidAdmittanceParams,
            dt=dt,
            B=np.r_[gains["B_translation"] * tr, gains["B_rotation"] * rot],
            D=np.r_[gains["D_translation"] * tr, gains["D_rotation"] * rot],
            M=np.r_[gains["M_translation"] * tr, gains["M_rotation"] * rot],
            derivative_cutoff_hz=gains["derivative_cutoff_hz"],
            bounds=bounds,
        )
    elif method == "impedance-filter":
        params.impedance_filter = make(
            _core.ImpedanceFilterParams,
            dt=dt,
            M=np.r_[gains["impedance_M"] * tr, gains["impedance_M_rotation"] * rot],
            B=np.r_[gains["impedance_B"] * tr, gains["impedance_B_rotation"] * rot],
            D=np.r_[gains["impedance_D"] * tr, gains["impedance_D_rotation"] * rot],
            bounds=bounds,
        )
    return params


def exo_model_uses(gains) -> list[str]:
    """What of the plant's model a seed-000 controller uses (metrics.json plant_model_uses)."""
    if not gains["gravity_compensation"]:
        return []
    scale = gains.get("gravity_mass_scale", 1.0)
    if scale == 1.0:
        return ["gravity compensation g(q), Eq. (25) (the exact model)"]
    return [f"approximate gravity compensation, Remark 2 / Eq. (25): link masses x{scale:g}"]


def exo_pipeline(robot, gains, dt, method):
    """The seed-000 pipeline of a scenario: its Params built from the gains, then the controller."""
    pipeline = _core.TaskSpacePipeline(
        str(robot.mjcf_path), exo_pipeline_params(robot, gains, dt, method)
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


def run_exoul7_admittance(config: dict, progress, execute=simulate) -> dict | None:
    task, gains = config["task"], config["controller"]
    robot = models.load("exo-ul7")
    dt = config["plant"]["control_period_s"]
    logs, metrics, recorded = {}, {"interaction_force_rms_n": {}, "interaction_force_max_n": {}}, {}
    methods = task["methods"]
    for index, method in enumerate(methods):
        plant = sim.Plant(plant_config(config, "exo-ul7", task["q0"]))
        target = exo_reach_targets(task, plant.site_position("human_hand_grip"), dt)
        plant.set_human_target(target)
        controller = exo_pipeline(robot, gains, dt, method)
        duration = len(target) * dt
        log, faults = execute(
            config,
            method,
            plant,
            controller,
            duration,
            lambda f, i=index: progress((i + f) / len(methods)),
        )
        if log is None:
            continue
        logs[method] = log
        recorded[method] = faults
        rms, peak = {}, {}
        for sensor in EXO_SENSORS:
            # The true interaction force in a simulation; on a device, the measured one.
            wrench = (
                f"sensors/{sensor}/wrench_true"
                if f"sensors/{sensor}/wrench_true" in log
                else f"sensors/{sensor}/wrench_measured"
            )
            force = np.linalg.norm(log[wrench][:, :3], axis=1)
            rms[sensor], peak[sensor] = float(np.sqrt(np.mean(force**2))), float(force.max())
        metrics["interaction_force_rms_n"][method] = rms
        metrics["interaction_force_max_n"][method] = peak
        # f_d's torque tau_0 (Sec. III), what a rotational admittance regulates, and the device's
        # distance from its reference x_d, which Eq. (17)'s +f keeps free of the user's force.
        fused_torque = np.linalg.norm(log["controller/wrench_base"][:, 3:], axis=1)
        metrics.setdefault("fused_torque_rms_nm", {})[method] = _rms(fused_torque)
        task_error = np.linalg.norm(log["controller/task_error"][:, :3], axis=1)
        metrics.setdefault("task_position_error_max_m", {})[method] = _peak(task_error)
        metrics.setdefault("task_position_error_rms_m", {})[method] = _rms(task_error)
        if "human/hand_position" not in log:
            continue  # a device does not know where the human's hand is
        hand_error = np.linalg.norm(log["human/hand_position"] - target[: len(log.time)], axis=1)
        metrics.setdefault("hand_tracking_rmse_m", {})[method] = float(
            np.sqrt(np.mean(hand_error**2))
        )
        ee = log["task/position"]
        follow = np.linalg.norm(
            ee - log["human/hand_position"] + (ee[0] - log["human/hand_position"][0]), axis=1
        )
        metrics.setdefault("position_rmse_m", {})[method] = float(np.sqrt(np.mean(follow**2)))
        metrics.setdefault("position_max_error_m", {})[method] = float(follow.max())
    if not logs:
        return None
    model_uses = exo_model_uses(gains)
    metrics.update(uses_plant_model=bool(model_uses), plant_model_uses=model_uses)
    return {"logs": logs, "metrics": metrics, "recorded_faults": recorded}


def run_exoul7_regulation(config: dict, progress) -> dict:
    from exoctl.design import gains as gains_files

    task, gains = config["task"], config["controller"]
    robot = models.load("exo-ul7")
    dt = config["plant"]["control_period_s"]
    rng = np.random.default_rng(config["scenario"]["seed"])
    q_target = np.array(task["q_target"])
    kin = robot.kinematics(["end_effector"])
    state = _core.KinematicsState(kin)
    kin.update(q_target, state)
    p_target, R_target = state.position(0), state.rotation(0)
    certificate = gains_files.load(gains["gains"]).get("certificate") if gains["gains"] else None
    results, logs, recorded, visited = {}, {}, {}, []
    variants = gains["variants"]
    total = task["runs"] * len(variants)
    done = 0
    for variant in variants:
        per_run = []
        for run in range(task["runs"]):
            q0 = _regulation_start(robot, gains, task, run, rng, q_target, p_target, certificate)
            plant = sim.Plant(plant_config(config, "exo-ul7", q0, human=False))
            supervise(plant, config)
            g = dict(gains, gravity_compensation=(variant == "pid-gravity"))
            controller = exo_pipeline(robot, g, dt, "position-hold")
            controller.set_target(p_target, R_target)
            log = plant.run(controller, task["duration_s"])
            visited.append(log["q"][::THEOREM1_LOG_STRIDE])
            recorded[variant if run == 0 else f"{variant}/run{run}"] = plant.safety_faults()
            entry = _regulation_run(log, p_target, task["tolerance_m"])
            entry["start_offset_rad"] = float(np.max(np.abs(q0 - q_target)))
            if certificate is not None:  # the region is the certificate's: V judged per run
                region = {"region": {k: certificate[k] for k in ("lower", "upper")}}
                lyap = theorem1_lyapunov(
                    robot, gains, region, log, variant == "pid-gravity", q_target
                )
                entry["lyapunov"] = {
                    k: lyap[k]
                    for k in ("non_increasing_inside_sigma", "increases_inside_sigma", "V0")
                }
                entry["lyapunov"]["V_final"] = lyap["V_final"]
                entry["lyapunov"]["after_saturation"] = lyap["after_saturation"]
            per_run.append(entry)
            if run == 0:
                logs[variant] = log
            done += 1
            progress(done / total)
        results[variant] = {
            "final_error_m": [r["final_error_m"] for r in per_run],
            "convergence_time_s": [r["convergence_time_s"] for r in per_run],
            "converged": all(r["convergence_time_s"] is not None for r in per_run),
            "runs": per_run,
        }
    metrics = {
        "runs": task["runs"],
        "final_error_max_m": {v: max(r["final_error_m"]) for v, r in results.items()},
        "convergence_time_max_s": {
            v: (max(r["convergence_time_s"]) if r["converged"] else None)
            for v, r in results.items()
        },
        "all_converged": {v: r["converged"] for v, r in results.items()},
        "anti_windup": gains["anti_windup"],
        "per_run": results,
    }
    metrics["theorem1"] = theorem1_check(
        robot, gains, np.vstack(visited), q_target, config["scenario"]["seed"]
    )
    metrics["theorem1"]["lyapunov"] = {
        variant: theorem1_lyapunov(
            robot, gains, metrics["theorem1"], log, variant == "pid-gravity", q_target
        )
        for variant, log in logs.items()
    }
    model_uses = (
        ["gravity compensation g(q), Eq. (25) (variant pid-gravity)"]
        if "pid-gravity" in variants
        else []
    )
    metrics.update(uses_plant_model=bool(model_uses), plant_model_uses=model_uses)
    return {"logs": logs, "metrics": metrics, "recorded_faults": recorded}


def _regulation_start(robot, gains, task, run, rng, q_target, p_target, certificate):
    """Run `run`'s initial configuration (params: exoul7-regulation task.start)."""
    if task["start"] == "task-offset":  # a random start in the offset ball, through IK
        offset = rng.normal(size=3)
        offset *= task["initial_offset_m"] * rng.uniform(0.3, 1.0) / np.linalg.norm(offset)
        return ik.solve_path(robot, "end_effector", [p_target + offset], q0=q_target)[0]
    direction = rng.uniform(-1.0, 1.0, size=q_target.size)
    direction /= np.max(np.abs(direction))
    q0 = q_target + (run + 1) / task["runs"] * task["start_radius_rad"] * direction
    columns = [robot.joint(name).qpos_index for name in exo_task(robot, gains).joint_names]
    if certificate is not None:
        q0[columns] = np.clip(q0[columns], certificate["lower"], certificate["upper"])
    return q0


def _regulation_run(log, p_target, tolerance) -> dict:
    """One regulation run's x-tilde -> 0: the final position error and full |xt| (every task
    coordinate: m, rad), the convergence time, the decay rate -d ln|xt|/dt fitted (least squares)
    over the run's second half, and the torque saturation (outside Theorem 1's premises)."""
    error = np.linalg.norm(log["task/position"] - p_target, axis=1)
    xt = np.linalg.norm(np.asarray(log["controller/task_error"]), axis=1)
    half = log.time >= log.time[-1] / 2
    rate = -np.polyfit(log.time[half], np.log(np.maximum(xt[half], 1e-300)), 1)[0]
    saturated = np.asarray(log["controller/saturated"]) > 0
    return {
        "final_error_m": float(error[-1]),
        "final_task_error": float(xt[-1]),
        "initial_task_error": float(xt[0]),
        "convergence_time_s": _convergence_time(log.time, error, tolerance),
        "decay_rate_second_half_1_s": float(rate),
        "final_integral_max": float(np.abs(np.asarray(log["controller/integral"])[-1]).max()),
        "saturated_fraction": float(np.mean(saturated)),
        "last_saturated_s": float(log.time[np.nonzero(saturated)[0][-1]])
        if saturated.any()
        else None,
    }


#: every this many control steps of each run, a logged configuration enters the Theorem 1 check
THEOREM1_LOG_STRIDE = 10


def theorem1_check(robot, gains, q_visited, q_target, seed) -> dict:
    """Eq. (21) for the gains a run ran, checked against the configurations its log visited.

    certified: the gains satisfy Eq. (21) and the proof's alpha condition with the constants of
    the visited configurations (no margin) and, when the gains file carries a [certificate],
    every visited configuration lies in its joint box and the certificate's own constants also
    give Eq. (21). Without a certificate, `region` is the largest joint box around q_target on
    which the gains satisfy Eq. (21) (theorem1.largest_region), radius 0 when there is none."""
    from exoctl.design import gains as gains_files
    from exoctl.design import theorem1

    task = exo_task(robot, gains)
    columns = [robot.joint(name).qpos_index for name in task.joint_names]
    q = np.asarray(q_visited)[:, columns]
    constants = theorem1.at_configurations(task, q, seed=seed)
    conds = theorem1.conditions(constants, gains["Kp"], gains["Ki"], gains["Kd"])
    lower, upper = q.min(axis=0), q.max(axis=0)
    center = np.asarray(q_target)[columns]
    out = {
        "gains_file": gains["gains"] or None,
        "certificate": None,
        "visited": {
            "configurations": int(len(q)),
            "lower": lower.tolist(),
            "upper": upper.tolist(),
            "radius_rad": float(np.max(np.abs(q - center))),
            **constants,
        },
        "conditions": conds,
        "margin": theorem1.margin(conds),
    }
    certified = all(c["holds"] for c in conds)
    certificate = gains_files.load(gains["gains"]).get("certificate") if gains["gains"] else None
    if certificate is not None:
        box_lo, box_hi = np.array(certificate["lower"]), np.array(certificate["upper"])
        inside = bool(np.all(lower >= box_lo) and np.all(upper <= box_hi))
        own = theorem1.conditions(certificate, gains["Kp"], gains["Ki"], gains["Kd"])
        out["certificate"] = {
            "visited_inside_region": inside,
            "conditions": own,
            "margin": theorem1.margin(own),
        }
        out["region"] = {"lower": list(certificate["lower"]), "upper": list(certificate["upper"])}
        certified = certified and inside and all(c["holds"] for c in own)
    else:
        largest = theorem1.largest_region(robot, task, center, gains, radius_max=float(np.pi))
        out["region"] = {
            "lower": largest["lower"],
            "upper": largest["upper"],
            "radius_rad": largest["radius"],
            "reason": largest["reason"],
            "note": "largest joint box around q_target where these gains satisfy Eq. (21)",
        }
    out["certified"] = bool(certified)
    return out


def theorem1_lyapunov(robot, gains, t1, log, gravity_compensated: bool, q_target) -> dict:
    """metrics.json theorem1.lyapunov of one logged run: the proof's V (Eqs. 22-23) along it and
    whether it is non-increasing inside the proof's region.

    alpha = beta / lambda_M(M_x), the largest value for which V >= 0 (theorem1.ball), with the
    constants the gains are certified with: the gains file's [certificate], else the visited
    configurations' (t1["visited"]). Inside sigma: the proof's ball |xt| <= sigma = lambda_M(M_x) /
    (alpha k_c) (after Eq. 24), intersected with the joint box those constants hold on (the
    certificate's, else the largest certified box t1["region"]); without such a box no sample is
    inside. x^d's configuration: one Newton step from the run's last logged configuration q_f
    along its last task error, q_f + J(q_f)^-1 xt(q_f) (q_f itself once xt has gone to 0)."""
    from exoctl.design import gains as gains_files
    from exoctl.design import theorem1

    certificate = gains_files.load(gains["gains"]).get("certificate") if gains["gains"] else None
    constants = certificate if certificate is not None else t1["visited"]
    task = exo_task(robot, gains)
    columns = [robot.joint(name).qpos_index for name in task.joint_names]
    q_final = np.asarray(log["q"][-1])[columns]
    J_final = task.certifier().task_quantities(q_final)[0]
    q_desired = q_final + np.linalg.solve(J_final, np.asarray(log["controller/task_error"][-1]))
    ball = theorem1.ball(
        constants, float(min(gains["Kp"])), float(min(gains["Kd"])), constants["k_c"]
    )
    entry = {
        "alpha": ball["alpha"],
        "sigma": ball["sigma"],
        "sigma_with_Kd": ball["sigma_with_Kd"],
        "constants": "gains file [certificate]"
        if certificate is not None
        else "visited configurations",
        "gravity_compensated": gravity_compensated,
        "q_desired": q_desired.tolist(),
        "q_desired_from_q_target_rad": float(
            np.max(np.abs(q_desired - np.asarray(q_target)[columns]))
        ),
        "region": {"lower": t1["region"]["lower"], "upper": t1["region"]["upper"]},
    }
    series, inside = lyapunov_series(robot, gains, entry, log)
    entry.update(theorem1.lyapunov_verdict(series["time"], series["V"], inside))
    # Theorem 1's plant has no torque limit: from the last saturated sample on, the run is inside
    # its premises (the state there is a new initial condition).
    saturated = np.nonzero(log["controller/saturated"] > 0)[0]
    after = np.arange(len(inside)) > (saturated[-1] if saturated.size else -1)
    entry["after_saturation"] = {
        k: v
        for k, v in theorem1.lyapunov_verdict(series["time"], series["V"], inside & after).items()
        if k in ("non_increasing_inside_sigma", "samples_inside_sigma", "increases_inside_sigma")
    }
    entry["saturated_samples_inside_sigma"] = int(
        np.count_nonzero(inside & (log["controller/saturated"] > 0))
    )
    return entry


def lyapunov_series(robot, gains, entry, log):
    """(theorem1.lyapunov of `log` with the alpha, x^d and compensation `entry` records, the
    samples inside sigma) - what theorem1_lyapunov judged and the report plots."""
    from exoctl.design import theorem1

    task = exo_task(robot, gains)
    series = theorem1.lyapunov(
        task,
        log,
        gains["Kp"],
        gains["Ki"],
        gains["Kd"],
        entry["alpha"],
        entry["q_desired"],
        entry["gravity_compensated"],
    )
    inside = series["task_error_norm"] <= entry["sigma"]
    lower, upper = entry["region"]["lower"], entry["region"]["upper"]
    if lower is None:
        inside[:] = False
    else:
        inside &= np.all(
            (series["q"] >= np.asarray(lower)) & (series["q"] <= np.asarray(upper)), axis=1
        )
    return series, inside
