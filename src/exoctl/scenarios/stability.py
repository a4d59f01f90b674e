"""Coupled stability of an admittance scenario's gains with its person (exoctl design stability).

The scenario's side of exoctl.design.stability: its person, controller and plant read from the
configuration (the robot's rows from pinocchio, the arm and cuffs from the plant's MuJoCo model),
the per-axis and whole-arm reports, the stability map, and the metrics a scenario's report and a
study read (`scenario_metrics`).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from exoctl.design.stability import (
    AXES,
    K_M_RANGE,
    T_M_RANGE,
    XI_M_RANGE,
    AxisPlant,
    Controller,
    MultibodyLoop,
    Person,
    axis_report,
    boundary_curve,
    critical_delay,
    critical_stiffness,
    delay_curve,
    designs,
    lumped_person,
    multibody_controller,
    multibody_parts,
    stable,
    stable_interval,
)
from exoctl.errors import ConfigError
from exoctl.scenarios.kinds.common import (
    ADMITTANCE_CONTROLLER,
    ADMITTANCE_CUFFS,
    exo_task,
    plant_config,
    robot_of,
)


def require_admittance(config: dict) -> None:
    """ConfigError unless the scenario's kind declares seed 000's admittance controller."""
    if any(key not in config["controller"] for key in ADMITTANCE_CONTROLLER):
        raise ConfigError(
            f"scenario kind '{config['scenario']['kind']}' has no admittance (its controller "
            "table is not the admittance kinds')"
        )


def scenario_person(config: dict) -> Person:
    h = config["plant"]["human"]
    return Person(h["K_m"], h["T_m"], h["xi_m"], h["endpoint_damping"])


def scenario_controller(config: dict, axis: int, reference: str, gains: dict | None = None):
    """The Controller of one translational axis of an admittance scenario; ``gains`` (B_a, D_a,
    M_a) replaces the scenario's PID admittance."""
    g, s = config["controller"], config["plant"]["sensors"]
    adm = gains or {
        "B_a": g["B_translation"],
        "D_a": g["D_translation"],
        "M_a": g["M_translation"],
    }
    return Controller(
        dt=config["plant"]["control_period_s"],
        Kp=g["Kp"][axis],
        Ki=g["Ki"][axis],
        Kd=g["Kd"][axis],
        reference=reference,
        derivative_cutoff_hz=g["derivative_cutoff_hz"],
        M_i=g["impedance_M"],
        B_i=g["impedance_B"],
        D_i=g["impedance_D"],
        velocity_cutoff_hz=s["velocity_cutoff_hz"],
        velocity_order=s["velocity_filter_order"],
        delay=s["delay_samples"],
        **adm,
    )


POSE_ROWS = ("x", "y", "z", "rx", "ry", "rz")


def inner_loop_delays(config: dict) -> dict:
    """Per pose row, the whole-sample measurement delay at which the robot's own position loop
    (task PID on e^T Lambda e and its friction, position hold, no person) turns unstable
    (`critical_delay`; None up to 512). The orientation rows' inertia is small against their
    gains, so their margin can be far below the translational loop's."""
    axes = _robot_rows(config)
    g, s = config["controller"], config["plant"]["sensors"]
    out = {}
    for i, name in enumerate(POSE_ROWS):
        mass, damping = axes[i]
        plant = AxisPlant(mass, damping, 1.0, 0.0, 0.0)
        c = Controller(
            dt=config["plant"]["control_period_s"],
            Kp=g["Kp"][i],
            Ki=g["Ki"][i],
            Kd=g["Kd"][i],
            reference="position-hold",
            velocity_cutoff_hz=s["velocity_cutoff_hz"],
            velocity_order=s["velocity_filter_order"],
        )
        # The person decoupled (no cuff) and stable on its own: only the robot's loop counts.
        out[name] = critical_delay(plant, Person(1.0, 0.1, 1.0, 1.0), replace(c, delay=0))
    return out


