"""exoctl on a device.

`exoctl run SCENARIO --device udp://HOST:PORT` runs the scenario's controller, references and
supervisor in the real-time runner (exoctl._core.device.DeviceRunner, cpp/device) against a
device speaking the protocol of docs/device-protocol.md, and writes the usual run folder.
`exoctl device sim SCENARIO --listen HOST:PORT` serves the scenario's plant (robot, human,
sensors, faults) as such a device, paced to the wall clock, or in lockstep (`--lockstep` on both
sides: the plant steps once per command, and the run's log is the in-process run's).

Both sides go through the scenario runners (exoctl.scenarios.kinds) with another `execute`:
the same plants, controllers, references and metrics as a simulation run, one device session
per plant the scenario makes (the admittance scenario's methods one after another).
"""

from __future__ import annotations

import json
import re
import sys
import zlib

import numpy as np

from exoctl import _core
from exoctl.core_params import safety_params
from exoctl.errors import ConfigError
from exoctl.scenarios.kinds import KINDS, device_kinds
from exoctl.scenarios.kinds.common import measured_task_position, safety_setup
from exoctl.scenarios.kinds.lexos import lexos_task_time
from exoctl.sim.log import Channel, Log

RUNNER_DEFAULTS = _core.device.RunnerParams()
ENDPOINT_DEFAULTS = _core.device.EndpointParams()


def parse_address(text: str, what: str) -> tuple[str, int]:
    """'udp://IP:PORT' or 'IP:PORT' -> (IP, PORT); a ConfigError naming `what` otherwise."""
    match = re.fullmatch(r"(?:udp://)?(\d{1,3}(?:\.\d{1,3}){3}):(\d{1,5})", text)
    if (
        not match
        or int(match.group(2)) > 65535
        or any(int(b) > 255 for b in match.group(1).split("."))
    ):
        raise ConfigError(f"{what} '{text}': expected udp://IPv4:PORT, e.g. udp://127.0.0.1:5000")
    return match.group(1), int(match.group(2))


def enter_realtime(priority: int, cpu: int) -> str:
    """The calling thread SCHED_FIFO at `priority` (0: none) and pinned to `cpu` (-1: none), and
    the process's memory locked, as the runner's loop asks for them (cpp/device/runner.hpp); what
    is refused, as one line. Locked, as a real device's loop is: a page the kernel reclaimed (this
    machine runs a DAMON pageout scheme on cold memory) would stall the loop when touched again."""
    if not 0 <= priority <= 99:
        raise ConfigError(f"--priority must be in [0, 99], got {priority}")
    params = _core.device.RealTimeParams()
    params.priority, params.cpu = priority, cpu
    return _core.device.enter_realtime(params)


POLL_IDLE_NEEDS_CPU = "--poll-idle needs --cpu: it keeps the loop's CPU out of idle"


def idle_poller(cpu: int):
    """The C++ IdlePoller on `cpu` (cpp/device/runner.hpp), and what it was refused, as one line."""
    if cpu < 0:
        raise ConfigError(POLL_IDLE_NEEDS_CPU)
    poller = _core.device.IdlePoller(cpu)
    return poller, poller.warning


def check_kind(config: dict) -> None:
    """A kind whose runner takes a device's `execute` (Kind.on_device; the regulation study is a
    batch of short runs)."""
    kind = config["scenario"]["kind"]
    if not KINDS[kind].on_device:
        raise ConfigError(
            f"scenario kind '{kind}' does not run on a device "
            f"(kinds that do: {', '.join(device_kinds())})"
        )


def settings_hashes(config: dict, robot: str) -> list[int]:
    """CRC-32 of each section the handshake compares (_core.device.SETTINGS_SECTIONS), of its
    resolved values as canonical JSON; never 0 (0 is "not checked"). The scenario's robot counts
    by its identity `robot` (RobotModel.identity), not by its file's path."""
    hashes = []
    for section in _core.device.SETTINGS_SECTIONS:
        values = config.get(section, {})
        if section == "scenario":
            values = {**values, "robot": robot}
        text = json.dumps(values, sort_keys=True, default=str)
        hashes.append(zlib.crc32(text.encode()) or 1)
    return hashes


