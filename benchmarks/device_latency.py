"""The device path against this machine's floor (issue 13's targets; results in BENCHMARKS.md).

For each scenario (lexos-force-position at 0.3 ms, exoul7-admittance at 1 ms) and each load
(none, or a busy process on the device sim's core):
  1. cyclictest (Debian rt-tests) as exoctl device check runs it (exoctl.bringup: -m -p PRIORITY
     -t 1 -a RUNNER_CPU -i PERIOD -l DURATION/PERIOD), the wake-up latency this kernel gives a
     SCHED_FIFO thread;
  2. `exoctl device sim` (CPU 0, SCHED_FIFO) and `exoctl run --device` (its loop on CPU 1, the
     same priority) for the same duration: the runner's wake-up latency, compute time, deadline
     misses, link counts, the device's round trip, and the scenario's metrics next to the
     in-process simulation of the same configuration and seed.
With --poll-idle, both CPUs are kept out of idle throughout (the runner's and the device sim's
--poll-idle, and the same C++ IdlePoller on both CPUs while cyclictest runs): the same floor for
both. With --hardware, each scenario runs at its shipped hardware file's SYNC period (HARDWARE)
and step 2 runs twice: over the exoctl protocol, then over CiA 402 and ATI Net F/T
(`exoctl device sim --hardware FILE`, `exoctl run --hardware`), each next to the in-process run
(issue 27's 25 %) and the second next to the first.

    .venv/bin/python benchmarks/device_latency.py --duration 60 --json device-latency.json
    .venv/bin/python benchmarks/device_latency.py --duration 60 --poll-idle \
        --json device-latency-poll.json
    .venv/bin/python benchmarks/device_latency.py --duration 60 --hardware \
        --json device-latency-hardware.json
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from exoctl import bringup, hardware

PRIORITY = bringup.CYCLICTEST_PRIORITY
DEVICE_CPU, RUNNER_CPU = 0, 1
# Settings that make each scenario last about `duration` seconds (one session each).
SCENARIOS = {
    "lexos-force-position": lambda d: [
        f"task.repetitions={max(1, round(d / 6.0))}",
        "task.move_time_s=5.0",
        "task.hold_s=1.0",
    ],
    "exoul7-admittance": lambda d: [
        "task.methods=['pid-admittance']",
        f"task.move_time_s={d / 4 * 0.75:g}",
        f"task.hold_s={d / 4 * 0.25:g}",
    ],
}
# The shipped hardware file of each scenario's robot (--hardware).
HARDWARE = {"lexos-force-position": "lexos", "exoul7-admittance": "exoul7"}
METRICS = {"lexos-force-position": ["force_rmse_n", "position_rmse_m"], "exoul7-admittance": []}
SENSORS = {
    "lexos-force-position": ["handle_sensor"],
    "exoul7-admittance": ["upper_arm_sensor", "forearm_sensor", "handle_sensor"],
}


def interaction_force_rms(log, sensor) -> float:
    """RMS of |F| the sensor measured, N: the same on both sides (the simulation's metric uses the
    true force, which a device does not have)."""
    force = np.linalg.norm(log[f"sensors/{sensor}/wrench_measured"][:, :3], axis=1)
    return float(np.sqrt(np.mean(force**2)))


def cyclictest(period_us: int, duration_s: float) -> dict:
    """Latency percentiles (us) and the wake-ups later than the period, from the histogram
    (exoctl device check's own run and parse)."""
    result = bringup.run_cyclictest(period_us, duration_s, RUNNER_CPU)
    if isinstance(result, str):
        raise SystemExit(result)
    return result


def busy(cpu: int) -> subprocess.Popen:
    """A process spinning on `cpu` (the load of the other core)."""
    return subprocess.Popen(
        [sys.executable, "-c", f"import os\nos.sched_setaffinity(0, {{{cpu}}})\nwhile True: pass"],
        start_new_session=True,
    )


def device_run(
    scenario: str, settings: list[str], out: Path, poll_idle: bool, hardware_file=None
) -> tuple[dict, list[dict]]:
    """A paced device run, over the exoctl protocol or (`hardware_file`) over its CiA 402 drives
    and Net F/T boxes; (metrics.json, the device sim's sessions)."""
    sets = [a for s in settings for a in ("--set", s)] + (["--poll-idle"] if poll_idle else [])
    exoctl = [sys.executable, "-m", "exoctl.cli"]
    served = out.parent / f"{out.name}-served.toml"
    sim_options = (
        ["--hardware", hardware_file, "--hardware-out", str(served)] if hardware_file else []
    )
    run_target = ["--hardware", str(served)] if hardware_file else []
    sim = subprocess.Popen(
        [
            *exoctl,
            "device",
            "sim",
            scenario,
            "--listen",
            "127.0.0.1:0",
            "--cpu",
            str(DEVICE_CPU),
            "--priority",
            str(PRIORITY),
            *sim_options,
            *sets,
        ],
        stdout=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        url = sim.stdout.readline().split()[-1]
        subprocess.run(
            [
                *exoctl,
                "run",
                scenario,
                *(run_target or ["--device", url]),
                "--cpu",
                str(RUNNER_CPU),
                "--priority",
                str(PRIORITY),
                "--out",
                str(out),
                "--quiet",
                *sets,
            ],
            check=True,
            stdout=subprocess.DEVNULL,
        )
        sessions = [
            json.loads(line)
            for line in sim.communicate(timeout=120)[0].splitlines()
            if line.startswith("{")
        ]
    finally:
        if sim.poll() is None:
            os.killpg(sim.pid, signal.SIGKILL)
            sim.wait()
    return json.loads((out / "metrics.json").read_text()), sessions


def metric(metrics: dict, key):
    for part in key if isinstance(key, tuple) else (key,):
        metrics = metrics[part]
    return metrics


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=60.0, help="s per run (default 60)")
    parser.add_argument("--json", help="write every number here")
    parser.add_argument(
        "--poll-idle", action="store_true", help="keep both CPUs out of idle (see above)"
    )
    parser.add_argument(
        "--hardware",
        action="store_true",
        help="at the hardware files' periods, also over CiA 402 and Net F/T (see above)",
    )
    args = parser.parse_args()
    from exoctl import _core, scenarios

    print(
        f"kernel {os.uname().release}; loop on CPU {RUNNER_CPU}, device sim "
        f"on CPU {DEVICE_CPU}, SCHED_FIFO {PRIORITY}; {args.duration:g} s "
        f"per run{'; both CPUs polled when idle' if args.poll_idle else ''}"
    )
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for scenario, settings_for in SCENARIOS.items():
            settings = settings_for(args.duration)
            if args.hardware:
                settings = hardware.scenario_overrides(hardware.load(HARDWARE[scenario]), settings)
            config = scenarios.load(scenario, settings)
            period_us = round(config["plant"]["control_period_s"] * 1e6)
            started = time.time()
            result, simulated = scenarios.evaluate(config)
            simulated_log = next(iter(result["logs"].values()))
            print(
                f"\n{scenario} ({period_us} us; in-process "
                f"simulation {time.time() - started:.0f} s)"
            )
            for load in (False, True):
                spinner = busy(DEVICE_CPU) if load else None
                try:
                    pollers = (
                        [_core.device.IdlePoller(cpu) for cpu in (DEVICE_CPU, RUNNER_CPU)]
                        if args.poll_idle
                        else []
                    )
                    floor = cyclictest(period_us, args.duration)
                    for poller in pollers:
                        poller.stop()
                    runs = {}
                    for transport in ("udp", "cia402") if args.hardware else ("udp",):
                        folder = Path(tmp) / f"{scenario}-{load}-{transport}"
                        file = HARDWARE[scenario] if transport == "cia402" else None
                        runs[transport] = (
                            folder,
                            *device_run(scenario, settings, folder, args.poll_idle, file),
                        )
                finally:
                    if spinner is not None:
                        os.killpg(spinner.pid, signal.SIGKILL)
                        spinner.wait()
                for transport, (folder, metrics, sessions) in runs.items():
                    case = {
                        "scenario": scenario,
                        "period_us": period_us,
                        "load": load,
                        "poll_idle": args.poll_idle,
                        "floor": floor,
                    }
                    results.append(
                        report_row(
                            case, transport, folder, metrics, sessions, simulated, simulated_log
                        )
                    )
                if "cia402" in runs:  # the last two rows: the exoctl protocol's, CiA 402's
                    udp, cia = results[-2]["metrics"], results[-1]["metrics"]
                    for key in cia:
                        print(
                            f"  {'':14s} {key}: CiA 402 {cia[key][0]:.4g}, exoctl protocol "
                            f"{udp[key][0]:.4g} ({(cia[key][0] / udp[key][0] - 1) * 100:+.1f} %)"
                        )
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1) + "\n")
    return 0


