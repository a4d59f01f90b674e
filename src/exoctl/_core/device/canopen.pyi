"""The CiA 402 master over CANopen."""

from collections.abc import Sequence
from typing import Annotated

import numpy
from numpy.typing import NDArray

import exoctl._core
import exoctl._core.device


class BusConfig:
    def __init__(self) -> None: ...

    @property
    def sync_period(self) -> float: ...

    @sync_period.setter
    def sync_period(self, arg: float, /) -> None: ...

    @property
    def sdo_timeout(self) -> float: ...

    @sdo_timeout.setter
    def sdo_timeout(self, arg: float, /) -> None: ...

    @property
    def boot_timeout(self) -> float: ...

    @boot_timeout.setter
    def boot_timeout(self, arg: float, /) -> None: ...

    @property
    def enable_timeout(self) -> float: ...

    @enable_timeout.setter
    def enable_timeout(self, arg: float, /) -> None: ...

    @property
    def tpdo_window(self) -> float: ...

    @tpdo_window.setter
    def tpdo_window(self, arg: float, /) -> None: ...

    @property
    def tolerance_cycles(self) -> int: ...

    @tolerance_cycles.setter
    def tolerance_cycles(self, arg: int, /) -> None: ...

    @property
    def give_up(self) -> float: ...

    @give_up.setter
    def give_up(self, arg: float, /) -> None: ...

    @property
    def lockstep(self) -> bool: ...

    @lockstep.setter
    def lockstep(self, arg: bool, /) -> None: ...

    FIELDS: tuple = ...

class DriveConfig:
    def __init__(self) -> None: ...

    @property
    def joint(self) -> str: ...

    @joint.setter
    def joint(self, arg: str, /) -> None: ...

    @property
    def node(self) -> int: ...

    @node.setter
    def node(self, arg: int, /) -> None: ...

    @property
    def mode(self) -> int: ...

    @mode.setter
    def mode(self, arg: int, /) -> None: ...

    @property
    def joint_index(self) -> int: ...

    @joint_index.setter
    def joint_index(self, arg: int, /) -> None: ...

    @property
    def actuator(self) -> int: ...

    @actuator.setter
    def actuator(self, arg: int, /) -> None: ...

    @property
    def gear_ratio(self) -> float: ...

    @gear_ratio.setter
    def gear_ratio(self, arg: float, /) -> None: ...

    @property
    def counts_per_rev(self) -> float: ...

    @counts_per_rev.setter
    def counts_per_rev(self, arg: float, /) -> None: ...

    @property
    def rated_torque(self) -> float: ...

    @rated_torque.setter
    def rated_torque(self, arg: float, /) -> None: ...

    @property
    def direction(self) -> int: ...

    @direction.setter
    def direction(self, arg: int, /) -> None: ...

    @property
    def zero_offset(self) -> float: ...

    @zero_offset.setter
    def zero_offset(self, arg: float, /) -> None: ...

    @property
    def torque_limit(self) -> float: ...

    @torque_limit.setter
    def torque_limit(self, arg: float, /) -> None: ...

    @property
    def position_min(self) -> float: ...

    @position_min.setter
    def position_min(self, arg: float, /) -> None: ...

    @property
    def position_max(self) -> float: ...

    @position_max.setter
    def position_max(self, arg: float, /) -> None: ...

    @property
    def heartbeat_period(self) -> float: ...

    @heartbeat_period.setter
    def heartbeat_period(self, arg: float, /) -> None: ...

    @property
    def heartbeat_timeout(self) -> float: ...

    @heartbeat_timeout.setter
    def heartbeat_timeout(self, arg: float, /) -> None: ...

    @property
    def device_type(self) -> int: ...

    @device_type.setter
    def device_type(self, arg: int, /) -> None: ...

    @property
    def vendor_id(self) -> int: ...

    @vendor_id.setter
    def vendor_id(self, arg: int, /) -> None: ...

    @property
    def product_code(self) -> int: ...

    @product_code.setter
    def product_code(self, arg: int, /) -> None: ...

    FIELDS: tuple = ...

def sdo_abort_name(code: int) -> str: ...

def device_type_refusal(drive: DriveConfig, device_type: int) -> str:
    """
    Why 0x1000 is not the drive's the file says (the master's refusal), '' when it is.
    """

def identity_refusal(drive: DriveConfig, vendor_id: int, product_code: int) -> str:
    """
    Why 0x1018:01/:02 are not the file's (each checked when the file gives it), or ''.
    """

def rated_torque_refusal(drive: DriveConfig, rated_torque_mnm: int) -> str:
    """Why 0x6076 (mN m) is not the file's rated torque, or ''."""

def modes_refusal(drive: DriveConfig, supported_modes: int) -> str:
    """Why 0x6502 lacks the drive's mode, or ''."""

def power_state(statusword: int) -> str:
    """The CiA 402 state of a statusword."""

def encode_can_datagram(id: int, data: bytes) -> bytes:
    """One CAN frame as the UDP framing's datagram (can.hpp)."""

