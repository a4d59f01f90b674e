"""Seed 000's admittance claims as experiments (issue 14): kind `exoul7-admittance-steady`.

E1 (steady state, data/exoul7-admittance-steady.toml) and E2 (small offsets,
data/exoul7-admittance-offsets.toml) are one experiment with different offsets: from rest, the
user's intended hand position moves by a held offset (minimum jerk), then stays there for
`task.hold_settling_times` designed settling times of the PID admittance's Fig. 4 loop
(`exoctl.design.admittance.settling_time` with the scenario's B_a, D_a, M_a and the plant's
K_m, T_m, xi_m). Over the last `task.window_s` of each hold, per method and offset: the tared
fused force f_d (what the reference generator sees), each cuff's tared force, and the distance of
the user's hand from where it intends to be. Seed 000 Sec. III expects f_d -> 0 with the PID
admittance and f_d -> D_i K_m / (D_i + K_m) x offset with the impedance filter; the linear loop's
value (python-control's DC gain of f_d / r of the Fig. 4 loop with each reference generator)
stands next to each measured one.
"""

from __future__ import annotations

import html

import numpy as np

from exoctl import models, sim
from exoctl.design import admittance
from exoctl.params import KINDS
from exoctl.safety.faults import LEVELS
from exoctl.scenarios.admittance_design import (
    designed_settling_time_s,
    hold_s,
    human_impedance,
    scenario_gains,
)
from exoctl.scenarios.runners import (
    EXO_SENSORS,
    exo_model_uses,
    exo_pipeline,
    plant_config,
    simulate,
)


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


def steady_window(log, window_s: float) -> np.ndarray:
    """Rows of the last window_s of a run."""
    return log.time >= log.time[-1] - window_s + 1e-9


def steady_state(log, offset_m: np.ndarray, direction: np.ndarray, window_s: float) -> dict:
    """Means over the last window_s of one hold; forces are the norms of the mean vectors (sensor
    noise averages out instead of adding a bias to a mean of norms). `direction`: the unit vector
    the fused force is projected on (the offsets' common direction, so a 0 mm hold has one too)."""
    w = steady_window(log, window_s)
    fused = log["controller/wrench_base"][w, :3].mean(axis=0)
    cuffs = {
        s: float(np.linalg.norm(log[f"sensors/{s}/wrench_measured"][w, :3].mean(axis=0)))
        for s in EXO_SENSORS
    }
    out = {
        "offset_m": float(np.linalg.norm(offset_m)),
        "fused_force_n": float(np.linalg.norm(fused)),
        "fused_force_along_offset_n": float(fused @ direction),
        "cuff_force_n": cuffs,
        # What the sum can lose: cuff forces that cancel in f_0 = sum w_i f_i.
        "cuff_force_cancelled_n": float(sum(cuffs.values()) - np.linalg.norm(fused)),
        "device_reference_displacement_m": float(
            np.linalg.norm(
                log["controller/x_desired"][w, :3].mean(axis=0) - log["controller/x_desired"][0, :3]
            )
        ),
    }
    if "human/hand_position" in log:  # a simulation's truth; a device does not know it
        out["hand_to_intended_m"] = float(
            np.linalg.norm((log["human/target"][w] - log["human/hand_position"][w]).mean(axis=0))
        )
        out["muscle_force_n"] = float(np.linalg.norm(log["human/muscle_force"][w].mean(axis=0)))
    return out


def offset_slope(points: list[tuple[float, float]]) -> dict | None:
    """Least-squares line force = slope x offset + intercept through (offset m, force N) points;
    None with fewer than two distinct offsets."""
    x = np.array([p[0] for p in points])
    y = np.array([p[1] for p in points])
    if len(np.unique(x)) < 2:
        return None
    slope, intercept = np.polyfit(x, y, 1)
    return {"slope_n_per_m": float(slope), "intercept_n": float(intercept)}


def run_label(method: str, index: int) -> str:
    return f"{method}-{index}"


