"""The device path end to end: `exoctl device sim` in a second process on the loopback, and
`exoctl run --device` against it. Every correctness test runs in lockstep (both sides
`--lockstep`), so that it does not depend on the machine's timing: the log equals the in-process
run's bit for bit, a silence and each injected link fault are counted exactly, the handshake
refuses a mismatch by name. A few short wall-clock runs remain, and skip when the machine stalled
the loop."""

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cli_process import device_sim
from exoctl import cli, scenarios

# A short L-Exos force/position run: 1.3 s of reaching at 0.3 ms.
# 1 s moves: faster than the scenario's differentiator (L = 1 rad/s^2) follows, so these device
# runs take the model-based observer's velocity.
# 1.3 s of real time with the earlier defaults, mu = 10 and the start from g(q0): the scenario's
# model-free start adds 4.5 s, and longer real-time runs meet more of this VM's stalls (20 % of
# the cycles late under load, a safe stop); with mu = 30 these fast moves, which bounce the handle,
# end in a force-jump safe stop (BENCHMARKS.md, issue 14). The start itself runs on the device in
# test_ctrl_c_ends_the_run_through_the_hold_and_keeps_the_log.
# This VM preempts the real-time thread for up to ~1 ms at a time, at times in three cycles
# running (one cycle's compute took 984 us): at 0.3 ms that is three periods in a row over 1.5 of
# it, the supervisor's default overrun limit, and a safe stop that ends the comparison. The rule
# has its exact-threshold tests (test_safety.cpp); here it tolerates 10 (3 ms).
LEXOS = [
    "task.repetitions=1",
    "task.move_time_s=1.0",
    "task.hold_s=0.3",
    "task.settle_s=0.5",
    "task.force_period_s=1.0",
    "controller.velocity_estimate=model-observer",
    "controller.engage=model-gravity",
    "controller.mu=10",
    "safety.overrun_limit=10",
]
EXO = ["task.methods=['pid-admittance']", "task.move_time_s=0.6", "task.hold_s=0.2"]


def may_lock_memory() -> bool:
    import resource

    return (
        os.geteuid() == 0
        or resource.getrlimit(resource.RLIMIT_MEMLOCK)[0] == resource.RLIM_INFINITY
    )


def sessions(process) -> list[dict]:
    out, err = process.communicate(timeout=60)
    assert process.returncode == 0, err
    return [json.loads(line) for line in out.splitlines() if line.startswith("{")]


def lockstep_run(scenario, settings, out, *device_options, runner_options=()):
    """A lockstep session: the device sim with `device_options`, the runner; (metrics, sessions)."""
    with device_sim(scenario, settings, "--lockstep", *device_options) as (url, process):
        assert run_on_device(url, scenario, settings, out, "--lockstep", *runner_options) == 0
        served = sessions(process)
    return json.loads((out / "metrics.json").read_text()), served


def differing_channels(simulated, on_device) -> dict:
    """Each channel both logs have whose samples are not bit-identical (NaN equals NaN): its
    largest difference."""
    differ = {}
    for name in sorted(set(simulated.channels) & set(on_device.channels)):
        a, b = np.asarray(simulated[name], float), np.asarray(on_device[name], float)
        if a.shape != b.shape:
            differ[name] = f"shape {a.shape} != {b.shape}"
        elif not np.array_equal(a, b, equal_nan=True):
            differ[name] = float(np.nanmax(np.abs(a - b)))
    return differ


def run_on_device(url, scenario, settings, out, *options):
    # The device sim on CPU 0, the runner on CPU 1, both SCHED_FIFO (the defaults' priority). The
    # handshake's wait is long: a loaded machine may hold a paced device sim back for seconds.
    return cli.main(
        [
            "run",
            scenario,
            "--device",
            url,
            "--handshake-timeout-ms",
            "30000",
            "--out",
            str(out),
            "--quiet",
            "--cpu",
            "1",
            *[a for s in settings for a in ("--set", s)],
            *options,
        ]
    )


def within(device_value, simulated, fraction):
    return abs(device_value - simulated) <= fraction * abs(simulated)