class CanopenLink:
    def __init__(self, interface: str, gateway_ip: str = '127.0.0.1', gateway_port: int = 0, local_port: int = 0, channel: str = 'can0', *, config: BusConfig, drives: Sequence[DriveConfig], joints: int, actuators: int) -> None: ...

    @property
    def port(self) -> int: ...

    def handshake(self, robot: str, period_ns: int) -> None:
        """
        The bring-up; RuntimeError (one line naming the node and the object) on a refusal.
        """

    def bring_up_disabled(self) -> None:
        """
        The bring-up with the drives left disabled (exoctl device check); RuntimeError as handshake.
        """

    def cycles(self, tau: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], hold: bool = False, paced: bool = False, sensors: Sequence[NetFtLink] = []) -> dict: ...

    def set_position_target(self, drive: int, q: float) -> None: ...

    def sdo_upload(self, node: int, index: int, sub: int) -> bytes: ...

    def sdo_download(self, node: int, index: int, sub: int, data: bytes) -> None: ...

    def link_down(self) -> bool: ...

    def events(self) -> list: ...

    def bus_counters(self) -> dict: ...

class DriveServer:
    def __init__(self, gateway_port: int, drives: Sequence[DriveConfig], period: float, inertia: float = 0.05, damping: float = 0.5) -> None:
        """
        CiA 402 drives (canopen_drive.hpp) on a CAN-over-UDP bus on 127.0.0.1 (port 0).
        """

    @property
    def port(self) -> int: ...

    def connect(self, port: int) -> None: ...

    def serve(self, syncs: int = 0) -> None:
        """Answers every frame until stop() (or `syncs` SYNCs); releases the GIL."""

    def stop(self) -> None: ...

    def fault(self, drive: int) -> None: ...

    def mute_heartbeat(self, drive: int) -> None: ...

    @property
    def syncs(self) -> int: ...

    def position(self, drive: int) -> float: ...

    def velocity(self, drive: int) -> float: ...

    def statusword(self, drive: int) -> int: ...

    def mode(self, drive: int) -> int: ...

def connect_link(arg0: CanopenLink, arg1: int, /) -> None: ...

class SensorConfig:
    def __init__(self) -> None: ...

    @property
    def name(self) -> str: ...

    @name.setter
    def name(self, arg: str, /) -> None: ...

    @property
    def sensor(self) -> int: ...

    @sensor.setter
    def sensor(self, arg: int, /) -> None: ...

    @property
    def ip(self) -> str: ...

    @ip.setter
    def ip(self, arg: str, /) -> None: ...

    @property
    def port(self) -> int: ...

    @port.setter
    def port(self, arg: int, /) -> None: ...

    @property
    def counts_per_force(self) -> float: ...

    @counts_per_force.setter
    def counts_per_force(self, arg: float, /) -> None: ...

    @property
    def counts_per_torque(self) -> float: ...

    @counts_per_torque.setter
    def counts_per_torque(self, arg: float, /) -> None: ...

    @property
    def rotation(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='F')]: ...

    @rotation.setter
    def rotation(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='F')], /) -> None: ...

    @property
    def position(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @position.setter
    def position(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def tare(self) -> bool: ...

    @tare.setter
    def tare(self, arg: bool, /) -> None: ...

    @property
    def tolerance_cycles(self) -> int: ...

    @tolerance_cycles.setter
    def tolerance_cycles(self, arg: int, /) -> None: ...

    FIELDS: tuple = ...

HARDWARE_FAULT_KINDS: tuple = ...

class CanGateway:
    def __init__(self, ip: str, port: int) -> None:
        """The device sim's end of a CAN-over-UDP bus, bound at ip:port."""

    @property
    def port(self) -> int: ...

class NetFtBox:
    def __init__(self, config: SensorConfig, port: int, ip: str) -> None: ...

    @property
    def port(self) -> int: ...

    def poll(self) -> bool: ...

    def send(self, force: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], torque: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], status: int = 0, saturate: bool = False) -> None: ...

class NetFtLink:
    def __init__(self, config: SensorConfig, sensors: int) -> None:
        """
        An ATI Net F/T RDT client (netft.hpp) for sensor config.sensor of `sensors`.
        """

    def handshake(self, timeout_s: float) -> None:
        """
        Starts the stream; RuntimeError (one line naming the sensor) without a record.
        """

    def stop(self) -> None: ...

    def counters(self) -> dict: ...

class HardwareEndpoint(exoctl._core.Controller):
    def __init__(self, bus: CanGateway, boxes: Sequence[NetFtBox], period: float, drives: Sequence[DriveConfig], sensors: Sequence[SensorConfig], hold_damping: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], faults: Sequence[tuple[str, float, int, float]], loss: float = 0.0, seed: int = 0, give_up: float = 30.0, drop_at: float = -1.0, drop_duration: float = 0.0) -> None: ...

    def counters(self) -> dict: ...

    def dropped_tpdos(self) -> list:
        """The TPDOs dropped, (period, COB-ID) in order."""

def hardware_runner(gateway_ip: str, gateway_port: int, local_port: int, config: BusConfig, drives: Sequence[DriveConfig], sensors: Sequence[SensorConfig], expected: exoctl._core.device.Description, actuated: Sequence[int], sensor_names: Sequence[str], params: exoctl._core.device.RunnerParams) -> exoctl._core.device.DeviceRunner:
    """
    A DeviceRunner over the CiA 402 master (the pacing link) and one Net F/T link per sensor.
    """

def runner_bus(runner: exoctl._core.device.DeviceRunner) -> dict: ...