def run_steady(config: dict, progress, execute=simulate) -> dict | None:
    task, gains = config["task"], config["controller"]
    robot = models.load("exo-ul7")
    dt = config["plant"]["control_period_s"]
    settling = designed_settling_time_s(config)
    hold = hold_s(config)
    offsets = [np.array(p) / 1000.0 for p in task["offsets_mm"]]
    largest = max(offsets, key=np.linalg.norm)
    direction = largest / np.linalg.norm(largest)  # check_consistency: not all zero
    steps = int(round((task["move_time_s"] + hold) / dt))
    runs = [(m, i) for m in task["methods"] for i in range(len(offsets))]
    logs, recorded, steady = {}, {}, {m: [] for m in task["methods"]}
    for n, (method, i) in enumerate(runs):
        plant = sim.Plant(plant_config(config, "exo-ul7", task["q0"]))
        hand = plant.site_position("human_hand_grip")
        target, _ = sim.minimum_jerk(
            hand, hand + offsets[i], task["move_time_s"], np.arange(steps) * dt
        )
        plant.set_human_target(target)
        label = run_label(method, i)
        log, faults = execute(
            config,
            label,
            plant,
            exo_pipeline(robot, gains, dt, method),
            steps * dt,
            lambda f, n=n: progress((n + f) / len(runs)),
        )
        if log is None:
            continue
        logs[label], recorded[label] = log, faults
        predicted = admittance.steady_force_per_offset(method_loop(config, method))
        entry = {
            "offset_mm": task["offsets_mm"][i],
            **steady_state(log, offsets[i], direction, task["window_s"]),
        }
        entry["predicted_fused_force_n"] = predicted * entry["offset_m"]
        steady[method].append(entry)
    if not logs:
        return None
    slopes = {}
    for method, entries in steady.items():
        predicted = admittance.steady_force_per_offset(method_loop(config, method))
        fit = offset_slope([(e["offset_m"], e["fused_force_along_offset_n"]) for e in entries])
        slopes[method] = {
            "predicted_n_per_m": predicted,
            **(fit or {"slope_n_per_m": None, "intercept_n": None}),
        }
    metrics = {
        "designed_settling_time_s": settling,
        "hold_s": hold,
        "window_s": task["window_s"],
        "steady": steady,
        "offset_slope": slopes,
    }
    model_uses = exo_model_uses(gains)
    metrics.update(uses_plant_model=bool(model_uses), plant_model_uses=model_uses)
    return {"logs": logs, "metrics": metrics, "recorded_faults": recorded}


# ----------------------------------------------------------------------------- report
def steady_figures(logs: dict, metrics: dict, save) -> None:
    """E1: fused and per-cuff force and the hand's distance from its intended point against time
    (first offset of each method); E2: steady force along the offset against the offset, with the
    linear loop's line."""
    from exoctl.figures import pyplot as _pyplot

    plt = _pyplot()
    window_s = metrics["window_s"]
    methods = list(metrics["steady"])
    fig, axes = plt.subplots(len(methods), 2, figsize=(11, 3.2 * len(methods)), squeeze=False)
    for row, method in enumerate(methods):
        log = logs.get(run_label(method, 0))
        if log is None:
            continue
        t = log.time
        ax = axes[row][0]
        ax.plot(
            t,
            np.linalg.norm(log["controller/wrench_base"][:, :3], axis=1),
            "k",
            label="fused |f_d|",
        )
        for s in EXO_SENSORS:
            ax.plot(
                t,
                np.linalg.norm(log[f"sensors/{s}/wrench_measured"][:, :3], axis=1),
                lw=0.7,
                label=s,
            )
        ax.axvspan(t[-1] - window_s, t[-1], color="0.9")
        ax.set_ylabel("tared force (N)")
        ax.set_title(f"{method}: forces")
        ax.legend(fontsize=7, loc="upper right")
        ax = axes[row][1]
        if "human/hand_position" in log:
            ax.plot(
                t, 1000 * np.linalg.norm(log["human/target"] - log["human/hand_position"], axis=1)
            )
        ax.axvspan(t[-1] - window_s, t[-1], color="0.9")
        ax.set_ylabel("hand to intended (mm)")
        ax.set_title(f"{method}: the user's hand")
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    save(fig, "steady_state")

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for method, entries in metrics["steady"].items():
        x = np.array([e["offset_m"] for e in entries]) * 1000
        y = np.array([e["fused_force_along_offset_n"] for e in entries])
        line = ax.plot(x, y, "o", label=f"{method} (simulated)")[0]
        grid = np.linspace(0, max(x.max(), 1e-3), 20)
        ax.plot(
            grid,
            metrics["offset_slope"][method]["predicted_n_per_m"] * grid / 1000,
            "--",
            color=line.get_color(),
            label=f"{method} (linear Fig. 4 loop)",
        )
    ax.set_xlabel("held offset, intended - start (mm)")
    ax.set_ylabel("steady fused force along the offset (N)")
    ax.set_title("steady force against offset")
    ax.legend(fontsize=7, loc="upper left")
    save(fig, "offset_slope")


