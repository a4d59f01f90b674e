"""exoctl's C++ CiA 402 master (cpp/device canopen.hpp) against python `canopen` (PyPI,
unmodified) as the other side: a drive emulated on canopen's LocalNode (its SDO server and NMT
slave; the CiA 402 power state machine and the PDOs in this test's callbacks, packed and unpacked
by the mapping the master wrote into the LocalNode's own dictionary), over a python-can bus for
exoctl's CAN-over-UDP framing on 127.0.0.1 (tests/can_udp.py). The master runs in lockstep (each
cycle waits for every TPDO of its SYNC), so nothing here depends on the machine's timing.

What the test checks, each against what canopen stored or saw: the PDO mapping and the settings
written at start-up, the targets that arrived (per mille of the rated torque, worked out here
from the file's numbers), the units of the measurement, segmented SDO both ways, canopen's own
abort code named, the refusals, and the reactions to a drive fault and an EMCY.
"""

from __future__ import annotations

import math
import struct
import threading
from contextlib import contextmanager

import numpy as np
import pytest

canopen = pytest.importorskip("canopen")
pytest.importorskip("can")

from can_udp import UdpCanBus  # noqa: E402
from exoctl import _core, hardware  # noqa: E402
from exoctl.errors import ConfigError  # noqa: E402

OD = canopen.objectdictionary
DEVICE_NAME = b"exoctl-emulated CiA 402 drive"

GEAR, CPR, RATED = 50.0, 2048.0, 0.25  # the hardware file's numbers for node 5


def variable(index, sub, name, data_type, default, access="rw"):
    var = OD.ODVariable(name, index, sub)
    var.data_type, var.access_type, var.default = data_type, access, default
    return var


def record(index, name, subs):
    rec = OD.ODRecord(name, index)
    for sub, (sub_name, data_type, default) in enumerate(subs):
        rec.add_member(variable(index, sub, sub_name, data_type, default))
    return rec


def dictionary(modes=0x3A5):
    """A drive's object dictionary: the communication objects the master writes, the 402 objects
    it reads and maps, a device name (segmented upload) and a domain (segmented download)."""
    U8, U16, U32, I8, I16, I32 = (
        OD.UNSIGNED8,
        OD.UNSIGNED16,
        OD.UNSIGNED32,
        OD.INTEGER8,
        OD.INTEGER16,
        OD.INTEGER32,
    )
    od = OD.ObjectDictionary()
    od.add_object(variable(0x1000, 0, "Device type", U32, 0x00020192, "ro"))
    od.add_object(variable(0x1006, 0, "Communication cycle period", U32, 0))
    name = variable(0x1008, 0, "Device name", OD.VISIBLE_STRING, DEVICE_NAME.decode(), "ro")
    od.add_object(name)
    od.add_object(variable(0x1017, 0, "Producer heartbeat time", U16, 0))
    od.add_object(
        record(
            0x1018,
            "Identity",
            [("n", U8, 4), ("vendor", U32, 0xFB), ("product", U32, 0x6050), ("rev", U32, 1)]
            + [("serial", U32, 77)],
        )
    )
    for index, cob in ((0x1400, 0x205), (0x1800, 0x185), (0x1801, 0x285)):
        od.add_object(
            record(index, "PDO communication", [("n", U8, 2), ("cob", U32, cob), ("type", U8, 255)])
        )
    for index in (0x1600, 0x1A00, 0x1A01):
        od.add_object(
            record(index, "PDO mapping", [("n", U8, 0)] + [(f"e{k}", U32, 0) for k in range(8)])
        )
    od.add_object(variable(0x2000, 0, "Domain", OD.DOMAIN, b""))
    for index, name, data_type, default in (
        (0x6040, "Controlword", U16, 0),
        (0x6041, "Statusword", U16, 0),
        (0x6060, "Modes of operation", I8, 0),
        (0x6061, "Modes of operation display", I8, 0),
        (0x6064, "Position actual", I32, 0),
        (0x606C, "Velocity actual", I32, 0),
        (0x6071, "Target torque", I16, 0),
        (0x6072, "Max torque", U16, 1000),
        (0x6076, "Motor rated torque", U32, round(RATED * 1000)),
        (0x6077, "Torque actual", I16, 0),
        (0x607A, "Target position", I32, 0),
        (0x6502, "Supported drive modes", U32, modes),
    ):
        od.add_object(variable(index, 0, name, data_type, default))
    return od


