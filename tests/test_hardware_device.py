"""A scenario on a lab's hardware, against the device sim: `exoctl device sim SCENARIO --hardware
FILE` serves the plant as the file's CiA 402 drives on a CAN-over-UDP bus and its force sensors
as ATI Net F/T boxes, and `exoctl run SCENARIO --hardware FILE --lockstep` runs the controller in
the real-time runner over exoctl's CiA 402 master (the pacing link: its SYNC is the bus's time)
and one Net F/T link per sensor. In lockstep only: nothing here depends on the machine's timing.

The expected values come from the hardware file's numbers and CiA 402 / ATI's rules as written
in REFERENCE.md, never from the C++ they check: the torque quantum (per mille of the rated torque
times the gear ratio), the encoder's increment, a Net F/T count, the heartbeat's consumer time in
SYNC periods. pynetft (PyPI, unmodified) reads a simulated sensor."""

import json
import math
from contextlib import contextmanager

import numpy as np
import pytest

from exoctl import cli, hardware, scenarios
from test_device import device_sim, sessions

PERIOD = 0.003  # the shipped exoul7 hardware file's SYNC period (7 drives on one 1 Mbit/s bus)
# The EXO-UL7's admittance scenario, one method, at the bus's period: 1,068 cycles.
EXO = [
    f"plant.control_period_s={PERIOD}",
    "task.methods=['pid-admittance']",
    "task.move_time_s=0.6",
    "task.hold_s=0.2",
]
SCENARIO = "exoul7-admittance"


@contextmanager
def hardware_sim(tmp_path, scenario, settings, *options, file="exoul7"):
    """`exoctl device sim --hardware FILE --lockstep` (test_device's device_sim: 127.0.0.1, CPU 0,
    so that its sends reach the loopback in order: docs/canopen.md); yields (the hardware file it
    served, with its addresses; the process); always stopped."""
    served = tmp_path / "served.toml"
    hardware_options = ("--hardware", file, "--hardware-out", str(served), "--lockstep")
    with device_sim(scenario, settings, *hardware_options, *options) as (_, process):
        yield served, process


def run_on_hardware(served, scenario, settings, out):
    return cli.main(
        [
            "run",
            scenario,
            "--hardware",
            str(served),
            "--lockstep",
            "--out",
            str(out),
            "--quiet",
            "--priority",
            "0",
            *[a for s in settings for a in ("--set", s)],
        ]
    )


def lockstep_run(tmp_path, scenario, settings, *device_options):
    """(metrics.json, the log, the device sim's sessions) of a lockstep run on the hardware."""
    from exoctl.sim.log import Log

    with hardware_sim(tmp_path, scenario, settings, *device_options) as (served, process):
        assert run_on_hardware(served, scenario, settings, tmp_path / "run") == 0
        device_sessions = sessions(process)
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    return metrics, Log.load(tmp_path / "run" / "log.h5"), device_sessions


@pytest.fixture(scope="module")
def in_process():
    result, metrics = scenarios.evaluate(scenarios.load(SCENARIO, EXO))
    return next(iter(result["logs"].values())), metrics


def quanta():
    """The torque quantum (N m at the joint) and the encoder increment (rad) of each drive of the
    shipped exoul7 file: 0x6071/0x6077 are per mille of the rated torque (REFERENCE.md), at the
    joint times the gear ratio; 0x6064 counts the motor's encoder, 2 pi / (counts x gear)."""
    drives = hardware.load("exoul7")["drive"]
    torque = np.array([d["rated_torque"] * d["gear_ratio"] / 1000 for d in drives])
    angle = np.array([2 * math.pi / (d["counts_per_rev"] * d["gear_ratio"]) for d in drives])
    return torque, angle


