"""What this machine gives any program, against which issues 13 and 15 measure (BENCHMARKS.md).

1. The floor's own repeatability: cyclictest (the settings of device_latency.py) in consecutive
   windows, alternately with its CPU idling and polling (exoctl's IdlePoller on it, as
   --poll-idle does). The latency targets compare the runner with one cyclictest window at 1.5x;
   windows that differ from each other by more than that cannot decide them.
2. Compute after a sleep: a fixed computation of about the loop step's size (machine_floor.c)
   timed back to back, after a clock_nanosleep to each period's deadline (as the runner waits),
   the same with the CPU polling, and after a busy wait to it, on the loop's CPU at SCHED_FIFO.
   What a loop's compute tail is here whatever the program.
3. A neighbour's cost: one exoctl simulation (four runs of exoul7-admittance, pid-admittance) on
   CPU 0 with CPU 1 idle, running a loop of `pause`, or running a second such simulation. What
   two local workers can get here.

    .venv/bin/python benchmarks/machine_floor.py --json machine-floor.json
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from device_latency import PRIORITY, RUNNER_CPU, cyclictest  # noqa: E402  the same settings

PERIOD_US = 300
WORK_REPS = 8  # about 3.5 us back to back here, the L-Exos step's size [E: sized by hand]


def one_simulation() -> None:
    """Four in-process runs of exoul7-admittance after a warm-up; prints their seconds."""
    from exoctl import scenarios

    config = scenarios.load("exoul7-admittance", ["task.methods=['pid-admittance']"])
    scenarios.evaluate(config)
    started = time.perf_counter()
    for _ in range(4):
        scenarios.evaluate(config)
    print(f"{time.perf_counter() - started:.3f}")


def simulation_on(cpu: int) -> subprocess.Popen:
    return subprocess.Popen(
        ["taskset", "-c", str(cpu), sys.executable, __file__, "--one-simulation"],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
        start_new_session=True,
    )


def neighbour(kind: str, floor_binary: Path) -> float:
    """Seconds of one simulation on CPU 0 with CPU 1 idle, pausing, or running a simulation too."""
    other = None
    if kind == "pause":
        other = subprocess.Popen(
            ["taskset", "-c", "1", str(floor_binary), "pause"], start_new_session=True
        )
    elif kind == "simulation":
        other = simulation_on(1)
    try:
        time.sleep(0.2)
        seconds = float(simulation_on(0).communicate()[0])
        if kind == "simulation":
            seconds = max(seconds, float(other.communicate()[0]))  # the pair ends with the slower
        return seconds
    finally:
        if other is not None and other.poll() is None:
            other.kill()
            other.wait()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--windows", type=int, default=4, help="cyclictest windows of each kind (default 4)"
    )
    parser.add_argument(
        "--window-s", type=float, default=20.0, help="s per window and per compute run (default 20)"
    )
    parser.add_argument(
        "--repeats", type=int, default=3, help="of each compute mode and neighbour (default 3)"
    )
    parser.add_argument("--json", help="write every number here")
    parser.add_argument("--one-simulation", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one_simulation:
        one_simulation()
        return 0
    report: dict = {
        "kernel": os.uname().release,
        "cpu": RUNNER_CPU,
        "priority": PRIORITY,
        "period_us": PERIOD_US,
    }
    print(f"kernel {report['kernel']}; CPU {RUNNER_CPU}, SCHED_FIFO {PRIORITY}, {PERIOD_US} us")

    from exoctl import _core

    windows = {"idle": [], "polled": []}
    for i in range(2 * args.windows):
        cpu_state = "polled" if i % 2 else "idle"
        poller = _core.device.IdlePoller(RUNNER_CPU) if cpu_state == "polled" else None
        windows[cpu_state].append(cyclictest(PERIOD_US, args.window_s))
        if poller is not None:
            poller.stop()
        w = windows[cpu_state][-1]
        print(
            f"cyclictest {time.strftime('%H:%M:%S')}, CPU {cpu_state:6s}: p50/p99/p99.9/max "
            f"{w['p50']:.0f}/{w['p99']:.0f}/{w['p999']:.0f}/{w['max']:.0f} us, "
            f"{w['later_than_period']} later than the period"
        )
    report["cyclictest"] = {}
    for cpu_state, runs in windows.items():
        spread = {
            key: max(w[key] for w in runs) / max(min(w[key] for w in runs), 1)
            for key in ("p99", "p999", "later_than_period")
        }
        print(
            f"  CPU {cpu_state}, largest / smallest window: "
            + ", ".join(f"{k} {v:.2f}x" for k, v in spread.items())
        )
        report["cyclictest"][cpu_state] = {"windows": runs, "largest_over_smallest": spread}

    with tempfile.TemporaryDirectory() as tmp:
        binary = Path(tmp) / "machine_floor"
        subprocess.run(
            ["cc", "-O2", "-o", str(binary), str(Path(__file__).with_suffix(".c"))], check=True
        )
        cycles = round(args.window_s / (PERIOD_US * 1e-6))
        compute = {mode: [] for mode in ("hot", "sleep", "sleep, CPU polled", "spin")}
        for _ in range(args.repeats):
            for mode, runs in compute.items():
                poller = _core.device.IdlePoller(RUNNER_CPU) if mode.endswith("polled") else None
                out = subprocess.run(
                    [
                        str(binary),
                        "compute",
                        mode.split(",")[0],
                        str(cycles),
                        str(PERIOD_US),
                        str(WORK_REPS),
                        str(RUNNER_CPU),
                        str(PRIORITY),
                    ],
                    capture_output=True,
                    text=True,
                    check=True,
                )
                if poller is not None:
                    poller.stop()
                runs.append(json.loads(out.stdout))
                r = runs[-1]
                print(
                    f"compute {mode:17s}: p50/p99/p99.9/max "
                    f"{r['p50']:.1f}/{r['p99']:.1f}/{r['p999']:.1f}/{r['max']:.0f} us "
                    f"({r['p999'] / PERIOD_US * 100:.1f} % of the period at p99.9)"
                )
        report["compute"] = compute

        seconds = {kind: [] for kind in ("idle", "pause", "simulation")}
        for _ in range(args.repeats):
            for kind, runs in seconds.items():
                runs.append(neighbour(kind, binary))
        median = {kind: statistics.median(runs) for kind, runs in seconds.items()}
        for kind, runs in seconds.items():
            print(
                f"one simulation, CPU 1 {kind:10s}: " + " / ".join(f"{s:.2f}" for s in runs) + " s"
            )
        two_workers = 2 * median["idle"] / median["simulation"]
        print(
            f"  two simulations at once give {two_workers:.2f}x the throughput of one; a "
            f"pause loop beside one makes it {median['pause'] / median['idle']:.2f}x slower"
        )
        report["neighbour_s"] = seconds
        report["two_workers_speedup"] = two_workers
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
