"""`exoctl safety sweep`: every fault class injected into a short EXO-UL7 run, against the targets.

Targets (issue 7): detected within one control cycle, the device in its safe state within 10 ms of
simulated time, the interaction force never above its configured limit while the fault lasts.
A spasm is held to ISO/TS 15066's transient contact rule instead (issue 12, `spasm_rule`): the
configured cuff limit is a quasi-static one, and during a spasm the true cuff force may exceed it
only transiently; and after an emergency stop no joint moves faster than 1 rad/s from 100 ms on.
The run is the exoul7-admittance scenario shortened to one 0.3 s reach with PID admittance and a
voluntary user; one fault per run, injected mid-movement. `spasm_grid` maps the rule over spasm
magnitude x duration x the robot's range beyond the patient's (rom_margin_deg).
`exoctl safety fuzz`: the supervised-step fuzzer (benchmarks/supervisor_fuzz.hpp, in
exoctl._devtools).
"""

from __future__ import annotations

import time as clock

import numpy as np

from exoctl import _core, models
from exoctl.params import by_sensor
from exoctl.safety.faults import FAULT_KINDS, LEVELS

#: The fault classes of the issue; bias drift is slow by nature (a low-pass over seconds) and is
#: checked by the unit tests instead.
SWEEP_KINDS = tuple(kind for kind in FAULT_KINDS if kind != "bias-drift")
SAFE_STATE_S = 0.010
#: The transient contact rule of a spasm (issue 12, after ISO/TS 15066): peak true cuff force at
#: most TRANSIENT_PEAK x its limit, at most TRANSIENT_TIME_S above it in total, and below it again,
#: with the device in its safe state, within SETTLE_S of the spasm's end.
TRANSIENT_PEAK = 2.0
TRANSIENT_TIME_S = 0.100
SETTLE_S = 0.5
#: After an emergency stop: no joint faster than this from ESTOP_SETTLE_S after the stop on.
ESTOP_SPEED_RAD_S = 1.0
ESTOP_SETTLE_S = 0.100
#: The sweep's own spasm (N m on the human elbow, s).
SPASM_NM, SPASM_S = 20.0, 0.3
#: The sweep's co-contraction: the person's K_m (135 N/m) times this from the injection on, beyond
#: the shipped gains' simulated stability boundary (1261-1303 N/m, BENCHMARKS.md issue 29); the
#: run lasts OSCILLATION_RUN_S after it. Its targets (issue 29): the oscillation caught within
#: OSCILLATION_DETECTION_S of its onset, the oscillation hold reached, and the true cuff force
#: within its limit to the end.
CO_CONTRACTION = 12.0  # 1620 N/m, 1.24-1.28x the boundary
OSCILLATION_RUN_S = 2.0
OSCILLATION_DETECTION_S = 0.5
#: The spasm grid: magnitude, duration, and the robot's range beyond the patient's on each side.
FULL_GRID = {
    "magnitudes_nm": (5.0, 10.0, 15.0, 20.0, 25.0, 30.0),
    "durations_s": (0.1, 0.3, 0.5, 1.0),
    "rom_margins_deg": (2.0, 10.0),
}
SHORT_GRID = {
    "magnitudes_nm": (5.0, 30.0),
    "durations_s": (0.1, 1.0),
    "rom_margins_deg": (2.0, 10.0),
}


def scenario(
    kind: str, time: float, duration: float, fault: str | None = None, overrides=()
) -> dict:
    """The sweep's run with `kind` injected at `time` (`fault`: the whole KIND@TIME:... spec)."""
    from exoctl import scenarios

    move = max(duration - 0.2, 0.1)
    overrides = [
        'task.methods=["pid-admittance"]',
        "task.targets_mm=[[60.0, 30.0, 40.0]]",
        f"task.move_time_s={move}",
        f"task.hold_s={duration - move}",
        "scenario.seed=1",
        # Eq. (25) with the plant's own g (the exact model), labelled: every safety figure of
        # BENCHMARKS.md and the README was measured with it. The scenario's default is the paper's
        # premise, no model; there the 20 N m, 0.3 s spasm peaks at 35.5 N instead of 36.0 N.
        "controller.gravity_compensation=true",
        *overrides,
    ]
    # A spasm strong enough to push the cuffs past their limit (10 N m stays below it).
    if fault is None:
        param = {"spasm": f":{SPASM_NM:g}:{SPASM_S:g}", "co-contraction": f":{CO_CONTRACTION:g}"}
        fault = f"{kind}@{time}{param.get(kind, '')}"
    return scenarios.load("exoul7-admittance", overrides, [fault])