def test_the_exoul7_over_cia402_and_netft_in_lockstep_follows_the_in_process_run(
    tmp_path, in_process
):
    simulated, simulated_metrics = in_process
    metrics, on_device, _ = lockstep_run(tmp_path, SCENARIO, EXO)
    n = len(simulated.time)
    assert len(on_device.time) == n == 1068
    # The bus's SYNC is the time master: cycle k's time stamp is k periods (the in-process run
    # adds its timestep each step: the two differ by rounding, ~1e-12 s).
    assert np.max(np.abs(on_device.time - simulated.time)) < 1e-9
    torque_quantum, increment = quanta()
    q_dev, q_sim = on_device["q_measured"], simulated["q_measured"]
    # The first sample is the same state: within one encoder increment of the drive (the
    # device's q is the drive's 0x6064 count times the increment).
    assert np.all(np.abs(q_dev[0] - q_sim[0]) <= increment / 2 + 1e-12)
    # Every measured angle is a whole number of the drive's increments.
    counts = q_dev / increment
    assert np.max(np.abs(counts - np.round(counts))) < 1e-6
    # The drive applies the command quantised to its per mille (0x6071), clamped to the file's
    # torque limit: tau_applied of cycle k + 1 (0x6077) is tau_command of cycle k to within half a
    # quantum.
    tau_cmd, applied = on_device["tau_command"], on_device["tau_applied_measured"]
    limit = np.array([d["torque_limit"] for d in hardware.load("exoul7")["drive"]])
    expected = np.round(np.clip(tau_cmd[:-1], -limit, limit) / torque_quantum) * torque_quantum
    assert np.max(np.abs(applied[1:] - expected)) <= 1e-9
    # The closed loop on quantised torque and angles drifts from the in-process run by its
    # response to that quantisation: here 3.5e-4 rad at most, and the cuff forces' RMS by 1-14 %
    # (the upper arm's 1.75 N against 2.03 N). A sign error in the law is unstable, far outside.
    assert np.max(np.abs(q_dev - q_sim)) < 1e-3
    ours, theirs = (
        m["interaction_force_rms_n"]["pid-admittance"] for m in (metrics, simulated_metrics)
    )
    for name, value in theirs.items():
        assert ours[name] == pytest.approx(value, rel=0.2), name
    bus = metrics["bus"]
    assert bus["syncs"] >= n and bus["tpdos_missed"] == 0 and bus["emcy"] == 0
    assert {node["heartbeat"] for node in bus["nodes"].values()} == {"alive"}
    for name in ("upper_arm_sensor", "forearm_sensor", "handle_sensor"):
        assert bus["sensors"][name]["received"] >= n and bus["sensors"][name]["lost"] == 0
    assert not metrics["link"]["lost_link"]
    assert metrics["supervisor_final_level"] == simulated_metrics["supervisor_final_level"]


def test_pynetft_reads_a_simulated_sensor_to_within_one_count():
    # exoctl's Net F/T box (the device sim's) streams a wrench, given in the model's site frame,
    # from a box frame turned and moved against the site; pynetft (PyPI, unmodified) asks for the
    # stream and decodes the records with the box's calibration. What it reads is the wrench in
    # the box frame, worked out here from the pose: F_box = R^T F, T_box = R^T (T - p x F).
    import threading

    pynetft = pytest.importorskip("pynetft")
    from exoctl import _core

    entry = {
        "frame_roll": 0.3,
        "frame_pitch": -0.2,
        "frame_yaw": 1.1,
        "frame_x": 0.01,
        "frame_y": -0.02,
        "frame_z": 0.03,
    }
    config = _core.device.canopen.SensorConfig()
    config.name, config.counts_per_force, config.counts_per_torque = "handle_sensor", 1e6, 5e5
    c, s = np.cos, np.sin
    r, p, y = entry["frame_roll"], entry["frame_pitch"], entry["frame_yaw"]
    rotation = (
        np.array([[c(y), -s(y), 0], [s(y), c(y), 0], [0, 0, 1]])
        @ np.array([[c(p), 0, s(p)], [0, 1, 0], [-s(p), 0, c(p)]])
        @ np.array([[1, 0, 0], [0, c(r), -s(r)], [0, s(r), c(r)]])
    )
    position = np.array([entry["frame_x"], entry["frame_y"], entry["frame_z"]])
    config.rotation, config.position = rotation, position
    box = _core.device.canopen.NetFtBox(config, 0, "127.0.0.1")
    force, torque = np.array([2.5, -1.25, 7.0]), np.array([0.1, 0.02, -0.3])
    stop = threading.Event()

    def stream():
        while not stop.is_set():
            box.poll()
            box.send(force, torque)
            stop.wait(0.001)

    feeder = threading.Thread(target=stream)
    feeder.start()
    calibration = pynetft.Calibration(
        counts_per_force_unit=1e6,
        counts_per_torque_unit=5e5,
        force_unit=pynetft.ForceUnit.NEWTON,
        torque_unit=pynetft.TorqueUnit.NEWTON_METER,
    )
    try:
        with pynetft.Client(
            pynetft.Config(
                sensor_host="127.0.0.1", rdt_port=box.port, calibration_override=calibration
            )
        ) as client:
            sample = next(client.samples())
    finally:
        stop.set()
        feeder.join()
    force_box = rotation.T @ force
    torque_box = rotation.T @ (torque - np.cross(position, force))
    assert sample.status == 0
    assert np.all(np.abs(np.array(sample.force) - force_box) <= 1 / 1e6 + 1e-12)
    assert np.all(np.abs(np.array(sample.torque) - torque_box) <= 1 / 5e5 + 1e-12)


