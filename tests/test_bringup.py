"""exoctl device check (exoctl.bringup, docs/bring-up.md): every verdict against its threshold.

The PC's lines read a fake /sys and /proc tree made here, with SCHED_FIFO and cyclictest given,
so each verdict is exact; cyclictest's parsing reads a recorded histogram. The bus's lines run
the C++ master against exoctl's served CiA 402 drives in lockstep, and the exoctl protocol's
against `exoctl device sim --lockstep`: their counts do not depend on the machine's timing (the
round trip, a wall-clock time, is checked for its shape only). One smoke test runs the real
cyclictest briefly and checks only the report's shape.
"""

from __future__ import annotations

import gzip
import json
import threading

import numpy as np
import pytest

from cli_process import device_sim, exoctl
from exoctl import _core, bringup, hardware
from exoctl.cli import main

MS = 1e-3  # the period of the PC tests


def tree(tmp_path, files: dict) -> str:
    for path, text in files.items():
        p = tmp_path / path
        p.parent.mkdir(parents=True, exist_ok=True)
        if path.endswith(".gz"):
            p.write_bytes(gzip.compress(text.encode()))
        else:
            p.write_text(text)
    return tmp_path


LIMITS = "Limit                     Soft Limit           Hard Limit           Units\n"
THIS_VM = {  # as this Firecracker VM reads (BENCHMARKS.md)
    "proc/sys/kernel/version": "#1 SMP PREEMPT_DYNAMIC @0\n",
    "proc/config.gz": "CONFIG_PREEMPT_DYNAMIC=y\nCONFIG_PREEMPT_NONE=y\n",
    "proc/cmdline": "console=ttyS0 quiet\n",
    "sys/devices/system/cpu/cpuidle/current_driver": "none\n",
    "sys/devices/system/cpu/cpu0/topology/core_id": "0\n",
    "sys/devices/system/cpu/cpu1/topology/core_id": "1\n",
    "sys/devices/system/cpu/isolated": "\n",
    "proc/sys/kernel/sched_rt_runtime_us": "950000\n",
    "proc/sys/kernel/sched_rt_period_us": "1000000\n",
    "proc/self/limits": LIMITS + "Max locked memory  8388608  8388608  bytes\n",
    "proc/self/status": "Name:\tpython\nCapEff:\t0000000000000000\n",
}


def state(cpu, k, name, latency, disabled=0):
    base = f"sys/devices/system/cpu/cpu{cpu}/cpuidle/state{k}/"
    return {base + "name": name, base + "latency": str(latency), base + "disable": str(disabled)}


TUNED_RT = {
    "proc/sys/kernel/version": "#1 SMP PREEMPT_RT Debian 6.1.0-rt\n",
    "sys/kernel/realtime": "1\n",
    "proc/cmdline": "isolcpus=1 nohz_full=1\n",
    "sys/devices/system/cpu/cpuidle/current_driver": "intel_idle\n",
    **state(0, 0, "POLL", 0),
    **state(0, 1, "C1", 2),
    **state(0, 2, "C6", 133, disabled=1),
    **state(1, 0, "POLL", 0),
    **state(1, 1, "C1E", 50),  # 50 us: CSTATE_EXIT_MAX x 1 ms, just inside
    "sys/devices/system/cpu/cpu0/cpufreq/scaling_governor": "performance\n",
    "sys/devices/system/cpu/cpu1/cpufreq/scaling_governor": "performance\n",
    "sys/devices/system/cpu/isolated": "1\n",
    "sys/devices/system/cpu/nohz_full": "1\n",
    "proc/sys/kernel/sched_rt_runtime_us": "-1\n",
    "proc/sys/kernel/sched_rt_period_us": "1000000\n",
    "proc/self/limits": LIMITS + "Max locked memory  unlimited  unlimited  bytes\n",
    "proc/self/status": "CapEff:\t0000000000000000\n",
}

# cyclictest -m -p 80 -t 1 -a 1 -i 1000 -D 1 -q -h 20000, as it prints (rows cut to those > 0):
# 1000 wake-ups, 990 at 5 us, 8 at 30 us, 1 at 1000 us (on time), 1 at 1001 us (late).
RECORDED = """# /dev/cpu_dma_latency set to 0us
# Histogram
000000 000000
000005 000990
000030 000008
001000 000001
001001 000001
019999 000000
# Total: 000001000
# Min Latencies: 00005
# Avg Latencies: 00007
# Max Latencies: 01001
# Histogram Overflows: 00000
# Histogram Overflow at cycle number:
# Thread 0:
"""