def test_lexos_on_the_device_sim_matches_the_simulation(tmp_path, capsys):
    # This VM stalls a real-time thread for up to ~20 ms now and then (seen once in five runs
    # under load here): a tolerance of 30 ms keeps such a stall from a safe stop that would end
    # the comparison.
    with device_sim("lexos-force-position", LEXOS) as (url, process):
        assert (
            run_on_device(
                url, "lexos-force-position", LEXOS, tmp_path / "run", "--link-tolerance-ms", "30"
            )
            == 0
        )
        served = sessions(process)
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    # A wall-clock smoke test: where the machine held either loop back by more than 1 ms (a
    # third of the supervisor's overrun tolerance here), it measured the machine, not the path.
    stall = max(metrics["loop"]["wakeup_latency_us"]["max"] * 1e-6, served[0]["pacing_late_max_s"])
    if stall > 1e-3:
        pytest.skip(f"the machine stalled a loop for {stall * 1e3:.1f} ms")
    _, simulated = scenarios.evaluate(scenarios.load("lexos-force-position", LEXOS))
    for key in ("force_rmse_n", "position_rmse_m"):
        assert within(metrics[key], simulated[key], 0.25), (key, metrics[key], simulated[key])
    # A sign error in the force law drives lambda away from 2.5 N by far more than half of it.
    assert metrics["force_rmse_n"] < 0.5 * 2.5
    cycles = round(1.3 / 0.0003)  # one move of 1 s and a hold of 0.3 s
    assert metrics["loop"]["cycles"] == cycles
    assert metrics["link"]["received"] >= cycles - 50 and not metrics["link"]["lost_link"]
    assert metrics["device"]["url"] == url and metrics["device"]["protocol_version"] == 3
    # The device's round trips reach the controller in its states: those of the states it used
    # (all but the last, and but those a late cycle read in a burst and passed over).
    ours, theirs = metrics["link"]["round_trip_us"], served[0]["round_trip_us"]
    assert set(ours) == {"p50", "p99", "max"} and ours["max"] <= theirs["max"]
    assert 0.5 * theirs["p50"] <= ours["p50"] <= theirs["p99"], (ours, theirs)
    # A wake-up later than half a period is an overrun, which the supervisor reports (degraded:
    # the same torque, limited); the floor of this VM has them. No safe stop.
    assert metrics["supervisor_final_level"]["run"] in ("running", "degraded")
    assert len(served) == 1 and served[0]["watchdog_cycles"] == 0
    # The loop thread's CPU time in its compute is the step's own work, some microseconds, and part
    # of that compute's wall time: to within the two clocks' reading order, but for a few cycles
    # (2-41 of 4,333 more than 1 us over, up to 37.6 us, in three runs here: the guest's CPU clock
    # less its steal time does not keep exact step with CLOCK_MONOTONIC).
    from exoctl.sim.log import Log

    log = Log.load(tmp_path / "run" / "log.h5")
    cpu, wall = log["loop/compute_cpu_us"], log["loop/compute_us"]
    assert 1.0 < np.median(cpu) <= np.median(wall) and np.percentile(cpu - wall, 99) <= 3.0
    assert metrics["loop"]["compute_cpu_us"]["p50"] == pytest.approx(np.median(cpu))
    assert {"config.toml", "log.h5", "metrics.json", "report.html"} <= {
        p.name for p in (tmp_path / "run").iterdir()
    }


LOCKSTEP_LEXOS = [
    "task.repetitions=1",
    "task.move_time_s=1.0",
    "task.hold_s=0.3",
    "task.settle_s=0.5",
]