def description(plant, config: dict, lockstep: bool) -> _core.device.Description:
    """What the handshake compares: the robot, its shape, the control period, lockstep and the
    scenario's settings."""
    robot = plant.robot.identity  # once: a robot file's identity hashes its model
    d = _core.device.describe(
        robot,
        plant.robot.nq,
        plant.model.nu,
        len(plant.robot.sensors),
        int(round(plant.config.control_period * 1e9)),
    )
    d.flags = _core.device.LOCKSTEP if lockstep else 0
    d.settings = settings_hashes(config, robot)
    return d


ROUND_TRIP_PERCENTILES = (
    ("p50", 50),
    ("p99", 99),
    ("max", 100),
)  # metrics.json's link.round_trip_us


def _percentiles(values, keys=(("p50", 50), ("p99", 99), ("p999", 99.9), ("max", 100))) -> dict:
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return {name: None for name, _ in keys}
    return {name: float(np.percentile(values, q)) for name, q in keys}


class OnDevice:
    """`execute` of the scenario runners that runs each plant's controller against the device."""

    def __init__(
        self,
        url: str,
        priority: int = RUNNER_DEFAULTS.realtime.priority,
        cpu: int = RUNNER_DEFAULTS.realtime.cpu,
        link_tolerance_s: float = RUNNER_DEFAULTS.link_tolerance,
        handshake_timeout_s: float = RUNNER_DEFAULTS.handshake_timeout,
        poll_idle: bool = RUNNER_DEFAULTS.realtime.poll_idle,
        lockstep: bool = RUNNER_DEFAULTS.lockstep,
        hardware: dict | None = None,
    ):
        # With `hardware` (a validated hardware file) the drives are its CiA 402 bus (the pacing
        # link, cpp/device canopen.hpp) and the force sensors its Net F/T boxes (netft.hpp).
        self.hardware = hardware
        if hardware is not None:
            url = hardware["bus"]["gateway"]
        self.url = url
        self.ip, self.port = parse_address(url, "--device")
        if not 0 <= priority <= 99:
            raise ConfigError(f"--priority must be in [0, 99], got {priority}")
        if not link_tolerance_s >= 0:
            raise ConfigError(f"--link-tolerance-ms must be >= 0, got {link_tolerance_s * 1e3:g}")
        self.params = _core.device.RunnerParams()
        if poll_idle and cpu < 0:
            raise ConfigError(POLL_IDLE_NEEDS_CPU)
        self.params.realtime.priority, self.params.realtime.cpu = priority, cpu
        self.params.realtime.poll_idle = poll_idle
        self.params.link_tolerance = link_tolerance_s
        self.params.handshake_timeout = handshake_timeout_s
        self.params.lockstep = lockstep
        self.sessions: dict[str, dict] = {}
        self.stopped = False

    def __call__(self, config: dict, label: str, plant, controller, duration: float, progress):
        if self.stopped:
            return None, []
        dt = plant.config.control_period
        self.params.period = dt
        robot = plant.robot
        try:
            runner = self._runner(plant, config)
        except ValueError as e:
            raise ConfigError(str(e)) from None
        supervised, faults = safety_setup(config)
        if faults:
            raise ConfigError(
                "--fault on a device run: faults are injected "
                "by the device (exoctl device sim --fault)"
            )
        if supervised:
            params = safety_params(config, robot, plant.actuated, plant.config.sensors.full_scale)
            # A silent cycle is a stale sample: the supervisor's tolerance is the link's.
            params.stale_cycles = self.params.link_tolerance_cycles()
            runner.set_supervisor(
                _core.SafetySupervisor(params),
                str(robot.mjcf_path),
                [s.name for s in robot.sensors],
            )
        cycles = int(round(duration / dt))
        try:
            result = runner.run(controller, cycles)  # the handshake, then the loop
        except (RuntimeError, ValueError) as e:  # ValueError: a controller of another period
            raise ConfigError(str(e)) from None
        if result.warning:
            print(
                f"exoctl: warning: real-time loop: {result.warning}; it ran without",
                file=sys.stderr,
            )
        self.stopped = bool(result.stopped)
        log = Log.from_simulation(
            runner.log(), runner.channels(controller), _Steps(result.cycles, result.cycles * dt)
        )
        log.channels["task/position_measured"] = Channel(
            measured_task_position(robot, log), "m", "base"
        )
        log.attributes["joint_names"] = [j.name for j in robot.joints]
        log.attributes["actuated_joint_names"] = [robot.joints[a].name for a in plant.actuated]
        self.sessions[label] = self._session_metrics(runner, result, log, dt)
        if self.hardware is not None:
            self.sessions[label]["bus"] = self._bus_metrics(runner)
        progress(1.0)
        return log, runner.safety_faults()

    def _runner(self, plant, config):
        robot = plant.robot
        names = [s.name for s in robot.sensors]
        expected = description(plant, config, self.params.lockstep)
        if self.hardware is None:
            return _core.device.DeviceRunner(
                self.ip, self.port, expected, plant.actuated, names, self.params
            )
        from exoctl import hardware

        hardware.check_period(self.hardware, plant.config.control_period)
        bus, drives = hardware.to_cpp(self.hardware, [j.name for j in robot.joints], plant.actuated)
        bus.lockstep = bus.lockstep or self.params.lockstep
        # The SYNC is the bus's time: a lockstep master steps the device sim's plant.
        expected.flags = 0
        return _core.device.canopen.hardware_runner(
            self.ip,
            self.port,
            self.hardware["bus"]["local_port"],
            bus,
            drives,
            hardware.sensors_to_cpp(self.hardware, names),
            expected,
            plant.actuated,
            names,
            self.params,
        )

    def _bus_metrics(self, runner) -> dict:
        """metrics.json's bus block: the master's counters and events, per node its mode and
        heartbeat state, and each sensor's link."""
        assert self.hardware is not None, "a bus's metrics: a run over a hardware file"
        raw = _core.device.canopen.runner_bus(runner)
        events = raw["events"]
        nodes = {}
        for d in self.hardware["drive"]:
            mine = [e for e in events if e["node"] == d["node"]]
            nodes[str(d["node"])] = {
                "joint": d["joint"],
                "mode": d["mode"],
                "heartbeat": "timeout"
                if any(e["kind"] == "heartbeat-timeout" for e in mine)
                else "alive",
                "events": [e for e in mine if e["kind"] not in ("missed-tpdo", "late-tpdo")][:20],
                # The cycles it missed a TPDO in (of the master's first 256 events).
                "missed_tpdo_cycles": [e["cycle"] for e in mine if e["kind"] == "missed-tpdo"],
            }
        c = raw["counters"]
        return {
            "interface": self.hardware["bus"]["interface"],
            "gateway": self.url,
            "sync_period_s": self.hardware["bus"]["sync_period"],
            "syncs": c["syncs"],
            "frames_sent": c["frames_sent"],
            "frames_received": c["frames_received"],
            "tpdos_missed": c["tpdos_missed"],
            "tpdos_late": c["tpdos_late"],
            "emcy": c["emcy"],
            "heartbeat_timeouts": c["heartbeat_timeouts"],
            "nodes": nodes,
            "sensors": {
                s["name"]: {**s["counters"], "events": s["events"][:20]} for s in raw["sensors"]
            },
        }

    def _session_metrics(self, runner, result, log, dt) -> dict:
        events = log["link/events"].astype(np.int64)
        late = int(np.count_nonzero(events & 2))
        return {
            "device": {
                "url": self.url,
                "protocol_version": int(_core.device.PROTOCOL_VERSION),
                "lockstep": bool(self.params.lockstep),
                "realtime": bool(result.realtime),
                "priority": int(self.params.realtime.priority),
                "cpu": int(self.params.realtime.cpu),
                "pinned": bool(result.pinned),
                "memory_locked": bool(result.memory_locked),
            },
            "loop": {
                "period_s": dt,
                "cycles": int(result.cycles),
                "deadline_misses": int(np.count_nonzero(log["loop/deadline_miss"])),
                "wakeup_latency_us": _percentiles(log["loop/wakeup_latency_us"]),
                "compute_us": _percentiles(log["loop/compute_us"]),
                "compute_cpu_us": _percentiles(log["loop/compute_cpu_us"]),
                "send_us": _percentiles(log["loop/send_us"]),
                "ring_overflows": int(result.ring_overflows),
                "stopped": bool(result.stopped),
            },
            "link": {
                "sent": int(result.sent),
                **{k: int(v) for k, v in runner.link().items()},
                "late_cycles": late,
                "round_trip_us": _percentiles(
                    log["link/device_round_trip_us"], ROUND_TRIP_PERCENTILES
                ),
                "lost_link": bool(result.link_lost),
                "lost_link_at_s": float(result.link_lost_time) if result.link_lost else None,
            },
        }

    def metrics(self) -> dict:
        """device, loop and link of metrics.json: of the one session, or per session."""
        if len(self.sessions) == 1:
            return next(iter(self.sessions.values()))
        return {
            key: {label: s[key] for label, s in self.sessions.items()}
            for key in ("device", "loop", "link", *(("bus",) if self.hardware else ()))
        }