def verdicts(lines):
    return {x["name"]: x["ok"] for x in lines}


def fake_floor(result):
    return lambda period_us, polled: result[polled]


PARSED = bringup.parse_cyclictest(RECORDED, 1000)


def test_this_vm_fails_preemption_idle_isolation_and_memlock(tmp_path):
    lines = bringup.pc_lines(
        MS, 1, 1.0, tree(tmp_path, THIS_VM), (True, "granted"), fake_floor([PARSED, PARSED])
    )
    assert verdicts(lines) == {
        "preemption": False,
        "cpuidle": False,
        "governor": True,  # no cpufreq policy: the host sets the frequency
        "isolcpus": False,
        "nohz_full": False,
        "sched_rt_runtime": True,  # 950000 of 1000000: RT_RUNTIME_MIN exactly
        "memlock": False,
        "SCHED_FIFO": True,
        "cyclictest": True,  # 1 late of 1000: LATE_WAKEUP_MAX exactly
        "cyclictest --poll-idle": True,
    }
    assert lines[0]["value"].startswith("PREEMPT_DYNAMIC (uname -v: #1 SMP PREEMPT_DYNAMIC @0)")
    assert lines[1]["value"] == "no cpuidle driver: an idle CPU halts"
    assert "--poll-idle" in lines[1]["fix"]
    assert all(x["fix"] for x in lines if not x["ok"]) and not any(
        x["fix"] for x in lines if x["ok"]
    )


def test_a_tuned_preempt_rt_machine_passes_every_pc_line(tmp_path):
    lines = bringup.pc_lines(
        MS, 1, 1.0, tree(tmp_path, TUNED_RT), (True, "granted"), fake_floor([PARSED, PARSED])
    )
    assert all(verdicts(lines).values()), [x for x in lines if not x["ok"]]
    assert lines[1]["data"]["deepest_enabled_latency_us"] == 50  # C6 (133 us) is disabled


@pytest.mark.parametrize(
    "changes, name, ok",
    [
        ({**state(1, 1, "C1E", 51)}, "cpuidle", False),  # 51 us > 5 % of 1 ms
        ({"proc/sys/kernel/sched_rt_runtime_us": "950000"}, "sched_rt_runtime", True),
        ({"proc/sys/kernel/sched_rt_runtime_us": "949999"}, "sched_rt_runtime", False),
        ({"proc/self/limits": LIMITS + "Max locked memory  1073741824  x  bytes"}, "memlock", True),
        (
            {"proc/self/limits": LIMITS + "Max locked memory  1073741823  x  bytes"},
            "memlock",
            False,
        ),
        (  # CAP_IPC_LOCK (bit 14): the limit does not apply
            {
                "proc/self/limits": LIMITS + "Max locked memory  65536  x  bytes",
                "proc/self/status": "CapEff:\t0000000000004000\n",
            },
            "memlock",
            True,
        ),
        ({"sys/devices/system/cpu/cpu1/cpufreq/scaling_governor": "powersave"}, "governor", False),
        ({"sys/devices/system/cpu/isolated": "0"}, "isolcpus", False),  # not the loop's CPU 1
        ({"sys/devices/system/cpu/isolated": "0-3"}, "isolcpus", True),
        ({"sys/kernel/realtime": "0", "proc/sys/kernel/version": "#1 SMP"}, "preemption", False),
    ],
)
def test_each_pc_threshold_just_inside_and_outside(tmp_path, changes, name, ok):
    root = tree(tmp_path, {**TUNED_RT, **changes})
    lines = bringup.pc_lines(MS, 1, 1.0, root, (True, ""), fake_floor([PARSED, PARSED]))
    assert verdicts(lines)[name] is ok


