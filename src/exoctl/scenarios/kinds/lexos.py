"""Kind `lexos`: seed 003's second-order sliding-mode force/position control of the 5-DOF L-Exos
(data/lexos-*.toml): a reaching line back and forth, optionally pressing on the plane of
Eq. (21) with a sinusoidal lambda_d."""

from __future__ import annotations

import math

import numpy as np

from exoctl import _core, ik, sim
from exoctl.core_params import sliding_mode_law
from exoctl.errors import ConfigError
from exoctl.params import CF, CI, B, F, I, S, V, fill, make
from exoctl.scenarios.kinds.common import (
    TASK_FRAME,
    Kind,
    Metrics,
    convergence_time,
    peak_of,
    peak_time_of,
    plant_config,
    rms_of,
    robot_of,
    simulate,
)
from exoctl.scenarios.report import RUN_FIGURES, cell, format_value, run_figures, verdict_of

SCHEMA = {
    "task": {
        "start_mm": V(
            [225.0, 663.0, 117.0],
            3,
            unit="mm",
            doc="X(t0), start of the reaching line (seed 003 Sec. VI)",
        ),
        "end_mm": V([188.0, 882.0, 219.0], 3, unit="mm", doc="X(T), end of the reaching line"),
        "move_time_s": F(5.0, 0.1, 600.0, "s", "T, duration of one move"),
        "repetitions": I(
            10, 1, 1000, "", "m of Sec. VI's 'back and forth m = 10' (see task.repetition)"
        ),
        "repetition": S(
            "move",
            ("move", "round-trip"),
            doc="what one of task.repetitions is: a single move (our reading of Sec. VI) "
            "or a round trip",
        ),
        "hold_s": F(1.0, 0.0, 60.0, "s", "hold at each end"),
        "force_control": B(
            False,
            "regulate the plane's contact force (Sec. VI-B)",
            fills="SlidingModeParams.force_control",
        ),
        "force_constant_n": F(2.5, 0.0, 100.0, "N", "constant part of lambda_d"),
        "force_amplitude_n": F(0.23, 0.0, 100.0, "N", "sinusoidal part of lambda_d"),
        "force_period_s": F(6.0, 0.01, 600.0, "s", "period of lambda_d"),
        "settle_s": F(
            2.0,
            0.0,
            600.0,
            "s",
            "start-up excluded from the metrics, from where the task's law "
            "engages (after engage = approach's start)",
        ),
        "initial_offset_mm": V([0.0, 0.0, 0.0], 3, -200.0, 200.0, "mm", "start away from X(t0)"),
        "position_tolerance_mm": F(1.0, 1e-6, 100.0, "mm", "band of the position convergence time"),
    },
    "controller": {
        "Kd": F(
            10.0,
            1e-6,
            1e4,
            "N m s/rad",
            "K_d, Eq. (12)",
            fills="SlidingModeParams.Kd",
            per="actuator",
        ),
        "alpha1": F(
            25.0,
            1e-6,
            1e4,
            "1/s",
            "alpha_1 of S_qp, Eq. (9)",
            fills="SlidingModeParams.alpha1",
            per="actuator",
        ),
        "alpha2": CF("SlidingModeParams.alpha2", 1e-6, 1e4, "1/s", "alpha_2 of S_qF"),
        "gamma1": F(
            0.5,
            0.0,
            1e4,
            "rad/s",
            "gamma_1, sign-integral gain of the position surface",
            fills="SlidingModeParams.gamma1",
            per="actuator",
        ),
        "gamma2": CF(
            "SlidingModeParams.gamma2",
            0.0,
            1e4,
            "",
            "gamma_2, sign-integral gain of the force surface",
        ),
        "rho_position": CF(
            "SlidingModeParams.rho_position", 1e-6, 1e5, "1/s", "rho_0, decay of S_dp"
        ),
        "rho_force": CF("SlidingModeParams.rho_force", 1e-6, 1e5, "1/s", "rho_1, decay of S_dF"),
        "eta": CF("SlidingModeParams.eta", 1e-6, 1e4, "", "eta of the force term"),
        "beta": CF("SlidingModeParams.beta", 1e-6, 1e4, "", "beta of the force term"),
        "mu": CF("SlidingModeParams.mu", 1e-6, 1e5, "1/N", "slope of tanh(mu S_qF)"),
        "tbg_convergence_time_s": F(
            0.0,
            0.0,
            600.0,
            "s",
            "t_b of the time-base generator; 0: no TBG",
            fills="TimeBaseGeneratorParams.convergence_time",
            convert="zero-unset",
        ),
        "tbg_alpha0": CF(
            "TimeBaseGeneratorParams.alpha0",
            1e-6,
            100.0,
            "",
            "alpha_0 of the time-base generator",
        ),
        "tbg_delta": CF(
            "TimeBaseGeneratorParams.delta", 1e-9, 0.999, "", "delta of the time-base generator"
        ),
        "velocity_estimate": S(
            "differentiator",
            ("differentiator", "model-observer", "encoder-filter"),
            doc="the joint velocity the law uses: Levant's differentiator of the encoder "
            "positions (no model); the observer on the plant's own dynamic model; the "
            "encoders' filtered difference (plant.sensors)",
        ),
        "differentiator_order": CI(
            "LevantDifferentiatorParams.order",
            1,
            len(_core.LevantDifferentiator.lambdas) - 1,
            "",
            "n of Levant's differentiator (velocity_estimate = differentiator)",
        ),
        "differentiator_lipschitz": CF(
            "LevantDifferentiatorParams.lipschitz",
            1e-6,
            1e9,
            "rad/s^(n+1)",
            "L >= |d^(n+1) q / dt^(n+1)| of Levant's differentiator [E]",
        ),
        "velocity_observer_hz": F(
            10.0,
            1e-6,
            1e4,
            "Hz",
            "bandwidth of the model-based observer (velocity_estimate = model-observer)",
        ),
        "engage": S(
            "kinematic",
            ("kinematic", "model-gravity", "approach"),
            doc="the start: kinematic presses with lambda_d along J_phi and leaves gravity to "
            "the law's sign integral (no model); model-gravity adds g(q0) of the plant's "
            "model; approach starts above the surface, brings the handle onto it with the "
            "law position-only and engages from the applied torque measured there (no model)",
        ),
        "approach_clearance_mm": F(
            30.0,
            0.0,
            200.0,
            "mm",
            "engage = approach: start this far above the surface, along its normal [E] "
            "(the arm sags 12 mm before the sign integral takes up gravity)",
        ),
        "approach_hold_s": F(
            3.0,
            0.0,
            60.0,
            "s",
            "engage = approach: hold there while the sign integral takes up gravity [E]",
        ),
        "approach_time_s": F(
            1.0, 0.01, 60.0, "s", "engage = approach: minimum-jerk move onto the surface [E]"
        ),
        "approach_dwell_s": F(
            0.5,
            0.001,
            60.0,
            "s",
            "engage = approach: at rest on the surface; its mean applied torque is the hold "
            "the task's law engages from [E]",
        ),
        "model_mass_scale": F(
            1.0,
            0.1,
            10.0,
            "",
            "every link mass of the controller's dynamic model times this (a wrong model; "
            "model-observer and model-gravity only)",
        ),
        "model_com_shift_mm": V(
            [0.0, 0.0, 0.0],
            3,
            -200.0,
            200.0,
            "mm",
            "every link's centre of mass moved by this in the controller's dynamic model",
        ),
    },
    "targets": {
        "position_rmse_m": F(0.002, 0.0, unit="m", doc="position RMS error target"),
        "force_rmse_n": F(0.05, 0.0, unit="N", doc="force RMS error target (with force control)"),
        "constraint_max_m": F(
            0.001, 0.0, unit="m", doc="largest |phi| target (with force control)"
        ),
        "user_force_max_n": F(3.75, 0.0, unit="N", doc="the paper's peak user force (Sec. VI-A)"),
    },
}