def supervisor_faults(metrics, kind):
    return [f for f in metrics["faults"] if f["source"] == "supervisor" and f["kind"] == kind]


# Every fault below is at 0.3 s, the plant's period 100 (3 ms SYNC).
FAULT_CYCLE = 100
# The runner's link tolerance, 10 ms, is 3 whole SYNC periods; the supervisor's stale-sample check
# uses it: a sample counter that has not moved for more than 3 cycles trips it.
STALE = 3


def test_a_drive_fault_is_seen_in_its_own_sync_and_every_drive_quick_stops(tmp_path):
    # Node 2 faults at period 100: its statusword's fault bit in that SYNC's TPDO1 and its EMCY
    # (0x5400, power section) before it. The master records both in cycle 100 and latches: the
    # link is down from then (0.3 s), every drive is sent quick stop, and the runner counts no
    # sample new from cycle 100, so the supervisor's stale check trips in its (STALE + 1)-th
    # cycle without a new sample, 103.
    metrics, log, _ = lockstep_run(tmp_path, SCENARIO, EXO, "--fault", "drive-fault@0.3:2")
    events = metrics["bus"]["nodes"]["2"]["events"]
    assert [(e["cycle"], e["kind"]) for e in events][:2] == [
        (FAULT_CYCLE, "emcy"),
        (FAULT_CYCLE, "drive-fault"),
    ]
    assert events[0]["code"] & 0xFFFF == 0x5400 and events[1]["code"] & 0x0008
    assert metrics["bus"]["emcy"] == 1
    assert metrics["link"]["lost_link_at_s"] == pytest.approx(FAULT_CYCLE * PERIOD, abs=1e-12)
    stale = supervisor_faults(metrics, "sensor_stale")
    assert stale and stale[0]["time_s"] == pytest.approx((FAULT_CYCLE + STALE) * PERIOD, abs=1e-12)
    # From the fault on every command asks for the hold (the bus's quick stop).
    hold = log["link/hold"]
    assert not hold[:FAULT_CYCLE].any() and hold[FAULT_CYCLE:].all()


def test_a_heartbeat_loss_is_seen_when_its_consumer_time_has_passed(tmp_path):
    # The served drives beat every round(100 ms / 3 ms) = 33 SYNCs, at periods 32, 65, 98, ...:
    # node 3's last heartbeat before its loss at period 100 is period 98's. The file's consumer
    # time, 0.25 s, is ceil(83.3) = 84 SYNC periods: the timeout is seen in the cycle 85 after
    # that heartbeat, 183.
    metrics, _, _ = lockstep_run(tmp_path, SCENARIO, EXO, "--fault", "heartbeat-loss@0.3:3")
    seen = 98 + 85
    events = metrics["bus"]["nodes"]["3"]["events"]
    assert [(e["cycle"], e["kind"]) for e in events] == [(seen, "heartbeat-timeout")]
    assert metrics["bus"]["nodes"]["3"]["heartbeat"] == "timeout"
    assert metrics["bus"]["nodes"]["2"]["heartbeat"] == "alive"
    assert metrics["link"]["lost_link_at_s"] == pytest.approx(seen * PERIOD, abs=1e-12)
    stale = supervisor_faults(metrics, "sensor_stale")
    assert stale[0]["time_s"] == pytest.approx((seen + STALE) * PERIOD, abs=1e-12)