def test_preempt_rt_from_the_kernel_config_and_idle_poll_without_a_driver(tmp_path):
    root = tree(
        tmp_path,
        {
            **THIS_VM,
            "proc/config.gz": "CONFIG_PREEMPT_RT=y\n",
            "proc/cmdline": "quiet idle=poll\n",
        },
    )
    lines = bringup.pc_lines(
        MS,
        1,
        1.0,
        root,
        (False, "refused (Operation not permitted)"),
        fake_floor([PARSED, "cyclictest not found (Debian: rt-tests)"]),
    )
    v = verdicts(lines)
    assert (v["preemption"], v["cpuidle"], v["SCHED_FIFO"], v["cyclictest --poll-idle"]) == (
        True,
        True,
        False,
        False,
    )


def test_cyclictest_histogram_parsed_and_judged_at_the_late_wakeup_threshold():
    # The 1000 values as cyclictest counted them; their percentiles by numpy, independently.
    values = np.sort(np.r_[np.full(990, 5.0), np.full(8, 30.0), 1000.0, 1001.0])
    assert PARSED["p99"] == pytest.approx(np.percentile(values, 99))
    assert PARSED["p999"] == pytest.approx(np.percentile(values, 99.9))
    assert (PARSED["samples"], PARSED["max"], PARSED["later_than_period"]) == (1000, 1001.0, 1)
    inside = bringup.cyclictest_line("c", PARSED, 1000, "fix")  # 1 of 1000: 0.1 %
    assert inside["ok"]
    two_late = RECORDED.replace("001000 000001", "001000 000000").replace(
        "# Histogram Overflows: 00000", "# Histogram Overflows: 00001"
    )
    outside = bringup.parse_cyclictest(two_late, 1000)  # 999 in the histogram + 1 overflow
    assert (outside["samples"], outside["later_than_period"]) == (1000, 2)
    assert not bringup.cyclictest_line("c", outside, 1000, "fix")["ok"]
    assert bringup.histogram_us(100_000) == 100_001  # overflows are always later than the period


COMM = {
    "cycles": 1000,
    "period_s": 1e-3,
    "paced": True,
    "missed_syncs": 1,
    "records": 2000,
    "late_records": 2,
    "lost_of": 1000,
    "lost_records": 1,
    "successful_cycles": 999,
    "round_trip_us": np.r_[np.full(990, 100.0), np.full(10, 500.0)],
    "faults": [],
}


@pytest.mark.parametrize(
    "key, outside",
    [
        ("missed_syncs", 2),
        ("late_records", 3),
        ("lost_records", 2),
        ("successful_cycles", 998),
        ("round_trip_us", np.r_[np.full(980, 100.0), np.full(20, 501.0)]),
        ("faults", ["node 2 emcy 0x15400"]),
    ],
)
def test_each_communication_threshold_just_inside_and_outside(key, outside):
    assert all(x["ok"] for x in bringup.comm_lines(COMM, "TPDO"))
    lines = bringup.comm_lines({**COMM, key: outside}, "TPDO")
    assert [x["name"] for x in lines if not x["ok"]] == [
        {
            "missed_syncs": "missed SYNCs",
            "late_records": "late TPDOs",
            "lost_records": "lost TPDOs",
            "successful_cycles": "success rate",
            "round_trip_us": "round trip",
            "faults": "faults",
        }[key]
    ]


def test_a_sensor_line_judges_its_rate_and_status():
    assert bringup.sensor_line("s", 999.0, 1e-3, "ok")["ok"]
    assert not bringup.sensor_line("s", 998.9, 1e-3, "ok")["ok"]
    assert not bringup.sensor_line("s", 1000.0, 1e-3, "saturated")["ok"]
    w = np.zeros((11, 6))
    w[1::2, 0] = 1.0  # every reading differs from the one before: 10 new in 10 periods
    assert bringup.sensor_stream(w, 1e-3, [40] * 6) == (1000.0, "ok")
    assert bringup.sensor_stream(np.ones((11, 6)), 1e-3, [40] * 6) == (0.0, "ok")
    w[3, 2] = 120.0
    assert bringup.sensor_stream(w, 1e-3, [40, 40, 120, 2, 2, 2])[1] == "saturated"
    w[4, 1] = np.nan
    assert bringup.sensor_stream(w, 1e-3, [40] * 6)[1] == "non-finite readings"


# ------------------------------------------------------------------ the bus, against drives


SERVED_VENDOR, SERVED_PRODUCT = 0xE0C7, 402  # what exoctl's served drives say (0x1018)


