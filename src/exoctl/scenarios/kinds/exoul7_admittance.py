"""Kind `exoul7-admittance`: seed 000's reference generators compared on the 7-DOF EXO-UL7
(data/exoul7-admittance*.toml): a voluntary user reaches to its targets, one run per method (PID
admittance, impedance filter, position hold), and the interaction force each leaves."""

from __future__ import annotations

import numpy as np

from exoctl import sim
from exoctl.params import F, Field
from exoctl.scenarios.kinds.common import (
    ADMITTANCE_CONTROLLER,
    ADMITTANCE_CUFFS,
    ADMITTANCE_START,
    EXO_SENSORS,
    Kind,
    Metrics,
    exo_model_uses,
    exo_pipeline,
    exo_reach_targets,
    peak_of,
    plant_config,
    require_voluntary_human,
    rms_of,
    robot_of,
    simulate,
)
from exoctl.scenarios.report import RUN_FIGURES, cell, run_figures, verdict_of

SCHEMA = {
    "task": {
        "targets_mm": Field(
            "points",
            [[80.0, 40.0, 60.0], [0.0, 0.0, 0.0]],
            "mm",
            "the user's intended hand targets, from its start",
        ),
        "move_time_s": F(2.0, 0.1, 60.0, "s", "minimum-jerk move to each target"),
        "hold_s": F(1.0, 0.0, 60.0, "s", "hold at each target"),
        **ADMITTANCE_START,
    },
    "controller": ADMITTANCE_CONTROLLER,
    "targets": {},
}


def run_exoul7_admittance(config: dict, progress, execute=simulate) -> dict | None:
    task, gains = config["task"], config["controller"]
    robot = robot_of(config)
    dt = config["plant"]["control_period_s"]
    logs, recorded = {}, {}
    metrics: Metrics = {"interaction_force_rms_n": {}, "interaction_force_max_n": {}}
    methods = task["methods"]
    for index, method in enumerate(methods):
        plant = sim.Plant(plant_config(config, task["q0"], ADMITTANCE_CUFFS))
        target = exo_reach_targets(task, plant.site_position("human_hand_grip"), dt)
        plant.set_human_target(target)
        controller = exo_pipeline(robot, gains, config, method)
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
        metrics.setdefault("fused_torque_rms_nm", {})[method] = rms_of(fused_torque)
        task_error = np.linalg.norm(log["controller/task_error"][:, :3], axis=1)
        metrics.setdefault("task_position_error_max_m", {})[method] = peak_of(task_error)
        metrics.setdefault("task_position_error_rms_m", {})[method] = rms_of(task_error)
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


def coupled_stability(config: dict) -> dict:
    """A run of the PID admittance (the whole-arm loop's controller): the linearised whole-arm
    loop of these gains with this person (exoctl design stability); the report states its
    margins, a study can take them as metrics."""
    if "pid-admittance" not in config["task"].get("methods", []):
        return {}
    from exoctl.scenarios import stability

    return {"coupled_stability": stability.scenario_metrics(config)}


def draw(logs, metrics, save, config, reference_path) -> None:
    run_figures(logs, save, reference_path, hand=True)


def key_results(config: dict, metrics: dict) -> tuple[list[str], list[tuple]]:
    """The methods side by side: interaction forces, tracking and the coupled loop's margins."""
    rows = []
    rms, peak = metrics["interaction_force_rms_n"], metrics["interaction_force_max_n"]
    columns = list(rms)
    for sensor in next(iter(rms.values()), {}):
        values = [rms[m][sensor] for m in columns]
        # Seed 000 makes no claim about force during motion (no experiments section).
        claim, verdict = "no claim (seed 000)", ""
        rows.append(
            (
                f"RMS interaction force, {sensor}",
                "N",
                [cell(v) for v in values],
                claim,
                verdict,
            )
        )
    for sensor in next(iter(peak.values()), {}):
        rows.append(
            (
                f"peak interaction force, {sensor}",
                "N",
                [cell(peak[m][sensor]) for m in columns],
                "",
                "",
            )
        )
    for key, quantity in (
        ("hand_tracking_rmse_m", "hand RMS error to the user's target"),
        ("position_rmse_m", "end effector RMS error to the hand"),
    ):
        if key in metrics:
            rows.append(
                (
                    quantity,
                    "mm",
                    [cell(metrics[key][m], 1000) if m in metrics[key] else "-" for m in columns],
                    "",
                    "",
                )
            )
    stability = metrics.get("coupled_stability")
    if stability and "pid-admittance" in columns:
        from exoctl.design.stability import critical_text

        person = config["plant"]["human"]["K_m"]

        def pid_only(value):
            return [value if m == "pid-admittance" else "-" for m in columns]

        k = stability["critical_K_m_n_m"]
        rows.append(
            (
                "critical human stiffness K_m (linearised whole-arm loop)",
                "N/m",
                pid_only(critical_text(k, stability["stable"], cell)),
                f"above this person's {cell(person)}",
                verdict_of(stability["stable"]),
            )
        )
        d = stability["critical_delay_samples"]
        rows.append(
            (
                "measurement delay at which the loop turns unstable",
                "samples",
                pid_only(str(d) if d is not None else "none up to 200"),
                "",
                "",
            )
        )
    return columns, rows


def paper_notes(config: dict, metrics: dict) -> list[str]:
    """Each cuff's force with PID admittance against the other methods (seed 000 claims none)."""
    notes = []
    rms = metrics["interaction_force_rms_n"]
    if "pid-admittance" in rms:
        for sensor in rms["pid-admittance"]:
            others = {m: v[sensor] for m, v in rms.items() if m != "pid-admittance"}
            notes.append(
                f"{sensor}: RMS interaction force with PID admittance "
                f"{rms['pid-admittance'][sensor]:.3f} N; "
                + ", ".join(f"{m} {v:.3f} N" for m, v in others.items())
                + " (seed 000 makes no claim about these forces)."
            )
    return notes


KIND = Kind(
    cuffs=ADMITTANCE_CUFFS,
    name="exoul7-admittance",
    schema=SCHEMA,
    run=run_exoul7_admittance,
    draw=draw,
    figures=RUN_FIGURES,
    key_results=key_results,
    paper_notes=paper_notes,
    check=require_voluntary_human,
    extra_metrics=coupled_stability,
    on_device=True,
)
