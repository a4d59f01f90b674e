"""
exoctl C++ core: real-time kinematics and controllers (see exoctl/*.hpp).
"""

from collections.abc import Sequence
import enum
from typing import Annotated, Final

import numpy
from numpy.typing import NDArray

from exoctl._core import device as device, sim as sim


def robot_model_archive(path: str) -> str:
    """
    pinocchio's text archive of the controllers' model of a robot file (MJCF or URDF), built
    from MuJoCo's compiled model (exoctl/models/robot_model.hpp); read it with
    pinocchio.Model().loadFromString. Raises ValueError naming the file when it cannot be used.
    """

class VelocityObserverParams:
    def __init__(self) -> None: ...

    @property
    def dt(self) -> float: ...

    @dt.setter
    def dt(self, arg: float, /) -> None: ...

    @property
    def bandwidth_hz(self) -> float: ...

    @bandwidth_hz.setter
    def bandwidth_hz(self, arg: float, /) -> None: ...

    @property
    def force_frame(self) -> str: ...

    @force_frame.setter
    def force_frame(self, arg: str, /) -> None: ...

    FIELDS: tuple = ('dt', 'bandwidth_hz', 'force_frame')

class VelocityObserver:
    """
    Model-based joint velocity observer (exoctl/velocity_observer.hpp): pinocchio's ABA under the applied torque and a 3-axis force sensor's reading, corrected by the encoder positions with an alpha-beta-gamma gain whose error poles sit at bandwidth_hz.
    """

    def __init__(self, mjcf_path: str, params: VelocityObserverParams) -> None: ...

    @property
    def nv(self) -> int: ...

    @property
    def gains(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """
        (alpha, beta, gamma): q^ += alpha e, v^ += beta / dt e, d^ += 2 gamma / dt^2 e.
        """

    def reset(self, q: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], state: VelocityObserverState) -> None:
        """Start at rest at q (nv,), rad."""

    def correct(self, q_measured: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], state: VelocityObserverState) -> None:
        """
        Correct with the encoder reading (nv,), rad; the estimate is then state.v.
        """

    def predict(self, tau: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], force: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], state: VelocityObserverState) -> None:
        """
        Predict one period under tau (nv,), N m, and the sensor's force (3,), sensor frame, N.
        """

class VelocityObserverState:
    """Preallocated buffers of one VelocityObserver."""

    def __init__(self, observer: VelocityObserver) -> None: ...

    @property
    def q(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """q^, rad."""

    @property
    def v(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """v^, rad/s."""

    @property
    def disturbance(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
        """d^, rad/s^2."""

class LevantDifferentiatorParams:
    def __init__(self) -> None: ...

    @property
    def dt(self) -> float: ...

    @dt.setter
    def dt(self, arg: float, /) -> None: ...

    @property
    def order(self) -> int: ...

    @order.setter
    def order(self, arg: int, /) -> None: ...

    @property
    def lipschitz(self) -> float: ...

    @lipschitz.setter
    def lipschitz(self, arg: float, /) -> None: ...

    FIELDS: tuple = ('dt', 'order', 'lipschitz')

class LevantDifferentiator:
    """
    Levant's robust exact differentiator of order n (exoctl/levant_differentiator.hpp), one per signal: no model of what produces the signal, only L >= |f^(n+1)|.
    """

    def __init__(self, signals: int, params: LevantDifferentiatorParams) -> None: ...

    @property
    def signals(self) -> int: ...

    lambdas: Final[list[float]] = ...
    """lambda_0 .. lambda_5 of Levant 2003."""

    def reset(self, f: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], state: LevantDifferentiatorState) -> None:
        """z_0 = f (signals,), every derivative 0."""

    def update(self, f: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], state: LevantDifferentiatorState) -> None:
        """
        One sampling period ending with the reading f (signals,); non-finite: predicted.
        """

    def predict(self, state: LevantDifferentiatorState) -> None:
        """One sampling period without a reading."""

class LevantDifferentiatorState:
    """Preallocated buffers of one LevantDifferentiator."""

    def __init__(self, differentiator: LevantDifferentiator) -> None: ...

    @property
    def z(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """(signals, order + 1): column i the estimate of the i-th derivative."""

class Kinematics:
    """
    Forward kinematics and base-frame Jacobians of named frames of an MJCF model (pinocchio). Constant; buffers live in a KinematicsState.
    """

    def __init__(self, mjcf_path: str, frames: Sequence[str], pose_frames: Sequence[str] = []) -> None:
        """
        Parameters
        ----------
        mjcf_path : str
            MJCF file read by pinocchio.
        frames : list of str
            Frames with pose and Jacobian (MJCF sites, then bodies, then joints).
        pose_frames : list of str
            Frames with pose only; indices follow `frames`.
        """

    @property
    def nq(self) -> int: ...

    @property
    def nv(self) -> int: ...

    @property
    def frame_names(self) -> list[str]: ...

    def frame_index(self, name: str) -> int: ...

    def update(self, q: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], state: KinematicsState) -> None:
        """
        Compute every frame's pose and Jacobian at configuration q (shape (nq,), rad) into state.
        """

class KinematicsState:
    """Preallocated buffers of one Kinematics."""

    def __init__(self, kinematics: Kinematics) -> None: ...

    def position(self, index: int) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """Frame origin in the base frame, shape (3,), m."""

    def rotation(self, index: int) -> Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='F')]:
        """R_base_frame, shape (3, 3)."""

    def jacobian(self, index: int) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """
        Geometric Jacobian [v; w] in base-frame axes, shape (6, nv) (LOCAL_WORLD_ALIGNED).
        """