class _Steps:
    """The fields of a simulation's RunResult that Log.from_simulation reads."""

    def __init__(self, steps, time):
        self.steps, self.time, self.wall_seconds, self.diverged = steps, time, time, False


class ServeAsDevice:
    """`execute` of the scenario runners that serves each plant as a device, one session each:
    over the exoctl protocol, or with `hardware` (a validated hardware file) as its CiA 402 drives
    on a CAN-over-UDP bus at `listen` and its force sensors as ATI Net F/T boxes
    (cpp/device hardware_endpoint.hpp); `hardware_out` then receives the file with the addresses
    served, for `exoctl run --hardware`."""

    def __init__(
        self,
        listen: str,
        link: dict,
        watchdog_s: float = ENDPOINT_DEFAULTS.watchdog,
        lockstep: bool = False,
        announce=print,
        hardware: dict | None = None,
        hardware_out: str | None = None,
    ):
        ip, port = parse_address(listen, "--listen")
        self.hardware, self.hardware_out, self.boxes = hardware, hardware_out, None
        self.socket: _core.device.UdpSocket | _core.device.canopen.CanGateway
        try:
            if hardware is None:
                self.socket = _core.device.UdpSocket(port, ip)
            else:
                self.socket = _core.device.canopen.CanGateway(ip, port)
        except (OSError, ValueError) as e:
            raise ConfigError(f"--listen {listen}: {e}") from None
        if watchdog_s <= 0:
            raise ConfigError(f"--watchdog-ms must be > 0, got {watchdog_s * 1000:g}")
        if lockstep and link.get("delay", 0) != 0:
            raise ConfigError("a link delay has no meaning in lockstep (no wall clock)")
        self.link, self.watchdog_s, self.lockstep = link, watchdog_s, lockstep
        self.ip = ip
        self.sessions: dict[str, dict] = {}
        self.stopped = False
        # The address is announced once the first session's plant is ready: a device that is
        # still preparing must not look like no device.
        self.announce = announce
        self.announced = False

    def __call__(self, config: dict, label: str, plant, controller, duration: float, progress):
        if self.stopped:
            return None, []
        _, faults = safety_setup(config)
        plant_faults = [f for f in faults if not f.hardware]
        if plant_faults:
            plant.supervise(None, plant_faults)  # injected into what the device measures and does
        if self.hardware is not None:
            return self._serve_hardware(config, label, plant, duration, faults)
        if len(plant_faults) != len(faults):
            raise ConfigError("hardware faults need the device sim on a hardware file (--hardware)")
        p = _core.device.EndpointParams()
        p.description = description(plant, config, self.lockstep)
        p.actuated = plant.actuated
        p.hold_damping = safety_params(
            config, plant.robot, p.actuated, plant.config.sensors.full_scale
        ).hold_damping
        p.watchdog = self.watchdog_s
        link = _core.device.LinkFaults()
        for key, value in self.link.items():
            setattr(link, key, value)
        link.seed = config["scenario"]["seed"]
        p.link = link
        assert isinstance(self.socket, _core.device.UdpSocket)  # no hardware file: a UDP link
        try:
            endpoint = _core.device.DeviceEndpoint(self.socket, p)
        except ValueError as e:
            raise ConfigError(str(e)) from None
        if not self.announced:
            self.announce(f"listening on udp://{self.ip}:{self.socket.port}")
            self.announced = True
        if not endpoint.accept():
            self.stopped = True
            return None, []
        print(f"session {label}: controller {endpoint.peer}", flush=True)
        log = _core.device.catching_stop_signals(lambda: plant.run(endpoint, duration))
        assert isinstance(log, Log)  # plant.run's (the binding returns run()'s value untyped)
        self.stopped = _core.device.stop_requested()
        counters = endpoint.counters()
        self.sessions[label] = {
            **counters,
            "round_trip_us": _percentiles(log["device/round_trip_us"], ROUND_TRIP_PERCENTILES),
        }
        return None, []

    def _serve_hardware(self, config, label, plant, duration, faults):
        from exoctl import hardware

        robot, dt = plant.robot, plant.config.control_period
        hardware.check_period(self.hardware, dt)
        names = [s.name for s in robot.sensors]
        _, drives = hardware.to_cpp(self.hardware, [j.name for j in robot.joints], plant.actuated)
        sensors = hardware.sensors_to_cpp(self.hardware, names)
        if self.boxes is None:
            try:
                self.boxes = [
                    _core.device.canopen.NetFtBox(
                        s, s.port, s.ip if s.ip == "127.0.0.1" else "0.0.0.0"
                    )
                    for s in sensors
                ]
            except (OSError, ValueError) as e:
                raise ConfigError(f"a Net F/T box's address: {e}") from None
        hold = safety_params(
            config, robot, plant.actuated, plant.config.sensors.full_scale
        ).hold_damping
        endpoint = _core.device.canopen.HardwareEndpoint(
            self.socket,
            self.boxes,
            dt,
            drives,
            sensors,
            hold,
            [f.hardware_tuple() for f in faults if f.hardware],
            loss=self.link.get("loss", 0.0),
            seed=config["scenario"]["seed"],
            drop_at=self.link.get("drop_at", -1.0),
            drop_duration=self.link.get("drop_duration", 0.0),
        )
        if not self.announced:
            if self.hardware_out is not None:
                self._write_hardware(sensors)
            self.announce(f"listening on udp://{self.ip}:{self.socket.port}")
            for s, box in zip(sensors, self.boxes, strict=True):
                self.announce(f"sensor {s.name}: ATI Net F/T on udp://{s.ip}:{box.port}")
            self.announced = True
        _core.device.catching_stop_signals(lambda: plant.run(endpoint, duration))
        self.stopped = _core.device.stop_requested()
        self.sessions[label] = {
            **endpoint.counters(),
            "dropped_tpdos": [list(d) for d in endpoint.dropped_tpdos()],
        }
        return None, []

    def _write_hardware(self, sensors):
        import copy
        import os

        import tomli_w

        served = copy.deepcopy(self.hardware)
        served["bus"]["gateway"] = f"udp://{self.ip}:{self.socket.port}"
        ports = {s.name: box.port for s, box in zip(sensors, self.boxes, strict=True)}
        for entry in served["sensors"]:
            ip, _ = entry["address"][len("udp://") :].rsplit(":", 1)
            entry["address"] = f"udp://{ip}:{ports[entry['name']]}"
        partial = f"{self.hardware_out}.partial"
        with open(partial, "wb") as f:
            tomli_w.dump(served, f)
        os.replace(partial, self.hardware_out)