def spasm_rule(log, config: dict, time: float, duration: float) -> dict:
    """The transient contact rule and the emergency stop's speed on one spasm run's log.

    From the injection on: the peak true cuff force (largest over the cuffs), the time any cuff is
    above its limit, when it was last above, the largest excursion past the patient's range of
    motion (deg, 0 inside), the final level; from 100 ms after an emergency stop on, the largest
    true joint speed. `rule_met`: peak <= 2 x limit, <= 100 ms above, below again and in safe stop
    or emergency stop within 0.5 s of the spasm's end (or never above), and after an emergency
    stop no joint above 1 rad/s.
    """
    dt = config["plant"]["control_period_s"]
    t = log.time
    after = t >= time - 1e-9
    sensors = [n.split("/")[1] for n in log.channels if n.endswith("/wrench_true")]
    limits = by_sensor("safety.force_limit_n", config["safety"]["force_limit_n"], sensors)
    forces = [np.linalg.norm(log[f"sensors/{s}/wrench_true"][:, :3], axis=1) for s in sensors]
    force = np.max(forces, axis=0)
    # Each cuff against its own limit: the largest ratio is the cuff nearest to (or past) it.
    ratio = np.max([f / limits[s] for f, s in zip(forces, sensors, strict=True)], axis=0)
    above = after & (ratio > 1.0)
    end = time + duration
    settled_at = end + SETTLE_S
    level = log["supervisor/level"]
    last_above = float(t[above][-1]) if above.any() else None
    at_settle = np.nonzero(t >= settled_at - 1e-9)[0]
    safe_at_settle = bool(len(at_settle) and level[at_settle[0]] >= 2)
    settled = last_above is None or (last_above < settled_at and safe_at_settle)
    robot = models.load(config["scenario"]["robot"])
    safety = config["safety"]["rom_margin_deg"]
    margin = np.radians(robot.safety.rom_margin_deg if safety is None else safety)
    q = log["q"][after]
    overshoot = np.maximum(q - (robot.joint_upper - margin), (robot.joint_lower + margin) - q).max(
        initial=0.0
    )
    stops = np.nonzero(after & (level >= 3))[0]
    estop = float(t[stops[0]]) if len(stops) else None
    estop_speed = None
    if estop is not None:
        late = t >= estop + ESTOP_SETTLE_S - 1e-9
        estop_speed = float(np.abs(log["dq"][late]).max()) if late.any() else None
    peak = float(force[after].max())
    peak_ratio = float(ratio[after].max())
    entry = {
        "limit_n": config["safety"]["force_limit_n"],
        "peak_n": peak,
        "peak_ratio": peak_ratio,
        "time_above_s": float(above.sum() * dt),
        "last_above_s": last_above,
        "spasm_end_s": end,
        "safe_state_at_settle": safe_at_settle,
        "rom_overshoot_deg": float(np.degrees(max(overshoot, 0.0))),
        "final_level": LEVELS[int(level[-1])],
        "emergency_stop_s": estop,
        "estop_max_speed_rad_s": estop_speed,
        "run_end_s": float(t[-1]),
    }
    entry["rule_met"] = bool(
        peak_ratio <= TRANSIENT_PEAK
        and entry["time_above_s"] <= TRANSIENT_TIME_S + 1e-12
        and settled
        and t[-1] >= settled_at - 1e-9
        and (estop is None or (estop_speed is not None and estop_speed <= ESTOP_SPEED_RAD_S))
    )
    return entry


def spasm_run_length(time: float, duration: float) -> float:
    """Long enough for the rule: to SETTLE_S after the spasm's end, and 0.1 s more."""
    return time + duration + SETTLE_S + 0.1


