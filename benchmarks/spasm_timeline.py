"""Where a spasm run's time above the cuff limit comes from (BENCHMARKS.md, issue 12 section 4).

    .venv/bin/python benchmarks/spasm_timeline.py [MAGNITUDE_NM DURATION_S]

Runs the sweep's spasm (default 20 N m, 0.3 s; exoctl.safety_sweep) and prints the supervisor's
recorded faults, the time each cuff spends above its limit during the spasm and after its end,
the stretches above, and every 10 ms (and at each level or yield change): the level, whether it
yields, the true force per cuff, the elbow's angle, speed and torque, the human's elbow angle
and muscle force, and how far the nearest joint is inside the patient's range of motion.
"""

import sys

import numpy as np

from exoctl import _core, models
from exoctl import safety_sweep as sweep
from exoctl.params import by_sensor
from exoctl.scenarios.kinds import kind_of

ELBOW = 3  # EXO-UL7's elbow_flexion, also the human model's elbow


def main(magnitude_nm: float, duration_s: float, start_s: float = 0.3) -> None:
    config = sweep.scenario(
        "spasm",
        start_s,
        sweep.spasm_run_length(start_s, duration_s),
        f"spasm@{start_s}:{magnitude_nm:g}:{duration_s:g}",
    )
    result = kind_of(config).run(config, lambda fraction: None)
    log = next(iter(result["logs"].values()))
    for record in next(iter(result["recorded_faults"].values())):
        print(
            f"fault {record['time']:.3f} s {record['kind']} [{record['index']}] "
            f"{record['value']:.3f} (limit {record['limit']:.3f}) -> {record['action']}"
        )
    robot = models.load(config["scenario"]["robot"])
    margin = np.radians(robot.safety.rom_margin_deg)
    lower, upper = np.asarray(robot.joint_lower) + margin, np.asarray(robot.joint_upper) - margin
    t, end = log.time, start_s + duration_s
    cuffs = [n.split("/")[1] for n in log.channels if n.endswith("/wrench_true")]
    limits = by_sensor("safety.force_limit_n", config["safety"]["force_limit_n"], cuffs)
    force = np.array(
        [np.linalg.norm(log[f"sensors/{c}/wrench_true"][:, :3], axis=1) for c in cuffs]
    )
    # Each cuff against its own limit; "any cuff" is the largest force over its cuff's limit.
    ratio = np.max([f / limits[c] for f, c in zip(force, cuffs, strict=True)], axis=0)
    after, during = t >= start_s - 1e-9, t < end - 1e-9
    dt = config["plant"]["control_period_s"]
    rows = [("any cuff", force.max(axis=0), ratio > 1.0)]
    rows += [(c, f, f > limits[c]) for c, f in zip(cuffs, force, strict=True)]
    for name, f, over in rows:
        above = after & over
        print(
            f"{name}: {above.sum() * dt * 1e3:.0f} ms above its limit "
            f"({(above & during).sum() * dt * 1e3:.0f} ms during the spasm, "
            f"{(above & ~during).sum() * dt * 1e3:.0f} ms after its end at {end:.3f} "
            f"s), peak {f[after].max():.2f} N at {t[after][f[after].argmax()]:.3f} s"
        )
    above = np.nonzero(after & (ratio > 1.0))[0]
    for stretch in np.split(above, np.nonzero(np.diff(above) > 1)[0] + 1) if len(above) else []:
        print(
            f"above {t[stretch[0]]:.3f}-{t[stretch[-1]]:.3f} s ({len(stretch) * dt * 1e3:.0f} ms)"
        )
    level, yielding = log["supervisor/level"], log["supervisor/yielding"]
    active = log["supervisor/active"].astype(int)
    q, dq, tau, human_q = log["q"], log["dq"], log["tau_applied"], log["human/q"]
    muscle = np.linalg.norm(log["human/muscle_force"], axis=1)
    kinds = list(_core.FAULT_KINDS)
    changes = np.nonzero((np.diff(level) != 0) | (np.diff(yielding) != 0))[0] + 1
    rows = sorted(set(np.nonzero(after)[0][::10]) | set(changes))
    print(
        "t s, level, yield, cuff forces N ("
        + "/".join(cuffs)
        + "), elbow deg, elbow rad/s, elbow N m, "
        "human elbow deg, muscle force N, nearest joint "
        "inside the patient's range deg [joint], active"
    )
    for k in rows:
        inside = np.degrees(np.minimum(q[k] - lower, upper - q[k]))
        print(
            f"{t[k]:.3f} {sweep.LEVELS[int(level[k])]:>14s} {int(yielding[k])} "
            + "/".join(f"{f:.1f}" for f in force[:, k])
            + f" {np.degrees(q[k, ELBOW]):6.1f} {dq[k, ELBOW]:+6.2f} {tau[k, ELBOW]:+6.1f}"
            f" {np.degrees(human_q[k, ELBOW]):6.1f} {muscle[k]:5.1f} "
            f"{inside.min():+6.2f} [{inside.argmin()}] "
            + ",".join(kinds[b] for b in range(len(kinds)) if active[k] >> b & 1)
        )


if __name__ == "__main__":
    if len(sys.argv) not in (1, 3):
        sys.exit("usage: spasm_timeline.py [MAGNITUDE_NM DURATION_S]")
    spasm = (
        [float(a) for a in sys.argv[1:]] if len(sys.argv) == 3 else [sweep.SPASM_NM, sweep.SPASM_S]
    )
    main(*spasm)
