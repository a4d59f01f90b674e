"""Hardware files: the CiA 402 drives of a robot on a CAN bus (docs/canopen.md) and its force
sensors on ATI Net F/T boxes.

A hardware file is TOML with a ``[bus]`` table, one ``[[drive]]`` table per drive and one
``[[sensors]]`` table per force sensor (``kind = "ati-netft"``). ``load``
validates it like a scenario (unknown keys, wrong types, values out of bounds: a ConfigError of
one line naming the key); ``describe`` gives every key with its value, unit and bounds
(``exoctl hardware describe FILE``); ``to_cpp`` fills the C++ master's BusConfig and DriveConfig
(cpp/device/include/exoctl/device/canopen.hpp) for a robot's joints.

The PDO mapping is not a key: it follows from each drive's mode, one fixed layout the master
decodes at fixed offsets (allocation-free), written by SDO at start-up and read back:
RPDO1 = 0x6040 controlword + 0x6071 target torque (cst) or 0x607A target position (csp);
TPDO1 = 0x6041 statusword + 0x6064 position actual; TPDO2 = 0x606C velocity actual + 0x6077
torque actual; all with transmission type 1 (on every SYNC).
"""

from __future__ import annotations

import contextlib
import math
import re
import threading
import tomllib
from pathlib import Path

import numpy as np

from exoctl.errors import ConfigError
from exoctl.params import CIA402_MODES, B, F, Field, I, S, fill

DATA = Path(__file__).parent / "hardware_data"

BUS = {
    "interface": S(
        "udp",
        ("udp", "socketcan"),
        doc="udp: CAN frames over UDP to a gateway (one datagram per frame, the 16 bytes of "
        "Linux's struct can_frame); socketcan: a Linux CAN interface (untested here)",
    ),
    "gateway": S("udp://127.0.0.1:0", doc="udp: the gateway's udp://IPv4:PORT"),
    "local_port": I(0, 0, 65535, "", "udp: the master's own port (0: the system picks)"),
    "channel": S("can0", doc="socketcan: the interface (set its bitrate with `ip link`)"),
    "bitrate": I(1000000, 10000, 1000000, "bit/s", "the bus's bitrate (CiA 301: up to 1 Mbit/s)"),
    "sync_period": F(
        1e-3,
        2.5e-4,
        0.1,
        "s",
        "the SYNC period, which is the control period",
        fills="BusConfig.sync_period",
    ),
    "sdo_timeout": F(
        0.1, 1e-3, 10.0, "s", "wait for one SDO answer [E]", fills="BusConfig.sdo_timeout"
    ),
    "boot_timeout": F(
        2.0,
        0.01,
        60.0,
        "s",
        "wait for every boot-up after reset communication [E]",
        fills="BusConfig.boot_timeout",
    ),
    "enable_timeout": F(
        1.0,
        0.01,
        60.0,
        "s",
        "wait for every drive in Operation Enabled [E]",
        fills="BusConfig.enable_timeout",
    ),
    "tpdo_window": F(
        0.5,
        0.05,
        0.95,
        "",
        "fraction of the period a cycle waits for the TPDOs after SYNC [E]",
        fills="BusConfig.tpdo_window",
    ),
    "tolerance_cycles": I(
        10,
        0,
        1000,
        "",
        "cycles in a row without a drive's TPDOs before the bus is lost",
        fills="BusConfig.tolerance_cycles",
    ),
    "lockstep": B(
        False,
        "every cycle waits for all TPDOs (the device sim steps once per SYNC)",
        fills="BusConfig.lockstep",
    ),
}