def _robot_rows(config: dict) -> list[tuple[float, float]]:
    """(e^T Lambda e, e^T J#^T B_0 J# e) per pose row at the scenario's start posture."""
    import pinocchio as pin

    robot = robot_of(config)
    q0 = np.asarray(config["task"]["q0"], dtype=float)
    task = exo_task(robot, config["controller"])
    J = np.asarray(task.certifier().task_quantities(q0)[0])[: len(task.rows)]
    model = robot.pinocchio_model()
    q = task.q_fixed.copy()
    q[list(task.dof)] = q0
    M = pin.crba(model, model.createData(), q)
    M = (np.triu(M) + np.triu(M, 1).T)[np.ix_(task.dof, task.dof)]
    # The pose rows only: the augmented row of Eq. (4) can vanish at a working pose (it does at
    # the shipped q0, b = e_7), and then J^-T M J^-1 does not exist. Lambda is the mass felt
    # along the pose coordinates with the null space free, and J# its dynamically consistent
    # inverse, through which the joints' viscous friction B_0 shows at the hand.
    M_inv = np.linalg.inv(M)
    Lambda = np.linalg.inv(J @ M_inv @ J.T)
    J_sharp = M_inv @ J.T @ Lambda
    mj = robot.mj_model
    damping = np.array(
        [mj.dof_damping[mj.jnt_dofadr[mj.joint(robot.joints[i].name).id]] for i in task.dof]
    )
    B_x = J_sharp.T @ np.diag(damping) @ J_sharp
    return [(float(Lambda[i, i]), float(B_x[i, i])) for i in range(len(task.rows))]


def scenario_axes(config: dict) -> list[AxisPlant]:
    """AxisPlant of x, y, z at the scenario's start posture: Lambda and the joints' viscous friction
    from the controller's own task (pinocchio), the arm and cuffs from the plant (`lumped_person`).
    """
    from exoctl import sim

    require_admittance(config)
    rows = _robot_rows(config)
    q0 = np.asarray(config["task"]["q0"], dtype=float)
    plant = sim.Plant(plant_config(config, q0, ADMITTANCE_CUFFS))
    axes = []
    for i in range(3):
        lumped = lumped_person(plant, i)
        axes.append(
            AxisPlant(
                robot_mass=rows[i][0],
                robot_damping=rows[i][1],
                human_mass=lumped["human_mass"],
                coupling_stiffness=lumped["coupling_stiffness"],
                coupling_damping=lumped["coupling_damping"],
            )
        )
    return axes


def whole_arm_report(config: dict, person: Person) -> dict | None:
    """The PID admittance's whole-arm loop (`MultibodyLoop`): stable, critical K_m, the xi_m and
    T_m intervals, the critical delay; None when the scenario admits rotations (not modelled)."""
    g = config["controller"]
    if any(g[k] for k in ("B_rotation", "D_rotation", "M_rotation")):
        return None
    loop = multibody_loop(config)
    delay = config["plant"]["sensors"]["delay_samples"]
    return {
        "stable": loop.stable(person, delay),
        "K_m": loop.critical_stiffness(person, delay),
        "xi_m": stable_interval(
            lambda x: loop.stable(replace(person, xi_m=x), delay), person.xi_m, XI_M_RANGE
        ),
        "T_m": stable_interval(
            lambda t: loop.stable(replace(person, T_m=t), delay), person.T_m, T_M_RANGE
        ),
        "critical_delay_samples": loop.critical_delay(person),
    }


def report(config: dict) -> dict:
    """Per reference generator of the scenario and per axis, `axis_report`; the PID admittance
    also for the Eq. 16, Ziegler-Nichols and Cohen-Coon designs (K_m and delay only)."""
    person = scenario_person(config)
    axes = scenario_axes(config)
    methods = [m for m in config["task"].get("methods", ["pid-admittance"])]
    out = {
        "person": vars(person),
        "control_period_s": config["plant"]["control_period_s"],
        "delay_samples": config["plant"]["sensors"]["delay_samples"],
        "inner_loop_critical_delay_samples": inner_loop_delays(config),
        "whole_arm": whole_arm_report(config, person),
        "methods": {},
        "designs": {},
    }
    for method in methods:
        out["methods"][method] = {
            name: axis_report(axis, person, scenario_controller(config, i, method))
            for i, (name, axis) in enumerate(zip(AXES, axes, strict=True))
        }
    for rule, gains in designs(person).items():
        per_axis = {}
        for i, (name, axis) in enumerate(zip(AXES, axes, strict=True)):
            c = scenario_controller(config, i, "pid-admittance", gains)
            per_axis[name] = {
                "stable": stable(axis, person, c),
                "K_m": critical_stiffness(axis, person, c),
                "critical_delay_samples": critical_delay(axis, person, c),
            }
        out["designs"][rule] = {"gains": gains, "axes": per_axis}
    return out