class TorqueFlags:
    """Output-stage flags."""

    @property
    def saturated(self) -> bool:
        """Some joint was clamped to its torque limit."""

    @property
    def fault(self) -> bool:
        """A non-finite input or torque: zero torque commanded."""

class TorqueOutput:
    """Torque saturation; non-finite torque -> zeros."""

    def __init__(self, torque_limit: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]) -> None: ...

    def apply(self, tau: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]) -> tuple:
        """Returns (saturated tau, flags); tau shape (n,), N m."""

class WrenchFusionParams:
    def __init__(self) -> None: ...

    @property
    def force_weights(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @force_weights.setter
    def force_weights(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def torque_weights(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @torque_weights.setter
    def torque_weights(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def moment_arm(self) -> list[bool]: ...

    @moment_arm.setter
    def moment_arm(self, arg: Sequence[bool], /) -> None: ...

    FIELDS: tuple = ('force_weights', 'torque_weights', 'moment_arm')

class WrenchFusion:
    """
    Multi-sensor wrench fusion (seed 000, Sec. III): f_0 = sum w_i R_i F_i, tau_0 = sum v_i (R_i Gamma_i [+ r_i x R_i F_i]).
    """

    def __init__(self, params: WrenchFusionParams) -> None: ...

    @property
    def sensor_count(self) -> int: ...

    def update(self, rotations: Annotated[NDArray[numpy.float64], dict(shape=(3, None), order='F')], positions: Annotated[NDArray[numpy.float64], dict(shape=(3, None), order='F')], forces: Annotated[NDArray[numpy.float64], dict(shape=(3, None), order='F')], torques: Annotated[NDArray[numpy.float64], dict(shape=(3, None), order='F')], reference: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')] = ...) -> Annotated[NDArray[numpy.float64], dict(shape=(6), order='C')]:
        """
        rotations (3, 3N) [R_1 ... R_N]; positions, forces, torques (3, N); reference (3,).
        Returns the wrench [f_0; tau_0], shape (6,), base frame.
        """

class ReferenceBounds:
    """Per-axis bounds; empty vectors: no bound."""

    def __init__(self) -> None: ...

    @property
    def deadband(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @deadband.setter
    def deadband(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def velocity_limit(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @velocity_limit.setter
    def velocity_limit(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def workspace_lower(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @workspace_lower.setter
    def workspace_lower(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def workspace_upper(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @workspace_upper.setter
    def workspace_upper(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    FIELDS: tuple = ...

class PidAdmittanceParams:
    def __init__(self) -> None: ...

    @property
    def dt(self) -> float: ...

    @dt.setter
    def dt(self, arg: float, /) -> None: ...

    @property
    def B(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @B.setter
    def B(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def D(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @D.setter
    def D(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def M(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @M.setter
    def M(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def derivative_cutoff_hz(self) -> float: ...

    @derivative_cutoff_hz.setter
    def derivative_cutoff_hz(self, arg: float, /) -> None: ...

    @property
    def bounds(self) -> ReferenceBounds: ...

    @bounds.setter
    def bounds(self, arg: ReferenceBounds, /) -> None: ...

    FIELDS: tuple = ...

class ImpedanceFilterParams:
    def __init__(self) -> None: ...

    @property
    def dt(self) -> float: ...

    @dt.setter
    def dt(self, arg: float, /) -> None: ...

    @property
    def M(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @M.setter
    def M(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def B(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @B.setter
    def B(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def D(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @D.setter
    def D(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def bounds(self) -> ReferenceBounds: ...

    @bounds.setter
    def bounds(self, arg: ReferenceBounds, /) -> None: ...

    FIELDS: tuple = ('dt', 'M', 'B', 'D', 'bounds')

class TimeBaseGeneratorParams:
    def __init__(self) -> None: ...

    @property
    def convergence_time(self) -> float: ...

    @convergence_time.setter
    def convergence_time(self, arg: float, /) -> None: ...

    @property
    def alpha0(self) -> float: ...

    @alpha0.setter
    def alpha0(self, arg: float, /) -> None: ...

    @property
    def delta(self) -> float: ...

    @delta.setter
    def delta(self, arg: float, /) -> None: ...

    FIELDS: tuple = ('convergence_time', 'alpha0', 'delta')

class ReferenceOutput:
    def __init__(self, axes: int) -> None: ...

    @property
    def x_desired(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def xdot_desired(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def at_bound(self) -> bool: ...

    @property
    def fault(self) -> bool: ...

class PidAdmittanceState:
    def __init__(self, axes: int) -> None: ...

    @property
    def force_integral(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def force_derivative(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def x_desired(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

class PidAdmittance:
    """PID admittance, seed 000 Eqs. (14)-(15), Tustin-discretized."""

    def __init__(self, params: PidAdmittanceParams) -> None: ...

    @property
    def axes(self) -> int: ...

    def reset(self, x0: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], state: PidAdmittanceState) -> None: ...

    def update(self, force: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], state: PidAdmittanceState, output: ReferenceOutput) -> None:
        """force (axes,), N. Writes output.x_desired, xdot_desired."""

class ImpedanceFilterState:
    def __init__(self, axes: int) -> None: ...

    @property
    def velocity(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

class ImpedanceFilter:
    """Impedance filter, seed 000 Eq. (13), Tustin-discretized."""

    def __init__(self, params: ImpedanceFilterParams) -> None: ...

    @property
    def axes(self) -> int: ...

    def reset(self, x0: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], state: ImpedanceFilterState) -> None: ...

    def update(self, force: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], state: ImpedanceFilterState, output: ReferenceOutput) -> None: ...

class TimeBaseGenerator:
    """Time-base generator: alpha(t) = alpha0 xi_dot / (1 - xi + delta)."""

    def __init__(self, params: TimeBaseGeneratorParams) -> None: ...

    def xi(self, t: float) -> float: ...

    def xi_dot(self, t: float) -> float: ...

    def alpha(self, t: float) -> float: ...

    def error_ratio(self, t: float) -> float: ...

class TaskKind(enum.Enum):
    position = 3

    pose = 6

class AugmentedTaskSpaceParams:
    def __init__(self) -> None: ...

    @property
    def b(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @b.setter
    def b(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def manipulability_threshold(self) -> float: ...

    @manipulability_threshold.setter
    def manipulability_threshold(self, arg: float, /) -> None: ...

    @property
    def damping_max(self) -> float: ...

    @damping_max.setter
    def damping_max(self, arg: float, /) -> None: ...

    FIELDS: tuple = ('b', 'manipulability_threshold', 'damping_max')

class TaskSpacePidParams:
    def __init__(self) -> None: ...

    @property
    def dt(self) -> float: ...

    @dt.setter
    def dt(self, arg: float, /) -> None: ...

    @property
    def task(self) -> TaskKind: ...

    @task.setter
    def task(self, arg: TaskKind, /) -> None: ...

    @property
    def Kp(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @Kp.setter
    def Kp(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def Ki(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @Ki.setter
    def Ki(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def Kd(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @Kd.setter
    def Kd(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def integral_limit(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @integral_limit.setter
    def integral_limit(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def torque_limit(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @torque_limit.setter
    def torque_limit(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def force_feedthrough(self) -> bool: ...

    @force_feedthrough.setter
    def force_feedthrough(self, arg: bool, /) -> None: ...

    @property
    def gravity_compensation(self) -> bool: ...

    @gravity_compensation.setter
    def gravity_compensation(self, arg: bool, /) -> None: ...

    @property
    def anti_windup(self) -> bool: ...

    @anti_windup.setter
    def anti_windup(self, arg: bool, /) -> None: ...

    @property
    def augmentation(self) -> AugmentedTaskSpaceParams: ...

    @augmentation.setter
    def augmentation(self, arg: AugmentedTaskSpaceParams, /) -> None: ...

    FIELDS: tuple = ...

class AugmentedTaskSpaceOutput:
    @property
    def jacobian(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]: ...

    @property
    def null_row(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def manipulability(self) -> float: ...

    @property
    def damping(self) -> float: ...

    @property
    def null_norm(self) -> float: ...

class AugmentedTaskSpace:
    """Augmented Jacobian J = [J_1; hdot^T], seed 000 Eqs. (3)-(4)."""

    def __init__(self, task_rows: int, joints: int, params: AugmentedTaskSpaceParams) -> None: ...

    def update(self, jacobian_task: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]) -> AugmentedTaskSpaceOutput:
        """jacobian_task (m, n). Returns J (n, n), hdot (n,) and conditioning."""

class TaskSpacePidState:
    @property
    def integral(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def augmented_position(self) -> float: ...

class TaskSpacePidOutput:
    @property
    def tau(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def error(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def error_rate(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def task_command(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def augmentation(self) -> AugmentedTaskSpaceOutput: ...

    @property
    def flags(self) -> TorqueFlags: ...

class TaskSpacePid:
    """Linear task-space PID, seed 000 Eqs. (17)-(19), (25)."""

    def __init__(self, joints: int, params: TaskSpacePidParams) -> None: ...

    @property
    def coordinates(self) -> int: ...

    def make_state(self) -> TaskSpacePidState: ...

    def make_output(self) -> TaskSpacePidOutput: ...

    def reset(self, state: TaskSpacePidState) -> None: ...

    def update(self, position: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], rotation: Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='F')], jacobian: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], dq: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], position_desired: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], state: TaskSpacePidState, output: TaskSpacePidOutput, rotation_desired: Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='F')] = ..., twist_desired: Annotated[NDArray[numpy.float64], dict(shape=(6), order='C')] = ..., wrench: Annotated[NDArray[numpy.float64], dict(shape=(6), order='C')] = ..., gravity: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')] | None = None) -> None:
        """
        position (3,), rotation (3, 3), jacobian (6, n) [v; w] base frame, dq (n,), position_desired (3,), rotation_desired (3, 3), twist_desired (6,), wrench (6,), gravity (n,). Writes output.tau (n,).
        """

class SlidingModeParams:
    def __init__(self) -> None: ...

    @property
    def dt(self) -> float: ...

    @dt.setter
    def dt(self, arg: float, /) -> None: ...

    @property
    def Kd(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @Kd.setter
    def Kd(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def alpha1(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @alpha1.setter
    def alpha1(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def gamma1(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @gamma1.setter
    def gamma1(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def alpha2(self) -> float: ...

    @alpha2.setter
    def alpha2(self, arg: float, /) -> None: ...

    @property
    def gamma2(self) -> float: ...

    @gamma2.setter
    def gamma2(self, arg: float, /) -> None: ...

    @property
    def rho_position(self) -> float: ...

    @rho_position.setter
    def rho_position(self, arg: float, /) -> None: ...

    @property
    def rho_force(self) -> float: ...

    @rho_force.setter
    def rho_force(self, arg: float, /) -> None: ...

    @property
    def eta(self) -> float: ...

    @eta.setter
    def eta(self, arg: float, /) -> None: ...

    @property
    def beta(self) -> float: ...

    @beta.setter
    def beta(self, arg: float, /) -> None: ...

    @property
    def mu(self) -> float: ...

    @mu.setter
    def mu(self, arg: float, /) -> None: ...

    @property
    def force_control(self) -> bool: ...

    @force_control.setter
    def force_control(self, arg: bool, /) -> None: ...

    @property
    def use_time_base_generator(self) -> bool: ...

    @use_time_base_generator.setter
    def use_time_base_generator(self, arg: bool, /) -> None: ...

    @property
    def time_base_generator(self) -> TimeBaseGeneratorParams: ...

    @time_base_generator.setter
    def time_base_generator(self, arg: TimeBaseGeneratorParams, /) -> None: ...

    @property
    def torque_limit(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @torque_limit.setter
    def torque_limit(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    FIELDS: tuple = ...

class SlidingModeState:
    def __init__(self, joints: int) -> None: ...

    @property
    def started(self) -> bool: ...

    @property
    def sign_integral_position(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def surface_force_start(self) -> float: ...

    @property
    def force_integral(self) -> float: ...

    @property
    def force_double_integral(self) -> float: ...

    @property
    def sign_integral_force(self) -> float: ...

class SlidingModeOutput:
    def __init__(self, joints: int) -> None: ...

    @property
    def tau(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def S_p(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def S_dp(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def S_qp(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def S_vp(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def S_r(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def qdot_r(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def alpha1(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def alpha2(self) -> float: ...

    @property
    def S_F(self) -> float: ...

    @property
    def S_dF(self) -> float: ...

    @property
    def S_qF(self) -> float: ...

    @property
    def S_vF(self) -> float: ...

    @property
    def flags(self) -> TorqueFlags: ...

class SlidingModeForcePosition:
    """
    Regressor-free second-order sliding-mode force/position control, seed 003 Eqs. (8)-(16).
    """

    def __init__(self, joints: int, params: SlidingModeParams) -> None: ...

    @property
    def joints(self) -> int: ...

    def reset(self, state: SlidingModeState) -> None: ...

    def engage(self, torque: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], constraint_jacobian: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], lambda_desired: float, state: SlidingModeState) -> None:
        """
        Preset the sign integrals so that the first update, with lambda_desired, commands
        torque (n,) N m (after reset, before the first update).
        """

    def update(self, time: float, q: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], dq: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], q_desired: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], dq_desired: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], state: SlidingModeState, output: SlidingModeOutput, lambda_measured: float = 0.0, lambda_desired: float = 0.0, constraint_jacobian: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')] | None = None) -> None:
        """
        q, dq, q_desired, dq_desired (n,) rad; lambda in N; constraint_jacobian J_phi (n,).
        """

class JointPdGravityParams:
    def __init__(self) -> None: ...

    @property
    def Kp(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @Kp.setter
    def Kp(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def Kd(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @Kd.setter
    def Kd(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def torque_limit(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @torque_limit.setter
    def torque_limit(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    FIELDS: tuple = ('Kp', 'Kd', 'torque_limit')

class ModelImpedanceParams:
    def __init__(self) -> None: ...

    @property
    def dt(self) -> float: ...

    @dt.setter
    def dt(self, arg: float, /) -> None: ...

    @property
    def task(self) -> TaskKind: ...

    @task.setter
    def task(self, arg: TaskKind, /) -> None: ...

    @property
    def M(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @M.setter
    def M(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def B(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @B.setter
    def B(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def D(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @D.setter
    def D(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def torque_limit(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @torque_limit.setter
    def torque_limit(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def augmentation(self) -> AugmentedTaskSpaceParams: ...

    @augmentation.setter
    def augmentation(self, arg: AugmentedTaskSpaceParams, /) -> None: ...

    FIELDS: tuple = ...

class JointPdGravity:
    """Joint PD with gravity compensation: Kp (q_d - q) + Kd (dq_d - dq) + g."""

    def __init__(self, params: JointPdGravityParams) -> None: ...

    def update(self, q: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], dq: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], q_desired: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], dq_desired: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], gravity: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]) -> tuple:
        """Returns (tau (n,), flags)."""

class ModelImpedanceState:
    def __init__(self, task_rows: int, joints: int) -> None: ...

    @property
    def augmented_position(self) -> float: ...

class ModelImpedanceOutput:
    def __init__(self, joints: int) -> None: ...

    @property
    def tau(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def augmentation(self) -> AugmentedTaskSpaceOutput: ...

    @property
    def flags(self) -> TorqueFlags: ...

class ModelImpedance:
    """Model-based impedance control, seed 000 Sec. III (first equations)."""

    def __init__(self, joints: int, params: ModelImpedanceParams) -> None: ...

    def update(self, position: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], rotation: Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='F')], jacobian: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], jacobian_dot_dq: Annotated[NDArray[numpy.float64], dict(shape=(6), order='C')], dq: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], position_desired: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], rotation_desired: Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='F')], twist_desired: Annotated[NDArray[numpy.float64], dict(shape=(6), order='C')], acceleration_desired: Annotated[NDArray[numpy.float64], dict(shape=(6), order='C')], wrench: Annotated[NDArray[numpy.float64], dict(shape=(6), order='C')], mass: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], nonlinear: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], state: ModelImpedanceState, output: ModelImpedanceOutput) -> None: ...

class TaskSpacePipelineState:
    def __init__(self, pipeline: TaskSpacePipeline) -> None: ...

class TaskSpacePipelineOutput:
    def __init__(self, pipeline: TaskSpacePipeline) -> None: ...

    @property
    def tau(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def wrench_base(self) -> Annotated[NDArray[numpy.float64], dict(shape=(6), order='C')]: ...

    @property
    def reference(self) -> ReferenceOutput: ...

    @property
    def controller(self) -> TaskSpacePidOutput: ...

    @property
    def fault(self) -> bool: ...

class TorqueReference(enum.Enum):
    base = 0

    task_frame = 1

class ReferenceKind(enum.Enum):
    pid_admittance = 0

    impedance_filter = 1

    fixed = 2

class TaskSpacePipelineParams:
    def __init__(self) -> None: ...

    @property
    def task_frame(self) -> str: ...

    @task_frame.setter
    def task_frame(self, arg: str, /) -> None: ...

    @property
    def sensor_frames(self) -> list[str]: ...

    @sensor_frames.setter
    def sensor_frames(self, arg: Sequence[str], /) -> None: ...

    @property
    def contact_sensor(self) -> int: ...

    @contact_sensor.setter
    def contact_sensor(self, arg: int, /) -> None: ...

    @property
    def torque_reference(self) -> TorqueReference: ...

    @torque_reference.setter
    def torque_reference(self, arg: TorqueReference, /) -> None: ...

    @property
    def fusion(self) -> WrenchFusionParams: ...

    @fusion.setter
    def fusion(self, arg: WrenchFusionParams, /) -> None: ...

    @property
    def reference(self) -> ReferenceKind: ...

    @reference.setter
    def reference(self, arg: ReferenceKind, /) -> None: ...

    @property
    def admittance(self) -> PidAdmittanceParams: ...

    @admittance.setter
    def admittance(self, arg: PidAdmittanceParams, /) -> None: ...

    @property
    def impedance_filter(self) -> ImpedanceFilterParams: ...

    @impedance_filter.setter
    def impedance_filter(self, arg: ImpedanceFilterParams, /) -> None: ...

    @property
    def controller(self) -> TaskSpacePidParams: ...

    @controller.setter
    def controller(self, arg: TaskSpacePidParams, /) -> None: ...

    @property
    def gravity_mass_scale(self) -> float: ...

    @gravity_mass_scale.setter
    def gravity_mass_scale(self, arg: float, /) -> None: ...

    FIELDS: tuple = ...

class TaskSpacePipeline:
    """
    Seed 000 control step: kinematics -> wrench fusion -> PID admittance -> augmented task-space PID -> saturation.
    """

    def __init__(self, mjcf_path: str, params: TaskSpacePipelineParams) -> None:
        """
        params.reference: pid_admittance (Eqs. 14-15), impedance_filter (Eq. 13) or fixed (a fixed pose: position hold, or regulation to set_target()).
        """

    def reset(self, q: Annotated[NDArray[numpy.float64], dict(shape=(None,), writable=False)], state: TaskSpacePipelineState) -> None: ...

    def set_target(self, position_desired: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], rotation_desired: Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='F')], state: TaskSpacePipelineState) -> None:
        """Fixed reference only: position (3,) m and rotation (3, 3), base frame."""

    def update(self, q: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], dq: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], forces: Annotated[NDArray[numpy.float64], dict(shape=(3, None), order='F')], torques: Annotated[NDArray[numpy.float64], dict(shape=(3, None), order='F')], state: TaskSpacePipelineState, output: TaskSpacePipelineOutput) -> None:
        """
        q, dq (nq,); forces, torques (3, N) in each sensor's frame. Writes output.tau (nq,).
        Wrong sizes or a non-finite q give output.fault and zero torque.
        """

class Controller:
    """A controller the loops (simulation, device) drive."""

class ConstantTorque(Controller):
    """Commands a fixed torque (exoctl device check)."""

    def __init__(self, torque: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], period: float) -> None: ...

class PipelineController(Controller):
    def __init__(self, pipeline: TaskSpacePipeline) -> None: ...

    def set_target(self, position: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], rotation: Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='F')]) -> None: ...

class SlidingModeSetup:
    """
    Seed 003's controller as a scenario resolves it (controller_factories.hpp: every field's meaning and unit).
    """

    def __init__(self) -> None: ...

    @property
    def law(self) -> SlidingModeParams: ...

    @law.setter
    def law(self, arg: SlidingModeParams, /) -> None: ...

    @property
    def task_frame(self) -> str: ...

    @task_frame.setter
    def task_frame(self, arg: str, /) -> None: ...

    @property
    def sensor_frame(self) -> str: ...

    @sensor_frame.setter
    def sensor_frame(self, arg: str, /) -> None: ...

    @property
    def actuated(self) -> list[int]: ...

    @actuated.setter
    def actuated(self, arg: Sequence[int], /) -> None: ...

    @property
    def sensor(self) -> int: ...

    @sensor.setter
    def sensor(self, arg: int, /) -> None: ...

    @property
    def plane_normal(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @plane_normal.setter
    def plane_normal(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def plane_offset(self) -> float: ...

    @plane_offset.setter
    def plane_offset(self, arg: float, /) -> None: ...

    @property
    def q_desired(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]: ...

    @q_desired.setter
    def q_desired(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def dq_desired(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]: ...

    @dq_desired.setter
    def dq_desired(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def lambda_desired(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @lambda_desired.setter
    def lambda_desired(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def engage_torque(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @engage_torque.setter
    def engage_torque(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def velocity_estimate(self) -> str: ...

    @velocity_estimate.setter
    def velocity_estimate(self, arg: str, /) -> None: ...

    @property
    def differentiator(self) -> LevantDifferentiatorParams: ...

    @differentiator.setter
    def differentiator(self, arg: LevantDifferentiatorParams, /) -> None: ...

    @property
    def velocity_observer_hz(self) -> float: ...

    @velocity_observer_hz.setter
    def velocity_observer_hz(self, arg: float, /) -> None: ...

    @property
    def model_mass_scale(self) -> float: ...

    @model_mass_scale.setter
    def model_mass_scale(self, arg: float, /) -> None: ...

    @property
    def model_com_shift(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @model_com_shift.setter
    def model_com_shift(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def start_q_desired(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]: ...

    @start_q_desired.setter
    def start_q_desired(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def start_dq_desired(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]: ...

    @start_dq_desired.setter
    def start_dq_desired(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def start_average_steps(self) -> int: ...

    @start_average_steps.setter
    def start_average_steps(self, arg: int, /) -> None: ...

    FIELDS: tuple = ...

class SlidingModeController(Controller):
    def __init__(self, mjcf_path: str, setup: SlidingModeSetup) -> None:
        """
        make_sliding_mode_controller on the model of mjcf_path: the law, its velocity estimate and its engage logic.
        """

def model_gravity(mjcf_path: str, q: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], model_mass_scale: float = 1.0, model_com_shift: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')] = ...) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]:
    """
    g(q) (nv,), N m, of the model of mjcf_path made wrong as the model-observer's (link masses x model_mass_scale, centres of mass moved by model_com_shift (3,) m): the gravity hold of a model-based start.
    """

class SafetyLevel(enum.Enum):
    running = 0

    degraded = 1

    safe_stop = 2

    emergency_stop = 3

FAULT_KINDS: list = ...

class SafetyParams:
    """Limits of the supervisor (see exoctl/safety.hpp)."""

    def __init__(self) -> None: ...

    @property
    def dt(self) -> float: ...

    @dt.setter
    def dt(self, arg: float, /) -> None: ...

    @property
    def actuated(self) -> list[int]: ...

    @actuated.setter
    def actuated(self, arg: Sequence[int], /) -> None: ...

    @property
    def torque_limit(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @torque_limit.setter
    def torque_limit(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def torque_rate_limit(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @torque_rate_limit.setter
    def torque_rate_limit(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def velocity_limit(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @velocity_limit.setter
    def velocity_limit(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def joint_lower(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @joint_lower.setter
    def joint_lower(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def joint_upper(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @joint_upper.setter
    def joint_upper(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def robot_lower(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @robot_lower.setter
    def robot_lower(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def robot_upper(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @robot_upper.setter
    def robot_upper(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def encoder_jump(self) -> float: ...

    @encoder_jump.setter
    def encoder_jump(self, arg: float, /) -> None: ...

    @property
    def force_jump(self) -> float: ...

    @force_jump.setter
    def force_jump(self, arg: float, /) -> None: ...

    @property
    def force_limit(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @force_limit.setter
    def force_limit(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def moment_limit(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @moment_limit.setter
    def moment_limit(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def full_scale(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]: ...

    @full_scale.setter
    def full_scale(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def bias_drift_limit(self) -> float: ...

    @bias_drift_limit.setter
    def bias_drift_limit(self, arg: float, /) -> None: ...

    @property
    def bias_time_constant(self) -> float: ...

    @bias_time_constant.setter
    def bias_time_constant(self, arg: float, /) -> None: ...

    @property
    def oscillation_limit(self) -> float: ...

    @oscillation_limit.setter
    def oscillation_limit(self, arg: float, /) -> None: ...

    @property
    def oscillation_low_hz(self) -> float: ...

    @oscillation_low_hz.setter
    def oscillation_low_hz(self, arg: float, /) -> None: ...

    @property
    def oscillation_high_hz(self) -> float: ...

    @oscillation_high_hz.setter
    def oscillation_high_hz(self, arg: float, /) -> None: ...

    @property
    def oscillation_window(self) -> float: ...

    @oscillation_window.setter
    def oscillation_window(self, arg: float, /) -> None: ...

    @property
    def oscillation_swings(self) -> int: ...

    @oscillation_swings.setter
    def oscillation_swings(self, arg: int, /) -> None: ...

    @property
    def oscillation_hold_stiffness(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @oscillation_hold_stiffness.setter
    def oscillation_hold_stiffness(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def oscillation_hold_damping(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @oscillation_hold_damping.setter
    def oscillation_hold_damping(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def oscillation_hold_corner_hz(self) -> float: ...

    @oscillation_hold_corner_hz.setter
    def oscillation_hold_corner_hz(self, arg: float, /) -> None: ...

    @property
    def workspace_lower(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @workspace_lower.setter
    def workspace_lower(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def workspace_upper(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @workspace_upper.setter
    def workspace_upper(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def stale_cycles(self) -> int: ...

    @stale_cycles.setter
    def stale_cycles(self, arg: int, /) -> None: ...

    @property
    def command_timeout_cycles(self) -> int: ...

    @command_timeout_cycles.setter
    def command_timeout_cycles(self, arg: int, /) -> None: ...

    @property
    def overrun_tolerance(self) -> float: ...

    @overrun_tolerance.setter
    def overrun_tolerance(self, arg: float, /) -> None: ...

    @property
    def overrun_limit(self) -> int: ...

    @overrun_limit.setter
    def overrun_limit(self, arg: int, /) -> None: ...

    @property
    def saturation_limit(self) -> int: ...

    @saturation_limit.setter
    def saturation_limit(self, arg: int, /) -> None: ...

    @property
    def hold_damping(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @hold_damping.setter
    def hold_damping(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def yield_gain(self) -> float: ...

    @yield_gain.setter
    def yield_gain(self, arg: float, /) -> None: ...

    @property
    def rom_stiffness(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @rom_stiffness.setter
    def rom_stiffness(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def brake_zone(self) -> float: ...

    @brake_zone.setter
    def brake_zone(self, arg: float, /) -> None: ...

    @property
    def brake_damping(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @brake_damping.setter
    def brake_damping(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def brake_time(self) -> float: ...

    @brake_time.setter
    def brake_time(self, arg: float, /) -> None: ...

    @property
    def switch_time(self) -> float: ...

    @switch_time.setter
    def switch_time(self, arg: float, /) -> None: ...

    @property
    def holding_brake_delay(self) -> float: ...

    @holding_brake_delay.setter
    def holding_brake_delay(self, arg: float, /) -> None: ...

    @property
    def fault_capacity(self) -> int: ...

    @fault_capacity.setter
    def fault_capacity(self, arg: int, /) -> None: ...

    FIELDS: tuple = ...

class SafetySupervisor:
    def __init__(self, params: SafetyParams) -> None: ...

    def update(self, input: SafetyInput, state: SafetyState, output: SafetyOutput) -> None: ...

    def reset(self, state: SafetyState) -> None: ...

    @property
    def params(self) -> SafetyParams: ...

    @property
    def joints(self) -> int: ...

    @property
    def actuated(self) -> int: ...

    @property
    def sensors(self) -> int: ...

class SafetyInput:
    def __init__(self, supervisor: SafetySupervisor) -> None: ...

    @property
    def time(self) -> float: ...

    @time.setter
    def time(self, arg: float, /) -> None: ...

    @property
    def sensor_counter(self) -> int: ...

    @sensor_counter.setter
    def sensor_counter(self, arg: int, /) -> None: ...

    @property
    def command_counter(self) -> int: ...

    @command_counter.setter
    def command_counter(self, arg: int, /) -> None: ...

    @property
    def q(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @q.setter
    def q(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def dq(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @dq.setter
    def dq(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def force(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3, None), order='F')]: ...

    @force.setter
    def force(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3, None), order='F')], /) -> None: ...

    @property
    def moment(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3, None), order='F')]: ...

    @moment.setter
    def moment(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3, None), order='F')], /) -> None: ...

    @property
    def tau_command(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @tau_command.setter
    def tau_command(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def gravity(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @gravity.setter
    def gravity(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def sensor_jacobian(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]: ...

    @sensor_jacobian.setter
    def sensor_jacobian(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')], /) -> None: ...

    @property
    def has_reference(self) -> bool: ...

    @has_reference.setter
    def has_reference(self, arg: bool, /) -> None: ...

    @property
    def x_reference(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @x_reference.setter
    def x_reference(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def controller_id(self) -> int: ...

    @controller_id.setter
    def controller_id(self, arg: int, /) -> None: ...

    @property
    def emergency(self) -> bool: ...

    @emergency.setter
    def emergency(self, arg: bool, /) -> None: ...

class SafetyOutput:
    def __init__(self, supervisor: SafetySupervisor) -> None: ...

    @property
    def tau(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def level(self) -> SafetyLevel: ...

    @property
    def yielding(self) -> bool: ...

    @property
    def oscillation_hold(self) -> bool: ...

    @property
    def phases_shorted(self) -> bool: ...

    @property
    def holding_brake(self) -> bool: ...

    @property
    def active(self) -> list:
        """Names of the fault kinds seen in the last update."""

class SafetyState:
    def __init__(self, supervisor: SafetySupervisor) -> None: ...

    @property
    def level(self) -> SafetyLevel: ...

    @property
    def yielding(self) -> bool: ...

    @property
    def oscillation_hold(self) -> bool: ...

    @property
    def q_hold(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @property
    def patient_stop(self) -> bool: ...

    @property
    def cycle(self) -> int: ...

    @property
    def recorded(self) -> int: ...

    def faults(self) -> list:
        """
        Recorded faults, oldest first: dicts of cycle, time, kind, index, value, limit, action.
        """

class CertifierParams:
    def __init__(self) -> None: ...

    @property
    def frame(self) -> str: ...

    @frame.setter
    def frame(self, arg: str, /) -> None: ...

    @property
    def task_rows(self) -> list[int]: ...

    @task_rows.setter
    def task_rows(self, arg: Sequence[int], /) -> None: ...

    @property
    def joints(self) -> list[int]: ...

    @joints.setter
    def joints(self, arg: Sequence[int], /) -> None: ...

    @property
    def q_fixed(self) -> Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]: ...

    @q_fixed.setter
    def q_fixed(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], /) -> None: ...

    @property
    def augmentation(self) -> AugmentedTaskSpaceParams: ...

    @augmentation.setter
    def augmentation(self, arg: AugmentedTaskSpaceParams, /) -> None: ...

    @property
    def fd_step(self) -> float: ...

    @fd_step.setter
    def fd_step(self, arg: float, /) -> None: ...

    FIELDS: tuple = ...

class Certifier:
    """
    Pointwise quantities of Theorem 1 (seed 000, Eq. 21): eigenvalues of M_x = J^-T M J^-1, k_g(q) = |(dg_x/dq) J^-1|_2 (P3), k_c(q, u) = |C_x u| (P2), max |m_ij| (Remark 1) and sigma_min(J), with J the augmented Jacobian (Eqs. 3-4) or a plain square J_1.
    """

    def __init__(self, mjcf_path: str, params: CertifierParams) -> None: ...

    @property
    def joints(self) -> int: ...

    @property
    def augmented(self) -> bool: ...

    def evaluate(self, q: Annotated[NDArray[numpy.float64], dict(shape=(None, None), writable=False)], directions: Annotated[NDArray[numpy.float64], dict(shape=(None, None), writable=False)], threads: int = 1) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='F')]:
        """
        q (N, n) joint values, rad; directions (N, n) task-velocity directions u. Returns (N, 6): lambda_min(M_x), lambda_max(M_x), k_g(q), |C_x u|/|u|^2, max |m_ij|, sigma_min(J).
        """

    def task_quantities(self, q: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')]) -> tuple:
        """Returns (J (n, n), M_x (n, n), g_x (n,)) at joint values q (n,)."""