FORMAT = {(0x6040, 16): "<H", (0x6041, 16): "<H", (0x6064, 32): "<i", (0x606C, 32): "<i"}
FORMAT |= {(0x6071, 16): "<h", (0x6077, 16): "<h", (0x607A, 32): "<i"}


class Drive402:
    """A CiA 402 drive on a LocalNode: the state machine of CiA 402 Fig. 17 (the transitions
    exoctl uses), torque actual = the last target torque, a fixed position and velocity."""

    def __init__(self, network, node_id, od):
        self.node = canopen.LocalNode(node_id, od)
        network.add_node(self.node)
        self.network, self.id = network, node_id
        self.statusword = 0x0250  # switch on disabled, remote
        self.position, self.velocity, self.torque = 123456, -20480, 0
        self.rpdos = []  # (controlword, target) as they arrived
        self.lock = threading.Lock()
        self.node.add_read_callback(self.on_read)
        network.subscribe(0x80, self.on_sync)
        network.subscribe(0x200 + node_id, self.on_rpdo)
        network.subscribe(0, self.on_nmt)

    def u(self, index, sub):
        return int.from_bytes(self.node.get_data(index, sub), "little")

    def mapping(self, index):
        return [self.u(index, k) for k in range(1, self.u(index, 0) + 1)]

    def on_read(self, index, subindex, od):
        if index == 0x6061:  # the display follows the mode at once
            return int.from_bytes(self.node.get_data(0x6060, 0), "little", signed=True)
        return None

    def on_nmt(self, can_id, data, timestamp):
        # canopen's NmtSlave changes its state; the boot-up after reset communication (CiA 301)
        # is sent here, in case the installed canopen does not send it itself.
        if data[0] == 0x82 and data[1] in (0, self.id):
            self.network.send_message(0x700 + self.id, [0])

    def on_sync(self, can_id, data, timestamp):
        if self.node.nmt.state != "OPERATIONAL":
            return
        values = {0x6041: self.statusword, 0x6064: self.position}
        values |= {0x606C: self.velocity, 0x6077: self.torque}
        for communication, mapping in ((0x1800, 0x1A00), (0x1801, 0x1A01)):
            cob = self.u(communication, 1)
            if cob & 0x80000000:
                continue
            payload = b"".join(
                struct.pack(FORMAT[(e >> 16, e & 0xFF)], values[e >> 16])
                for e in self.mapping(mapping)
            )
            self.network.send_message(cob & 0x7FF, payload)

    def on_rpdo(self, can_id, data, timestamp):
        fields, offset = {}, 0
        for e in self.mapping(0x1600):
            fmt = FORMAT[(e >> 16, e & 0xFF)]
            (fields[e >> 16],) = struct.unpack_from(fmt, data, offset)
            offset += struct.calcsize(fmt)
        cw = fields[0x6040]
        target = fields.get(0x6071, fields.get(0x607A))
        with self.lock:
            self.rpdos.append((cw, target))
        if 0x6071 in fields:
            self.torque = target
        state = self.statusword & 0x6F
        if (self.statusword & 0x4F) == 0x08:  # fault: reset on bit 7
            if cw & 0x80:
                self.statusword = 0x0250
        elif (cw & 0x87) == 0x06 and (self.statusword & 0x4F) == 0x40:
            self.statusword = 0x0231
        elif (cw & 0x8F) == 0x07 and state == 0x21:
            self.statusword = 0x0233
        elif (cw & 0x8F) == 0x0F and state in (0x23, 0x27):
            self.statusword = 0x0237
        elif (cw & 0x86) == 0x02 and state == 0x27:
            self.statusword = 0x0217  # quick stop active


def wait_for(condition, timeout=5.0):
    """The frames the master sent last are handled on python-can's notifier thread: wait for them
    (an event, not a duration; the timeout only bounds a failure)."""
    done = threading.Event()
    for _ in range(int(timeout / 0.01)):
        if condition():
            return True
        done.wait(0.01)
    return condition()


@pytest.fixture
def network():
    bus = UdpCanBus()
    net = canopen.Network(bus)
    net.connect()
    try:
        yield net
    finally:
        net.disconnect()


