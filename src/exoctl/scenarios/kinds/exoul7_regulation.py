"""Kind `exoul7-regulation`: seed 000's Theorem 1 on the 7-DOF EXO-UL7 (exoul7-regulation.toml):
the task-space PID (Eq. 17) and with gravity compensation (Eq. 25) regulating from random
starts, every run's convergence, Eq. (21)'s certificate of the gains, and the proof's V along
the logged runs."""

from __future__ import annotations

import numpy as np

from exoctl import _core, ik, sim
from exoctl.figures import pyplot as _pyplot
from exoctl.params import F, Field, I, S, V
from exoctl.scenarios.kinds.common import (
    FUSION,
    TASK_FRAME,
    TASK_PID,
    Kind,
    Metrics,
    convergence_time,
    exo_pipeline,
    exo_task,
    plant_config,
    robot_of,
    supervise,
)
from exoctl.scenarios.report import RUN_FIGURES, cell, run_figures, verdict_of

SCHEMA = {
    "task": {
        "runs": I(20, 1, 1000, "", "random starts"),
        "duration_s": F(4.0, 0.1, 600.0, "s", "length of each run"),
        "q_target": V(
            [0.3, 0.4, 0.0, 1.2, 0.0, 0.0, 0.0],
            unit="rad",
            doc="configuration regulated to",
            per="joint",
        ),
        "start": S(
            "task-offset",
            ("task-offset", "joint-box"),
            doc="task-offset: the task frame displaced up to initial_offset_m (IK); "
            "joint-box: run k of N starts at q_target + (k+1)/N start_radius_rad d, d a random "
            "box-corner direction (max |d_i| = 1), cut to the gains' certificate box",
        ),
        "initial_offset_m": F(0.05, 0.0, 1.0, "m", "largest start offset of the task frame"),
        "start_radius_rad": F(
            0.4, 0.0, 3.2, "rad", "joint-box: the largest start's joint offset (max norm)"
        ),
        "tolerance_m": F(1e-3, 0.0, 1.0, "m", "band of the convergence time"),
    },
    "controller": {
        **FUSION,
        **TASK_PID,
        "variants": Field(
            "strs",
            ["pid", "pid-gravity"],
            doc="pid: Eq. (17); pid-gravity: with Eq. (25)",
            choices=("pid", "pid-gravity"),
        ),
    },
    "targets": {},
}


def run_exoul7_regulation(config: dict, progress) -> dict:
    from exoctl.design import gains as gains_files

    task, gains = config["task"], config["controller"]
    robot = robot_of(config)
    rng = np.random.default_rng(config["scenario"]["seed"])
    q_target = np.array(task["q_target"])
    kin = robot.kinematics([TASK_FRAME])
    state = _core.KinematicsState(kin)
    kin.update(q_target, state)
    p_target, R_target = state.position(0), state.rotation(0)
    certificate = gains_files.load(gains["gains"]).get("certificate") if gains["gains"] else None
    results: dict[str, Metrics] = {}
    logs, recorded, visited = {}, {}, []
    variants = gains["variants"]
    total = task["runs"] * len(variants)
    done = 0
    for variant in variants:
        per_run = []
        for run in range(task["runs"]):
            q0 = _regulation_start(robot, gains, task, run, rng, q_target, p_target, certificate)
            plant = sim.Plant(plant_config(config, q0, human=False))
            supervise(plant, config)
            g = dict(gains, gravity_compensation=(variant == "pid-gravity"))
            controller = exo_pipeline(robot, g, config, "position-hold")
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
        return ik.solve_path(robot, TASK_FRAME, [p_target + offset], q0=q_target)[0]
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
        "convergence_time_s": convergence_time(log.time, error, tolerance),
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


def lyapunov_figure(plt, config, log, entry):
    """V(t) of Eqs. (22)-(23) (log scale), samples outside sigma marked, and V's increments."""
    series, inside = lyapunov_series(robot_of(config), config["controller"], entry, log)
    t, V = series["time"], series["V"]
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.5))
    positive = V > 0
    ax[0].semilogy(
        t[positive],
        V[positive],
        lw=0.8,
        label=f"V ({inside.sum()} of {V.size} samples inside sigma)",
    )
    if np.any(~inside):
        ax[0].semilogy(
            t[~inside & positive], V[~inside & positive], "r.", ms=2, label="outside sigma"
        )
    ax[0].set_xlabel("t (s)")
    ax[0].set_ylabel("V (J)")
    ax[0].legend()
    ax[0].set_title(f"Lyapunov V, Eqs. (22)-(23), alpha = {entry['alpha']:.3g}")
    step = np.diff(V)
    both = inside[1:] & inside[:-1]
    rising = both & (step > entry["tolerance"])
    ax[1].semilogy(
        t[1:][rising], step[rising], "r.", ms=2, label=f"increases inside sigma ({rising.sum()})"
    )
    ax[1].semilogy(
        t[1:][both & ~rising], -step[both & ~rising], "b.", ms=1, alpha=0.3, label="-(decreases)"
    )
    ax[1].set_xlabel("t (s)")
    ax[1].set_ylabel("|V(t_k+1) - V(t_k)| (J)")
    ax[1].legend()
    ax[1].set_title("V's increments between control samples")
    return fig