def steady_section(metrics: dict) -> tuple[str, str]:
    """(title, HTML) of the report's section: the steady values per method and offset."""
    head = (
        "<tr><th>method</th><th>offset (mm)</th><th>fused |f_d| (N)</th><th>predicted (N)</th>"
        + "".join(f"<th>{s} (N)</th>" for s in EXO_SENSORS)
        + "<th>cancelled in the sum (N)</th><th>hand to intended (mm)</th><th>muscle force "
        "(N)</th></tr>"
    )
    rows = []
    for method, entries in metrics["steady"].items():
        for e in entries:
            hand = e.get("hand_to_intended_m")
            human = (
                "<td>-</td><td>-</td>"
                if hand is None
                else f"<td>{hand * 1000:.1f}</td><td>{e['muscle_force_n']:.3f}</td>"
            )
            rows.append(
                f"<tr><td>{html.escape(method)}</td><td>{e['offset_m'] * 1000:.1f}</td>"
                f"<td>{e['fused_force_n']:.3f}</td><td>{e['predicted_fused_force_n']:.3f}</td>"
                + "".join(f"<td>{e['cuff_force_n'][s]:.3f}</td>" for s in EXO_SENSORS)
                + f"<td>{e['cuff_force_cancelled_n']:.3f}</td>{human}</tr>"
            )
    slopes = "".join(
        f"<tr><td>{html.escape(m)}</td><td>{_number(s['slope_n_per_m'])}</td><td>{s['predicted_n_per_m']:.4g}</td>"
        f"<td>{_number(s['intercept_n'])}</td></tr>"
        for m, s in metrics["offset_slope"].items()
    )
    body = (
        f"<p>Each hold lasts {metrics['hold_s']:.3g} s = task.hold_settling_times x the designed "
        f"settling time {metrics['designed_settling_time_s']:.3g} s; values are means over its "
        f"last {metrics['window_s']:g} s.</p><table>{head}{''.join(rows)}</table><h3>Steady "
        "force against offset</h3><table><tr><th>method</th><th>fitted slope "
        f"(N/m)</th><th>linear loop (N/m)</th><th>intercept (N)</th></tr>{slopes}</table>"
    )
    return "Steady state (issue 14, E1 / E2)", body


def _number(value):
    return "-" if value is None else f"{value:.4g}"


def steady_notes(config: dict, metrics: dict) -> list[str]:
    """The paper's expectation next to the measured steady state, and what the fusion cannot see."""
    notes = []
    for method, entries in metrics["steady"].items():
        for e in entries:
            text = (
                f"{method}, offset {e['offset_m'] * 1000:.1f} mm: fused "
                f"|f_d| = {e['fused_force_n']:.3f} N (linear Fig. 4 "
                f"loop: {e['predicted_fused_force_n']:.3f} N); cuffs "
                + " / ".join(f"{e['cuff_force_n'][s]:.3f}" for s in EXO_SENSORS)
                + " N"
            )
            if "hand_to_intended_m" in e:
                text += (
                    f"; the hand is {e['hand_to_intended_m'] * 1000:.1f} mm from its intended point"
                )
            notes.append(text + ".")
    w = config["controller"]["force_weights"]
    notes.append(
        f"The fusion f_0 = sum w_i f_i (w = {w}) observes only the net force on the "
        "device: cuff forces that cancel in the sum (the 'cancelled' column) and the "
        "user's own effort balanced inside the arm (muscle force against its joints' "
        "passive stiffness and weight, leaving the hand away from its intended point) are "
        "invisible to it, so f_d -> 0 does not mean the user is where it intends to be."
    )
    return notes