def make_link(net, drives_toml, joints, actuated, **bus_keys):
    """The master from a hardware file whose gateway is the python-can bus's port."""
    raw = {
        "bus": {"gateway": f"udp://127.0.0.1:{net.bus.port}", "lockstep": True, **bus_keys},
        "drive": drives_toml,
    }
    link = hardware.open_link(hardware.validate(raw), joints, actuated)
    net.bus.connect(link.port)
    return link


DRIVE5 = {
    "joint": "q1",
    "node": 5,
    "gear_ratio": GEAR,
    "counts_per_rev": CPR,
    "rated_torque": RATED,
    "direction": -1,
    "zero_offset": 0.5,
    "torque_limit": 10.0,
    "heartbeat_period": 0.05,
    "heartbeat_timeout": 0.5,
    "vendor_id": 0xFB,
    "product_code": 0x6050,
}


def test_master_configures_and_runs_a_canopen_local_node(network):
    drive = Drive402(network, 5, dictionary())
    link = make_link(network, [DRIVE5], ["q1"], [0], sdo_timeout=1.0)
    link.handshake("lexos", 1_000_000)
    # The mapping and the settings, as canopen's LocalNode stored them.
    assert drive.mapping(0x1600) == [0x60400010, 0x60710010]
    assert drive.mapping(0x1A00) == [0x60410010, 0x60640020]
    assert drive.mapping(0x1A01) == [0x606C0020, 0x60770010]
    assert [drive.u(i, 1) for i in (0x1400, 0x1800, 0x1801)] == [0x205, 0x185, 0x285]
    assert [drive.u(i, 2) for i in (0x1400, 0x1800, 0x1801)] == [1, 1, 1]
    assert drive.u(0x1006, 0) == 1000
    assert drive.u(0x1017, 0) == 50
    assert drive.u(0x6060, 0) == 10
    # 0x6072: 10 N m at the joint over 50 x 0.25 N m, per mille, floored: 800.
    assert drive.u(0x6072, 0) == 800
    assert drive.node.nmt.state == "OPERATIONAL"
    assert drive.statusword == 0x0237
    assert [cw for cw, _ in drive.rpdos] == [0x0006, 0x0007, 0x000F]
    # Cycles: the torques, per mille of 0.25 N m at the motor through 50:1, negative direction:
    # -tau / 12.5 N m * 1000, rounded; 30 N m is clamped to the 10 N m limit first.
    taus = [1.5, -2.25, 30.0, 0.0]
    expected = [round(-t / 12.5 * 1000) for t in (1.5, -2.25, 10.0, 0.0)]
    assert expected == [-120, 180, -800, 0]
    n_before = len(drive.rpdos)
    out = link.cycles(np.array([[t] for t in taus], dtype=float))
    assert wait_for(lambda: len(drive.rpdos) == n_before + 4)
    assert drive.rpdos[n_before:] == [(0x000F, e) for e in expected]
    assert list(out["events"][:, 0]) == [0, 0, 0, 0]
    q = 0.5 - 123456 * 2 * math.pi / (CPR * GEAR)
    assert out["q"][0, 0] == pytest.approx(q, rel=1e-15)
    assert out["dq"][0, 0] == pytest.approx(20480 * 2 * math.pi / (CPR * GEAR), rel=1e-15)
    # The torque actual is the target of the cycle before, back in N m at the joint.
    assert list(out["tau_applied"][1:, 0]) == pytest.approx(
        [-e * 12.5 / 1000 for e in expected[:3]], rel=1e-15
    )
    assert not link.link_down()
    counters = link.bus_counters()
    assert (counters["tpdos_missed"], counters["tpdos_late"], counters["emcy"]) == (0, 0, 0)


def test_segmented_sdo_both_ways_and_canopens_abort_named(network):
    drive = Drive402(network, 5, dictionary())
    link = make_link(network, [DRIVE5], ["q1"], [0], sdo_timeout=1.0)
    assert link.sdo_upload(5, 0x1008, 0) == DEVICE_NAME  # 29 bytes: segmented
    payload = bytes(range(3, 40))
    link.sdo_download(5, 0x2000, 0, payload)  # 37 bytes: 6 segments
    assert drive.node.get_data(0x2000, 0) == payload
    assert link.sdo_upload(5, 0x1018, 2) == (0x6050).to_bytes(4, "little")  # expedited
    with pytest.raises(RuntimeError) as error:
        link.sdo_upload(5, 0x2001, 0)
    assert str(error.value) == (
        "node 5: SDO upload of 0x2001:00 aborted: 0x06020000 object does not exist in the "
        "object dictionary"
    )
    with pytest.raises(RuntimeError) as error:
        link.sdo_download(5, 0x1000, 0, b"\x01\x02\x03\x04")
    assert str(error.value) == (
        "node 5: SDO download of 0x1000:00 aborted: 0x06010002 attempt to write a read-only object"
    )


