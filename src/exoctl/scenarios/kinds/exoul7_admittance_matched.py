"""Kind `exoul7-admittance-matched`: seed 000's dynamics at a matched design (issue 14, E3)."""

from __future__ import annotations

import html

import numpy as np

from exoctl import sim
from exoctl.design import admittance
from exoctl.errors import ConfigError
from exoctl.params import F, Field, S, V
from exoctl.scenarios.admittance_design import human_impedance, scenario_gains
from exoctl.scenarios.kinds.common import (
    ADMITTANCE_CONTROLLER,
    ADMITTANCE_CUFFS,
    ADMITTANCE_START,
    STOPPED_LEVELS,
    Kind,
    Metrics,
    exo_model_uses,
    exo_pipeline,
    exo_reach_targets,
    method_loop,
    number,
    plant_config,
    require_voluntary_human,
    robot_of,
    simulate,
)
from exoctl.scenarios.report import shown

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
        "q0": ADMITTANCE_START["q0"],
        "match": S(
            "phase-margin",
            ("phase-margin", "bandwidth"),
            doc="what the impedance filter's gain matches of the PID admittance's Fig. 4 loop",
        ),
        "gain_scales": V(
            [0.25, 0.5, 1.0, 2.0, 4.0],
            None,
            1e-3,
            1e3,
            "",
            "gain scales of the sweep, each method; 1 is the matched pair",
        ),
    },
    "controller": ADMITTANCE_CONTROLLER,
    "targets": {},
}


# ----------------------------------------------------------------------------- E3: matched design
# Kind `exoul7-admittance-matched` (data/exoul7-admittance-matched.toml): the PID admittance of
# the scenario (Eq. 16) and the impedance filter with its gain chosen so that its Fig. 4 loop has
# the same phase margin (or closed-loop bandwidth, task.match) as the PID admittance's
# (exoctl.design.admittance.match_impedance_filter), then both swept over task.gain_scales
# (PID: B_a, D_a, M_a x scale; filter: its gain x scale) on the reaching task of
# exoul7-admittance. Per point: RMS tared fused force during the moves, RMS distance of the hand
# from the user's intended path over the run.
def matched_designs(config: dict) -> dict:
    """{method: [(scale, controller gains, design report of its Fig. 4 loop)]} of the sweep, and
    the matched filter gain."""
    human, pid, c = human_impedance(config), scenario_gains(config), config["controller"]
    filter_gain = admittance.match_impedance_filter(
        human, pid, c["impedance_M"], c["impedance_B"], c["impedance_D"], config["task"]["match"]
    )
    out: dict[str, list[tuple[float, dict, dict]]] = {"pid-admittance": [], "impedance-filter": []}
    for scale in config["task"]["gain_scales"]:
        gains = dict(
            c,
            B_translation=c["B_translation"] * scale,
            D_translation=c["D_translation"] * scale,
            M_translation=c["M_translation"] * scale,
        )
        out["pid-admittance"].append(
            (
                scale,
                gains,
                admittance.loop_report(
                    method_loop(config | {"controller": gains}, "pid-admittance")
                ),
            )
        )
        g = filter_gain * scale
        gains = dict(
            c,
            impedance_M=c["impedance_M"] / g,
            impedance_B=c["impedance_B"] / g,
            impedance_D=c["impedance_D"] / g,
        )
        out["impedance-filter"].append(
            (
                scale,
                gains,
                admittance.loop_report(
                    method_loop(config | {"controller": gains}, "impedance-filter")
                ),
            )
        )
    return {"filter_gain": filter_gain, "sweep": out}


def run_matched(config: dict, progress, execute=simulate) -> dict | None:
    task = config["task"]
    robot = robot_of(config)
    dt = config["plant"]["control_period_s"]
    designs = matched_designs(config)
    runs = [(m, *point) for m, points in designs["sweep"].items() for point in points]
    moving = (np.arange(int(round((task["move_time_s"] + task["hold_s"]) / dt))) * dt) < task[
        "move_time_s"
    ]
    moving = np.tile(moving, len(task["targets_mm"]))
    logs, recorded = {}, {}
    sweep: dict[str, list[Metrics]] = {m: [] for m in designs["sweep"]}
    for n, (method, scale, gains, report) in enumerate(runs):
        plant = sim.Plant(plant_config(config, task["q0"], ADMITTANCE_CUFFS))
        target = exo_reach_targets(task, plant.site_position("human_hand_grip"), dt)
        plant.set_human_target(target)
        label = f"{method}-x{scale:g}"
        log, faults = execute(
            config,
            label,
            plant,
            exo_pipeline(robot, gains, config, method),
            len(target) * dt,
            lambda f, n=n: progress((n + f) / len(runs)),
        )
        if log is None:
            continue
        logs[label], recorded[label] = log, faults
        rows = len(log.time)
        force = np.linalg.norm(log["controller/wrench_base"][:, :3], axis=1)
        entry = {
            "gain_scale": scale,
            "phase_margin_deg": report["phase_margin_deg"],
            "bandwidth_rad_s": report["bandwidth_rad_s"],
            "stable": report["stable"],
            "force_rms_motion_n": float(np.sqrt(np.mean(force[moving[:rows]] ** 2))),
        }
        if "human/hand_position" in log:
            error = np.linalg.norm(log["human/hand_position"] - target[:rows], axis=1)
            entry["hand_tracking_rmse_m"] = float(np.sqrt(np.mean(error**2)))
        if "supervisor/level" in log:
            stopped = np.isin(log["supervisor/level"], STOPPED_LEVELS)
            entry["safe_stop_at_s"] = float(log.time[np.argmax(stopped)]) if stopped.any() else None
        sweep[method].append(entry)
    if not logs:
        return None
    metrics = {
        "match": task["match"],
        "impedance_filter_gain": designs["filter_gain"],
        "sweep": sweep,
    }
    gains = config["controller"]
    model_uses = exo_model_uses(gains)
    metrics.update(uses_plant_model=bool(model_uses), plant_model_uses=model_uses)
    return {"logs": logs, "metrics": metrics, "recorded_faults": recorded}


