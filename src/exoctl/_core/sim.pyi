"""Human-in-the-loop MuJoCo plant and closed loop."""

from collections.abc import Sequence
import enum
from typing import Annotated

import numpy
from numpy.typing import NDArray

import exoctl._core


class Coupling:
    """Zero-length spring-damper between a cuff and an arm segment."""

    def __init__(self) -> None: ...

    @property
    def robot_body(self) -> int: ...

    @robot_body.setter
    def robot_body(self, arg: int, /) -> None: ...

    @property
    def human_body(self) -> int: ...

    @human_body.setter
    def human_body(self, arg: int, /) -> None: ...

    @property
    def robot_point(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @robot_point.setter
    def robot_point(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def human_point(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @human_point.setter
    def human_point(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def stiffness(self) -> float: ...

    @stiffness.setter
    def stiffness(self, arg: float, /) -> None: ...

    @property
    def damping(self) -> float: ...

    @damping.setter
    def damping(self, arg: float, /) -> None: ...

    @property
    def rotational_stiffness(self) -> float: ...

    @rotational_stiffness.setter
    def rotational_stiffness(self, arg: float, /) -> None: ...

    @property
    def rotational_damping(self) -> float: ...

    @rotational_damping.setter
    def rotational_damping(self, arg: float, /) -> None: ...

    FIELDS: tuple = ...

class ForceSensorModel:
    def __init__(self) -> None: ...

    @property
    def force_address(self) -> int: ...

    @force_address.setter
    def force_address(self, arg: int, /) -> None: ...

    @property
    def torque_address(self) -> int: ...

    @torque_address.setter
    def torque_address(self, arg: int, /) -> None: ...

    @property
    def full_scale(self) -> Annotated[NDArray[numpy.float64], dict(shape=(6), order='C')]: ...

    @full_scale.setter
    def full_scale(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(6), order='C')], /) -> None: ...

    @property
    def noise_std(self) -> Annotated[NDArray[numpy.float64], dict(shape=(6), order='C')]: ...

    @noise_std.setter
    def noise_std(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(6), order='C')], /) -> None: ...

    @property
    def bias(self) -> Annotated[NDArray[numpy.float64], dict(shape=(6), order='C')]: ...

    @bias.setter
    def bias(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(6), order='C')], /) -> None: ...

    @property
    def adc_bits(self) -> int: ...

    @adc_bits.setter
    def adc_bits(self, arg: int, /) -> None: ...

    @property
    def tare(self) -> bool: ...

    @tare.setter
    def tare(self, arg: bool, /) -> None: ...

    FIELDS: tuple = ...