def test_start_up_refuses_naming_the_node_and_the_object(network):
    Drive402(network, 5, dictionary(modes=0x85))  # pp, tq, csp: no cst
    link = make_link(network, [DRIVE5], ["q1"], [0], sdo_timeout=1.0)
    with pytest.raises(RuntimeError) as error:
        link.handshake("lexos", 1_000_000)
    assert str(error.value) == (
        "node 5 ('q1'): 0x6502 supported drive modes 0x00000085 lacks cst (10, bit 9)"
    )
    missing = {**DRIVE5, "node": 6}
    link = make_link(network, [missing], ["q1"], [0], boot_timeout=0.2)
    with pytest.raises(RuntimeError) as error:
        link.handshake("lexos", 1_000_000)
    assert str(error.value) == (
        "node 6 ('q1'): no boot-up (0x706) within 0.2 s of NMT reset communication: is the "
        "drive on the bus?"
    )
    wrong = {**DRIVE5, "product_code": 0x6051}
    link = make_link(network, [wrong], ["q1"], [0], sdo_timeout=1.0)
    with pytest.raises(RuntimeError) as error:
        link.handshake("lexos", 1_000_000)
    assert str(error.value) == (
        "node 5 ('q1'): 0x1018:02 product code is 0x00006050, the file says 0x00006051"
    )


def test_a_fault_and_an_emcy_are_seen_in_their_cycle_and_quick_stop_every_drive(network):
    d5 = Drive402(network, 5, dictionary())
    d7 = Drive402(network, 7, dictionary())
    second = {**DRIVE5, "node": 7, "joint": "q2", "vendor_id": 0, "product_code": 0}
    link = make_link(network, [DRIVE5, second], ["q1", "q2"], [0, 1], sdo_timeout=1.0)
    link.handshake("lexos", 1_000_000)
    link.cycles(np.array([[0.0, 0.0]] * 3, dtype=float))
    assert link.events() == []
    # The bring-up's three RPDOs and the three cycles', all handled before the fault is raised.
    n5 = n7 = 6
    assert wait_for(lambda: len(d5.rpdos) == n5 and len(d7.rpdos) == n7)
    d7.statusword = 0x0218  # fault: in the TPDO of the next SYNC
    out = link.cycles(np.array([[1.0, 1.0]], dtype=float))
    assert int(out["events"][0, 0]) & 0x40  # kLinkDown
    events = link.events()
    assert [(e["node"], e["kind"], e["code"]) for e in events] == [
        (7, "drive-fault", 0x0218),
        (7, "left-operation-enabled", 0x0218),
    ]
    assert events[0]["cycle"] == events[1]["cycle"]
    assert wait_for(lambda: len(d5.rpdos) == n5 + 1 and len(d7.rpdos) == n7 + 1)
    assert d5.rpdos[n5:] == [(0x0002, 0)]  # quick stop, the healthy drive too, no torque
    assert d7.rpdos[n7:] == [(0x0002, 0)]
    assert d5.statusword == 0x0217  # quick stop active on the healthy drive


def test_an_emcy_from_canopens_producer_is_latched_with_its_code(network):
    d5 = Drive402(network, 5, dictionary())
    link = make_link(network, [DRIVE5], ["q1"], [0], sdo_timeout=1.0)
    link.handshake("lexos", 1_000_000)
    link.cycles(np.array([[0.0]] * 2, dtype=float))
    d5.node.emcy.send(0x2310, 0x03)  # current at the device's output too high
    out = link.cycles(np.array([[0.5]], dtype=float))
    assert int(out["events"][0, 0]) & 0x40
    assert [(e["node"], e["kind"], e["code"]) for e in link.events()] == [(5, "emcy", 0x032310)]
    assert wait_for(lambda: d5.rpdos[-1][0] == 0x0002)
    assert d5.rpdos[-1] == (0x0002, 0)