# ----------------------------------------------------------------------------- E4: the tuning rule
# Kind `exoul7-admittance-tuning` (data/exoul7-admittance-tuning.toml): the PID admittance tuned by
# each rule of exoctl.design.admittance.RULES from the human impedance, under each reading of the
# K_m of Eq. (16): "stiffness", the arm's f/x (135 N/m), or "admittance", the gain of the low-pass
# form K_m / (T_m^2 s^2 + 2 xi_m T_m s + 1) the paper writes, which with T_m = sqrt(M/K) and
# xi_m = B / (2 sqrt(K M)) is the arm's x/f, 1/K. The simulated arm is the same in both. Each
# design runs twice from rest: once with the user's intended point stepped by task.offset_mm and
# once without; their difference (the loop is linear in the offset) is the simulated x_d / r step,
# free of the forces the offset does not cause.
K_M_READINGS = KINDS["exoul7-admittance-tuning"]["task"]["km_readings"].choices
STOPPED_LEVELS = [
    LEVELS.index("safe_stop"),
    LEVELS.index("emergency_stop"),
]  # supervisor/level codes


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
    robot = models.load("exo-ul7")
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
            plant = sim.Plant(plant_config(config, "exo-ul7", task["q0"]))
            plant.set_human_target(
                np.tile(plant.site_position("human_hand_grip") + step, (steps, 1))
            )
            name = label if k == 0 else f"{label}-rest"
            log, faults = execute(
                config,
                name,
                plant,
                exo_pipeline(robot, run_gains, dt, "pid-admittance"),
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
                else []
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


def tuning_figures(logs: dict, metrics: dict, save) -> None:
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
            f"<td>{_number(d['phase_margin_deg'])}</td>"
            f"<td>{_number(d['overshoot_percent'] if d['stable'] else None)}</td>"
            f"<td>{_number(d['settling_time_s'] if d['stable'] else None)}</td>"
            f"<td>{_number(a['phase_margin_deg'])}{'' if a['stable'] else ' (unstable)'}</td>"
            f"<td>{_number(s.get('overshoot_percent'))}</td><td>{_number(s.get('settling_time_s'))}</td>"
            f"<td>{_number(e['safe_stop_at_s'])}</td></tr>"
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
        text = f"{label}: design PM {_number(d['phase_margin_deg'])} deg" + (
            f", overshoot {d['overshoot_percent']:.3g} %, settling {d['settling_time_s']:.3g} s"
            if d["stable"]
            else " (unstable)"
        )
        if s is not None:
            text += (
                f"; simulated overshoot {s['overshoot_percent']:.3g} %, settling "
                f"{_number(s['settling_time_s'])} s"
            )
        else:
            text += (
                f"; simulated: the supervisor stopped it at {e['safe_stop_at_s']:.3g} s "
                f"(peak fused force {e['peak_fused_force_n']:.3g} N)"
            )
        notes.append(text + ".")
    return notes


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
    out = {"pid-admittance": [], "impedance-filter": []}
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
    from exoctl.scenarios.runners import exo_reach_targets

    task = config["task"]
    robot = models.load("exo-ul7")
    dt = config["plant"]["control_period_s"]
    designs = matched_designs(config)
    runs = [(m, *point) for m, points in designs["sweep"].items() for point in points]
    moving = (np.arange(int(round((task["move_time_s"] + task["hold_s"]) / dt))) * dt) < task[
        "move_time_s"
    ]
    moving = np.tile(moving, len(task["targets_mm"]))
    logs, recorded, sweep = {}, {}, {m: [] for m in designs["sweep"]}
    for n, (method, scale, gains, report) in enumerate(runs):
        plant = sim.Plant(plant_config(config, "exo-ul7", task["q0"]))
        target = exo_reach_targets(task, plant.site_position("human_hand_grip"), dt)
        plant.set_human_target(target)
        label = f"{method}-x{scale:g}"
        log, faults = execute(
            config,
            label,
            plant,
            exo_pipeline(robot, gains, dt, method),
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


def matched_figures(logs: dict, metrics: dict, save) -> None:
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
        f"<tr><td>{html.escape(m)}</td><td>{p['gain_scale']:g}</td><td>{_number(p['phase_margin_deg'])}</td>"
        f"<td>{_number(p['bandwidth_rad_s'])}</td><td>{p['force_rms_motion_n']:.3f}</td>"
        f"<td>{_number(p.get('hand_tracking_rmse_m') and 1000 * p['hand_tracking_rmse_m'])}</td>"
        f"<td>{_number(p.get('safe_stop_at_s'))}</td></tr>"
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
                f"{_number(p.get('hand_tracking_rmse_m') and 1000 * p['hand_tracking_rmse_m'])} mm"
                for p in points
            )
            + "."
        )
    return notes


# What each experiment kind adds to its run folder's report: figures(logs, metrics, save),
# section(metrics) -> (title, HTML body), notes(config, metrics) -> list of lines.
REPORTS = {
    "exoul7-admittance-steady": (steady_figures, steady_section, steady_notes),
    "exoul7-admittance-tuning": (tuning_figures, tuning_section, tuning_notes),
    "exoul7-admittance-matched": (matched_figures, matched_section, matched_notes),
}