def drive(joint, node, **keys):
    keys = {"vendor_id": SERVED_VENDOR, "product_code": SERVED_PRODUCT, **keys}
    return {"joint": joint, "node": node, **keys}


@pytest.fixture
def served():
    """exoctl's CiA 402 drives for nodes 1-3 on CAN-over-UDP on 127.0.0.1 (port 0), and a
    function giving the hardware file for `drives`, in lockstep, on that bus."""
    co = _core.device.canopen
    raw = {
        "bus": {"lockstep": True, "sync_period": 0.01},
        "drive": [drive(f"j{n}", n) for n in (1, 2, 3)],
    }
    _, configs = hardware.to_cpp(hardware.validate(raw), ["j1", "j2", "j3"], [0, 1, 2])
    server = co.DriveServer(gateway_port=0, drives=configs, period=0.01)
    thread = threading.Thread(target=server.serve, daemon=True)
    thread.start()

    def file(drives):
        import socket

        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:  # the master's port
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        server.connect(port)
        bus = {"gateway": f"udp://127.0.0.1:{server.port}", "local_port": port}
        bus |= {"lockstep": True, "sync_period": 0.01, "sdo_timeout": 0.05}
        return hardware.validate({"bus": bus, "drive": drives})

    try:
        yield file
    finally:
        server.stop()
        thread.join(timeout=5)
        assert not thread.is_alive()


def test_the_served_bus_passes_every_bus_and_communication_line(served):
    hw = served([drive(f"j{n}", n) for n in (1, 2, 3)])
    lines = bringup.canopen_lines(hw, 0.5, 0, -1)
    judged = {x["name"]: x["ok"] for x in lines if x["name"] != "round trip"}
    assert all(judged.values()), [x for x in lines if not x["ok"]]
    assert [x["name"] for x in lines if x["part"] == "bus"][:5] == [
        "node 1 (j1) present",
        "node 1 (j1) device type",
        "node 1 (j1) identity",
        "node 1 (j1) rated torque",
        "node 1 (j1) modes",
    ]
    by_name = {x["name"]: x for x in lines}
    assert by_name["node 2 (j2) identity"]["value"] == (
        "vendor 0x0000E0C7, product 0x00000192, revision 1, serial 2"
    )
    assert by_name["node 3 (j3) pdo mapping"]["value"] == (
        "rpdo1 0x6040:00 + 0x6071:00; tpdo1 0x6041:00 + 0x6064:00; tpdo2 0x606C:00 + 0x6077:00"
    )
    # 50 lockstep cycles of 3 drives' two TPDOs: all in, none late.
    assert by_name["success rate"]["data"] == {"rate": 1.0, "cycles": 50}
    assert by_name["lost TPDOs"]["data"] == {"lost": 0, "of": 150}
    assert by_name["late TPDOs"]["data"] == {"late": 0, "records": 300}
    assert by_name["round trip"]["value"].startswith("min/median/p99/max ")


def test_a_missing_node_a_wrong_device_type_and_a_wrong_identity_fail_their_lines(served):
    hw = served(
        [
            drive("j1", 1),
            drive("j2", 2, device_type=0x00010192),
            drive("j3", 3, product_code=403),
            drive("j4", 9),  # nobody serves node 9
        ]
    )
    lines = bringup.canopen_lines(hw, 0.5, 0, -1)
    failed = [x["name"] for x in lines if not x["ok"]]
    assert failed == [
        "node 2 (j2) device type",
        "node 3 (j3) identity",
        "node 9 (j4) present",
        "pdo mapping",
        "communication test",
    ]
    by_name = {x["name"]: x for x in lines}
    assert by_name["node 2 (j2) device type"]["value"] == (
        "0x00020192: 0x1000 device type is 0x00020192, the file says 0x00010192"
    )
    assert by_name["node 3 (j3) identity"]["value"].endswith(
        "0x1018:02 product code is 0x00000192, the file says 0x00000193"
    )


# ------------------------------------------------------------------ Net F/T sensors


def netft(fresh=1000, of=1000, status=0, peak=0.0, cpf=1e6, cpt=1e6, period=MS):
    """netft_lines of `of` cycles, the first `fresh` with a new record; by name."""
    lines = bringup.netft_lines(
        "s",
        period,
        np.arange(of) < fresh,
        np.full(of, status),
        np.full(of, peak),
        cpf,
        cpt,
    )
    return {x["name"]: x for x in lines}