def test_csp_on_an_actuated_joint_is_refused_at_load():
    raw = {"bus": {}, "drive": [{"joint": "q1", "node": 1, "mode": "csp"}]}
    with pytest.raises(ConfigError, match=r"drive\[0\] \(q1\): mode csp on an actuated joint"):
        hardware.to_cpp(hardware.validate(raw), ["q1"], [0])


@pytest.fixture
def served(network):
    """exoctl's CiA 402 drive (node 3, cpp/device canopen_drive.hpp) on the python-can bus,
    served on a thread that is stopped and joined whatever the test does."""
    raw = {"bus": {}, "drive": [{**DRIVE5, "node": 3}]}
    _, drives = hardware.to_cpp(hardware.validate(raw), ["q1"], [0])
    server = _core.device.canopen.DriveServer(
        gateway_port=network.bus.port, drives=drives, period=1e-3, inertia=0.02, damping=0.1
    )
    network.bus.connect(server.port)
    thread = threading.Thread(target=server.serve, daemon=True)
    thread.start()
    try:
        yield server
    finally:
        server.stop()
        thread.join(timeout=5)
        assert not thread.is_alive()


def test_canopens_basenode402_drives_exoctls_served_drive(network, served):
    node = canopen.BaseNode402(3, dictionary())
    network.add_node(node)
    boot_ups = []  # heard before the command is sent: canopen's wait_for_bootup would race it
    network.subscribe(0x703, lambda can_id, data, timestamp: boot_ups.append(bytes(data)))
    node.nmt.state = "RESET COMMUNICATION"
    assert wait_for(lambda: boot_ups == [b"\x00"])
    node.nmt.state = "PRE-OPERATIONAL"
    node.setup_402_state_machine()  # reads the PDO configuration (all invalid: SDO from here)
    assert node.sdo[0x1000].raw == 0x00020192
    assert node.sdo[0x1008].raw == "exoctl CiA 402 drive q1"  # a segmented upload
    assert node.sdo[0x6076].raw == 250
    # The power state machine, by canopen's transition table.
    node.state = "OPERATION ENABLED"
    assert node.state == "OPERATION ENABLED"
    assert served.statusword(0) == 0x0227
    # A mode switch checked against 0x6502 by canopen, confirmed on 0x6061.
    node.op_mode = "CYCLIC SYNCHRONOUS TORQUE"
    assert node.op_mode == "CYCLIC SYNCHRONOUS TORQUE"
    node.nmt.state = "OPERATIONAL"
    # A CST move: 400 per mille of 0.25 N m through 50:1, direction -1: -5 N m at the joint, on a
    # 0.02 kg m^2 joint with 0.1 N m s/rad, one semi-implicit Euler step of 1 ms per SYNC.
    node.sdo[0x6071].raw = 400
    q, dq, h = 0.5, 0.0, 1e-3
    for k in range(1, 21):
        network.sync.transmit()
        assert wait_for(lambda k=k: served.syncs == k)
        dq += h * (-5.0 - 0.1 * dq) / 0.02
        q += h * dq
    increments = round((q - 0.5) / (-2 * math.pi / (CPR * GEAR)))
    assert node.sdo[0x6064].raw == increments
    assert node.sdo[0x6077].raw == 400  # torque actual, per mille
    # Switch to CSP (in Operation Enabled) and move to a target position in one SYNC.
    node.op_mode = "CYCLIC SYNCHRONOUS POSITION"
    assert node.op_mode == "CYCLIC SYNCHRONOUS POSITION"
    assert served.mode(0) == 8
    node.sdo[0x607A].raw = -51200  # 25 motor revolutions: half a joint revolution, +pi rad
    network.sync.transmit()
    assert wait_for(lambda: served.syncs == 21)
    assert node.sdo[0x6064].raw == -51200
    assert served.position(0) == pytest.approx(0.5 + 51200 * 2 * math.pi / (CPR * GEAR), rel=1e-15)
    # An unsupported mode is refused by canopen on 0x6502 (bit 6, interpolated position: absent).
    assert not node.is_op_mode_supported("INTERPOLATED POSITION")
    node.state = "SWITCH ON DISABLED"
    assert served.statusword(0) == 0x0240


