"""The device runtime: real-time runner, protocol, device side."""

from collections.abc import Callable, Sequence
from typing import Annotated

import numpy
from numpy.typing import NDArray

import exoctl._core
from exoctl._core.device import canopen as canopen


PROTOCOL_VERSION: int = 3

def stop_requested() -> bool:
    """Whether the last run or wait ended on SIGINT/SIGTERM."""

class UdpSocket:
    def __init__(self, port: int = 0, ip: str = '127.0.0.1') -> None:
        """Binds ip:port (port 0: the system picks one)."""

    @property
    def port(self) -> int: ...

class Description:
    def __init__(self) -> None: ...

    @property
    def robot(self) -> str: ...

    @property
    def joints(self) -> int: ...

    @joints.setter
    def joints(self, arg: int, /) -> None: ...

    @property
    def actuators(self) -> int: ...

    @actuators.setter
    def actuators(self, arg: int, /) -> None: ...

    @property
    def sensors(self) -> int: ...

    @sensors.setter
    def sensors(self, arg: int, /) -> None: ...

    @property
    def period_ns(self) -> int: ...

    @period_ns.setter
    def period_ns(self, arg: int, /) -> None: ...

    @property
    def flags(self) -> int: ...

    @flags.setter
    def flags(self, arg: int, /) -> None: ...

    @property
    def settings(self) -> list[int]:
        """
        CRC-32 of the scenario's sections SETTINGS_SECTIONS, in order (0: not checked)
        """

    @settings.setter
    def settings(self, arg: Sequence[int], /) -> None: ...

LOCKSTEP: int = 1

LINK_EVENTS: dict = ...

SETTINGS_SECTIONS: tuple = ('scenario', 'plant', 'task')

def describe(robot: str, joints: int, actuators: int, sensors: int, period_ns: int) -> Description: ...

class LinkFaults:
    def __init__(self) -> None: ...

    @property
    def loss(self) -> float: ...

    @loss.setter
    def loss(self, arg: float, /) -> None: ...

    @property
    def duplicate(self) -> float: ...

    @duplicate.setter
    def duplicate(self, arg: float, /) -> None: ...

    @property
    def reorder(self) -> float: ...

    @reorder.setter
    def reorder(self, arg: float, /) -> None: ...

    @property
    def corrupt(self) -> float: ...

    @corrupt.setter
    def corrupt(self, arg: float, /) -> None: ...

    @property
    def delay(self) -> float: ...

    @delay.setter
    def delay(self, arg: float, /) -> None: ...

    @property
    def drop_at(self) -> float: ...

    @drop_at.setter
    def drop_at(self, arg: float, /) -> None: ...

    @property
    def drop_duration(self) -> float: ...

    @drop_duration.setter
    def drop_duration(self, arg: float, /) -> None: ...

    @property
    def seed(self) -> int: ...

    @seed.setter
    def seed(self, arg: int, /) -> None: ...

    FIELDS: tuple = ...