DRIVE = {
    "joint": S("", doc="the robot's joint this drive moves", fills="DriveConfig.joint"),
    "node": I(1, 1, 127, "", "CANopen node id", fills="DriveConfig.node"),
    "mode": S(
        "cst",
        tuple(CIA402_MODES),
        doc="cst: cyclic synchronous torque (10); csp: position (8)",
        fills="DriveConfig.mode",
        convert="cia402-mode",
    ),
    "gear_ratio": F(
        1.0, 1e-3, 1e4, "", "motor revolutions per joint revolution", fills="DriveConfig.gear_ratio"
    ),
    "counts_per_rev": F(
        4096.0,
        1.0,
        2**31,
        "increments",
        "encoder increments per motor revolution",
        fills="DriveConfig.counts_per_rev",
    ),
    "rated_torque": F(
        1.0,
        1e-3,
        1e3,
        "N m",
        "the motor's rated torque, 0x6076 (read and compared at start-up)",
        fills="DriveConfig.rated_torque",
    ),
    "direction": I(
        1,
        -1,
        1,
        "",
        "+1 or -1: the joint's positive sense on the motor",
        fills="DriveConfig.direction",
    ),
    "zero_offset": F(
        0.0,
        -math.pi,
        math.pi,
        "rad",
        "the joint's angle at position increment 0",
        fills="DriveConfig.zero_offset",
    ),
    "torque_limit": F(
        1.0,
        0.0,
        1e3,
        "N m",
        "|tau| at the joint clamped to it; 0x6072 from it",
        fills="DriveConfig.torque_limit",
    ),
    "position_min": F(
        -math.pi,
        -2 * math.pi,
        2 * math.pi,
        "rad",
        "csp targets clamped above it",
        fills="DriveConfig.position_min",
    ),
    "position_max": F(
        math.pi,
        -2 * math.pi,
        2 * math.pi,
        "rad",
        "csp targets clamped below it",
        fills="DriveConfig.position_max",
    ),
    "heartbeat_period": F(
        0.1,
        1e-3,
        60.0,
        "s",
        "the drive's heartbeat producer time, 0x1017",
        fills="DriveConfig.heartbeat_period",
    ),
    "heartbeat_timeout": F(
        0.25,
        1e-3,
        120.0,
        "s",
        "the consumer time: a silence longer is a fault [E]",
        fills="DriveConfig.heartbeat_timeout",
    ),
    "device_type": I(
        0,
        0,
        2**32 - 1,
        "",
        "0x1000 expected (0: its low 16 bits must be 402)",
        fills="DriveConfig.device_type",
    ),
    "vendor_id": I(
        0, 0, 2**32 - 1, "", "0x1018:01 expected (0: not checked)", fills="DriveConfig.vendor_id"
    ),
    "product_code": I(
        0, 0, 2**32 - 1, "", "0x1018:02 expected (0: not checked)", fills="DriveConfig.product_code"
    ),
}


SENSOR = {
    "kind": S("ati-netft", ("ati-netft",), doc="ATI Net F/T: RDT over UDP (REFERENCE.md)"),
    "name": S("", doc="the model's force sensor this box reads", fills="SensorConfig.name"),
    "address": S(
        "udp://127.0.0.1:49152",
        doc="the box's udp://IPv4:PORT (RDT is port 49152; 0: the device sim picks one)",
    ),
    "counts_per_force": F(
        1e6,
        1.0,
        1e9,
        "counts/N",
        "the box's calibration (its web page)",
        fills="SensorConfig.counts_per_force",
    ),
    "counts_per_torque": F(
        1e6,
        1.0,
        1e9,
        "counts/(N m)",
        "the box's calibration",
        fills="SensorConfig.counts_per_torque",
    ),
    "frame_x": F(0.0, -1.0, 1.0, "m", "the box frame's origin in the model's sensor site frame"),
    "frame_y": F(0.0, -1.0, 1.0, "m", "the box frame's origin in the site frame"),
    "frame_z": F(0.0, -1.0, 1.0, "m", "the box frame's origin in the site frame"),
    "frame_roll": F(
        0.0, -math.pi, math.pi, "rad", "the box frame's rotation: Rz(yaw) Ry(pitch) Rx(roll)"
    ),
    "frame_pitch": F(0.0, -math.pi, math.pi, "rad", "(see frame_roll)"),
    "frame_yaw": F(0.0, -math.pi, math.pi, "rad", "(see frame_roll)"),
    "tare": B(
        False,
        "the first record's wrench is the bias, subtracted from every later one",
        fills="SensorConfig.tare",
    ),
}
ADDRESS = re.compile(r"udp://(\d{1,3}(?:\.\d{1,3}){3}):(\d{1,5})")


def _value(where: str, field: Field, value):
    kinds = {"float": (int, float), "int": (int,), "bool": (bool,), "str": (str,)}
    if isinstance(value, bool) and field.kind != "bool" or not isinstance(value, kinds[field.kind]):
        raise ConfigError(f"{where} = {value!r}: expected {field.kind}")
    if field.choices and value not in field.choices:
        raise ConfigError(f"{where} = {value!r}: expected one of {', '.join(field.choices)}")
    if field.kind in ("float", "int") and isinstance(value, (int, float)):  # (checked above)
        if not math.isfinite(value) or (
            (field.low is not None and value < field.low)
            or (field.high is not None and value > field.high)
        ):
            raise ConfigError(f"{where} = {value!r} is outside [{field.low:g}, {field.high:g}]")
        return float(value) if field.kind == "float" else value
    return value