@pytest.mark.parametrize(
    "scenario, settings",
    [("lexos-force-position", LOCKSTEP_LEXOS), ("exoul7-admittance", EXO)],
)
def test_a_lockstep_device_run_logs_what_the_in_process_run_logs_bit_for_bit(
    tmp_path, scenario, settings
):
    # The same plant, controller, references and supervisor, with the real protocol, codec and
    # runner between them: each state the device sends is the in-process sample, each command
    # the in-process torque, applied in the same period (the device waits for it). q and dq as
    # measured, the wrenches, tau_command, the references, every controller and supervisor
    # channel, and the time stamps: equal to the last bit.
    from exoctl.sim.log import Log

    metrics, served = lockstep_run(scenario, settings, tmp_path / "run")
    result, simulated_metrics = scenarios.evaluate(scenarios.load(scenario, settings))
    simulated = next(iter(result["logs"].values()))
    on_device = Log.load(tmp_path / "run" / "log.h5")
    assert len(on_device.time) == len(simulated.time) > 1000
    shared = set(simulated.channels) & set(on_device.channels)
    assert {"q_measured", "dq_measured", "tau_command", "supervisor/level", "time"} <= shared
    assert sum(name.startswith("controller/") for name in shared) >= 5
    assert differing_channels(simulated, on_device) == {}
    assert metrics["device"]["lockstep"] and metrics["loop"]["deadline_misses"] == 0
    assert metrics["link"]["received"] == len(simulated.time) and not metrics["link"]["lost_link"]
    assert served[0]["commands"] == len(simulated.time) and served[0]["late_commands"] == 0
    assert metrics["supervisor_final_level"] == simulated_metrics["supervisor_final_level"]


def test_a_silence_in_lockstep_loses_the_link_on_its_eleventh_cycle_and_the_watchdog_holds(
    tmp_path,
):
    # 1 ms periods. The device is silent from the state of device time 0.5 s, state 499 (device
    # time (k + 1) ms), for 0.2 s. The runner's tolerance is 10 cycles: its 11th silent cycle,
    # 509, loses the link; a silent cycle's time is the last state's (498 ms) and a period per
    # cycle since, so 509 ms. The device heard its last command in period 498 and holds once more
    # than its watchdog's 20 ms have passed: period 519, device time 520 ms.
    metrics, served = lockstep_run(
        "exoul7-admittance", EXO, tmp_path / "run", "--link-drop-at", "0.5:0.2"
    )
    link = metrics["link"]
    assert link["lost_link"] and link["lost_link_at_s"] == pytest.approx(0.509, abs=1e-9)
    assert served[0]["watchdog_since_s"] == pytest.approx(0.520, abs=1e-9)
    assert link["lost"] == 200  # the gap the silence left, counted when state 699 came
    assert metrics["supervisor_final_level"] == {"pid-admittance": "safe_stop"}
    assert any(
        f["kind"] == "sensor_stale" for f in metrics["faults"] if f["source"] == "supervisor"
    )
    assert metrics["loop"]["cycles"] == 3200  # the log is complete past the silence


def idle_threads_cpus(pid="self") -> list[str]:
    """The CPUs each SCHED_IDLE thread of process `pid` may run on (/proc), as /proc writes them."""
    found = []
    for task in os.listdir(f"/proc/{pid}/task"):
        try:
            stat = open(f"/proc/{pid}/task/{task}/stat").read()
            status = open(f"/proc/{pid}/task/{task}/status").read()
        except (
            FileNotFoundError,
            ProcessLookupError,
        ):  # the thread ended before the open, or before the read
            continue
        if int(stat[stat.rindex(")") + 2 :].split()[38]) == os.SCHED_IDLE:  # field 41: the policy
            found += [
                line.split()[1]
                for line in status.splitlines()
                if line.startswith("Cpus_allowed_list:")
            ]
    return found


def test_poll_idle_keeps_each_loops_cpu_out_of_idle_while_it_runs(tmp_path):
    import threading

    assert idle_threads_cpus() == []
    seen, running = set(), threading.Event()

    def sample():  # the runner's poller lives in this process while its loop runs
        while not running.wait(0.02):
            seen.update(idle_threads_cpus())

    with device_sim("exoul7-admittance", EXO, "--poll-idle") as (url, process):
        assert idle_threads_cpus(process.pid) == ["0"]  # the device sim's, on its CPU
        # The device sim's memory is locked, as the runner's is, where the process may lock it.
        locked_kb = next(
            int(line.split()[1])
            for line in open(f"/proc/{process.pid}/status")
            if line.startswith("VmLck:")
        )
        assert (locked_kb > 0) == may_lock_memory(), locked_kb
        sampler = threading.Thread(target=sample)
        sampler.start()
        try:
            assert (
                run_on_device(url, "exoul7-admittance", EXO, tmp_path / "run", "--poll-idle") == 0
            )
        finally:
            running.set()
            sampler.join()
        sessions(process)
    assert seen == {"1"}  # the runner's, on the loop's CPU
    assert idle_threads_cpus() == []  # stopped with the loop


