"""Seed 000's Theorem 1 shown on the certified regulation (issue 26, part 4).

    .venv/bin/python benchmarks/theorem1_regulation.py [--runs N] [--duration S] [--json PATH]

exoul7-regulation with its certified gains file (Eq. 21 on the joint box q_target +- 0.4 rad, the
largest certified region, BENCHMARKS.md issue 14), with starts across that box
(task.start = joint-box: run k of N at (k+1)/N x 0.4 rad along a random box-corner direction, cut
to the box), plain PID (Eq. 19) and Eq. (25) side by side. The supervisor is off: it is not part
of the theorem (the control law and the plant are what is measured), and so is the scenario's
bound on each integral (integral_limit 1e6: Eq. 19 has none). Rows:
  - the shipped loop: 1 kHz, 8192-count encoders, 50 Hz velocity low-pass; anti-windup off (the
    paper's law) and on (task_pid.hpp's labelled option: every integral holds while any joint's
    torque is saturated; not in the paper);
  - the loop close to the proof's continuous-time premise: 4 kHz, exact encoders, no low-pass.
Torque saturation is outside Theorem 1 (its plant, Eq. 5, has no torque limit): each run's
saturated fraction and last saturated time are reported, and V is judged inside sigma both over
the whole run and after the last saturated sample (from there the run is inside the premises).
Prints one Markdown row per (loop, anti-windup, variant); --json writes every run's numbers.
"""

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from exoctl import scenarios

LOOPS = {
    "1 kHz, shipped sensors": [],
    "4 kHz, exact encoders, no low-pass": [
        "plant.control_period_s=0.00025",
        "plant.sensors.counts_per_revolution=0",
        "plant.sensors.velocity_cutoff_hz=0",
    ],
}
# (loop, anti_windup): the paper's law on both loops; the option only where it acts (the 1 kHz
# loop saturates at most samples, BENCHMARKS.md issue 14).
ROWS = [
    ("1 kHz, shipped sensors", False),
    ("1 kHz, shipped sensors", True),
    ("4 kHz, exact encoders, no low-pass", False),
]


def measure(loop: str, anti_windup: bool, runs: int, duration: float) -> dict:
    overrides = [
        "task.start=joint-box",
        f"task.runs={runs}",
        f"task.duration_s={duration}",
        "safety.enabled=off",
        # Eq. (19) bounds no integral; the scenario's 30 N bound is not the paper's
        "controller.integral_limit=1e6",
        f"controller.anti_windup={'true' if anti_windup else 'false'}",
        *LOOPS[loop],
    ]
    config = scenarios.load("exoul7-regulation", overrides)
    _, metrics = scenarios.evaluate(config)
    return {"loop": loop, "anti_windup": anti_windup, "overrides": overrides, "metrics": metrics}


def rows(result: dict):
    m = result["metrics"]
    for variant, r in m["per_run"].items():
        runs = r["runs"]
        final = [x["final_error_m"] * 1000 for x in runs]
        xt = [x["final_task_error"] for x in runs]
        rate = [x["decay_rate_second_half_1_s"] for x in runs]
        sat = [x["saturated_fraction"] * 100 for x in runs]
        last = [x["last_saturated_s"] or 0.0 for x in runs]
        whole = sum(x["lyapunov"]["non_increasing_inside_sigma"] is True for x in runs)
        after = sum(
            x["lyapunov"]["after_saturation"]["non_increasing_inside_sigma"] is True for x in runs
        )
        conv = [x["convergence_time_s"] for x in runs if x["convergence_time_s"] is not None]
        last_conv = f"{max(conv):.2f} s" if conv else "-"
        offsets = [x["start_offset_rad"] for x in runs]
        yield (
            f"| {result['loop']} | {'on' if result['anti_windup'] else 'off'} | {variant} "
            f"| {min(offsets):.3f}-{max(offsets):.3f} "
            f"| {max(final):.4g} | {max(xt):.3g} | {min(rate):.3g}-{max(rate):.3g} "
            f"| {len(conv)}/{len(runs)} ({last_conv}) "
            f"| {min(sat):.1f}-{max(sat):.1f} % (last {max(last):.2f} s) "
            f"| {whole}/{len(runs)} | {after}/{len(runs)} "
            f"| {m['theorem1']['certified']} |"
        )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=6)
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args(argv)
    print(
        "| loop | anti-windup | variant | start offset, rad (max norm) | final position error, "
        "max mm | final \\|xt\\|, max | decay rate 2nd half, 1/s | within 1 mm (last) "
        "| torque saturated (last saturated) | V non-increasing inside sigma: whole run "
        "| after last saturation | certified over visited |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    results = []
    for loop, anti_windup in ROWS:
        result = measure(loop, anti_windup, args.runs, args.duration)
        results.append(result)
        for row in rows(result):
            print(row, flush=True)
    if args.json:
        args.json.write_text(json.dumps(results, indent=1, default=_plain))
    return 0


def _plain(value):
    return value.tolist() if isinstance(value, np.ndarray) else str(value)


if __name__ == "__main__":
    sys.exit(main())