def test_a_sensor_status_error_is_a_non_finite_wrench_in_its_own_cycle(tmp_path):
    # The box's records carry a status error from period 100: the link reads it in cycle 100 and
    # gives NaN for that wrench, the supervisor's sensor_non_finite (a safe stop) in that cycle.
    metrics, _, _ = lockstep_run(tmp_path, SCENARIO, EXO, "--fault", "netft-status@0.3:0")
    events = metrics["bus"]["sensors"]["upper_arm_sensor"]["events"]
    assert (events[0]["cycle"], events[0]["kind"]) == (FAULT_CYCLE, "status-error")
    assert events[0]["code"] == 0x80000000
    fault = supervisor_faults(metrics, "sensor_non_finite")
    assert fault[0]["time_s"] == pytest.approx(FAULT_CYCLE * PERIOD, abs=1e-12)
    assert metrics["supervisor_final_level"]["pid-admittance"] == "safe_stop"


def test_a_stopped_sensor_stream_is_silent_in_its_own_cycle(tmp_path):
    # The upper arm's box sends nothing for 30 ms from period 100: cycle 100 is silent for its link
    # (recorded), the cycle's samples are not new, and the supervisor's stale check trips in the
    # (STALE + 1)-th such cycle, 103.
    metrics, _, _ = lockstep_run(tmp_path, SCENARIO, EXO, "--fault", "netft-stream-stop@0.3:0:0.03")
    sensor = metrics["bus"]["sensors"]["upper_arm_sensor"]
    assert (sensor["events"][0]["cycle"], sensor["events"][0]["kind"]) == (FAULT_CYCLE, "silent")
    assert sensor["lost"] == 0  # the box's rdt_sequence counts records sent, none skipped
    stale = supervisor_faults(metrics, "sensor_stale")
    assert stale[0]["time_s"] == pytest.approx((FAULT_CYCLE + STALE) * PERIOD, abs=1e-12)


def test_a_saturated_sensor_is_a_safe_stop_in_its_own_cycle(tmp_path):
    # The upper arm's box sends every count at the int32 limit of its sign from period 100 (ATI's
    # gauge saturation): at the file's 1e6 counts per N (and N m) that is 2147.48 N on each axis,
    # beyond the sensor's full scale, so the supervisor's sensor_saturated (a safe stop) is in
    # cycle 100, for sensor 0's axes (index 6 x 0 + axis). The status word stays 0: no event of
    # the link.
    metrics, _, _ = lockstep_run(tmp_path, SCENARIO, EXO, "--fault", "netft-saturation@0.3:0")
    saturated = supervisor_faults(metrics, "sensor_saturated")
    assert saturated and saturated[0]["time_s"] == pytest.approx(FAULT_CYCLE * PERIOD, abs=1e-12)
    assert {f["index"] for f in saturated} <= set(range(6))
    assert saturated[0]["value"] == pytest.approx((2**31 - 1) / 1e6, abs=1e-6) or saturated[0][
        "value"
    ] == pytest.approx(2**31 / 1e6, abs=1e-6)
    earlier = [f for f in metrics["faults"] if f["time_s"] < FAULT_CYCLE * PERIOD - 1e-12]
    assert earlier == []
    assert metrics["bus"]["sensors"]["upper_arm_sensor"]["events"] == []
    assert metrics["supervisor_final_level"]["pid-admittance"] == "safe_stop"


def missed_tpdos(metrics):
    """The master's missed TPDOs, (cycle, node), from metrics.json's bus block."""
    return sorted(
        (cycle, int(node))
        for node, n in metrics["bus"]["nodes"].items()
        for cycle in n["missed_tpdo_cycles"]
    )