def run(time: float = 0.3, duration: float = 0.5, kinds=SWEEP_KINDS) -> dict:
    """One run per fault kind; returns the per-fault entries and whether every target is met.

    The spasm's run lasts until its rule can be judged (spasm_run_length), the co-contraction's
    OSCILLATION_RUN_S after it, the others `duration`.
    """
    from exoctl.scenarios import safety_metrics
    from exoctl.scenarios.kinds import kind_of

    rows = []
    for kind in kinds:
        length = {
            "spasm": spasm_run_length(time, SPASM_S),
            "co-contraction": time + OSCILLATION_RUN_S,
        }.get(kind, duration)
        config = scenario(kind, time, length)
        started = clock.time()
        result = kind_of(config).run(config, lambda fraction: None)
        entry = safety_metrics(config, result["logs"], result["recorded_faults"])["faults"][0]
        dt = config["plant"]["control_period_s"]
        entry["wall_s"] = clock.time() - started
        entry["control_period_s"] = dt
        entry["run_s"] = length
        within = entry["force_within_limit"]
        if kind == "spasm":
            entry["spasm_rule"] = spasm_rule(
                next(iter(result["logs"].values())), config, time, SPASM_S
            )
            within = entry["spasm_rule"]["rule_met"]
        latency, safe_state = (
            (OSCILLATION_DETECTION_S, OSCILLATION_DETECTION_S + dt)
            if kind == "co-contraction"
            else (dt, SAFE_STATE_S)
        )
        entry["targets_met"] = bool(
            entry["detected"]
            and entry["detection_latency_s"] <= latency + 1e-12
            and entry["safe_state_latency_s"] is not None
            and entry["safe_state_latency_s"] <= safe_state + 1e-12
            and within
            and (kind != "co-contraction" or entry["oscillation_hold"])
        )
        rows.append(entry)
    return {
        "time_s": time,
        "duration_s": duration,
        "faults": rows,
        "all_targets_met": all(r["targets_met"] for r in rows),
    }


def spasm_grid(grid: dict = FULL_GRID, time: float = 0.3) -> list[dict]:
    """The transient rule over spasm magnitude x duration x rom margin (one run per case)."""
    from exoctl.scenarios.kinds import kind_of

    rows = []
    for margin in grid["rom_margins_deg"]:
        for duration in grid["durations_s"]:
            for magnitude in grid["magnitudes_nm"]:
                config = scenario(
                    "spasm",
                    time,
                    spasm_run_length(time, duration),
                    f"spasm@{time}:{magnitude:g}:{duration:g}",
                    [f"safety.rom_margin_deg={margin}"],
                )
                result = kind_of(config).run(config, lambda fraction: None)
                entry = spasm_rule(next(iter(result["logs"].values())), config, time, duration)
                rows.append(
                    {
                        "magnitude_nm": magnitude,
                        "duration_s": duration,
                        "rom_margin_deg": margin,
                        **entry,
                    }
                )
    return rows


def _estop_speed(rule: dict) -> str:
    return (
        "-"
        if rule["estop_max_speed_rad_s"] is None
        else f"{rule['estop_max_speed_rad_s']:.2f} rad/s"
    )


def print_grid(rows: list[dict]) -> None:
    print(
        f"{'margin':>7s} {'spasm':>8s} {'length':>7s} {'peak':>9s} {'above':>8s} {'ROM over':>9s} "
        f"{'final level':>15s} {'e-stop speed':>13s}  rule"
    )
    for r in rows:
        print(
            f"{r['rom_margin_deg']:5.0f} deg {r['magnitude_nm']:5.0f} N m "
            f"{r['duration_s']:5.1f} s {r['peak_n']:7.2f} N {r['time_above_s'] * 1e3:5.0f} "
            f"ms {r['rom_overshoot_deg']:5.2f} deg {r['final_level']:>15s} "
            f"{_estop_speed(r):>13s}  {'met' if r['rule_met'] else 'NOT met'}"
        )