# ----------------------------------------------------------------------------- key results
def key_results(kind: str, metrics: dict, value) -> tuple[list[str], list[tuple]]:
    """The report's key-results table of an experiment kind, as exoctl.scenarios.report.key_results
    has it: (columns, rows of (quantity, unit, values, target, verdict)); `value` formats a number
    (and a scale). The paper's expectations are stated as targets; no verdict is computed."""

    def show(x, scale=1.0):
        return "-" if x is None else value(x, scale)

    rows = []
    if kind == "exoul7-admittance-steady":
        columns = list(metrics["steady"])
        offsets = [e["offset_m"] for e in metrics["steady"][columns[0]]]
        for i, offset in enumerate(offsets):
            entries = [metrics["steady"][m][i] for m in columns]
            rows.append(
                (
                    f"steady fused tared force, {offset * 1000:g} mm offset",
                    "N",
                    [show(e["fused_force_n"]) for e in entries],
                    "linear Fig. 4 loop: "
                    + ", ".join(show(e["predicted_fused_force_n"]) for e in entries),
                    "",
                )
            )
        largest = max(range(len(offsets)), key=offsets.__getitem__)
        entries = [metrics["steady"][m][largest] for m in columns]
        for sensor in EXO_SENSORS:
            rows.append(
                (
                    f"steady {sensor} force, {offsets[largest] * 1000:g} mm",
                    "N",
                    [show(e["cuff_force_n"][sensor]) for e in entries],
                    "",
                    "",
                )
            )
        if "hand_to_intended_m" in entries[0]:
            rows.append(
                (
                    f"hand to its intended point, {offsets[largest] * 1000:g} mm",
                    "mm",
                    [show(e["hand_to_intended_m"], 1000) for e in entries],
                    "",
                    "",
                )
            )
        slopes = [metrics["offset_slope"][m] for m in columns]
        if slopes[0]["slope_n_per_m"] is not None:
            rows.append(
                (
                    "slope of steady force against offset",
                    "N/m",
                    [show(s["slope_n_per_m"]) for s in slopes],
                    "linear Fig. 4 loop: "
                    + ", ".join(show(s["predicted_n_per_m"]) for s in slopes),
                    "",
                )
            )
    elif kind == "exoul7-admittance-tuning":
        columns = list(metrics["designs"])
        designs = [metrics["designs"][c] for c in columns]
        rows.append(
            (
                "design: phase margin",
                "deg",
                [show(d["design"]["phase_margin_deg"]) for d in designs],
                "",
                "",
            )
        )
        rows.append(
            (
                "phase margin on the simulated arm",
                "deg",
                [show(d["design_on_the_simulated_arm"]["phase_margin_deg"]) for d in designs],
                "",
                "",
            )
        )
        for key, unit in (("overshoot_percent", "%"), ("settling_time_s", "s")):
            rows.append(
                (
                    f"design: {key.rsplit('_', 1)[0].replace('_', ' ')}",
                    unit,
                    [
                        show(d["design"][key]) if d["design"]["stable"] else "unstable"
                        for d in designs
                    ],
                    "",
                    "",
                )
            )
            rows.append(
                (
                    f"simulated: {key.rsplit('_', 1)[0].replace('_', ' ')}",
                    unit,
                    [show(d["simulated"][key]) if d["simulated"] else "-" for d in designs],
                    "",
                    "",
                )
            )
        rows.append(("safe stop at", "s", [value(d["safe_stop_at_s"]) for d in designs], "", ""))
    else:  # exoul7-admittance-matched
        columns = list(metrics["sweep"])
        scales = [p["gain_scale"] for p in metrics["sweep"][columns[0]]]
        for i, scale in enumerate(scales):
            points = [metrics["sweep"][m][i] for m in columns]
            rows.append(
                (
                    f"x{scale:g}: force RMS during motion",
                    "N",
                    [show(p["force_rms_motion_n"]) for p in points],
                    "",
                    "",
                )
            )
            rows.append(
                (
                    f"x{scale:g}: hand tracking RMS",
                    "mm",
                    [show(p.get("hand_tracking_rmse_m"), 1000) for p in points],
                    "",
                    "",
                )
            )
            rows.append(
                (
                    f"x{scale:g}: phase margin of the Fig. 4 loop",
                    "deg",
                    [show(p["phase_margin_deg"]) for p in points],
                    "",
                    "",
                )
            )
    return columns, rows