class HumanModel:
    def __init__(self) -> None: ...

    @property
    def dofs(self) -> list[int]: ...

    @dofs.setter
    def dofs(self, arg: Sequence[int], /) -> None: ...

    @property
    def voluntary(self) -> bool: ...

    @voluntary.setter
    def voluntary(self, arg: bool, /) -> None: ...

    @property
    def hand_body(self) -> int: ...

    @hand_body.setter
    def hand_body(self, arg: int, /) -> None: ...

    @property
    def hand_point(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @hand_point.setter
    def hand_point(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def K_m(self) -> float: ...

    @K_m.setter
    def K_m(self, arg: float, /) -> None: ...

    @property
    def T_m(self) -> float: ...

    @T_m.setter
    def T_m(self, arg: float, /) -> None: ...

    @property
    def xi_m(self) -> float: ...

    @xi_m.setter
    def xi_m(self, arg: float, /) -> None: ...

    @property
    def endpoint_damping(self) -> float: ...

    @endpoint_damping.setter
    def endpoint_damping(self, arg: float, /) -> None: ...

    @property
    def target(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3, None), order='F')]: ...

    @target.setter
    def target(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3, None), order='F')], /) -> None: ...

    @property
    def tremor_hz(self) -> float: ...

    @tremor_hz.setter
    def tremor_hz(self, arg: float, /) -> None: ...

    @property
    def tremor_amplitude(self) -> float: ...

    @tremor_amplitude.setter
    def tremor_amplitude(self, arg: float, /) -> None: ...

    @property
    def tremor_wander_hz(self) -> float: ...

    @tremor_wander_hz.setter
    def tremor_wander_hz(self, arg: float, /) -> None: ...

    @property
    def tremor_gain(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @tremor_gain.setter
    def tremor_gain(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    FIELDS: tuple = ...

class SimulationParams:
    def __init__(self) -> None: ...

    @property
    def control_period(self) -> float: ...

    @control_period.setter
    def control_period(self, arg: float, /) -> None: ...

    @property
    def robot_dofs(self) -> list[int]: ...

    @robot_dofs.setter
    def robot_dofs(self, arg: Sequence[int], /) -> None: ...

    @property
    def actuated(self) -> list[int]: ...

    @actuated.setter
    def actuated(self, arg: Sequence[int], /) -> None: ...

    @property
    def couplings(self) -> list[Coupling]: ...

    @couplings.setter
    def couplings(self, arg: Sequence[Coupling], /) -> None: ...

    @property
    def sensors(self) -> list[ForceSensorModel]: ...

    @sensors.setter
    def sensors(self, arg: Sequence[ForceSensorModel], /) -> None: ...

    @property
    def counts_per_revolution(self) -> float: ...

    @counts_per_revolution.setter
    def counts_per_revolution(self, arg: float, /) -> None: ...

    @property
    def gear_ratio(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @gear_ratio.setter
    def gear_ratio(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def velocity_cutoff_hz(self) -> float: ...

    @velocity_cutoff_hz.setter
    def velocity_cutoff_hz(self, arg: float, /) -> None: ...

    @property
    def velocity_filter_order(self) -> int: ...

    @velocity_filter_order.setter
    def velocity_filter_order(self, arg: int, /) -> None: ...

    @property
    def coulomb_friction(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @coulomb_friction.setter
    def coulomb_friction(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def short_circuit_damping(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @short_circuit_damping.setter
    def short_circuit_damping(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def holding_brake_torque(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @holding_brake_torque.setter
    def holding_brake_torque(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def holding_brake_stiffness(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @holding_brake_stiffness.setter
    def holding_brake_stiffness(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def coulomb_velocity(self) -> float: ...

    @coulomb_velocity.setter
    def coulomb_velocity(self, arg: float, /) -> None: ...

    @property
    def human(self) -> HumanModel: ...

    @human.setter
    def human(self, arg: HumanModel, /) -> None: ...

    @property
    def delay_samples(self) -> int: ...

    @delay_samples.setter
    def delay_samples(self, arg: int, /) -> None: ...

    @property
    def seed(self) -> int: ...

    @seed.setter
    def seed(self, arg: int, /) -> None: ...

    @property
    def divergence_velocity(self) -> float: ...

    @divergence_velocity.setter
    def divergence_velocity(self, arg: float, /) -> None: ...

    @property
    def task_site(self) -> int: ...

    @task_site.setter
    def task_site(self, arg: int, /) -> None: ...

    @property
    def sensor_names(self) -> list[str]: ...

    @sensor_names.setter
    def sensor_names(self, arg: Sequence[str], /) -> None: ...

    @property
    def coupling_names(self) -> list[str]: ...

    @coupling_names.setter
    def coupling_names(self, arg: Sequence[str], /) -> None: ...

    FIELDS: tuple = ...

class FaultInjection:
    """A fault injected while time is in [time, time + duration)."""

    def __init__(self) -> None: ...

    @property
    def kind(self) -> FaultInjection.Kind: ...

    @kind.setter
    def kind(self, arg: FaultInjection.Kind, /) -> None: ...

    @property
    def time(self) -> float: ...

    @time.setter
    def time(self, arg: float, /) -> None: ...

    @property
    def duration(self) -> float: ...

    @duration.setter
    def duration(self, arg: float, /) -> None: ...

    @property
    def param(self) -> float: ...

    @param.setter
    def param(self, arg: float, /) -> None: ...

    @property
    def index(self) -> int: ...

    @index.setter
    def index(self, arg: int, /) -> None: ...

    FIELDS: tuple = ('kind', 'time', 'duration', 'param', 'index')

    class Kind(enum.Enum):
        sensor_nan = 0

        encoder_nan = 1

        stuck_sensor = 2

        force_spike = 3

        encoder_jump = 4

        bias_drift = 5

        actuator_saturation = 6

        command_loss = 7

        loop_overrun = 8

        spasm = 9

        co_contraction = 10

class RunResult:
    @property
    def steps(self) -> int: ...

    @property
    def diverged(self) -> bool: ...

    @property
    def time(self) -> float: ...

    @property
    def wall_seconds(self) -> float: ...

    @property
    def reason(self) -> str: ...

class Simulation:
    def __init__(self, model: object, data: object, params: SimulationParams) -> None:
        """
        model, data: mujoco.MjModel and mujoco.MjData, kept alive by the Simulation.
        """

    def run(self, controller: exoctl._core.Controller, steps: int) -> RunResult: ...

    @property
    def substeps(self) -> int: ...

    def set_supervisor(self, supervisor: exoctl._core.SafetySupervisor, mjcf_path: str) -> None:
        """Supervise the actuators; g(q) of the hold from the robot's MJCF."""

    def set_faults(self, faults: Sequence[FaultInjection]) -> None: ...

    def safety_faults(self) -> list:
        """
        The supervisor's recorded faults, oldest first (empty without a supervisor).
        """

    def log(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """The last run's log, shape (steps, width); columns per channels()."""

    def channels(self, controller: exoctl._core.Controller) -> list[tuple[str, int, int, str, str]]:
        """(name, offset, width, unit, frame) per logged channel."""

def raw_step_rate(model: object, data: object, steps: int) -> float:
    """Plain mj_step calls per second on a copy of data."""