#: The L-Exos user's hand holds the handle, where the force sensor is.
SENSOR = "handle_sensor"
CUFFS = ((SENSOR, "hand"),)


def moves(task: dict) -> int:
    """Single moves of a lexos task: task.repetitions of them, or twice as many round trips."""
    return task["repetitions"] * (2 if task["repetition"] == "round-trip" else 1)


def lexos_plane_normal(start, end) -> list[float]:
    """Normal of the plane of Eq. (21) through the reaching line start -> end: the upward vertical
    made orthogonal to the line (a table-like surface the handle slides on)."""
    d = [b - a for a, b in zip(start, end, strict=True)]
    norm = math.sqrt(sum(x * x for x in d))
    d = [x / norm for x in d]
    normal = [(1.0 if i == 2 else 0.0) - d[2] * d[i] for i in range(3)]
    norm = math.sqrt(sum(x * x for x in normal))
    return [x / norm for x in normal]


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
    robot = robot_of(config)
    dt = config["plant"]["control_period_s"]
    start, end = np.array(task["start_mm"]) / 1000.0, np.array(task["end_mm"]) / 1000.0
    t, path, _ = sim.back_and_forth(
        start, end, task["move_time_s"], moves(task), dt, hold=task["hold_s"]
    )
    q_path = ik.solve_path(robot, TASK_FRAME, path)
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
        q0 = ik.solve_path(robot, TASK_FRAME, np.array([path[0] + start_offset]), q0=q_path[0])[0]
    start_path = (
        approach_path(path[0] + start_offset, normal, gains, dt)
        if gains["engage"] == "approach"
        else None
    )
    if start_path is not None:
        # Solved from the task's start backwards: the arm is redundant, and the start must end in q0
        # itself, not in another posture with the same handle position.
        q_start = ik.solve_path(robot, TASK_FRAME, start_path[::-1], q0=q0)[::-1]
        dq_start = np.gradient(q_start, dt, axis=0)
    plane = sim.PlaneConfig(tuple(normal), offset) if force_control else None
    # With a start above the surface the user is fitted in q0 first: the posture of a run
    # starting there.
    plant = sim.Plant(
        plant_config(config, q0, CUFFS, plane=plane)
        if start_path is None
        else plant_config(config, q_start[0], CUFFS, plane=plane, human_fit_q0=tuple(q0))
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
    law = sliding_mode_law(config, SCHEMA, robot, actuated)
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
        estimate["differentiator"] = fill(_core.LevantDifferentiatorParams(), config, SCHEMA)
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
        task_frame=TASK_FRAME,
        sensor_frame=SENSOR,
        actuated=actuated,
        sensor=[s.name for s in robot.sensors].index(SENSOR),
        plane_normal=normal,
        plane_offset=offset,
        q_desired=np.ascontiguousarray(q_path[:, actuated].T),
        dq_desired=np.ascontiguousarray(dq_path[:, actuated].T),
        lambda_desired=lambda_desired,
        **{"engage_torque": engage_torque, **estimate, **start},
    )
    controller = _core.SlidingModeController(str(robot.mjcf_path), setup)
    # What `exoctl controller export` writes for a C++ program: the class takes attributes
    # (nb::dynamic_attr), which its stub cannot say.
    controller.setup = setup  # type: ignore[attr-defined]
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
    metrics: Metrics = {
        "position_rmse_m": rms_of(error[settled]),
        "position_max_error_m": peak_of(error[settled]),
        "interaction_force_max_n": {
            SENSOR: float(
                np.linalg.norm(log[f"sensors/{SENSOR}/wrench_measured"][:, :3], axis=1).max()
            )
        },
    }
    if "couplings/handle/wrench_on_robot" in log:
        # The force the user exerts on the handle, during the task (after the start-up transient).
        user = np.linalg.norm(log["couplings/handle/wrench_on_robot"][:, :3], axis=1)
        # Peaks over the whole run and without its start (before settle_s of task time), each with
        # its task time (negative: in the start before the task's law engages).
        metrics["user_force_max_n"] = peak_of(user[settled])
        metrics["user_force_max_time_s"] = peak_time_of(task_time[settled], user[settled])
        metrics["user_force_rms_n"] = rms_of(user[settled])
        metrics["user_force_max_with_startup_n"] = float(user.max())
        metrics["user_force_max_with_startup_time_s"] = peak_time_of(task_time, user)
        metrics["user_force_max_from_engage_n"] = peak_of(user[engaged])
        metrics["user_force_max_from_engage_time_s"] = peak_time_of(
            task_time[engaged], user[engaged]
        )
    if force_control:
        force_error = log["controller/lambda"] - log["controller/lambda_desired"]
        phi = log["controller/phi"]
        metrics.update(
            {
                "force_rmse_n": rms_of(force_error[settled]),
                "force_max_error_n": peak_of(force_error[settled]),
                "constraint_rms_m": rms_of(phi[settled]),
                "constraint_max_m": peak_of(phi[settled]),
                # Sensor noise alone exceeds the force target in single samples: converged is the
                # 0.1 s moving average of the error (its bias) staying within it.
                "convergence_time_s": convergence_time(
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
    metrics[key] = convergence_time(task_time[engaged], error[engaged], position_tolerance)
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


def check(config: dict) -> None:
    """The rules between the fields of a lexos scenario, at load."""
    plant = config["plant"]
    dt = plant["control_period_s"]
    task, controller = config["task"], config["controller"]
    nyquist = 1.0 / (2.0 * math.pi * dt)
    if controller["velocity_observer_hz"] >= nyquist:
        raise ConfigError(
            f"controller.velocity_observer_hz: must be below 1 / (2 pi control_period_s) = "
            f"{nyquist:.4g} Hz, got {controller['velocity_observer_hz']:g}"
        )
    # A wrong dynamic model only means something where the controller uses one.
    uses_model = (
        controller["velocity_estimate"] == "model-observer"
        or controller["engage"] == "model-gravity"
    )
    for key, unchanged in (("model_mass_scale", 1.0), ("model_com_shift_mm", [0.0, 0.0, 0.0])):
        if controller[key] != unchanged and not uses_model:
            raise ConfigError(
                f"controller.{key}: the controller uses no "
                "dynamic model to make wrong (it needs "
                f'velocity_estimate = "model-observer" or engage = "model-gravity")'
            )
    if controller["engage"] == "approach" and not task["force_control"]:
        raise ConfigError(
            'controller.engage: "approach" brings the handle onto the surface of force '
            "control; without it (task.force_control = false) there is none"
        )
    steps = moves(task) * int(round(task["move_time_s"] / dt))
    steps += int(round(task["hold_s"] / dt)) if task["hold_s"] > 0 else 0
    if task["settle_s"] >= (steps - 1) * dt:
        raise ConfigError(
            f"task.settle_s: {task['settle_s']:g} s leaves nothing of the "
            f"{(steps - 1) * dt:.3g} s run to measure"
        )
    if task["force_control"]:
        normal = lexos_plane_normal(task["start_mm"], task["end_mm"])
        along = sum(n * o for n, o in zip(normal, task["initial_offset_mm"], strict=True))
        if abs(along) > 5e-2:
            raise ConfigError(
                f"task.initial_offset_mm: with force control the start must lie on the plane; "
                f"this offset has {along:.3g} mm along its normal"
            )


def draw(logs, metrics, save, config, reference_path) -> None:
    run_figures(logs, save, reference_path)


def key_results(config: dict, metrics: dict) -> tuple[list[str], list[tuple]]:
    """The run against the scenario's targets (seed 003 Sec. VI): one column, lengths in mm."""
    rows = []
    targets, columns = config["targets"], ["this run"]

    def bounded(quantity, key, unit, scale=1.0):
        value = metrics.get(key)
        ok = value is not None and value <= targets[key]
        rows.append(
            (
                quantity,
                unit,
                [cell(value, scale)],
                f"<= {targets[key] * scale:g}",
                verdict_of(ok),
            )
        )

    bounded("position RMS error (after task.settle_s)", "position_rmse_m", "mm", 1000)
    if config["task"]["force_control"]:
        bounded("force RMS error (after task.settle_s)", "force_rmse_n", "N")
        bounded("largest |phi| off the surface (Eq. 21)", "constraint_max_m", "mm", 1000)
        rows.append(
            ("force convergence time", "s", [cell(metrics.get("convergence_time_s"))], "", "")
        )
    elif "user_force_max_n" in metrics:
        rows.append(
            (
                "peak user force (after task.settle_s)",
                "N",
                [cell(metrics["user_force_max_n"])],
                f"paper: {targets['user_force_max_n']:g}",
                "for comparison",
            )
        )
    key = "position_convergence_time_s" if config["task"]["force_control"] else "convergence_time_s"
    rows.append(("position convergence time", "s", [cell(metrics.get(key))], "", ""))
    rows.append(
        (
            "peak handle force",
            "N",
            [cell(metrics["interaction_force_max_n"][SENSOR])],
            "",
            "",
        )
    )
    return columns, rows


def paper_notes(config: dict, metrics: dict) -> list[str]:
    """Seed 003's premise and numbers next to this run's."""
    notes = []
    targets = config["targets"]
    velocity = {
        "differentiator": "Levant's differentiator of the encoder positions (no model)",
        "model-observer": "the model-based observer",
        "encoder-filter": "the encoders' filtered difference (no model)",
    }
    uses = metrics["plant_model_uses"]
    notes.append(
        "Seed 003's premise is a controller with no model of the "
        "exoskeleton (Sec. I-C, Remarks 4.1, 4.4). Joint velocity "
        f"here: {velocity[config['controller']['velocity_estimate']]}. "
        + (
            "The controller uses the robot's dynamic model for: " + "; ".join(uses) + "."
            if uses
            else "The controller uses no dynamic model of the robot."
        )
    )
    gains = config["controller"]
    if gains["engage"] == "approach":
        notes.append(
            f"The start (no model): the handle starts {gains['approach_clearance_mm']:g} "
            "mm above the surface; the law, position-only, holds it there "
            f"{gains['approach_hold_s']:g} s while its sign integral takes up gravity, "
            f"sets it on the surface in {gains['approach_time_s']:g} s and rests "
            f"{gains['approach_dwell_s']:g} s; the force/position law then engages from "
            "the mean applied torque measured over that rest. The task and its metrics "
            f"start there, {metrics['start_s']:g} s into the run."
        )
    if config["task"]["force_control"]:
        notes.append(
            "Seed 003 Sec. VI-B reports force tracking with a 'physically achievable "
            "tracking error of zero' and gives no number; targets here: force RMS <= "
            f"{targets['force_rmse_n']:g} N, |phi| <= {targets['constraint_max_m'] * 1000:g} "
            f"mm, position RMS <= {targets['position_rmse_m'] * 1000:g} mm."
        )
        for key in ("force_rmse_n", "constraint_max_m", "position_rmse_m"):
            value = metrics.get(key)
            verdict = "met" if value is not None and value <= targets[key] else "NOT met"
            notes.append(
                f"{key} = {format_value(value)} against the target {targets[key]:g}: {verdict}."
            )
    else:
        notes.append(
            f"Seed 003 Sec. VI-A: without force control the user's force peaked at "
            f"{targets['user_force_max_n']:g} N."
        )
        if "user_force_max_n" in metrics:
            notes.append(
                f"Here the simulated user's peak force is {metrics['user_force_max_n']:.2f} N "
                f"(RMS {metrics['user_force_rms_n']:.2f} N)."
            )
        value = metrics["position_rmse_m"]
        notes.append(
            f"position RMS error {value * 1000:.3f} mm against the target "
            f"{targets['position_rmse_m'] * 1000:g} mm: "
            f"{'met' if value <= targets['position_rmse_m'] else 'NOT met'}."
        )
    return notes


KIND = Kind(
    robot="l-exos",
    cuffs=CUFFS,
    name="lexos",
    schema=SCHEMA,
    run=run_lexos,
    draw=draw,
    figures=RUN_FIGURES,
    key_results=key_results,
    paper_notes=paper_notes,
    check=check,
    on_device=True,
)
