"""Parameters: the C++ Params structs filled by field name, and every scenario parameter
declared once.

Every Params struct of the core is bound field by field by its C++ names (``bind_params`` of
bindings/expose.hpp reads them from the struct); a default-constructed one carries the C++ defaults,
the only defaults of the C++ side. ``make`` sets the named fields
and refuses a name the struct does not have, so a misspelt field never passes silently.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from exoctl import _core


def make(params_type, **fields):
    """A ``params_type()`` with ``fields`` set by name.

    Parameters
    ----------
    params_type : type
        A bound C++ Params struct, e.g. ``exoctl._core.PidAdmittanceParams``.
    **fields
        Field values (numpy arrays for Eigen vectors, nested Params for nested structs).

    Raises
    ------
    TypeError
        A field name the struct does not have.
    """
    params = params_type()
    for name, value in fields.items():
        if name.startswith("_") or not hasattr(params, name):
            raise TypeError(f"{params_type.__name__} has no field '{name}'")
        setattr(params, name, value)
    return params


def as_dict(params) -> dict:
    """Every field of a bound C++ Params struct under its C++ name (its class's FIELDS, in
    declaration order), nested structs as dicts and Eigen values as (nested) lists: what
    ``exoctl controller export`` writes for a C++ program to read back field by field."""
    import numpy as np

    out = {}
    for name in type(params).FIELDS:
        value = getattr(params, name)
        if hasattr(type(value), "FIELDS"):
            out[name] = as_dict(value)
        elif isinstance(value, np.ndarray):
            out[name] = value.tolist()
        elif isinstance(value, (list, tuple)):
            out[name] = list(value)
        else:
            out[name] = value
    return out


# ----------------------------------------------------------------------------- declarations
# Every scenario parameter is declared once below: type, unit, bounds, default and a one-line
# description. TOML validation, the defaults, --set and `exoctl scenarios describe` derive from
# these tables, and so do the defaults of the simulation's config objects (exoctl.sim). Where the
# C++ core has the same parameter with the same meaning, the default is read from a
# default-constructed C++ Params struct (CF, CI), so the two cannot differ.


@dataclass(frozen=True)
class Field:
    """One parameter.

    kind: "float", "int", "bool", "str", "strs" (list of strings), "floats" (list of numbers,
    `length` of them when given), "points" (list of [x, y, z]).
    """

    kind: str
    default: object
    unit: str = ""
    doc: str = ""
    low: float | None = None
    high: float | None = None
    choices: tuple | None = None
    length: int | None = None
    cpp: str | None = None  # "Struct.field" whose C++ default this is


def _cpp_default(cpp: str):
    struct, name = cpp.split(".")
    return getattr(getattr(_core, struct)(), name)


def F(default, low=None, high=None, unit="", doc=""):
    return Field("float", default, unit, doc, low, high)


def I(default, low=None, high=None, unit="", doc=""):  # noqa: E743 (an int field)
    return Field("int", default, unit, doc, low, high)


def CF(cpp, low=None, high=None, unit="", doc=""):
    """A float whose default is the C++ default of `cpp` ("Struct.field")."""
    return Field("float", float(_cpp_default(cpp)), unit, doc, low, high, cpp=cpp)


def CI(cpp, low=None, high=None, unit="", doc=""):
    """An int whose default is the C++ default of `cpp` ("Struct.field")."""
    return Field("int", int(_cpp_default(cpp)), unit, doc, low, high, cpp=cpp)


def B(default, doc=""):
    return Field("bool", default, doc=doc)


def CB(cpp, doc=""):
    """A bool whose default is the C++ default of `cpp` ("Struct.field")."""
    return Field("bool", bool(_cpp_default(cpp)), doc=doc, cpp=cpp)


def S(default, choices=None, doc=""):
    return Field("str", default, doc=doc, choices=choices)


def V(default, length=None, low=None, high=None, unit="", doc=""):
    return Field("floats", default, unit, doc, low, high, length=length)


# REFERENCE.md's measured endpoint trial M = 0.554 kg, B = 6.45 N s/m, K = 135 N/m, read as the
# human impedance of seed 000 Fig. 4: K_m = K, T_m = sqrt(M / K), xi_m = B / (2 sqrt(K M)).
_ARM_M, _ARM_B, _ARM_K = 0.554, 6.45, 135.0

HUMAN = {
    "mode": S(
        "passive",
        ("passive", "compliant", "voluntary"),
        doc="passive: relaxed arm on the cuffs; compliant: carries its weight, lets the robot "
        "guide; voluntary: moves toward its targets",
    ),
    "height_m": F(1.75, 0.5, 2.5, "m", "body height (de Leva segment model)"),
    "mass_kg": F(75.0, 10.0, 300.0, "kg", "body mass (de Leva segment model)"),
    "sex": S("male", ("male", "female"), doc="de Leva segment table"),
    "joint_stiffness": F(
        2.0, 0.0, 1e3, "N m/rad", "passive joint stiffness about the initial posture [E]"
    ),
    "joint_damping": F(0.5, 0.0, 1e2, "N m s/rad", "passive joint damping [E]"),
    "endpoint_damping": F(
        _ARM_B, 0.0, 1e3, "N s/m", "B_e, intrinsic hand viscosity (REFERENCE.md trial B)"
    ),
    "K_m": F(_ARM_K, 1e-3, 1e5, "N/m", "K_m of the Fig. 4 human impedance (REFERENCE.md)"),
    "T_m": F(
        math.sqrt(_ARM_M / _ARM_K),
        1e-4,
        10.0,
        "s",
        "T_m = sqrt(M / K) of the Fig. 4 human impedance",
    ),
    "xi_m": F(
        _ARM_B / (2.0 * math.sqrt(_ARM_K * _ARM_M)),
        1e-3,
        10.0,
        "",
        "xi_m = B / (2 sqrt(K M)) of the Fig. 4 human impedance",
    ),
    "tremor_hz": F(
        0.0, 0.0, 20.0, "Hz", "tremor centre frequency (4-12 Hz pathological, REFERENCE.md)"
    ),
    "tremor_amplitude_nm": F(0.0, 0.0, 10.0, "N m", "tremor torque amplitude (0: no tremor) [E]"),
    "tremor_wander_hz": F(
        1.5, 0.0, 5.0, "Hz", "tremor frequency wander (REFERENCE.md: about 1.5 Hz)"
    ),
    "shoulder_offset_mm": V(
        [0.0, 0.0, 0.0],
        3,
        -100.0,
        100.0,
        "mm",
        "human shoulder centre minus the robot's, base frame (REFERENCE.md: cuff "
        "misalignment 1-3 cm typical, up to 5 cm [E])",
    ),
    "heading_offset_deg": F(
        0.0,
        -90.0,
        90.0,
        "deg",
        "the person's heading about the vertical, relative to the robot's default one",
    ),
}
SENSORS = {
    "noise": B(True, "Gaussian F/T noise at the ATI Mini40's rest levels (REFERENCE.md)"),
    "adc_bits": I(14, 0, 32, "bit", "F/T acquisition resolution (seed 003's board); 0: none"),
    "tare": B(True, "F/T sensors zeroed in the initial posture"),
    "counts_per_revolution": F(
        8192.0,
        0.0,
        1e7,
        "count/rev",
        "motor encoder counts (seed 003: 2048 CPR in quadrature); 0: exact",
    ),
    "gear_ratio": F(20.0, 1e-3, 1e4, "", "motor-to-joint reduction [E]"),
    "velocity_cutoff_hz": F(
        50.0, 0.0, 1e4, "Hz", "low-pass of the differentiated encoder position [E]; 0: none"
    ),
    "velocity_filter_order": I(1, 1, 4, "", "identical first-order stages of that low-pass [E]"),
    "delay_samples": I(0, 0, 1000, "sample", "whole control samples of sensor delay"),
    "noise_scale": F(
        1.0,
        0.0,
        100.0,
        "",
        "F/T noise as a multiple of the Mini40's rest levels (REFERENCE.md: 15-70x during motion)",
    ),
    "force_bias_n": V(
        [0.0, 0.0, 0.0],
        3,
        -40.0,
        40.0,
        "N",
        "constant force offset of every F/T sensor, sensor frame (a tared sensor removes it)",
    ),
}
PLANT = {
    "control_period_s": F(1e-3, 1e-5, 0.1, "s", "controller period; a whole number of timesteps"),
    "timestep_s": F(2.5e-4, 1e-6, 0.01, "s", "MuJoCo integration step"),
    "coupling_stiffness": F(2000.0, 1.0, 1e6, "N/m", "cuff strap and soft-tissue stiffness [E]"),
    "coupling_damping": F(20.0, 0.0, 1e4, "N s/m", "cuff damping [E]"),
    "coulomb_friction_nm": F(0.05, 0.0, 100.0, "N m", "joint Coulomb friction [E]"),
    "human": HUMAN,
    "sensors": SENSORS,
}
# The supervisor's limits for this patient (exoctl.safety.SafetyConfig). Every run is
# supervised; "off" is for debugging a controller without it (injected faults still act, and
# metrics.json says the run was unsupervised). ISO/TS 15066's hand limit (140 N) bounds the cuff
# force limit.
SAFETY = {
    "enabled": S("on", ("on", "off"), doc="off: unsupervised (debugging only)"),
    "force_limit_n": F(
        30.0, 0.1, 140.0, "N", "cuff force limit, a fifth of ISO/TS 15066's hand limit [E]"
    ),
    "moment_limit_nm": F(
        1.8, 1e-3, 100.0, "N m", "cuff moment limit, below the Mini40's 2 N m full scale"
    ),
    "velocity_limit_rad_s": F(3.0, 1e-3, 100.0, "rad/s", "joint speed limit [E]"),
    "torque_rate_limit_nm_s": F(5000.0, 1e-3, 1e7, "N m/s", "commanded torque rate limit"),
    "rom_margin_deg": F(
        None,
        0.0,
        90.0,
        "deg",
        "patient range = robot range narrowed by this on each side "
        "(unset: the robot's own, exoctl_rom_margin_deg in its MJCF [E])",
    ),
    "encoder_jump_rad": CF(
        "SafetyParams.encoder_jump", 1e-6, 10.0, "rad", "largest physical change of q in one cycle"
    ),
    "force_jump_n": F(
        20.0,
        1e-3,
        1e4,
        "N",
        "largest physical change of a cuff force in one cycle [E] (C++ default: off)",
    ),
    "bias_drift_limit_n": CF(
        "SafetyParams.bias_drift_limit", 1e-3, 1e3, "N", "limit on the slowly low-passed cuff force"
    ),
    "bias_time_constant_s": CF(
        "SafetyParams.bias_time_constant", 1e-3, 1e4, "s", "time constant of that low-pass"
    ),
    "oscillation_limit_n": F(
        None,
        0.01,
        1e4,
        "N",
        "RMS cuff force in the oscillation band that trips interaction_oscillation, unset: off "
        "[E] (exoul7-admittance: 3.6 N, 1.17x what a 1 N m tremor at 4 Hz trips; the L-Exos "
        "scenarios' start rings at 6.1 N)",
    ),
    "oscillation_low_hz": CF(
        "SafetyParams.oscillation_low_hz", 1e-3, 100.0, "Hz", "oscillation band's lower corner"
    ),
    "oscillation_high_hz": CF(
        "SafetyParams.oscillation_high_hz", 1e-3, 400.0, "Hz", "oscillation band's upper corner"
    ),
    "oscillation_swings": CI(
        "SafetyParams.oscillation_swings",
        1,
        100,
        "",
        "swings across +-oscillation_limit_n in a row (each within the band's longest period)",
    ),
    "oscillation_window_s": CF(
        "SafetyParams.oscillation_window", 1e-3, 10.0, "s", "oscillation band's RMS window"
    ),
    "oscillation_hold_stiffness_nm_rad": F(
        0.0,
        0.0,
        1e5,
        "N m/rad",
        "stiffness of the oscillation hold about where it tripped, strongest actuator, scaled by "
        "torque limit [E] (0: a damped hold; a stiff one resists a person who keeps reaching)",
    ),
    "oscillation_hold_damping_nm_s_rad": F(
        80.0,
        0.0,
        1e3,
        "N m s/rad",
        "damping of the oscillation hold, strongest actuator, scaled by torque limit [E] "
        "(BENCHMARKS.md issue 29; C++ default: hold_damping's)",
    ),
    "stale_cycles": CI(
        "SafetyParams.stale_cycles", 0, 10000, "cycle", "updates without a new sample tolerated"
    ),
    "command_timeout_cycles": CI(
        "SafetyParams.command_timeout_cycles",
        0,
        10000,
        "cycle",
        "updates without a new command tolerated",
    ),
    "overrun_tolerance": CF(
        "SafetyParams.overrun_tolerance",
        0.0,
        100.0,
        "",
        "a period above dt (1 + this) is an overrun",
    ),
    "overrun_limit": CI(
        "SafetyParams.overrun_limit",
        0,
        10000,
        "cycle",
        "consecutive overruns tolerated in degraded",
    ),
    "saturation_limit": CI(
        "SafetyParams.saturation_limit",
        0,
        10000,
        "cycle",
        "consecutive cycles of clamped torque tolerated",
    ),
    "hold_damping_nm_s_rad": F(
        2.0,
        0.0,
        1e3,
        "N m s/rad",
        "safe-stop hold damping on the strongest actuator, scaled by torque limit",
    ),
    "brake_time_s": CF(
        "SafetyParams.brake_time",
        1e-3,
        60.0,
        "s",
        "time in safe stop before the speed must be within its limit",
    ),
    "switch_time_s": CF(
        "SafetyParams.switch_time", 0.0, 10.0, "s", "bumpless blend after a switch or reset"
    ),
    "yield_gain": F(
        2.0,
        0.0,
        100.0,
        "",
        "k of the yielding safe stop, tau += k J^T F [E] (C++ default 0: never yields)",
    ),
    "rom_stiffness_nm_rad": F(
        400.0, 0.0, 1e5, "N m/rad", "one-sided spring stopping the yield at the patient's range [E]"
    ),
    "brake_zone_deg": F(
        40.0,
        0.0,
        90.0,
        "deg",
        "braking zone before each bound of the patient's range [E] (C++ default 0)",
    ),
    "brake_damping_nm_s_rad": F(
        5.0,
        0.0,
        1e4,
        "N m s/rad",
        "damping at the bound of the braking zone, strongest actuator [E]",
    ),
}
# One [[faults]] entry; param and duration_s default per kind (exoctl.safety.FAULT_KINDS). The
# kinds are the C++ enum FaultInjection::Kind's, hyphenated ("actuator-saturation").
FAULT_KIND_NAMES = tuple(kind.name.replace("_", "-") for kind in _core.sim.FaultInjection.Kind)
# The faults of a lab's hardware, which the device sim injects (exoctl device sim --hardware; the
# C++ enum HardwareFault::Kind's, hyphenated): param is the drive's node id or the sensor's index.
HARDWARE_FAULT_KIND_NAMES = tuple(
    name.replace("_", "-") for name in _core.device.canopen.HARDWARE_FAULT_KINDS
)
FAULT = {
    "kind": S(None, FAULT_KIND_NAMES + HARDWARE_FAULT_KIND_NAMES, doc="fault class"),
    "time_s": F(None, 0.0, 1e6, "s", "injection time (simulated)"),
    "param": F(None, unit="per kind", doc="magnitude (default per kind)"),
    "duration_s": F(None, 1e-9, 1e6, "s", "duration (default per kind)"),
    "index": I(0, 0, 1000, "", "sensor, joint or human dof it acts on"),
}
FAULT_REQUIRED = ("kind", "time_s")

SCENARIO = {
    "kind": S(
        "lexos",
        (
            "lexos",
            "exoul7-admittance",
            "exoul7-admittance-steady",
            "exoul7-admittance-tuning",
            "exoul7-admittance-matched",
            "exoul7-regulation",
        ),
        doc="which experiment runs",
    ),
    "description": S("", doc="one line shown by `exoctl scenarios`"),
    "seed": I(0, 0, 2**63 - 1, "", "seed of every random number of the run"),
}

_EXO_KP = [2000.0] * 3 + [60.0] * 3 + [30.0]
_EXO_KD = [60.0] * 3 + [1.5] * 3 + [0.5]
_FUSION = {
    "force_weights": V(
        [1.0, 1.0, 1.0],
        3,
        0.0,
        unit="",
        doc="w_i of the wrench fusion (Sec. III), upper arm, forearm, handle",
    ),
    "torque_weights": V(
        [1.0, 1.0, 1.0], 3, 0.0, unit="", doc="v_i of the wrench fusion (Sec. III)"
    ),
}
_TASK_PID = {
    "Kp": V(
        _EXO_KP,
        7,
        0.0,
        unit="N/m, N m/rad",
        doc="task PID proportional gains (x, y, z, rx, ry, rz, aug) [E]",
    ),
    "Ki": V(_EXO_KP, 7, 0.0, unit="N/(m s), N m/(rad s)", doc="task PID integral gains [E]"),
    "Kd": V(_EXO_KD, 7, 0.0, unit="N s/m, N m s/rad", doc="task PID derivative gains [E]"),
    "integral_limit": F(30.0, 1e-9, 1e6, "N, N m", "bound on each integral term"),
    "anti_windup": CB(
        "TaskSpacePidParams.anti_windup",
        "not in seed 000: hold every integral while any joint's torque is saturated "
        "(Eq. (19) integrates always)",
    ),
    "b": V(
        [0.0] * 6 + [1.0],
        7,
        unit="",
        doc="b of Eq. (4), the augmented row hdot = (I - J_1^+ J_1) b "
        "(per joint); the controller and the Theorem 1 check read this one",
    ),
    "gains": S(
        "",
        doc="gains file written by `exoctl design theorem1` (path; relative: from the scenario's "
        "folder); its [task_pid] Kp, Ki, Kd and b replace "
        "the ones here, its [certificate] is checked",
    ),
}

_EXO_ADMITTANCE_START = {
    "q0": V([0.3, 0.4, 0.0, 1.2, 0.0, 0.0, 0.0], 7, unit="rad", doc="initial joint configuration"),
    "methods": Field(
        "strs",
        ["pid-admittance", "impedance-filter", "position-hold"],
        doc="reference generators compared, one run each",
        choices=("pid-admittance", "impedance-filter", "position-hold"),
    ),
}
_EXO_ADMITTANCE_CONTROLLER = {
    "B_translation": F(0.00354, 0.0, 10.0, "m/(N s)", "B_a, proportional admittance (Eq. 14)"),
    "D_translation": F(0.00988, 0.0, 100.0, "m/(N s^2)", "D_a, integral admittance"),
    "M_translation": F(1.45e-6, 0.0, 1.0, "m/N", "M_a, derivative admittance"),
    "B_rotation": F(0.2, 0.0, 100.0, "rad/(N m s)", "rotational B_a"),
    "D_rotation": F(0.0, 0.0, 1000.0, "rad/(N m s^2)", "rotational D_a"),
    "M_rotation": F(0.0, 0.0, 10.0, "rad/(N m)", "rotational M_a"),
    "derivative_cutoff_hz": CF(
        "PidAdmittanceParams.derivative_cutoff_hz", 1e-3, 499.0, "Hz", "derivative filter cut-off"
    ),
    "deadband_n": F(0.0, 0.0, 100.0, "N", "force deadband of the reference generator"),
    "velocity_limit_m_s": F(0.5, 1e-6, 10.0, "m/s", "bound on the reference velocity"),
    "impedance_M": F(1.0, 1e-6, 1e3, "kg", "M_i, Eq. (13) [E]"),
    "impedance_B": F(20.0, 0.0, 1e5, "N s/m", "B_i, Eq. (13) [E]"),
    "impedance_D": F(100.0, 0.0, 1e6, "N/m", "D_i, Eq. (13) [E]"),
    "impedance_M_rotation": F(0.01, 1e-6, 1e3, "kg m^2", "rotational M_i [E]"),
    "impedance_B_rotation": F(0.5, 0.0, 1e5, "N m s/rad", "rotational B_i [E]"),
    "impedance_D_rotation": F(2.0, 0.0, 1e6, "N m/rad", "rotational D_i [E]"),
    **_FUSION,
    **_TASK_PID,
    "gravity_compensation": B(True, "Eq. (25): add g_hat(q) (off: Eq. (19), no model)"),
    "gravity_mass_scale": CF(
        "TaskSpacePipelineParams.gravity_mass_scale",
        0.1,
        10.0,
        "",
        "Remark 2's approximate gravity: g_hat from the model with every link mass x this "
        "(1: the plant's own g, the exact model)",
    ),
    "force_feedthrough": CB(
        "TaskSpacePidParams.force_feedthrough",
        "Eq. (17)'s +f: the task command minus the user's wrench f_h (= +f) on the handle, the "
        "end effector's sensor (Eq. 2's f; not the fused f_d of the three sensors)",
    ),
    "torque_reference": S(
        "base",
        ("base", "task-frame"),
        doc="point the fused torque is taken about: the base origin (Sec. III's r_i) or the task "
        "frame",
    ),
}

KINDS = {
    "lexos": {
        "task": {
            "start_mm": V(
                [225.0, 663.0, 117.0],
                3,
                unit="mm",
                doc="X(t0), start of the reaching line (seed 003 Sec. VI)",
            ),
            "end_mm": V([188.0, 882.0, 219.0], 3, unit="mm", doc="X(T), end of the reaching line"),
            "move_time_s": F(5.0, 0.1, 600.0, "s", "T, duration of one move"),
            "repetitions": I(
                10, 1, 1000, "", "m of Sec. VI's 'back and forth m = 10' (see task.repetition)"
            ),
            "repetition": S(
                "move",
                ("move", "round-trip"),
                doc="what one of task.repetitions is: a single move (our reading of Sec. VI) "
                "or a round trip",
            ),
            "hold_s": F(1.0, 0.0, 60.0, "s", "hold at each end"),
            "force_control": B(False, "regulate the plane's contact force (Sec. VI-B)"),
            "force_constant_n": F(2.5, 0.0, 100.0, "N", "constant part of lambda_d"),
            "force_amplitude_n": F(0.23, 0.0, 100.0, "N", "sinusoidal part of lambda_d"),
            "force_period_s": F(6.0, 0.01, 600.0, "s", "period of lambda_d"),
            "settle_s": F(
                2.0,
                0.0,
                600.0,
                "s",
                "start-up excluded from the metrics, from where the task's law "
                "engages (after engage = approach's start)",
            ),
            "initial_offset_mm": V(
                [0.0, 0.0, 0.0], 3, -200.0, 200.0, "mm", "start away from X(t0)"
            ),
            "position_tolerance_mm": F(
                1.0, 1e-6, 100.0, "mm", "band of the position convergence time"
            ),
        },
        "controller": {
            "Kd": F(10.0, 1e-6, 1e4, "N m s/rad", "K_d, Eq. (12)"),
            "alpha1": F(25.0, 1e-6, 1e4, "1/s", "alpha_1 of S_qp, Eq. (9)"),
            "alpha2": CF("SlidingModeParams.alpha2", 1e-6, 1e4, "1/s", "alpha_2 of S_qF"),
            "gamma1": F(
                0.5, 0.0, 1e4, "rad/s", "gamma_1, sign-integral gain of the position surface"
            ),
            "gamma2": CF(
                "SlidingModeParams.gamma2",
                0.0,
                1e4,
                "",
                "gamma_2, sign-integral gain of the force surface",
            ),
            "rho_position": CF(
                "SlidingModeParams.rho_position", 1e-6, 1e5, "1/s", "rho_0, decay of S_dp"
            ),
            "rho_force": CF(
                "SlidingModeParams.rho_force", 1e-6, 1e5, "1/s", "rho_1, decay of S_dF"
            ),
            "eta": CF("SlidingModeParams.eta", 1e-6, 1e4, "", "eta of the force term"),
            "beta": CF("SlidingModeParams.beta", 1e-6, 1e4, "", "beta of the force term"),
            "mu": CF("SlidingModeParams.mu", 1e-6, 1e5, "1/N", "slope of tanh(mu S_qF)"),
            "tbg_convergence_time_s": F(
                0.0, 0.0, 600.0, "s", "t_b of the time-base generator; 0: no TBG"
            ),
            "tbg_alpha0": CF(
                "TimeBaseGeneratorParams.alpha0",
                1e-6,
                100.0,
                "",
                "alpha_0 of the time-base generator",
            ),
            "tbg_delta": CF(
                "TimeBaseGeneratorParams.delta", 1e-9, 0.999, "", "delta of the time-base generator"
            ),
            "velocity_estimate": S(
                "differentiator",
                ("differentiator", "model-observer", "encoder-filter"),
                doc="the joint velocity the law uses: Levant's differentiator of the encoder "
                "positions (no model); the observer on the plant's own dynamic model; the "
                "encoders' filtered difference (plant.sensors)",
            ),
            "differentiator_order": CI(
                "LevantDifferentiatorParams.order",
                1,
                len(_core.LevantDifferentiator.lambdas) - 1,
                "",
                "n of Levant's differentiator (velocity_estimate = differentiator)",
            ),
            "differentiator_lipschitz": CF(
                "LevantDifferentiatorParams.lipschitz",
                1e-6,
                1e9,
                "rad/s^(n+1)",
                "L >= |d^(n+1) q / dt^(n+1)| of Levant's differentiator [E]",
            ),
            "velocity_observer_hz": F(
                10.0,
                1e-6,
                1e4,
                "Hz",
                "bandwidth of the model-based observer (velocity_estimate = model-observer)",
            ),
            "engage": S(
                "kinematic",
                ("kinematic", "model-gravity", "approach"),
                doc="the start: kinematic presses with lambda_d along J_phi and leaves gravity to "
                "the law's sign integral (no model); model-gravity adds g(q0) of the plant's "
                "model; approach starts above the surface, brings the handle onto it with the "
                "law position-only and engages from the applied torque measured there (no model)",
            ),
            "approach_clearance_mm": F(
                30.0,
                0.0,
                200.0,
                "mm",
                "engage = approach: start this far above the surface, along its normal [E] "
                "(the arm sags 12 mm before the sign integral takes up gravity)",
            ),
            "approach_hold_s": F(
                3.0,
                0.0,
                60.0,
                "s",
                "engage = approach: hold there while the sign integral takes up gravity [E]",
            ),
            "approach_time_s": F(
                1.0, 0.01, 60.0, "s", "engage = approach: minimum-jerk move onto the surface [E]"
            ),
            "approach_dwell_s": F(
                0.5,
                0.001,
                60.0,
                "s",
                "engage = approach: at rest on the surface; its mean applied torque is the hold "
                "the task's law engages from [E]",
            ),
            "model_mass_scale": F(
                1.0,
                0.1,
                10.0,
                "",
                "every link mass of the controller's dynamic model times this (a wrong model; "
                "model-observer and model-gravity only)",
            ),
            "model_com_shift_mm": V(
                [0.0, 0.0, 0.0],
                3,
                -200.0,
                200.0,
                "mm",
                "every link's centre of mass moved by this in the controller's dynamic model",
            ),
        },
        "targets": {
            "position_rmse_m": F(0.002, 0.0, unit="m", doc="position RMS error target"),
            "force_rmse_n": F(
                0.05, 0.0, unit="N", doc="force RMS error target (with force control)"
            ),
            "constraint_max_m": F(
                0.001, 0.0, unit="m", doc="largest |phi| target (with force control)"
            ),
            "user_force_max_n": F(
                3.75, 0.0, unit="N", doc="the paper's peak user force (Sec. VI-A)"
            ),
        },
    },
    "exoul7-admittance": {
        "task": {
            "targets_mm": Field(
                "points",
                [[80.0, 40.0, 60.0], [0.0, 0.0, 0.0]],
                "mm",
                "the user's intended hand targets, from its start",
            ),
            "move_time_s": F(2.0, 0.1, 60.0, "s", "minimum-jerk move to each target"),
            "hold_s": F(1.0, 0.0, 60.0, "s", "hold at each target"),
            **_EXO_ADMITTANCE_START,
        },
        "controller": _EXO_ADMITTANCE_CONTROLLER,
        "targets": {},
    },
    "exoul7-admittance-steady": {
        "task": {
            "offsets_mm": Field(
                "points",
                [[10.0, 0.0, 0.0]],
                "mm",
                "the user's intended hand offsets from its start, one reach and hold each; the "
                "fused force is projected on the largest one's direction",
            ),
            "move_time_s": F(1.0, 0.1, 60.0, "s", "minimum-jerk move to the offset"),
            "hold_settling_times": F(
                5.0,
                0.1,
                100.0,
                "",
                "hold after the move, in designed settling times of the PID admittance's "
                "Fig. 4 loop (exoctl.design.admittance.settling_time)",
            ),
            "window_s": F(
                2.0, 0.01, 600.0, "s", "end of each hold that the steady metrics average over"
            ),
            **_EXO_ADMITTANCE_START,
        },
        "controller": _EXO_ADMITTANCE_CONTROLLER,
        "targets": {},
    },
    "exoul7-admittance-tuning": {
        "task": {
            "offset_mm": V(
                [20.0, 0.0, 0.0],
                3,
                -200.0,
                200.0,
                "mm",
                "step of the user's intended hand position",
            ),
            "rules": Field(
                "strs",
                ["yu2011", "ziegler-nichols", "cohen-coon"],
                doc="tuning rules of the PID admittance (exoctl.design.admittance.RULES)",
                choices=("yu2011", "ziegler-nichols", "cohen-coon"),
            ),
            "km_readings": Field(
                "strs",
                ["stiffness", "admittance"],
                doc="K_m of the rules: the arm's stiffness f/x, or the gain of the low-pass "
                "form seed 000 writes (here the arm's admittance x/f = 1 / stiffness)",
                choices=("stiffness", "admittance"),
            ),
            "tau_m_s": F(
                None,
                1e-5,
                10.0,
                "s",
                "dead time of the Ziegler-Nichols and Cohen-Coon rules; unset: "
                "the apparent dead time of the human's step response (reaction-curve tangent) [E]",
            ),
            "hold_settling_times": F(
                5.0, 0.1, 100.0, "", "run length in the design tool's settling times"
            ),
            "hold_max_s": F(90.0, 1.0, 600.0, "s", "longest run of a stable design"),
            "unstable_hold_s": F(
                30.0, 0.5, 600.0, "s", "run length of a design the tool finds unstable"
            ),
            "window_s": F(
                2.0, 0.01, 600.0, "s", "end of a run whose mean is the simulated final value"
            ),
            "q0": _EXO_ADMITTANCE_START["q0"],
        },
        "controller": _EXO_ADMITTANCE_CONTROLLER,
        "targets": {},
    },
    "exoul7-admittance-matched": {
        "task": {
            "targets_mm": Field(
                "points",
                [[80.0, 40.0, 60.0], [0.0, 0.0, 0.0]],
                "mm",
                "the user's intended hand targets, from its start",
            ),
            "move_time_s": F(2.0, 0.1, 60.0, "s", "minimum-jerk move to each target"),
            "hold_s": F(1.0, 0.0, 60.0, "s", "hold at each target"),
            "q0": _EXO_ADMITTANCE_START["q0"],
            "match": S(
                "phase-margin",
                ("phase-margin", "bandwidth"),
                doc="what the impedance filter's gain matches of the PID admittance's Fig. 4 loop",
            ),
            "gain_scales": V(
                [0.25, 0.5, 1.0, 2.0, 4.0],
                None,
                1e-3,
                1e3,
                "",
                "gain scales of the sweep, each method; 1 is the matched pair",
            ),
        },
        "controller": _EXO_ADMITTANCE_CONTROLLER,
        "targets": {},
    },
    "exoul7-regulation": {
        "task": {
            "runs": I(20, 1, 1000, "", "random starts"),
            "duration_s": F(4.0, 0.1, 600.0, "s", "length of each run"),
            "q_target": V(
                [0.3, 0.4, 0.0, 1.2, 0.0, 0.0, 0.0], 7, unit="rad", doc="configuration regulated to"
            ),
            "start": S(
                "task-offset",
                ("task-offset", "joint-box"),
                doc="task-offset: the task frame displaced up to initial_offset_m (IK); "
                "joint-box: run k of N starts at q_target + (k+1)/N start_radius_rad d, d a random "
                "box-corner direction (max |d_i| = 1), cut to the gains' certificate box",
            ),
            "initial_offset_m": F(0.05, 0.0, 1.0, "m", "largest start offset of the task frame"),
            "start_radius_rad": F(
                0.4, 0.0, 3.2, "rad", "joint-box: the largest start's joint offset (max norm)"
            ),
            "tolerance_m": F(1e-3, 0.0, 1.0, "m", "band of the convergence time"),
        },
        "controller": {
            **_FUSION,
            **_TASK_PID,
            "variants": Field(
                "strs",
                ["pid", "pid-gravity"],
                doc="pid: Eq. (17); pid-gravity: with Eq. (25)",
                choices=("pid", "pid-gravity"),
            ),
        },
        "targets": {},
    },
}


def schema_for(kind: str) -> dict:
    """The declaration tree of one scenario kind."""
    return {"scenario": SCENARIO, "plant": PLANT, "safety": SAFETY, **KINDS[kind]}


def walk(tree: dict, prefix: str = ""):
    """(dotted key, Field) of every parameter of a declaration tree, in declaration order."""
    for key, value in tree.items():
        if isinstance(value, dict):
            yield from walk(value, f"{prefix}{key}.")
        else:
            yield prefix + key, value