def matched_figures(logs: dict, metrics: dict, save, *_) -> None:
    """One Pareto figure: RMS tared force during motion against hand tracking error."""
    from exoctl.figures import pyplot as _pyplot

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 5))
    for method, points in metrics["sweep"].items():
        points = [p for p in points if "hand_tracking_rmse_m" in p]
        x = [1000 * p["hand_tracking_rmse_m"] for p in points]
        y = [p["force_rms_motion_n"] for p in points]
        line = ax.plot(x, y, "o-", label=method)[0]
        for p, xi, yi in zip(points, x, y, strict=True):
            ax.annotate(
                f"x{p['gain_scale']:g}",
                (xi, yi),
                fontsize=7,
                xytext=(3, 3),
                textcoords="offset points",
                fontweight="bold" if p["gain_scale"] == 1 else "normal",
                color=line.get_color(),
            )
    ax.set_xlabel("hand tracking error, RMS (mm)")
    ax.set_ylabel("tared fused force during motion, RMS (N)")
    ax.set_title(f"matched {metrics['match']} (x1), gain-scale sweep")
    ax.legend(loc="lower right")
    save(fig, "pareto")


def matched_section(metrics: dict) -> tuple[str, str]:
    head = (
        "<tr><th>method</th><th>gain scale</th><th>PM (deg)</th><th>bandwidth "
        "(rad/s)</th><th>force RMS in motion (N)</th><th>hand tracking RMS "
        "(mm)</th><th>safe stop at (s)</th></tr>"
    )
    rows = [
        f"<tr><td>{html.escape(m)}</td><td>{p['gain_scale']:g}</td><td>{number(p['phase_margin_deg'])}</td>"
        f"<td>{number(p['bandwidth_rad_s'])}</td><td>{p['force_rms_motion_n']:.3f}</td>"
        f"<td>{number(p.get('hand_tracking_rmse_m') and 1000 * p['hand_tracking_rmse_m'])}</td>"
        f"<td>{number(p.get('safe_stop_at_s'))}</td></tr>"
        for m, points in metrics["sweep"].items()
        for p in points
    ]
    body = (
        f"<p>Matched by {html.escape(metrics['match'])}: impedance filter gain "
        f"{metrics['impedance_filter_gain']:.4g} x 1 / (M_i s^2 + B_i s + "
        "D_i); scale 1 is the matched pair. PM and bandwidth are the design "
        f"tool's, on the Fig. 4 loop.</p><table>{head}{''.join(rows)}</table>"
    )
    return "Dynamics at matched design (issue 14, E3)", body


def matched_notes(config: dict, metrics: dict) -> list[str]:
    notes = [
        "Seed 000 claims nothing about the force during "
        "motion; this sweep only measures the trade-off."
    ]
    for method, points in metrics["sweep"].items():
        notes.append(
            f"{method}: "
            + "; ".join(
                f"x{p['gain_scale']:g} force RMS {p['force_rms_motion_n']:.3f} N, hand RMS "
                f"{number(p.get('hand_tracking_rmse_m') and 1000 * p['hand_tracking_rmse_m'])} mm"
                for p in points
            )
            + "."
        )
    return notes


# What each experiment kind adds to its run folder's report: figures(logs, metrics, save),


def check(config: dict) -> None:
    """At load: a voluntary user and at least one gain scale."""
    require_voluntary_human(config)
    if not config["task"]["gain_scales"]:
        raise ConfigError("task.gain_scales: expected at least one scale")


def key_results(config: dict, metrics: dict) -> tuple[list[str], list[tuple]]:
    """Per gain scale and method: force during motion, hand tracking, the loop's phase margin."""
    rows = []
    columns = list(metrics["sweep"])
    scales = [p["gain_scale"] for p in metrics["sweep"][columns[0]]]
    for i, scale in enumerate(scales):
        points = [metrics["sweep"][m][i] for m in columns]
        rows.append(
            (
                f"x{scale:g}: force RMS during motion",
                "N",
                [shown(p["force_rms_motion_n"]) for p in points],
                "",
                "",
            )
        )
        rows.append(
            (
                f"x{scale:g}: hand tracking RMS",
                "mm",
                [shown(p.get("hand_tracking_rmse_m"), 1000) for p in points],
                "",
                "",
            )
        )
        rows.append(
            (
                f"x{scale:g}: phase margin of the Fig. 4 loop",
                "deg",
                [shown(p["phase_margin_deg"]) for p in points],
                "",
                "",
            )
        )
    return columns, rows


KIND = Kind(
    cuffs=ADMITTANCE_CUFFS,
    name="exoul7-admittance-matched",
    schema=SCHEMA,
    run=run_matched,
    draw=matched_figures,
    figures=("pareto",),
    per_run_figures=False,
    key_results=key_results,
    paper_notes=matched_notes,
    section=matched_section,
    check=check,
)
