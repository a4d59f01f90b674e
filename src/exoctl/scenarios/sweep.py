"""`exoctl safety sweep`: every fault class injected into a short EXO-UL7 run, against the targets.

Targets (issue 7): detected within one control cycle, the device in its safe state within 10 ms of
simulated time, the interaction force never above its configured limit while the fault lasts.
The run is the exoul7-admittance scenario shortened to one 0.3 s reach with PID admittance and a
voluntary user; one fault per run, injected mid-movement.
`exoctl safety fuzz`: the C++ fuzzer of the supervisor (exoctl/safety.hpp, fuzz_supervisor).
"""

from __future__ import annotations

import time as clock

import numpy as np

from exoctl import _core, models

#: The fault classes of the issue; bias drift is slow by nature (a low-pass over seconds) and is
#: checked by the unit tests instead.
SWEEP_KINDS = ("sensor-nan", "encoder-nan", "stuck-sensor", "force-spike", "encoder-jump",
               "actuator-saturation", "command-loss", "loop-overrun", "spasm")
SAFE_STATE_S = 0.010


def scenario(kind: str, time: float, duration: float) -> dict:
    from exoctl import scenarios

    move = max(duration - 0.2, 0.1)
    overrides = ['task.methods=["pid-admittance"]', "task.targets_mm=[[60.0, 30.0, 40.0]]",
                 f"task.move_time_s={move}", f"task.hold_s={duration - move}", "scenario.seed=1"]
    # A spasm strong enough to push the cuffs past their limit (10 N m stays below it).
    fault = f"{kind}@{time}:20" if kind == "spasm" else f"{kind}@{time}"
    return scenarios.load("exoul7-admittance", overrides, [fault])


def run(time: float = 0.3, duration: float = 0.5, kinds=SWEEP_KINDS) -> dict:
    """One run per fault kind; returns the per-fault entries and whether every target is met."""
    from exoctl.scenarios import safety_metrics
    from exoctl.scenarios.runners import RUNNERS

    rows = []
    for kind in kinds:
        config = scenario(kind, time, duration)
        started = clock.time()
        result = RUNNERS[config["scenario"]["kind"]](config, lambda fraction: None)
        entry = safety_metrics(config, result["logs"], result["recorded_faults"])["faults"][0]
        dt = config["plant"]["control_period_s"]
        entry["wall_s"] = clock.time() - started
        entry["control_period_s"] = dt
        entry["targets_met"] = bool(
            entry["detected"] and entry["detection_latency_s"] <= dt + 1e-12
            and entry["safe_state_latency_s"] is not None and entry["safe_state_latency_s"] <= SAFE_STATE_S + 1e-12
            and entry["force_within_limit"])
        rows.append(entry)
    return {"time_s": time, "duration_s": duration, "faults": rows,
            "all_targets_met": all(r["targets_met"] for r in rows)}


def print_table(report: dict) -> None:
    print(f"{'fault':20s} {'detected as':28s} {'latency':>9s} {'safe state':>11s} {'action':>15s} "
          f"{'peak force':>11s} {'in safe st.':>11s} {'limit':>6s}  targets")
    for r in report["faults"]:
        latency = "-" if r["detection_latency_s"] is None else f"{r['detection_latency_s'] * 1e3:.3g} ms"
        safe = "-" if r["safe_state_latency_s"] is None else f"{r['safe_state_latency_s'] * 1e3:.3g} ms"
        peak = max(r.get("peak_interaction_force_n", {0: 0.0}).values())
        held = "-" if r.get("peak_force_in_safe_state_n") is None else f"{r['peak_force_in_safe_state_n']:.2f} N"
        action = r["action"] + (" (yield)" if r.get("yielded") else "")
        print(f"{r['kind']:20s} {','.join(r['detected_as'])[:28]:28s} {latency:>9s} {safe:>11s} {action:>15s} "
              f"{peak:9.2f} N {held:>11s} {r['force_limit_n']:4.0f} N  {'met' if r['targets_met'] else 'NOT met'}")
    print("all targets met" if report["all_targets_met"] else "SOME TARGETS NOT MET")


def fuzz(inputs: int, seed: int = 0) -> dict:
    """The C++ fuzzer on the EXO-UL7's supervisor with the default patient limits."""
    from exoctl.sim.faults import SafetyConfig
    from exoctl.sim.plant import MINI40_FULL_SCALE

    robot = models.load("exo-ul7")
    actuated = [i for i, j in enumerate(robot.joints) if j.actuated]
    supervisor = _core.SafetySupervisor(SafetyConfig().params(robot, 1e-3, actuated, MINI40_FULL_SCALE))
    started = clock.time()
    report = _core.fuzz_supervisor(supervisor, inputs, seed)
    report["wall_s"] = clock.time() - started
    report["seed"] = seed
    report["torque_limit_nm"] = np.asarray(supervisor.params.torque_limit).tolist()
    return report
