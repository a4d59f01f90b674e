"""Kind `exoul7-admittance-steady`: seed 000's admittance claims as experiments (issue 14).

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

from exoctl import sim
from exoctl.design import admittance
from exoctl.errors import ConfigError
from exoctl.params import F, Field
from exoctl.scenarios.admittance_design import designed_settling_time_s, hold_s
from exoctl.scenarios.kinds.common import (
    ADMITTANCE_CONTROLLER,
    ADMITTANCE_CUFFS,
    ADMITTANCE_START,
    EXO_SENSORS,
    Kind,
    Metrics,
    exo_model_uses,
    exo_pipeline,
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
        "offsets_mm": Field(
            "points",
            [[10.0, 0.0, 0.0]],
            "mm",
            "the user's intended hand offsets from its start, one reach and hold each; the "
            "fused force is projected on the largest one's direction",
        ),
        "move_time_s": F(1.0, 0.1, 60.0, "s", "minimum-jerk move to the offset"),
        "hold_settling_times": F(
            5.0,
            0.1,
            100.0,
            "",
            "hold after the move, in designed settling times of the PID admittance's "
            "Fig. 4 loop (exoctl.design.admittance.settling_time)",
        ),
        "window_s": F(
            2.0, 0.01, 600.0, "s", "end of each hold that the steady metrics average over"
        ),
        **ADMITTANCE_START,
    },
    "controller": ADMITTANCE_CONTROLLER,
    "targets": {},
}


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
    robot = robot_of(config)
    dt = config["plant"]["control_period_s"]
    settling = designed_settling_time_s(config)
    hold = hold_s(config)
    offsets = [np.array(p) / 1000.0 for p in task["offsets_mm"]]
    largest = max(offsets, key=np.linalg.norm)
    direction = largest / np.linalg.norm(largest)  # check_consistency: not all zero
    steps = int(round((task["move_time_s"] + hold) / dt))
    runs = [(m, i) for m in task["methods"] for i in range(len(offsets))]
    logs, recorded = {}, {}
    steady: dict[str, list[Metrics]] = {m: [] for m in task["methods"]}
    for n, (method, i) in enumerate(runs):
        plant = sim.Plant(plant_config(config, task["q0"], ADMITTANCE_CUFFS))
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
            exo_pipeline(robot, gains, config, method),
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
def steady_figures(logs: dict, metrics: dict, save, *_) -> None:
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
        f"<tr><td>{html.escape(m)}</td><td>{number(s['slope_n_per_m'])}</td><td>{s['predicted_n_per_m']:.4g}</td>"
        f"<td>{number(s['intercept_n'])}</td></tr>"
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


def check(config: dict) -> None:
    """At load: a voluntary user, a non-zero offset, a designed loop that settles, a window
    inside the hold."""
    require_voluntary_human(config)
    if not any(any(v != 0 for v in p) for p in config["task"]["offsets_mm"]):
        raise ConfigError("task.offsets_mm: at least one offset must be non-zero")
    from exoctl.scenarios.admittance_design import hold_s

    try:
        hold = hold_s(config)
    except ConfigError as e:  # the designed loop has no settling time
        raise ConfigError(f"controller.B_translation, D_translation, M_translation: {e}") from None
    if config["task"]["window_s"] > hold:
        raise ConfigError(
            f"task.window_s: {config['task']['window_s']:g} s is longer than the hold "
            f"({hold:.4g} s = task.hold_settling_times x the designed settling time)"
        )


def key_results(config: dict, metrics: dict) -> tuple[list[str], list[tuple]]:
    """The steady values per method and offset, the linear loop's beside them (no verdict: the
    paper's expectations are stated as targets)."""
    rows = []
    columns = list(metrics["steady"])
    offsets = [e["offset_m"] for e in metrics["steady"][columns[0]]]
    for i, offset in enumerate(offsets):
        entries = [metrics["steady"][m][i] for m in columns]
        rows.append(
            (
                f"steady fused tared force, {offset * 1000:g} mm offset",
                "N",
                [shown(e["fused_force_n"]) for e in entries],
                "linear Fig. 4 loop: "
                + ", ".join(shown(e["predicted_fused_force_n"]) for e in entries),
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
                [shown(e["cuff_force_n"][sensor]) for e in entries],
                "",
                "",
            )
        )
    if "hand_to_intended_m" in entries[0]:
        rows.append(
            (
                f"hand to its intended point, {offsets[largest] * 1000:g} mm",
                "mm",
                [shown(e["hand_to_intended_m"], 1000) for e in entries],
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
                [shown(s["slope_n_per_m"]) for s in slopes],
                "linear Fig. 4 loop: " + ", ".join(shown(s["predicted_n_per_m"]) for s in slopes),
                "",
            )
        )
    return columns, rows


KIND = Kind(
    cuffs=ADMITTANCE_CUFFS,
    name="exoul7-admittance-steady",
    schema=SCHEMA,
    run=run_steady,
    draw=steady_figures,
    figures=("steady_state", "offset_slope"),
    per_run_figures=False,
    key_results=key_results,
    paper_notes=steady_notes,
    section=steady_section,
    check=check,
)