def lyapunov_sentence(variant: str, entry: dict) -> str:
    """The report's one-sentence verdict on V along a logged run."""
    head = (
        f"{variant}: the Lyapunov function V of Eqs. (22)-(23) (alpha "
        f"= {entry['alpha']:.3g}, sigma = {entry['sigma']:.3g})"
    )
    verdict = entry["non_increasing_inside_sigma"]
    if verdict is None:
        return head + " cannot be judged: no logged sample lies inside sigma (no certified region)."
    if verdict:
        return (
            head
            + f" is non-increasing at every one of the {entry['samples_inside_sigma']} samples "
            "inside sigma, as the proof says (from "
            f"{entry['V0']:.4g} J to {entry['V_final']:.4g} J)."
        )
    relative = entry["max_increase_relative_to_V0"]
    return (
        head
        + f" is NOT non-increasing inside sigma: it rises at {entry['increases_inside_sigma']} of "
        f"{entry['samples_inside_sigma']} samples, by at most "
        f"{entry['max_increase']:.3g} J (at t = {entry['max_increase_time_s']:.4g} s"
        + ("" if relative is None else f", {relative:.2g} of V(0)")
        + f"), while it falls from {entry['V0']:.4g} J to {entry['V_final']:.4g} J over the run; "
        f"the torque was saturated at {entry['saturated_samples_inside_sigma']} of those samples."
    )


def draw(logs, metrics, save, config, reference_path) -> None:
    """The run figures of each logged run, and V along it (metrics theorem1.lyapunov)."""

    def lyapunov(label, log, save):
        entries = ((metrics or {}).get("theorem1") or {}).get("lyapunov", {})
        if (
            len(logs) == 1 and len(entries) == 1
        ):  # log.h5 of one run has no label: it loads as "run"
            entries = {label: next(iter(entries.values()))}
        if label in entries and config is not None:
            save(lyapunov_figure(_pyplot(), config, log, entries[label]), "lyapunov", label)

    run_figures(logs, save, reference_path, per_log=lyapunov)


def key_results(config: dict, metrics: dict) -> tuple[list[str], list[tuple]]:
    """Each variant's convergence against Theorem 1, and V's verdict along its logged run."""
    rows = []
    converged = metrics["all_converged"]
    columns = list(converged)
    rows.append(
        (
            f"every run converged ({metrics['runs']} per variant)",
            "",
            [cell(converged[v]) for v in columns],
            "yes (Theorem 1, seed 000)",
            verdict_of(all(converged.values())),
        )
    )
    rows.append(
        (
            "largest final error",
            "mm",
            [cell(metrics["final_error_max_m"][v], 1000) for v in columns],
            "",
            "",
        )
    )
    rows.append(
        (
            "longest convergence time",
            "s",
            [cell(metrics["convergence_time_max_s"][v]) for v in columns],
            "",
            "",
        )
    )
    lyapunov = metrics.get("theorem1", {}).get("lyapunov")
    if lyapunov:
        verdicts = [
            lyapunov[v]["non_increasing_inside_sigma"] if v in lyapunov else None for v in columns
        ]
        rows.append(
            (
                "V of Eqs. (22)-(23) non-increasing inside sigma (logged run)",
                "",
                ["no sample inside" if ok is None else cell(ok) for ok in verdicts],
                "yes (proof of Theorem 1)",
                verdict_of(all(ok is True for ok in verdicts)),
            )
        )
    return columns, rows


def paper_notes(config: dict, metrics: dict) -> list[str]:
    """Theorem 1's claim next to every variant's convergence and the check of its gains."""
    notes = []
    for variant, ok in metrics["all_converged"].items():
        notes.append(
            f"{variant}: {'every run converged' if ok else 'NOT every run converged'} "
            f"(largest final error {metrics['final_error_max_m'][variant] * 1000:.4f} mm); "
            "Theorem 1 of seed 000 claims semiglobal asymptotic stability."
        )
    t1 = metrics.get("theorem1")
    if t1 is not None:
        source = t1["gains_file"] or "the scenario's own gains"
        failed = [c["name"] for c in t1["conditions"] if not c["holds"]]
        verdict = (
            "these gains ARE certified by Eq. (21) for every configuration the runs visited"
            if t1["certified"]
            else "these gains are NOT certified by Eq. (21) for the configurations the runs "
            "visited"
            + (
                f" (failing: {', '.join(failed)})"
                if failed
                else " (outside the certificate's region)"
            )
        )
        notes.append(
            f"Theorem 1 check of {source}: {verdict}; margin {t1['margin']:+.3g} over "
            f"{t1['visited']['configurations']} logged configurations."
        )
        radius = t1["region"].get("radius_rad")
        if radius is not None:
            notes.append(
                "Largest joint box around q_target on which they satisfy Eq. (21): "
                + (
                    f"+- {radius:.3g} rad."
                    if radius > 0
                    else "none (they fail at the working pose)."
                )
            )
        for variant, entry in t1.get("lyapunov", {}).items():
            notes.append(lyapunov_sentence(variant, entry))
    return notes


KIND = Kind(
    name="exoul7-regulation",
    schema=SCHEMA,
    run=run_exoul7_regulation,
    draw=draw,
    figures=(*RUN_FIGURES, "lyapunov"),
    key_results=key_results,
    paper_notes=paper_notes,
)