def test_a_sensors_stream_rate_is_judged_against_the_control_rate():
    # SENSOR_RATE_MIN = 0.999 of 1 kHz: 999 records/s pass, 998 fail.
    assert netft(fresh=999)["s stream rate"]["ok"]
    assert not netft(fresh=998)["s stream rate"]["ok"]
    assert netft(fresh=999)["s stream rate"]["value"] == "999.0 records/s"


def test_a_sensors_status_word_and_a_saturated_gauge_fail_their_line():
    assert netft()["s status word"]["value"] == "0x00000000 in every record of 1000 cycles"
    bad = netft(status=0x80000000)["s status word"]
    assert not bad["ok"] and bad["value"] == "0x80000000 in 1000 of 1000 cycles (first in cycle 0)"
    # A count one below the int32 limit is a reading, at it a saturated gauge.
    assert netft(peak=2**31 - 2)["s status word"]["ok"]
    saturated = netft(peak=2**31 - 1)["s status word"]
    assert not saturated["ok"] and saturated["value"].endswith("(first in cycle 0): saturated")
    # A status only counts with a record: cycles without one are the rate's.
    assert netft(fresh=0, status=0x80000000)["s status word"]["ok"]


@pytest.mark.parametrize(
    "cpf, cpt, ok",
    [
        # The int32 range: (2^31 - 1) / counts at least the Mini40's 120 N and 2 N m.
        ((2**31 - 1) / 120 * (1 - 1e-9), 1e6, True),
        ((2**31 - 1) / 120 * (1 + 1e-9), 1e6, False),
        (1e6, (2**31 - 1) / 2 * (1 - 1e-9), True),
        (1e6, (2**31 - 1) / 2 * (1 + 1e-9), False),
        # One count at most its resolution, 0.01 N and 0.00025 N m.
        (100 * (1 + 1e-9), 1e6, True),
        (100 * (1 - 1e-9), 1e6, False),
        (1e6, 4000 * (1 + 1e-9), True),
        (1e6, 4000 * (1 - 1e-9), False),
    ],
)
def test_a_sensors_counts_per_unit_span_the_mini40s_range_and_resolution(cpf, cpt, ok):
    assert netft(cpf=cpf, cpt=cpt)["s counts per unit"]["ok"] is ok


def test_the_check_reads_the_device_sims_netft_sensors_over_their_own_links(tmp_path):
    # The EXO-UL7's file against `exoctl device sim --hardware exoul7 --lockstep` with the
    # forearm's box (sensor 1) reporting status 0x80000000 from the start: the drives stay
    # disabled, every SYNC's answer carries each box's record first, so in lockstep each of the
    # 100 cycles has a new record of each sensor: 1 / 3 ms = 333.3 records/s, above 0.999 of it.
    from test_hardware_device import EXO, SCENARIO, hardware_sim

    with hardware_sim(tmp_path, SCENARIO, EXO, "--fault", "netft-status@0:1") as (served, _):
        hw = hardware.load(str(served))
        hw["bus"]["lockstep"] = True
        lines = {x["name"]: x for x in bringup.canopen_lines(hw, 0.3, 0, -1)}
    names = ("upper_arm_sensor", "forearm_sensor", "handle_sensor")
    for name in names:
        assert lines[f"{name} present"]["ok"], lines[f"{name} present"]
        rate = lines[f"{name} stream rate"]
        assert rate["ok"] and rate["data"]["rate_hz"] == pytest.approx(1 / 0.003, rel=1e-12)
        assert lines[f"{name} counts per unit"]["ok"]
        assert lines[f"{name} counts per unit"]["value"].startswith(
            "1e+06 counts/N, 1e+06 counts/N m: one count 1e-06 N, 1e-06 N m;"
        )
    assert lines["upper_arm_sensor status word"]["ok"] and lines["handle_sensor status word"]["ok"]
    forearm = lines["forearm_sensor status word"]
    assert not forearm["ok"]
    assert forearm["value"] == "0x80000000 in 100 of 100 cycles (first in cycle 0)"
    assert lines["success rate"]["ok"] and lines["lost TPDOs"]["data"]["lost"] == 0