def _table(name: str, table, schema: dict, required: tuple = ()) -> dict:
    if not isinstance(table, dict):
        raise ConfigError(f"{name}: expected a table")
    for key in table:
        if key not in schema:
            raise ConfigError(f"{name}.{key}: unknown key (known: {', '.join(schema)})")
    for key in required:
        if key not in table:
            raise ConfigError(f"{name}.{key}: required")
    return {k: _value(f"{name}.{k}", f, table.get(k, f.default)) for k, f in schema.items()}


def _frame_bits(data_bytes: int) -> int:
    """Worst-case bits of a base CAN frame with its stuff bits and interframe space (CiA 301's
    bus-load arithmetic: 47 fixed bits, 34 + 8n of them stuffable, one stuff bit per 4)."""
    return 47 + 8 * data_bytes + (34 + 8 * data_bytes - 1) // 4


def bus_load(hardware: dict) -> float:
    """The fraction of the bitrate one SYNC period's frames take: SYNC (0 bytes), per drive RPDO1
    (4 bytes cst, 6 csp) and TPDO1, TPDO2 (6 bytes each)."""
    bits = _frame_bits(0)
    for d in hardware["drive"]:
        bits += _frame_bits(4 if d["mode"] == "cst" else 6) + 2 * _frame_bits(6)
    return bits / (hardware["bus"]["bitrate"] * hardware["bus"]["sync_period"])


def validate(raw: dict, name: str = "hardware file") -> dict:
    """The validated hardware, every default filled in; ConfigError (one line) otherwise."""
    for key in raw:
        if key not in ("bus", "drive", "sensors"):
            raise ConfigError(f"{name}: unknown table '{key}' (known: bus, drive, sensors)")
    bus = _table(f"{name}: bus", raw.get("bus", {}), BUS)
    if bus["interface"] == "udp":
        match = ADDRESS.fullmatch(bus["gateway"])
        if not match or int(match.group(2)) > 65535:
            raise ConfigError(
                f"{name}: bus.gateway = {bus['gateway']!r}: expected udp://IPv4:PORT, "
                "e.g. udp://192.168.1.10:3000"
            )
    drives = raw.get("drive")
    if not isinstance(drives, list) or not drives:
        raise ConfigError(f"{name}: no [[drive]] table")
    drive_tables: list[dict] = []
    sensor_tables: list[dict] = []
    out = {"bus": bus, "drive": drive_tables, "sensors": sensor_tables}
    nodes: dict[int, int] = {}  # drive index by node id
    joints: dict[str, int] = {}  # drive index by joint
    for i, table in enumerate(drives):
        where = f"{name}: drive[{i}]"
        d = _table(where, table, DRIVE, required=("joint", "node"))
        if d["direction"] == 0:
            raise ConfigError(f"{where}.direction = 0: expected 1 or -1")
        if d["position_min"] >= d["position_max"]:
            raise ConfigError(f"{where}: position_min must be below position_max")
        if d["heartbeat_timeout"] <= d["heartbeat_period"]:
            raise ConfigError(f"{where}: heartbeat_timeout must exceed heartbeat_period")
        if d["node"] in nodes:
            raise ConfigError(f"{where}.node = {d['node']}: drive[{nodes[d['node']]}] has it too")
        if d["joint"] in joints:
            raise ConfigError(f"{where}.joint = {d['joint']!r}: drive[{joints[d['joint']]}] too")
        nodes[d["node"]], joints[d["joint"]] = i, i
        drive_tables.append(d)
    sensors = raw.get("sensors", [])
    if not isinstance(sensors, list):
        raise ConfigError(f"{name}: sensors: expected [[sensors]] tables")
    names: dict[str, int] = {}  # sensor index by name
    for i, table in enumerate(sensors):
        where = f"{name}: sensors[{i}]"
        sensor = _table(where, table, SENSOR, required=("name",))
        match = ADDRESS.fullmatch(sensor["address"])
        if not match or int(match.group(2)) > 65535:
            raise ConfigError(
                f"{where}.address = {sensor['address']!r}: expected udp://IPv4:PORT, "
                "e.g. udp://192.168.1.1:49152"
            )
        if sensor["name"] in names:
            raise ConfigError(
                f"{where}.name = {sensor['name']!r}: sensors[{names[sensor['name']]}] too"
            )
        names[sensor["name"]] = i
        sensor_tables.append(sensor)
    load = bus_load(out)
    if load > 1.0:
        raise ConfigError(
            f"{name}: the drives' PDOs need {load:.0%} of {bus['bitrate']} bit/s at a "
            f"{bus['sync_period'] * 1e3:g} ms SYNC period: fewer drives, a longer period, or a "
            "faster bus"
        )
    return out