class ExportController:
    """`execute` of the scenario runners that writes seed 003's controller, as the scenario
    resolved it, to a TOML file for a C++ program (examples/device_runner) instead of running it:
    [device], what the handshake describes, and [setup], every SlidingModeSetup field by its C++
    name (controller_factories.hpp)."""

    def __init__(self, path):
        self.path = path

    def __call__(self, config: dict, label: str, plant, controller, duration: float, progress):
        import os

        import tomli_w

        from exoctl.params import as_dict

        setup = getattr(controller, "setup", None)
        if setup is None:
            raise ConfigError(
                f"scenario kind '{config['scenario']['kind']}': only seed 003's controller "
                "(kind lexos) is exported for a C++ program"
            )
        d = description(plant, config, lockstep=False)
        dt = plant.config.control_period
        document = {
            "device": {
                "robot": d.robot,
                "joints": d.joints,
                "actuators": d.actuators,
                "sensors": d.sensors,
                "period_s": dt,
                "settings": list(d.settings),
                "sensor_names": [s.name for s in plant.robot.sensors],
                "mjcf": str(plant.robot.mjcf_path),
                "cycles": int(round(duration / dt)),
            },
            "setup": as_dict(setup),
            # The scenario's force_rmse_n is over the cycles from here (kinds/lexos.py: run_lexos).
            "metrics": {"settle_from_cycle": self.settle_from_cycle(config, setup, dt)},
        }
        # Whole or not at all: a file the C++ program reads is never half written.
        partial = f"{self.path}.partial"
        with open(partial, "wb") as f:
            tomli_w.dump(document, f)
        os.replace(partial, self.path)
        return None, []

    @staticmethod
    def settle_from_cycle(config, setup, dt) -> int:
        import numpy as np

        start_steps = setup.start_q_desired.shape[1] if setup.start_q_desired.size else 0
        cycles = start_steps + int(np.ceil(config["task"]["settle_s"] / dt)) + 2
        task_time = lexos_task_time(cycles, start_steps, dt)
        return int(np.argmax(task_time >= config["task"]["settle_s"]))