class EndpointParams:
    def __init__(self) -> None: ...

    @property
    def description(self) -> Description: ...

    @description.setter
    def description(self, arg: Description, /) -> None: ...

    @property
    def actuated(self) -> list[int]: ...

    @actuated.setter
    def actuated(self, arg: Sequence[int], /) -> None: ...

    @property
    def watchdog(self) -> float: ...

    @watchdog.setter
    def watchdog(self, arg: float, /) -> None: ...

    @property
    def hold_damping(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @hold_damping.setter
    def hold_damping(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def command_window(self) -> float: ...

    @command_window.setter
    def command_window(self, arg: float, /) -> None: ...

    @property
    def give_up(self) -> float: ...

    @give_up.setter
    def give_up(self, arg: float, /) -> None: ...

    @property
    def link(self) -> LinkFaults: ...

    @link.setter
    def link(self, arg: LinkFaults, /) -> None: ...

    FIELDS: tuple = ...

class DeviceEndpoint(exoctl._core.Controller):
    def __init__(self, socket: UdpSocket, params: EndpointParams) -> None: ...

    def accept(self) -> bool:
        """
        Waits for a controller's hello (welcome or refuse); False when stopped by a signal.
        """

    @property
    def peer(self) -> str: ...

    def stop(self) -> None: ...

    def counters(self) -> dict: ...

def catching_stop_signals(run: Callable) -> object:
    """
    Calls run() with SIGINT/SIGTERM setting the stop flag instead of raising.
    """

class RealTimeParams:
    def __init__(self) -> None: ...

    @property
    def priority(self) -> int: ...

    @priority.setter
    def priority(self, arg: int, /) -> None: ...

    @property
    def cpu(self) -> int: ...

    @cpu.setter
    def cpu(self, arg: int, /) -> None: ...

    @property
    def lock_memory(self) -> bool: ...

    @lock_memory.setter
    def lock_memory(self, arg: bool, /) -> None: ...

    @property
    def poll_idle(self) -> bool: ...

    @poll_idle.setter
    def poll_idle(self, arg: bool, /) -> None: ...

    FIELDS: tuple = ('priority', 'cpu', 'lock_memory', 'poll_idle')

def enter_realtime(params: RealTimeParams) -> str:
    """
    Memory locked, the calling thread pinned and SCHED_FIFO, as `params` asks; returns what was refused, as one line (empty: all granted).
    """

class IdlePoller:
    """
    Keeps one CPU out of idle until stop(): a SCHED_IDLE thread spinning on it.
    """

    def __init__(self, cpu: int) -> None: ...

    @property
    def warning(self) -> str:
        """what was refused, one line; empty: it polls"""

    def stop(self) -> None: ...

class RunnerParams:
    def __init__(self) -> None: ...

    @property
    def period(self) -> float: ...

    @period.setter
    def period(self, arg: float, /) -> None: ...

    @property
    def realtime(self) -> RealTimeParams: ...

    @realtime.setter
    def realtime(self, arg: RealTimeParams, /) -> None: ...

    @property
    def link_tolerance(self) -> float: ...

    @link_tolerance.setter
    def link_tolerance(self, arg: float, /) -> None: ...

    @property
    def handshake_timeout(self) -> float: ...

    @handshake_timeout.setter
    def handshake_timeout(self, arg: float, /) -> None: ...

    @property
    def stop_cycles(self) -> int: ...

    @stop_cycles.setter
    def stop_cycles(self, arg: int, /) -> None: ...

    @property
    def ring_rows(self) -> int: ...

    @ring_rows.setter
    def ring_rows(self, arg: int, /) -> None: ...

    @property
    def lockstep(self) -> bool: ...

    @lockstep.setter
    def lockstep(self, arg: bool, /) -> None: ...

    FIELDS: tuple = ...

    def link_tolerance_cycles(self) -> int: ...

class RunnerResult:
    @property
    def cycles(self) -> int: ...

    @property
    def stopped(self) -> bool: ...

    @property
    def link_lost(self) -> bool: ...

    @property
    def link_lost_time(self) -> float: ...

    @property
    def ring_overflows(self) -> int: ...

    @property
    def sent(self) -> int: ...

    @property
    def realtime(self) -> bool: ...

    @property
    def pinned(self) -> bool: ...

    @property
    def memory_locked(self) -> bool: ...

    @property
    def warning(self) -> str: ...

class DeviceRunner:
    def __init__(self, ip: str, port: int, expected: Description, actuated: Sequence[int], sensor_names: Sequence[str], params: RunnerParams) -> None:
        """
        Connects and runs the handshake; RuntimeError (one line) on a refusal, a mismatch or silence.
        """

    def set_supervisor(self, supervisor: exoctl._core.SafetySupervisor, mjcf_path: str, sensor_frames: Sequence[str]) -> None: ...

    def run(self, controller: exoctl._core.Controller, cycles: int) -> RunnerResult: ...

    def log(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]: ...

    def channels(self, controller: exoctl._core.Controller) -> list[tuple[str, int, int, str, str]]: ...

    def link(self) -> dict: ...

    def safety_faults(self) -> list: ...
