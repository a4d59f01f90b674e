"""Kind `exoul7-admittance-tuning`: seed 000's tuning rule (issue 14, E4)."""

from __future__ import annotations

import html

import numpy as np

from exoctl import sim
from exoctl.design import admittance
from exoctl.params import F, Field, V
from exoctl.scenarios.admittance_design import human_impedance
from exoctl.scenarios.kinds.common import (
    ADMITTANCE_CONTROLLER,
    ADMITTANCE_CUFFS,
    ADMITTANCE_START,
    STOPPED_LEVELS,
    Kind,
    exo_model_uses,
    exo_pipeline,
    number,
    plant_config,
    require_voluntary_human,
    robot_of,
    simulate,
)
from exoctl.scenarios.report import cell, shown

SCHEMA = {
    "task": {
        "offset_mm": V(
            [20.0, 0.0, 0.0],
            3,
            -200.0,
            200.0,
            "mm",
            "step of the user's intended hand position",
        ),
        "rules": Field(
            "strs",
            ["yu2011", "ziegler-nichols", "cohen-coon"],
            doc="tuning rules of the PID admittance (exoctl.design.admittance.RULES)",
            choices=("yu2011", "ziegler-nichols", "cohen-coon"),
        ),
        "km_readings": Field(
            "strs",
            ["stiffness", "admittance"],
            doc="K_m of the rules: the arm's stiffness f/x, or the gain of the low-pass "
            "form seed 000 writes (here the arm's admittance x/f = 1 / stiffness)",
            choices=("stiffness", "admittance"),
        ),
        "tau_m_s": F(
            None,
            1e-5,
            10.0,
            "s",
            "dead time of the Ziegler-Nichols and Cohen-Coon rules; unset: "
            "the apparent dead time of the human's step response (reaction-curve tangent) [E]",
        ),
        "hold_settling_times": F(
            5.0, 0.1, 100.0, "", "run length in the design tool's settling times"
        ),
        "hold_max_s": F(90.0, 1.0, 600.0, "s", "longest run of a stable design"),
        "unstable_hold_s": F(
            30.0, 0.5, 600.0, "s", "run length of a design the tool finds unstable"
        ),
        "window_s": F(
            2.0, 0.01, 600.0, "s", "end of a run whose mean is the simulated final value"
        ),
        "q0": ADMITTANCE_START["q0"],
    },
    "controller": ADMITTANCE_CONTROLLER,
    "targets": {},
}

K_M_READINGS = SCHEMA["task"]["km_readings"].choices


# ----------------------------------------------------------------------------- E4: the tuning rule
# Kind `exoul7-admittance-tuning` (data/exoul7-admittance-tuning.toml): the PID admittance tuned by
# each rule of exoctl.design.admittance.RULES from the human impedance, under each reading of the
# K_m of Eq. (16): "stiffness", the arm's f/x (135 N/m), or "admittance", the gain of the low-pass
# form K_m / (T_m^2 s^2 + 2 xi_m T_m s + 1) the paper writes, which with T_m = sqrt(M/K) and
# xi_m = B / (2 sqrt(K M)) is the arm's x/f, 1/K. The simulated arm is the same in both. Each
# design runs twice from rest: once with the user's intended point stepped by task.offset_mm and
# once without; their difference (the loop is linear in the offset) is the simulated x_d / r step,
# free of the forces the offset does not cause.
def reading_human(config: dict, reading: str) -> admittance.HumanImpedance:
    """The human impedance a rule's designer uses under one reading of K_m, with tau_m."""
    h = human_impedance(config)
    tau = config["task"]["tau_m_s"] or admittance.apparent_dead_time(h)
    K = h.K_m if reading == "stiffness" else 1.0 / h.K_m
    return admittance.HumanImpedance(K, h.T_m, h.xi_m, tau)


def step_metrics(t: np.ndarray, y: np.ndarray, window_s: float) -> dict:
    """Overshoot (% of the final value) and 2 % settling time of a simulated step response y(t),
    the final value being its mean over the last window_s (control.step_info's definitions); the
    settling time is None unless y stayed in the band for that whole window."""
    final = float(y[t >= t[-1] - window_s + 1e-9].mean())
    outside = np.nonzero(np.abs(y - final) > 0.02 * abs(final))[0]
    settled = (
        float(t[outside[-1] + 1] - t[0])
        if len(outside) and outside[-1] < len(t) - 1
        else (0.0 if not len(outside) else None)
    )
    if settled is not None and settled > t[-1] - t[0] - window_s:
        settled = None
    return {
        "final_value": final,
        "overshoot_percent": float(max(0.0, (y.max() - final) / final * 100)),
        "settling_time_s": settled,
    }


def _design_view(report: dict) -> dict:
    return {
        "phase_margin_deg": report["phase_margin_deg"],
        "gain_crossover_rad_s": report["gain_crossover_rad_s"],
        "stable": report["stable"],
        "overshoot_percent": report["step"]["overshoot_percent"],
        "settling_time_s": report["step"]["settling_time_s"],
    }