@pytest.mark.parametrize(
    "command",
    [
        ["run", "exoul7-admittance", "--device", "udp://127.0.0.1:9", "--out", "RUN"],
        ["device", "sim", "exoul7-admittance", "--listen", "127.0.0.1:0"],
    ],
)
def test_poll_idle_without_a_cpu_is_one_line(tmp_path, capsys, command):
    command = [str(tmp_path / "run") if a == "RUN" else a for a in command]
    assert cli.main([*command, "--poll-idle", "--cpu", "-1"]) == 2
    assert (
        capsys.readouterr().err
        == "exoctl: error: --poll-idle needs --cpu: it keeps the loop's CPU out of idle\n"
    )
    assert not (tmp_path / "run").exists()


def test_a_mismatched_device_is_refused_in_one_line(tmp_path, capsys):
    with device_sim("lexos-force-position", LEXOS + ["plant.control_period_s=0.0006"]) as (
        url,
        process,
    ):
        assert run_on_device(url, "lexos-force-position", LEXOS, tmp_path / "run") == 2
        os.killpg(process.pid, signal.SIGTERM)
    err = capsys.readouterr().err
    assert err == (
        f"exoctl: error: the device at {url.removeprefix('udp://')} refused: "
        "the device's control period is 600000 ns, the scenario's 300000 ns\n"
    )
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize(
    "url", ["udp://localhost:5000", "udp://127.0.0.1:70000", "tcp://127.0.0.1:5000"]
)
def test_a_bad_device_address_is_one_line(tmp_path, capsys, url):
    assert run_on_device(url, "lexos-force-position", LEXOS, tmp_path / "run") == 2
    err = capsys.readouterr().err
    assert (
        err
        == f"exoctl: error: --device '{url}': expected udp://IPv4:PORT, e.g. udp://127.0.0.1:5000\n"
    )


def test_no_device_is_one_line(tmp_path, capsys):
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as quiet:
        quiet.bind(("127.0.0.1", 0))
        port = quiet.getsockname()[1]
        assert (
            run_on_device(
                f"udp://127.0.0.1:{port}",
                "lexos-force-position",
                LEXOS,
                tmp_path / "run",
                "--handshake-timeout-ms",
                "250",
            )
            == 2
        )
    assert (
        capsys.readouterr().err
        == f"exoctl: error: no device answered at udp://127.0.0.1:{port} within 0.25 s\n"
    )


def test_ctrl_c_ends_the_run_through_the_hold_and_keeps_the_log(tmp_path):
    """SIGINT to `exoctl run --device` mid-run: hold commands, then the run folder up to there,
    130."""
    import time

    long = ["task.repetitions=1", "task.move_time_s=20.0", "task.hold_s=0.0", "task.settle_s=0.5"]
    with device_sim("lexos-force-position", long) as (url, sim):
        run = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "exoctl.cli",
                "run",
                "lexos-force-position",
                "--device",
                url,
                "--cpu",
                "1",
                "--out",
                str(tmp_path / "run"),
                "--quiet",
                *[a for s in long for a in ("--set", s)],
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
        try:
            # The handshake is the last step before the loop: the device's session line.
            assert sim.stdout.readline().startswith("session run: controller 127.0.0.1:")
            time.sleep(1.0)
            os.killpg(run.pid, signal.SIGINT)
            _, err = run.communicate(timeout=60)
        finally:
            if run.poll() is None:
                os.killpg(run.pid, signal.SIGKILL)
                run.wait()
        os.killpg(sim.pid, signal.SIGTERM)
    assert run.returncode == 130, err
    assert err.endswith(
        "exoctl: interrupted: the device was sent its hold; the run folder has the log up to it\n"
    )
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["loop"]["stopped"]
    cycles = metrics["loop"]["cycles"]
    assert 100 < cycles < round(20.0 / 0.0003)
    from exoctl.sim.log import Log

    hold = Log.load(tmp_path / "run" / "log.h5")["link/hold"]
    assert len(hold) == cycles
    assert (
        list(hold[-10:]) == [1.0] * 10 and hold[0] == 0.0
    )  # the last 10 cycles (stop_cycles) held