def load(path_or_name: str) -> dict:
    """A hardware file by path, or a shipped one by name (exoctl/hardware_data/NAME.toml)."""
    path = Path(path_or_name)
    if not path.exists() and (DATA / f"{path_or_name}.toml").exists():
        path = DATA / f"{path_or_name}.toml"
    try:
        raw = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"hardware file '{path_or_name}' not found") from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"hardware file '{path}': {e}") from None
    return validate(raw, f"hardware file '{path.name}'")


def mapping(drive: dict) -> dict:
    """The PDOs of a drive: name -> (COB-ID, [(index, sub, bits), ...])."""
    n = drive["node"]
    target = (0x6071, 0, 16) if drive["mode"] == "cst" else (0x607A, 0, 32)
    return {
        "rpdo1": (0x200 + n, [(0x6040, 0, 16), target]),
        "tpdo1": (0x180 + n, [(0x6041, 0, 16), (0x6064, 0, 32)]),
        "tpdo2": (0x280 + n, [(0x606C, 0, 32), (0x6077, 0, 16)]),
    }


def describe(hardware: dict) -> list[dict]:
    """Every key with its value, unit, bounds and description, then each drive's PDO mapping."""

    def row(key, field, value):
        bounds = list(field.choices) if field.choices else [field.low, field.high]
        return {
            "key": key,
            "value": value,
            "default": field.default,
            "unit": field.unit,
            "bounds": bounds if field.kind != "bool" else [],
            "description": field.doc,
        }

    rows = [row(f"bus.{k}", f, hardware["bus"][k]) for k, f in BUS.items()]
    for i, d in enumerate(hardware["drive"]):
        rows += [row(f"drive[{i}].{k}", f, d[k]) for k, f in DRIVE.items()]
        for pdo, (cob, entries) in mapping(d).items():
            text = " + ".join(f"0x{x:04X}:{s:02X}/{b}" for x, s, b in entries)
            rows.append(
                {
                    "key": f"drive[{i}].{pdo}",
                    "value": f"COB-ID 0x{cob:03X}: {text}",
                    "default": None,
                    "unit": "",
                    "bounds": [],
                    "description": "PDO mapping from the mode (not a key), on every SYNC",
                }
            )
    for i, sensor in enumerate(hardware["sensors"]):
        rows += [row(f"sensors[{i}].{k}", f, sensor[k]) for k, f in SENSOR.items()]
    rows.append(
        {
            "key": "bus load",
            "value": round(bus_load(hardware), 4),
            "default": None,
            "unit": "",
            "bounds": [0, 1],
            "description": "fraction of the bitrate the PDOs and SYNC take (worst-case stuffing)",
        }
    )
    return rows


def to_cpp(hardware: dict, joints: list[str], actuated: list[int]):
    """(BusConfig, [DriveConfig]) of the C++ master for a robot with `joints` (names, in the
    Measurement's order) and `actuated` (the joint of each actuator); ConfigError when a drive
    names a joint the robot lacks, or a csp drive sits on an actuated joint."""
    from exoctl import _core

    co = _core.device.canopen
    bus = fill(co.BusConfig(), hardware, {"bus": BUS})
    out = []
    for i, d in enumerate(hardware["drive"]):
        if d["joint"] not in joints:
            raise ConfigError(
                f"drive[{i}].joint = {d['joint']!r}: the robot's joints are {', '.join(joints)}"
            )
        c = fill(co.DriveConfig(), {"drive": d}, {"drive": DRIVE})
        c.joint_index = joints.index(d["joint"])
        c.actuator = actuated.index(c.joint_index) if c.joint_index in actuated else -1
        if d["mode"] == "csp" and c.actuator >= 0:
            raise ConfigError(
                f"drive[{i}] ({d['joint']}): mode csp on an actuated joint; the controllers "
                "command torque (cst)"
            )
        out.append(c)
    return bus, out


def address(text: str) -> tuple[str, int]:
    """'udp://IP:PORT' (validated) -> (IP, PORT)."""
    ip, port = text[len("udp://") :].rsplit(":", 1)
    return ip, int(port)