def run_tuning(config: dict, progress, execute=simulate) -> dict | None:
    task, gains = config["task"], config["controller"]
    robot = robot_of(config)
    dt = config["plant"]["control_period_s"]
    offset = np.array(task["offset_mm"]) / 1000.0
    plant_human = human_impedance(config)
    designs = [(rule, reading) for rule in task["rules"] for reading in task["km_readings"]]
    logs, recorded, results = {}, {}, {}
    for n, (rule, reading) in enumerate(designs):
        human = reading_human(config, reading)
        tuned = admittance.tune(human, rule)
        design = _design_view(admittance.frequency_report(human, tuned))
        settling = design["settling_time_s"] if design["stable"] else None
        hold = (
            min(task["hold_settling_times"] * settling, task["hold_max_s"])
            if settling
            else task["unstable_hold_s"]
        )
        steps = int(round(hold / dt))
        run_gains = dict(
            gains, B_translation=tuned.B_a, D_translation=tuned.D_a, M_translation=tuned.M_a
        )
        label = f"{rule}-{reading}"
        pair = {}
        for k, step in enumerate((offset, np.zeros(3))):
            plant = sim.Plant(plant_config(config, task["q0"], ADMITTANCE_CUFFS))
            plant.set_human_target(
                np.tile(plant.site_position("human_hand_grip") + step, (steps, 1))
            )
            name = label if k == 0 else f"{label}-rest"
            log, faults = execute(
                config,
                name,
                plant,
                exo_pipeline(robot, run_gains, config, "pid-admittance"),
                steps * dt,
                lambda f, i=2 * n + k: progress((i + f) / (2 * len(designs))),
            )
            if log is None:
                return None
            logs[name], recorded[name], pair[k] = log, faults, log
        entry = {
            "tau_m_s": human.tau_m,
            "K_m_used": human.K_m,
            "B_a": tuned.B_a,
            "D_a": tuned.D_a,
            "M_a": tuned.M_a,
            "hold_s": hold,
            "design": design,
            # The same gains in the loop with the simulated arm's own stiffness.
            "design_on_the_simulated_arm": _design_view(
                admittance.frequency_report(plant_human, tuned)
            ),
        }
        # A design that drives the device out of its limits ends in the supervisor's safe stop.
        stops = []
        for log in pair.values():
            stopped = (
                np.isin(log["supervisor/level"], STOPPED_LEVELS)
                if "supervisor/level" in log
                else np.zeros(len(log.time), bool)
            )
            if np.any(stopped):
                stops.append(float(log.time[np.argmax(stopped)]))
        entry["safe_stop_at_s"] = min(stops) if stops else None
        entry["peak_fused_force_n"] = float(
            np.linalg.norm(pair[0]["controller/wrench_base"][:, :3], axis=1).max()
        )
        if not stops:  # the step response exists only while both runs stayed under control
            direction = offset / np.linalg.norm(offset)
            y = (
                pair[0]["controller/x_desired"][:, :3] - pair[1]["controller/x_desired"][:, :3]
            ) @ direction
            entry["simulated"] = step_metrics(
                pair[0].time, y / np.linalg.norm(offset), task["window_s"]
            )
        else:
            entry["simulated"] = None
        results[label] = entry
    metrics = {
        "offset_mm": task["offset_mm"],
        "tau_m_s": reading_human(config, "stiffness").tau_m,
        "human": {"K_m": plant_human.K_m, "T_m": plant_human.T_m, "xi_m": plant_human.xi_m},
        "designs": results,
    }
    model_uses = exo_model_uses(gains)
    metrics.update(uses_plant_model=bool(model_uses), plant_model_uses=model_uses)
    return {"logs": logs, "metrics": metrics, "recorded_faults": recorded}


def tuning_figures(logs: dict, metrics: dict, save, *_) -> None:
    """Simulated x_d / r of each design (offset run minus rest run, along the offset) with the
    design tool's step response of the same gains and the designer's K_m."""
    import control

    from exoctl.figures import pyplot as _pyplot

    plt = _pyplot()
    offset = np.array(metrics["offset_mm"]) / 1000.0
    direction = offset / np.linalg.norm(offset)
    labels = list(metrics["designs"])
    fig, axes = plt.subplots(len(labels), 1, figsize=(9, 2.6 * len(labels)), squeeze=False)
    for ax, label in zip(axes[:, 0], labels, strict=True):
        entry = metrics["designs"][label]
        moved, rest = logs.get(label), logs.get(f"{label}-rest")
        if moved is None or rest is None:
            continue
        n = min(len(moved.time), len(rest.time))
        delta = (
            moved["controller/x_desired"][:n, :3] - rest["controller/x_desired"][:n, :3]
        ) @ direction
        ax.plot(moved.time[:n], delta / np.linalg.norm(offset), label="simulated")
        if entry["design"]["stable"]:
            human = admittance.HumanImpedance(
                entry["K_m_used"], metrics["human"]["T_m"], metrics["human"]["xi_m"]
            )
            gains = admittance.AdmittanceGains(
                label, 0, 0, 0, entry["B_a"], entry["D_a"], entry["M_a"]
            )
            response = control.step_response(
                admittance.loop(human, gains)["position"], T=moved.time[:n]
            )
            ax.plot(response.time, np.squeeze(response.outputs), "--", label="design tool")
        if entry["safe_stop_at_s"] is not None:
            ax.axvline(entry["safe_stop_at_s"], color="r", lw=0.8, label="safe stop")
        ax.set_ylabel("x_d / r along the offset")
        ax.set_title(label)
        ax.legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("t (s)")
    save(fig, "tuning_steps")