def test_each_lost_tpdo_is_missed_in_its_own_cycle_and_the_run_goes_on(tmp_path):
    # --link-loss 0.002: each frame the drives send is dropped with that probability (seeded).
    # In lockstep the device sim ends a SYNC's answer that lost a TPDO with its loss report, so
    # the master misses the TPDO in the cycle of its SYNC and goes on (before, it waited for the
    # TPDO until the 30 s give-up): every TPDO the device dropped, (its period, its node), is one
    # of the master's missed TPDOs in that cycle, and the master missed no other. One cycle
    # without a TPDO is within the stale-sample tolerance (3 cycles), and 4 in a row at this rate
    # are unlikely (2.8 % of cycles lose one of the 14 TPDOs): the run ends as it began.
    metrics, log, served = lockstep_run(tmp_path, SCENARIO, EXO, "--link-loss", "0.002")
    dropped = served[0]["dropped_tpdos"]
    assert 10 <= len(dropped) <= 70  # 0.2 % of 14 x 1,067 periods: 30
    assert all(cob & 0x780 in (0x180, 0x280) for _, cob in dropped)
    expected = sorted({(period, cob & 0x7F) for period, cob in dropped})
    assert missed_tpdos(metrics) == expected
    assert metrics["bus"]["tpdos_missed"] == len(expected)
    assert len(log.time) == 1068
    assert not metrics["link"]["lost_link"]
    assert metrics["faults"] == []


def test_a_silent_bus_is_missed_in_its_first_cycle_and_the_supervisor_stops(tmp_path):
    # --link-drop-at 0.3:0.06: the drives send nothing for 20 periods from period 100 (a cable
    # pulled). Every node's TPDOs are missed in cycles 100-119; the runner counts no new sample
    # from cycle 100, so the supervisor's stale check trips in the (STALE + 1)-th such cycle, 103;
    # the bus is lost after the file's tolerance_cycles (10) silent cycles in a row, in the 11th,
    # cycle 110.
    metrics, _, served = lockstep_run(tmp_path, SCENARIO, EXO, "--link-drop-at", "0.3:0.06")
    silent = range(FAULT_CYCLE, FAULT_CYCLE + 20)
    nodes = [d["node"] for d in hardware.load("exoul7")["drive"]]
    assert missed_tpdos(metrics) == sorted((c, n) for c in silent for n in nodes)
    assert sorted({p for p, _ in served[0]["dropped_tpdos"]}) == list(silent)
    stale = supervisor_faults(metrics, "sensor_stale")
    assert stale[0]["time_s"] == pytest.approx((FAULT_CYCLE + STALE) * PERIOD, abs=1e-12)
    assert [f["time_s"] for f in metrics["faults"]][0] == stale[0]["time_s"]
    tolerance = hardware.load("exoul7")["bus"]["tolerance_cycles"]
    assert metrics["link"]["lost_link_at_s"] == pytest.approx(
        (FAULT_CYCLE + tolerance) * PERIOD, abs=1e-12
    )


@pytest.mark.parametrize("command", ["run", "device"])
def test_a_scenario_period_other_than_the_sync_period_is_refused_by_name(tmp_path, capsys, command):
    # One period, from the hardware file: its 3 ms SYNC is the scenario's control period unless a
    # --set gives another, which both sides refuse by name.
    args = {
        "run": ["run", SCENARIO, "--hardware", "exoul7", "--out", str(tmp_path / "run")],
        "device": ["device", "sim", SCENARIO, "--hardware", "exoul7", "--listen", "127.0.0.1:0"],
    }[command]
    assert cli.main([*args, "--set", "plant.control_period_s=0.001"]) == 2
    assert capsys.readouterr().err == (
        "exoctl: error: the hardware file's bus.sync_period is 0.003 s, the scenario's "
        "plant.control_period_s 0.001 s: they are one period (the SYNC is the control period, "
        "taken from the file); leave out --set plant.control_period_s or give 0.003\n"
    )
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("file, sync", [("exoul7", 0.003), ("lexos", 0.002)])
def test_the_hardware_files_sync_period_is_the_scenarios_control_period(file, sync):
    # The shipped files' SYNC periods (3 ms, 2 ms: what one bus carries for their drives), not
    # the scenarios' own 1 ms and 0.3 ms; a --set after it is the user's and stays last.
    served = hardware.load(file)
    assert served["bus"]["sync_period"] == sync
    scenario = {"exoul7": SCENARIO, "lexos": "lexos-force-position"}[file]
    assert scenarios.load(scenario)["plant"]["control_period_s"] != sync
    overrides = hardware.scenario_overrides(served, ["task.hold_s=0.2"])
    assert overrides == [f"plant.control_period_s={sync}", "task.hold_s=0.2"]
    assert scenarios.load(scenario, overrides)["plant"]["control_period_s"] == sync