# ------------------------------------------------------- the exoctl protocol, and the command


SCENARIO = "lexos-force-position"
# A short task: both sides prepare the scenario's path (its inverse kinematics) before the check.
SHORT = ["task.repetitions=1", "task.move_time_s=1.0", "task.hold_s=0.3", "task.settle_s=0.5"]
SHORT += ["controller.engage=model-gravity"]


def lexos_plant():
    """The L-Exos scenario's plant (SHORT), as the device sim and the check build it."""
    from exoctl import scenarios
    from exoctl.scenarios.kinds import kind_of

    config = scenarios.load(SCENARIO, SHORT)
    plants = []

    def grab(config, label, plant, controller, duration, progress):
        plants.append(plant)
        return None, []

    kind_of(config).run(config, lambda fraction: None, execute=grab)
    return plants[0]


@pytest.mark.parametrize("held", [False, True])
def test_the_device_checks_gravity_hold_keeps_the_plant_where_it_starts(held):
    # The premise of the --device communication test: nothing moves. With no torque the L-Exos
    # falls (here 0.13-0.64 rad per joint in 0.3 s, in process) and the person's hand takes its
    # weight on the handle sensor (19 N, inside the Mini40's full scale); with the robot's gravity
    # at its start pose as a fixed torque (what CheckOnDevice sends) it stays within 1e-3 rad.
    plant = lexos_plant()
    dt = plant.config.control_period
    gravity = _core.model_gravity(str(plant.robot.mjcf_path), plant.exo_joint_angles())
    torque = np.asarray(gravity)[list(plant.actuated)] if held else np.zeros(len(plant.actuated))
    log = plant.run(_core.ConstantTorque(torque), 0.3)
    q = log["q_measured"]
    drift = np.abs(q - q[0]).max()
    assert drift < 1e-3 if held else drift > 0.1
    _, status = bringup.sensor_stream(
        log["sensors/handle_sensor/wrench_measured"], dt, plant.config.sensors.full_scale
    )
    assert status == "ok"


def test_the_check_against_the_device_sim_in_lockstep_finds_a_frozen_sensor():
    # One device sim (each costs its plant's preparation): the sensor frozen from the first sample.
    with device_sim(SCENARIO, SHORT, "--lockstep", "--fault", "stuck-sensor@0") as (url, _):
        sets = [a for x in SHORT for a in ("--set", x)]
        out = exoctl(
            "device",
            "check",
            "--device",
            url,
            *sets,
            "--scenario",
            SCENARIO,
            "--lockstep",
            "--seconds",
            "0.3",
            "--cpu",
            "-1",
            "--priority",
            "0",
            "--json",
        )
    report = json.loads(out.stdout)
    lines = {x["name"]: x for x in report["lines"]}
    # The report's shape, whatever this machine is: the PC's lines, cyclictest's numbers.
    assert {"preemption", "cpuidle", "cyclictest", "cyclictest --poll-idle"} <= set(lines)
    assert set(lines["cyclictest"]["data"]) >= {"p99", "p999", "max", "later_than_period"}
    assert out.returncode == 1
    assert lines["device"]["ok"]
    # 0.3 s at 0.3 ms in lockstep: every state in its cycle.
    assert lines["success rate"]["data"] == {"rate": 1.0, "cycles": 1000}
    assert (lines["lost states"]["ok"], lines["late states"]["ok"]) == (True, True)
    sensor = lines["handle_sensor"]
    assert (sensor["ok"], sensor["data"]["rate_hz"]) == (False, 0.0)
    assert "sensor.handle_sensor" in report["summary"]["failed"]


@pytest.mark.parametrize(
    "args, message",
    [
        ([], "give --hardware FILE or --device udp://IP:PORT"),
        (["--hardware", "lexos", "--device", "udp://127.0.0.1:1"], "give --hardware FILE or"),
        (["--device", "udp://127.0.0.1:1"], "give the scenario the device serves"),
        (["--hardware", "lexos", "--seconds", "0"], "--seconds must be in (0, 3600], got 0"),
        (["--hardware", "nonesuch"], "hardware file 'nonesuch' not found"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, args, message):
    assert main(["device", "check", *args]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