def tuning_section(metrics: dict) -> tuple[str, str]:
    """(title, HTML): per design, the design tool's numbers beside the simulated ones."""
    head = (
        "<tr><th>rule / K_m reading</th><th>K_m used</th><th>B_a, D_a, M_a</th>"
        "<th>design: PM (deg)</th><th>design: overshoot (%)</th><th>design: settling (s)</th>"
        "<th>PM on the simulated arm (deg)</th><th>simulated: overshoot (%)</th>"
        "<th>simulated: settling (s)</th><th>safe stop at (s)</th></tr>"
    )
    rows = []
    for label, e in metrics["designs"].items():
        d, a, s = e["design"], e["design_on_the_simulated_arm"], e["simulated"] or {}
        rows.append(
            f"<tr><td>{html.escape(label)}</td><td>{e['K_m_used']:.4g}</td>"
            f"<td>{e['B_a']:.3g}, {e['D_a']:.3g}, {e['M_a']:.3g}</td>"
            f"<td>{number(d['phase_margin_deg'])}</td>"
            f"<td>{number(d['overshoot_percent'] if d['stable'] else None)}</td>"
            f"<td>{number(d['settling_time_s'] if d['stable'] else None)}</td>"
            f"<td>{number(a['phase_margin_deg'])}{'' if a['stable'] else ' (unstable)'}</td>"
            f"<td>{number(s.get('overshoot_percent'))}</td><td>{number(s.get('settling_time_s'))}</td>"
            f"<td>{number(e['safe_stop_at_s'])}</td></tr>"
        )
    body = (
        "<p>Dead time of the Ziegler-Nichols and Cohen-Coon rules: tau_m "
        f"= {metrics['tau_m_s'] * 1000:.2f} ms. Design values are the "
        "design tool's (python-control) on the designer's loop; '-' where "
        f"it has none (unstable).</p><table>{head}{''.join(rows)}</table>"
    )
    return "Tuning rule (issue 14, E4)", body


def tuning_notes(config: dict, metrics: dict) -> list[str]:
    """Which reading of K_m the simulation supports, and how each rule fared, with numbers."""
    notes = []
    for label, e in metrics["designs"].items():
        d, s = e["design"], e["simulated"]
        text = f"{label}: design PM {number(d['phase_margin_deg'])} deg" + (
            f", overshoot {d['overshoot_percent']:.3g} %, settling {d['settling_time_s']:.3g} s"
            if d["stable"]
            else " (unstable)"
        )
        if s is not None:
            text += (
                f"; simulated overshoot {s['overshoot_percent']:.3g} %, settling "
                f"{number(s['settling_time_s'])} s"
            )
        else:
            text += (
                f"; simulated: the supervisor stopped it at {e['safe_stop_at_s']:.3g} s "
                f"(peak fused force {e['peak_fused_force_n']:.3g} N)"
            )
        notes.append(text + ".")
    return notes


def key_results(config: dict, metrics: dict) -> tuple[list[str], list[tuple]]:
    """Per design: the design tool's numbers beside the simulated ones."""
    rows = []
    columns = list(metrics["designs"])
    designs = [metrics["designs"][c] for c in columns]
    rows.append(
        (
            "design: phase margin",
            "deg",
            [shown(d["design"]["phase_margin_deg"]) for d in designs],
            "",
            "",
        )
    )
    rows.append(
        (
            "phase margin on the simulated arm",
            "deg",
            [shown(d["design_on_the_simulated_arm"]["phase_margin_deg"]) for d in designs],
            "",
            "",
        )
    )
    for key, unit in (("overshoot_percent", "%"), ("settling_time_s", "s")):
        rows.append(
            (
                f"design: {key.rsplit('_', 1)[0].replace('_', ' ')}",
                unit,
                [shown(d["design"][key]) if d["design"]["stable"] else "unstable" for d in designs],
                "",
                "",
            )
        )
        rows.append(
            (
                f"simulated: {key.rsplit('_', 1)[0].replace('_', ' ')}",
                unit,
                [shown(d["simulated"][key]) if d["simulated"] else "-" for d in designs],
                "",
                "",
            )
        )
    rows.append(("safe stop at", "s", [cell(d["safe_stop_at_s"]) for d in designs], "", ""))
    return columns, rows


KIND = Kind(
    cuffs=ADMITTANCE_CUFFS,
    name="exoul7-admittance-tuning",
    schema=SCHEMA,
    run=run_tuning,
    draw=tuning_figures,
    figures=("tuning_steps",),
    per_run_figures=False,
    key_results=key_results,
    paper_notes=tuning_notes,
    section=tuning_section,
    check=require_voluntary_human,
)