@contextmanager
def served_link(raw: dict, joints: list[str], robot: str):
    """hardware.served_bus on the hardware table `raw`, handshaken; yields (link, server)."""
    with hardware.served_bus(hardware.validate(raw), joints) as (link, server):
        link.handshake(robot, 3_000_000)
        yield link, server


def test_exoctls_master_on_exoctls_served_drives_seven_nodes(network):
    """Both of exoctl's sides over the UDP framing, 7 drives, 2000 lockstep cycles: every frame
    arrives (loopback), the bring-up and the targets as on canopen's side."""
    joints = [f"j{i}" for i in range(7)]
    raw = {
        "bus": {"gateway": "udp://127.0.0.1:1", "lockstep": True, "sync_period": 0.003},
        "drive": [
            {**DRIVE5, "node": i + 1, "joint": j, "vendor_id": 0, "product_code": 0}
            for i, j in enumerate(joints)
        ],
    }
    with served_link(raw, joints, "exoul7") as (link, _):
        tau = np.tile([0.25 * (i - 3) for i in range(7)], (2000, 1))
        out = link.cycles(tau)
        counters = link.bus_counters()
        assert (counters["tpdos_missed"], counters["tpdos_late"]) == (0, 0)
        assert not link.link_down()
        assert set(out["events"][:, 0]) == {0.0}
        # The torque actual of the last cycle is the target of the one before, exactly
        # representable: 0.25 N m steps of 12.5 mN m per mille.
        assert list(out["tau_applied"][-1]) == [0.25 * (i - 3) for i in range(7)]


@pytest.fixture
def pair():
    """exoctl's master and three of exoctl's served drives (nodes 1-3, SYNC 3 ms, heartbeat 50 ms,
    consumer time 0.5 s) over the UDP framing, in lockstep; the serving thread stopped and joined
    whatever the test does."""
    joints = ["a", "b", "c"]
    raw = {
        "bus": {"lockstep": True, "sync_period": 0.003},
        "drive": [
            {**DRIVE5, "node": i + 1, "joint": j, "vendor_id": 0, "product_code": 0}
            for i, j in enumerate(joints)
        ],
    }
    with served_link(raw, joints, "lexos") as pair:
        yield pair


def test_a_served_drives_fault_is_seen_with_its_emcy_in_that_sync(pair):
    link, server = pair
    link.cycles(np.zeros((5, 3)))
    server.fault(1)  # node 2, at the next SYNC
    out = link.cycles(np.ones((2, 3)))
    assert [int(e) & 0x40 for e in out["events"][:, 0]] == [0x40, 0x40]
    events = link.events()
    assert [(e["node"], e["kind"], e["code"]) for e in events] == [
        (2, "emcy", 0x015400),
        (2, "drive-fault", 0x0208),
        (2, "left-operation-enabled", 0x0208),
    ]
    assert len({e["cycle"] for e in events}) == 1
    # Quick stop on the other drives: operation enabled -> quick stop active.
    assert wait_for(lambda: server.statusword(0) == 0x0207 and server.statusword(2) == 0x0207)


def test_a_heartbeat_loss_is_seen_when_the_consumer_time_has_passed(pair):
    link, server = pair
    link.cycles(np.zeros((40, 3)))
    # The master goes on once the TPDOs are in, maybe before the serving thread has counted that
    # SYNC: wait until it has, or the count below is one short.
    assert wait_for(lambda: server.syncs == link.bus_counters()["syncs"])
    muted_after = server.syncs  # node 3 sends no heartbeat after this SYNC
    server.mute_heartbeat(2)
    # The served drive beats every round(50 ms / 3 ms) = 17 SYNCs; its last heartbeat is the
    # last multiple of 17 up to `muted_after`. The consumer time is ceil(0.5 s / 3 ms) = 167
    # SYNC periods: the timeout is seen in the SYNC 168 after that heartbeat, not before.
    last = muted_after // 17 * 17
    seen = last + 168
    before = link.cycles(np.zeros((seen - 1 - muted_after, 3)))
    assert not link.link_down() and link.events() == []
    assert set(before["events"][:, 0]) == {0.0}
    out = link.cycles(np.zeros((1, 3)))
    assert int(out["events"][0, 0]) & 0x40
    assert [(e["cycle"], e["node"], e["kind"], e["code"]) for e in link.events()] == [
        (seen, 3, "heartbeat-timeout", 0x05)
    ]