def gateway(hardware: dict) -> tuple[str, int]:
    """The udp gateway's (IP, port)."""
    return address(hardware["bus"]["gateway"])


def rotation(sensor: dict) -> np.ndarray:
    """The box frame's rotation in the site frame, Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = sensor["frame_roll"], sensor["frame_pitch"], sensor["frame_yaw"]
    cr, sr, cp, sp, cy, sy = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        math.sin(y),
    )
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def sensors_to_cpp(hardware: dict, sensor_names: list[str]):
    """[SensorConfig] of the C++ Net F/T link, one per robot sensor in its order; ConfigError
    when a robot sensor has no [[sensors]] entry or an entry names no robot sensor."""
    from exoctl import _core

    by_name = {s["name"]: s for s in hardware["sensors"]}
    for name in by_name:
        if name not in sensor_names:
            raise ConfigError(
                f"sensors: {name!r} is not one of the robot's force sensors "
                f"({', '.join(sensor_names)})"
            )
    out = []
    for i, name in enumerate(sensor_names):
        if name not in by_name:
            raise ConfigError(
                f"the robot's force sensor {name!r} has no [[sensors]] entry in the hardware file"
            )
        s = by_name[name]
        c = fill(_core.device.canopen.SensorConfig(), {"sensors": s}, {"sensors": SENSOR})
        c.sensor = i
        c.ip, c.port = address(s["address"])
        c.rotation = rotation(s)
        c.position = np.array([s["frame_x"], s["frame_y"], s["frame_z"]])
        out.append(c)
    return out


def scenario_overrides(hardware: dict | None, overrides: list[str]) -> list[str]:
    """A scenario's --set values on this hardware file: the file's SYNC period is the control
    period (plant.control_period_s), before the user's, so that a --set of another period is
    seen and refused by check_period."""
    if hardware is None:
        return list(overrides)
    return [f"plant.control_period_s={hardware['bus']['sync_period']!r}", *overrides]


def check_period(hardware: dict, control_period: float) -> None:
    """One period: the SYNC is the control period. A mismatch is refused by name."""
    sync = hardware["bus"]["sync_period"]
    if round(sync * 1e9) != round(control_period * 1e9):
        raise ConfigError(
            f"the hardware file's bus.sync_period is {sync:g} s, the scenario's "
            f"plant.control_period_s {control_period:g} s: they are one period (the SYNC is the "
            f"control period, taken from the file); leave out --set plant.control_period_s or "
            f"give {sync:g}"
        )


def open_link(hardware: dict, joints: list[str], actuated: list[int]):
    """The C++ master (exoctl._core.device.canopen.CanopenLink) on the file's bus, for a robot with
    `joints` and `actuated` (to_cpp); its bring-up is its handshake()."""
    from exoctl import _core

    bus, drives = to_cpp(hardware, joints, actuated)
    b = hardware["bus"]
    ip, port = gateway(hardware) if b["interface"] == "udp" else ("127.0.0.1", 0)
    return _core.device.canopen.CanopenLink(
        b["interface"],
        gateway_ip=ip,
        gateway_port=port,
        local_port=b["local_port"],
        channel=b["channel"],
        config=bus,
        drives=drives,
        joints=len(joints),
        actuators=len(actuated),
    )


@contextlib.contextmanager
def served_bus(hardware: dict, joints: list[str], serve=None):
    """exoctl's master on exoctl's own served drives (DriveServer), one drive per joint of the
    validated `hardware` table, in order, over the UDP framing at its bus.sync_period, without
    hardware: yields (link, server), not handshaken. `serve(server)` (default: server.serve())
    runs in the serving thread; the server is stopped and the thread joined however the block
    ends."""
    from exoctl import _core

    bus, drives = to_cpp(hardware, joints, list(range(len(joints))))
    co = _core.device.canopen
    server = co.DriveServer(gateway_port=0, drives=drives, period=hardware["bus"]["sync_period"])
    link = co.CanopenLink(
        "udp",
        gateway_port=server.port,
        config=bus,
        drives=drives,
        joints=len(joints),
        actuators=len(joints),
    )
    server.connect(link.port)
    thread = threading.Thread(target=(serve or type(server).serve), args=(server,), daemon=True)
    thread.start()
    try:
        yield link, server
    finally:
        server.stop()
        thread.join(timeout=5)
        if thread.is_alive():
            raise RuntimeError("the served drives' thread did not stop within 5 s")