def whole_arm_boundary(config: dict, person: Person, xi_values) -> list | None:
    """The whole arm's lowest unstable K_m from 1 N/m at each xi_m (NaN where it is unstable
    already at 1 N/m or stable to the bound); None when rotations are admitted."""
    g = config["controller"]
    if any(g[k] for k in ("B_rotation", "D_rotation", "M_rotation")):
        return None
    loop = multibody_loop(config)
    delay = config["plant"]["sensors"]["delay_samples"]
    out = []
    for x in xi_values:
        p = replace(person, xi_m=float(x))
        r = stable_interval(
            lambda k, p=p: loop.stable(replace(p, K_m=k), delay), 1.0, (1.0, K_M_RANGE[1])
        )
        out.append(r["high"] if r["nominal_stable"] and r["high"] is not None else np.nan)
    return out


def save_map(config: dict, result: dict, folder, axis: int = 0) -> Path:
    """stability_map.png: the lowest unstable K_m against xi_m and against the delay, per-axis
    loop of one axis, for the scenario's gains and the three designs, and against xi_m for the
    whole arm with the scenario's gains (against the delay the whole arm is unstable from 2
    samples for every K_m: the orientation rows); the person marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    person = scenario_person(config)
    plant = scenario_axes(config)[axis]
    rules = {
        "yu2011": "Eq. 16 (yu2011)",
        "ziegler-nichols": "Ziegler-Nichols",
        "cohen-coon": "Cohen-Coon",
    }
    gains = {"scenario gains": None, **{rules[k]: v for k, v in designs(person).items()}}
    xi_values = np.geomspace(0.05, 2.0, 24)
    delays = np.arange(0, 41, 2)
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.5))
    for label, g in gains.items():
        c = scenario_controller(config, axis, "pid-admittance", g)
        if not stable(plant, person, c):
            label += " (unstable for this person)"
        k_xi = [np.nan if k is None else k for k in boundary_curve(plant, person, c, xi_values)]
        k_d = [np.nan if k is None else k for k in delay_curve(plant, person, c, delays)]
        style = "-" if g is None else "--"
        left.loglog(xi_values, k_xi, style, label=label)
        right.semilogy(delays * c.dt * 1000, k_d, style, label=label)
    whole = whole_arm_boundary(config, person, xi_values)
    if whole is not None:
        left.loglog(xi_values, whole, "k-", lw=2, label="scenario gains, whole arm")
    for ax in (left, right):
        ax.axhline(person.K_m, color="k", lw=0.8)
        ax.grid(True, which="both", alpha=0.4)
        ax.set_ylabel("lowest unstable K_m (N/m); 1: every K_m")
    left.plot([person.xi_m], [person.K_m], "k*", ms=12, label="the scenario's person")
    left.set_xlabel("xi_m")
    right.plot(
        [result["delay_samples"] * config["plant"]["control_period_s"] * 1000],
        [person.K_m],
        "k*",
        ms=12,
    )
    right.set_xlabel("measurement delay (ms)")
    left.legend(fontsize=7)
    fig.suptitle(f"Coupled stability, axis {AXES[axis]}, PID admittance (linearised loop)")
    fig.tight_layout()
    path = folder / "stability_map.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def multibody_loop(config: dict) -> MultibodyLoop:
    """The scenario's whole-arm loop: its plant's `multibody_parts` at the start posture and its
    PID admittance pipeline's `multibody_controller`."""
    from exoctl import sim

    require_admittance(config)
    q0 = np.asarray(config["task"]["q0"], dtype=float)
    task = exo_task(robot_of(config), config["controller"])
    J_task = np.asarray(task.certifier().task_quantities(q0)[0])[:6]
    plant = sim.Plant(plant_config(config, q0, ADMITTANCE_CUFFS))
    return MultibodyLoop(
        multibody_parts(plant),
        multibody_controller(config, J_task),
        config["plant"]["control_period_s"],
    )


def scenario_metrics(config: dict) -> dict | None:
    """What an admittance scenario's report states about its PID admittance with its person
    (the whole-arm loop): stable, the critical K_m, its ratio to the person's K_m (the stiffness
    margin) and the critical delay (samples); None when the loop is not modelled (rotational
    admittance on)."""
    g = config["controller"]
    if any(g[k] for k in ("B_rotation", "D_rotation", "M_rotation")):
        return None
    loop = multibody_loop(config)
    person = scenario_person(config)
    delay = config["plant"]["sensors"]["delay_samples"]
    k = loop.critical_stiffness(person, delay)
    critical = loop.critical_delay(person)
    return {
        "stable": loop.stable(person, delay),
        "critical_K_m_n_m": k["high"],
        "K_m_margin": None if k["high"] is None else k["high"] / person.K_m,
        "critical_delay_samples": critical,
        "delay_margin_samples": None if critical is None else critical - delay,
    }