# Each link fault the device sim injects (seeded: the same draws each run), against what the
# runner counted, exactly: in lockstep every packet of a period reaches the runner in that
# period's cycle. One state per period at 1 ms, 3.2 s: a dropped, corrupted or held-back state
# leaves a gap (lost), counted when the next state comes; a held-back one arrives after the next
# (reordered); a duplicate is counted once more.
@pytest.mark.parametrize(
    "option, device_count, runner_counts",
    [
        ("--link-loss", "states_dropped", {"lost": 1}),
        ("--link-corrupt", "states_corrupted", {"corrupt": 1, "lost": 1}),
        ("--link-duplicate", "states_duplicated", {"duplicated": 1}),
        ("--link-reorder", "states_held_back", {"reordered": 1, "lost": 1}),
    ],
)
def test_each_injected_link_fault_is_counted_by_the_runner(
    tmp_path, option, device_count, runner_counts
):
    metrics, served = lockstep_run("exoul7-admittance", EXO, tmp_path / "run", option, "0.02")
    link = metrics["link"]
    injected = served[0][device_count]
    assert 30 <= injected <= 100  # 2 % of 3200
    for key, per_fault in runner_counts.items():
        assert link[key] == injected * per_fault, (key, link, served[0])
    for key in {"lost", "corrupt", "duplicated", "reordered"} - set(runner_counts):
        assert link[key] == 0, (key, link)
    assert not link["lost_link"]


@pytest.mark.parametrize(
    "device_options, runner_options, reason",
    [
        (("--lockstep",), (), "the device runs in lockstep and the runner does not"),
        ((), ("--lockstep",), "the runner runs in lockstep and the device does not"),
    ],
)
def test_lockstep_on_one_side_only_is_refused_in_one_line(
    tmp_path, capsys, device_options, runner_options, reason
):
    with device_sim("exoul7-admittance", EXO, *device_options) as (url, process):
        assert run_on_device(url, "exoul7-admittance", EXO, tmp_path / "run", *runner_options) == 2
        os.killpg(process.pid, signal.SIGTERM)
    assert capsys.readouterr().err == (
        f"exoctl: error: the device at {url.removeprefix('udp://')} refused: {reason} "
        "(--lockstep on both sides)\n"
    )
    assert not (tmp_path / "run").exists()


def test_settings_the_device_sim_was_not_given_are_refused_by_section(tmp_path, capsys):
    # The case: the runner's --set task.repetitions=2, a device sim without it.
    with device_sim("lexos-force-position", LOCKSTEP_LEXOS, "--lockstep") as (url, process):
        settings = [*LOCKSTEP_LEXOS, "task.repetitions=2"]
        assert (
            run_on_device(url, "lexos-force-position", settings, tmp_path / "run", "--lockstep")
            == 2
        )
        os.killpg(process.pid, signal.SIGTERM)
    assert capsys.readouterr().err == (
        f"exoctl: error: the device at {url.removeprefix('udp://')} refused: the device's [task] "
        "settings differ: give both sides the same --set\n"
    )


DEVICE_RUNNER = Path(__file__).resolve().parents[1] / "build" / "core" / "device_runner"


def exported_controller(folder: Path) -> Path:
    """`exoctl controller export` of the short L-Exos run (LEXOS) into folder/controller.toml."""
    path = folder / "controller.toml"
    sets = [a for s in LEXOS for a in ("--set", s)]
    assert cli.main(["controller", "export", "lexos-force-position", "-o", str(path), *sets]) == 0
    return path