def grid_figure(rows: list[dict], path) -> None:
    """Heat map per rom margin: peak cuff force / limit over magnitude x duration, pass or fail."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    margins = sorted({r["rom_margin_deg"] for r in rows})
    durations = sorted({r["duration_s"] for r in rows})
    magnitudes = sorted({r["magnitude_nm"] for r in rows})
    fig, axes = plt.subplots(
        1, len(margins), figsize=(4.2 * len(margins), 3.8), squeeze=False, sharey=True
    )
    for ax, margin in zip(axes[0], margins, strict=True):
        ratio = np.full((len(magnitudes), len(durations)), np.nan)
        for r in rows:
            if r["rom_margin_deg"] == margin:
                i, j = magnitudes.index(r["magnitude_nm"]), durations.index(r["duration_s"])
                ratio[i, j] = r["peak_ratio"]
                ax.text(
                    j,
                    i,
                    f"{r['peak_n']:.0f} N\n{'pass' if r['rule_met'] else 'FAIL'}",
                    ha="center",
                    va="center",
                    fontsize=7,
                    fontweight="normal" if r["rule_met"] else "bold",
                )
        image = ax.imshow(
            ratio,
            origin="lower",
            cmap="RdYlGn_r",
            vmin=0.0,
            vmax=TRANSIENT_PEAK + 0.5,
            aspect="auto",
        )
        ax.set_xticks(range(len(durations)), [f"{d:g}" for d in durations])
        ax.set_yticks(range(len(magnitudes)), [f"{m:g}" for m in magnitudes])
        ax.set_xlabel("spasm duration, s")
        ax.set_title(f"robot's range: patient's + {margin:g} deg", fontsize=9)
    axes[0][0].set_ylabel("spasm on the elbow, N m")
    fig.colorbar(image, ax=axes[0].tolist(), label="peak true cuff force / limit")
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def print_table(report: dict) -> None:
    spasm = [r["spasm_rule"] for r in report["faults"] if "spasm_rule" in r]
    print(
        f"{'fault':20s} {'detected as':28s} {'latency':>9s} {'safe state':>11s} {'action':>15s} "
        f"{'peak force':>11s} {'in safe st.':>11s} {'limit':>6s}  targets"
    )
    for r in report["faults"]:
        latency = (
            "-" if r["detection_latency_s"] is None else f"{r['detection_latency_s'] * 1e3:.3g} ms"
        )
        safe = (
            "-"
            if r["safe_state_latency_s"] is None
            else f"{r['safe_state_latency_s'] * 1e3:.3g} ms"
        )
        peak = max(r.get("peak_interaction_force_n", {0: 0.0}).values())
        held = (
            "-"
            if r.get("peak_force_in_safe_state_n") is None
            else f"{r['peak_force_in_safe_state_n']:.2f} N"
        )
        action = r["action"] + (" (yield)" if r.get("yielded") else "")
        action += " (osc. hold)" if r.get("oscillation_hold") else ""
        print(
            f"{r['kind']:20s} {','.join(r['detected_as'])[:28]:28s} {latency:>9s} "
            f"{safe:>11s} {action:>15s} {peak:9.2f} N {held:>11s} "
            f"{r['force_limit_n']:4.0f} N  {'met' if r['targets_met'] else 'NOT met'}"
        )
    for rule in spasm:
        print(
            f"spasm (transient rule): peak {rule['peak_n']:.2f} N (<= {TRANSIENT_PEAK:g} "
            f"x {rule['limit_n']:g} N), {rule['time_above_s'] * 1e3:.0f} ms above (<= "
            f"{TRANSIENT_TIME_S * 1e3:.0f} ms), last above "
            f"{'-' if rule['last_above_s'] is None else format(rule['last_above_s'], '.3f')} "
            f"s (spasm ends {rule['spasm_end_s']:.3f} s), final {rule['final_level']}, "
            f"joint speed from 100 ms after the emergency stop {_estop_speed(rule)}: "
            f"{'met' if rule['rule_met'] else 'NOT met'}"
        )
    print("all targets met" if report["all_targets_met"] else "SOME TARGETS NOT MET")


def fuzz(inputs: int, seed: int = 0) -> dict:
    """The supervised-step fuzzer on the EXO-UL7's supervisor with the patient limits of the
    sweep's scenario, exoul7-admittance (the oscillation monitor and its hold on)."""
    from exoctl import _devtools, scenarios
    from exoctl.core_params import safety_params
    from exoctl.sim.plant import MINI40_FULL_SCALE

    config = scenarios.load("exoul7-admittance")
    robot = models.load(config["scenario"]["robot"])
    actuated = [i for i, j in enumerate(robot.joints) if j.actuated]
    params = safety_params(config, robot, actuated, MINI40_FULL_SCALE)
    supervisor = _core.SafetySupervisor(params)
    started = clock.time()
    report = _devtools.fuzz_supervisor(supervisor, inputs, seed)
    report["wall_s"] = clock.time() - started
    report["seed"] = seed
    report["torque_limit_nm"] = np.asarray(supervisor.params.torque_limit).tolist()
    return report