def report_row(case, transport, folder, metrics, sessions, simulated, simulated_log) -> dict:
    """One run's row, printed; `case`: the scenario, period_us, load, poll_idle and the floor
    (cyclictest) it ran with."""
    from exoctl.sim.log import Log

    scenario, period_us, floor = case["scenario"], case["period_us"], case["floor"]

    loop, link = metrics["loop"], metrics["link"]
    row = {
        "scenario": scenario,
        "period_us": period_us,
        "load": case["load"],
        "transport": transport,
        "poll_idle": case["poll_idle"],
        "cyclictest": floor,
        "loop": loop,
        "link": link,
        "device": sessions[0] if sessions else None,
        "bus": metrics.get("bus"),
        "supervisor_final_level": metrics["supervisor_final_level"],
        "stops": [
            f
            for f in metrics["faults"]
            if f["source"] == "supervisor" and f["action"] in ("safe_stop", "emergency_stop")
        ],
        "metrics": {str(k): (metric(metrics, k), metric(simulated, k)) for k in METRICS[scenario]},
    }
    device_log = Log.load(folder / "log.h5")
    for sensor in SENSORS[scenario]:
        row["metrics"][f"interaction_force_rms_n/{sensor}"] = (
            interaction_force_rms(device_log, sensor),
            interaction_force_rms(simulated_log, sensor),
        )
    w, c = loop["wakeup_latency_us"], loop["compute_us"]
    print(
        f"  {transport}: load {f'on CPU {DEVICE_CPU}' if case['load'] else 'none':9s} cyclictest "
        "p50/p99/p99.9/max "
        f"{floor['p50']:.0f}/{floor['p99']:.0f}/{floor['p999']:.0f}/{floor['max']:.0f} "
        f"us, {floor['later_than_period']} of {floor['samples']} later than the period"
    )
    print(
        f"  {'':14s} runner     p50/p99/p99.9/max "
        f"{w['p50']:.0f}/{w['p99']:.0f}/{w['p999']:.0f}/{w['max']:.0f} us, "
        f"deadline misses {loop['deadline_misses']} of {loop['cycles']}; compute "
        f"p99.9 {c['p999']:.1f} us ({c['p999'] / period_us * 100:.1f} % of the "
        f"period; the thread's CPU time {loop['compute_cpu_us']['p999']:.1f} "
        f"us), send p99.9 {loop['send_us']['p999']:.1f} us"
    )
    if sessions and transport == "udp":
        rt = sessions[0]["round_trip_us"]
        print(
            f"  {'':14s} round trip p50/p99/max "
            f"{rt['p50']:.0f}/{rt['p99']:.0f}/{rt['max']:.0f} us; "
            f"device pacing misses {sessions[0]['pacing_misses']}, "
            f"watchdog cycles {sessions[0]['watchdog_cycles']}"
        )
    print(
        f"  {'':14s} link: received {link['received']}, lost {link['lost']}, "
        f"late {link['late']}, link lost {link['lost_link']}; supervisor "
        f"{metrics['supervisor_final_level']}"
    )
    if row["bus"] is not None:
        bus = row["bus"]
        print(
            f"  {'':14s} bus: SYNCs {bus['syncs']}, TPDOs missed {bus['tpdos_missed']}, late "
            f"{bus['tpdos_late']}, EMCY {bus['emcy']}, heartbeat timeouts "
            f"{bus['heartbeat_timeouts']}"
        )
    for stop in row["stops"][:1]:  # what brought the safe state first
        print(
            f"  {'':14s} first stop: {stop['kind']} at {stop['time_s']:.3f} s "
            f"(value {stop['value']:.4g}, limit {stop['limit']:.4g}), {stop['action']}"
        )
    for key, (on_device, in_process) in row["metrics"].items():
        print(
            f"  {'':14s} {key}: device {on_device:.4g}, simulation {in_process:.4g} "
            f"({(on_device / in_process - 1) * 100:+.1f} %)"
        )
    return row


if __name__ == "__main__":
    sys.exit(main())