def test_a_labs_cpp_program_runs_seed_003_from_the_file_exoctl_writes(tmp_path):
    # `exoctl controller export` writes the scenario's resolved controller; examples/device_runner
    # (C++, no Python) builds it with the factory the bindings use and runs it in lockstep against
    # the device sim. It runs without the supervisor, so its force error is that of the
    # in-process run without one (safety.enabled=off), to the last bit printed.
    import tomllib

    controller_file = exported_controller(tmp_path)
    exported = tomllib.loads(controller_file.read_text())
    assert exported["device"]["robot"] == "l-exos" and exported["setup"]["law"]["mu"] == 10.0
    unsupervised = scenarios.load("lexos-force-position", [*LEXOS, "safety.enabled=off"])
    result, simulated = scenarios.evaluate(unsupervised)
    log = result["logs"]["run"]
    with device_sim("lexos-force-position", LEXOS, "--lockstep") as (url, process):
        ran = subprocess.run(
            [str(DEVICE_RUNNER), str(controller_file), url, "--lockstep", "--priority", "0"],
            capture_output=True,
            text=True,
            timeout=120,
        )
        sessions(process)
    assert ran.returncode == 0, ran.stderr
    fields = ran.stdout.split()
    measured = dict(zip(fields[::2], fields[1::2], strict=True))
    assert int(measured["cycles"]) == len(log.time) == exported["device"]["cycles"]
    assert float(measured["force_rmse_n"]) == pytest.approx(simulated["force_rmse_n"], rel=1e-15)
    assert simulated["force_rmse_n"] < 0.5 * 2.5  # the law works: lambda near lambda_d
    assert measured["lost"] == "0" and measured["link_lost"] == "no"


@pytest.mark.parametrize(
    "edit, message",
    [
        (("mu = 10.0", "mu = 10.0\nmu_typo = 1.0"), "setup.law.mu_typo: no such field"),
        (("mu = 10.0", 'mu = "ten"'), "setup.law.mu: expected a number"),
    ],
)
def test_the_cpp_program_refuses_a_bad_controller_file_in_one_line(tmp_path, edit, message):
    controller_file = exported_controller(tmp_path)
    text = controller_file.read_text()
    assert edit[0] in text
    controller_file.write_text(text.replace(edit[0], edit[1], 1))
    ran = subprocess.run(
        [str(DEVICE_RUNNER), str(controller_file), "udp://127.0.0.1:9"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert (ran.returncode, ran.stdout) == (2, "")
    assert ran.stderr == f"device_runner: error: {message}\n"


def test_lockstep_without_a_device_is_one_line(tmp_path, capsys):
    assert cli.main(["run", "lexos-reaching", "--lockstep", "--out", str(tmp_path / "run")]) == 2
    assert capsys.readouterr().err == (
        "exoctl: error: --lockstep needs --device or --hardware: it paces a device run by the "
        "device's states\n"
    )
    assert not (tmp_path / "run").exists()


def test_a_robot_file_is_described_by_what_it_is_not_where_it_lies(tmp_path):
    # The handshake's robot and settings name a robot file by its model, not its path: the same
    # file by two paths (one longer than the protocol's 31-character name) describes one device;
    # the same file with one link mass changed describes another.
    from types import SimpleNamespace

    from exoctl import device, models

    text = (scenarios.DATA / "robots" / "cuff-arm.xml").read_text()
    near, far, heavier = (
        tmp_path / "a.xml",
        tmp_path / ("d" * 40) / "cuff-arm.xml",
        tmp_path / "h.xml",
    )
    far.parent.mkdir()
    near.write_text(text)
    far.write_text(text)
    assert text.count('mass="0.3"') >= 1
    heavier.write_text(text.replace('mass="0.3"', 'mass="0.31"', 1))

    def described(path):
        robot = models.load(path)
        plant = SimpleNamespace(
            robot=robot,
            model=SimpleNamespace(nu=len(robot.actuated_joints)),
            config=SimpleNamespace(control_period=1e-3),
        )
        config = scenarios.load("cuff-arm-admittance", [f"scenario.robot={path}"])
        d = device.description(plant, config, lockstep=True)
        return d.robot, list(d.settings)

    assert described(near) == described(far)
    assert described(near)[0].startswith("cuff-arm-")
    assert described(heavier)[0] != described(near)[0]
    assert described(heavier)[1][0] != described(near)[1][0]  # the scenario section
