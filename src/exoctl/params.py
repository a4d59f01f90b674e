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

import numpy as np

from exoctl import _core
from exoctl.errors import ConfigError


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
    out: dict[str, object] = {}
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
# Every scenario parameter is declared once: type, unit, bounds, default and a one-line
# description; the tables every scenario has below, each kind's own in its module of
# exoctl.scenarios.kinds (seed 000's shared ones in kinds/common.py). TOML validation, the
# defaults, --set and `exoctl scenarios describe` derive from these tables, and so do the
# defaults of the simulation's config objects (exoctl.sim). Where the
# C++ core has the same parameter with the same meaning, the default is read from a
# default-constructed C++ Params struct (CF, CI), so the two cannot differ.


#: The CiA 402 modes of operation (0x6060) a drive of a hardware file runs in: cyclic synchronous
#: torque and position.
CIA402_MODES = {"cst": 10, "csp": 8}
#: How a declared value becomes its C++ field's (Field.convert): the declaration's unit to the
#: struct's SI one.
CONVERSIONS = {
    "": lambda value: value,
    "deg": math.radians,
    "mm": lambda value: value / 1000.0,
    "unset-inf": lambda value: math.inf if value is None else value,  # unset: off (C++'s inf)
    "zero-unset": lambda value: value if value > 0 else None,  # 0: unused, the field not set
    # A choice names the C++ enum's member, hyphens for underscores (fill looks it up in the
    # field's enum).
    "enum": lambda value: value.replace("-", "_"),
    "cia402-mode": lambda value: CIA402_MODES[value],
}
#: What one declared value has one entry per, in the TOML and in its C++ field (Field.per): ""
#: nothing (a number, or a list of `length`, as it is); per robot joint or per actuated joint (a
#: number is every one's; a list must have one entry each, checked against the scenario's robot at
#: load); per actuated joint scaled by its torque limit over the strongest one's (a number); per
#: force sensor (cuff), where the value may also be a table keyed by the robot's sensor names; per
#: task axis (x, y, z, rx, ry, rz: a number is every axis'); a number for the three translation
#: axes or the three rotation axes of a six-axis field (two declarations fill it, one per half).
PER = ("", "joint", "actuator", "actuator-scaled", "sensor", "axis", "translation", "rotation")


@dataclass(frozen=True)
class Field:
    """One parameter.

    kind: "float", "int", "bool", "str", "strs" (list of strings), "floats" (list of numbers,
    `length` of them when given), "points" (list of [x, y, z]). per (PER): what it has one entry
    per, in the TOML and in the C++ fields it fills; a "floats" per joint or per actuated joint is
    checked against the scenario's robot at load (exoctl.scenarios.schema).
    fills: the C++ fields ("Struct.field") `fill` sets from it, through `convert`
    (CONVERSIONS) and sized by `per`; cpp: the one of them whose C++ default is this
    declaration's default.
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
    fills: tuple[str, ...] = ()
    convert: str = ""
    per: str = ""

    def __post_init__(self):
        assert self.convert in CONVERSIONS and self.per in PER, (self.convert, self.per)
        assert self.cpp is None or self.cpp in self.fills, (self.cpp, self.fills)

    def to_cpp(self, value):
        """The declared value in its C++ field's unit (before `per` sizes it)."""
        return CONVERSIONS[self.convert](value)


def core_struct(name: str):
    """The bound C++ struct `name` of exoctl._core or of its sim and device modules."""
    for module in (_core, _core.sim, _core.device, _core.device.canopen):
        if hasattr(module, name):
            return getattr(module, name)
    raise KeyError(f"no bound C++ struct {name}")


def _cpp_default(cpp: str):
    struct, name = cpp.split(".")
    return getattr(core_struct(struct)(), name)


def _fills(fills) -> tuple[str, ...]:
    return (fills,) if isinstance(fills, str) else tuple(fills)


def F(default, low=None, high=None, unit="", doc="", fills=(), convert="", per=""):
    return Field(
        "float", default, unit, doc, low, high, fills=_fills(fills), convert=convert, per=per
    )


def I(default, low=None, high=None, unit="", doc="", fills=()):  # noqa: E743 (an int field)
    return Field("int", default, unit, doc, low, high, fills=_fills(fills))


def CF(cpp, low=None, high=None, unit="", doc="", per=""):
    """A float that fills `cpp` ("Struct.field") and takes its C++ default."""
    return Field(
        "float", float(_cpp_default(cpp)), unit, doc, low, high, cpp=cpp, fills=(cpp,), per=per
    )


def CI(cpp, low=None, high=None, unit="", doc=""):
    """An int that fills `cpp` ("Struct.field") and takes its C++ default."""
    return Field("int", int(_cpp_default(cpp)), unit, doc, low, high, cpp=cpp, fills=(cpp,))


def B(default, doc="", fills=()):
    return Field("bool", default, doc=doc, fills=_fills(fills))


def CB(cpp, doc=""):
    """A bool that fills `cpp` ("Struct.field") and takes its C++ default."""
    return Field("bool", bool(_cpp_default(cpp)), doc=doc, cpp=cpp, fills=(cpp,))


def S(default, choices=None, doc="", fills=(), convert=""):
    return Field("str", default, doc=doc, choices=choices, fills=_fills(fills), convert=convert)


def V(default, length=None, low=None, high=None, unit="", doc="", per="", fills=()):
    return Field(
        "floats", default, unit, doc, low, high, length=length, fills=_fills(fills), per=per
    )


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
#: Every C++ field that holds the control period, filled from plant.control_period_s alone: none of
#: them has a default of its own (each constructor refuses a period left at 0), and the loops
#: (Simulation::run, DeviceRunner::run) refuse a controller built for another period.
CONTROL_PERIOD_FIELDS = (
    "SimulationParams.control_period",
    "RunnerParams.period",
    "SafetyParams.dt",
    "SlidingModeParams.dt",
    "LevantDifferentiatorParams.dt",
    "VelocityObserverParams.dt",
    "TaskSpacePidParams.dt",
    "PidAdmittanceParams.dt",
    "ImpedanceFilterParams.dt",
)
PLANT = {
    "control_period_s": F(
        1e-3,
        1e-5,
        0.1,
        "s",
        "controller period; a whole number of timesteps. The one period of a run: every C++ "
        "struct's period below is filled from it, and the loop refuses a controller built for "
        "another",
        fills=CONTROL_PERIOD_FIELDS,
    ),
    "timestep_s": F(2.5e-4, 1e-6, 0.01, "s", "MuJoCo integration step"),
    "coupling_stiffness": F(2000.0, 1.0, 1e6, "N/m", "cuff strap and soft-tissue stiffness [E]"),
    "coupling_damping": F(20.0, 0.0, 1e4, "N s/m", "cuff damping [E]"),
    "coulomb_friction_nm": F(0.05, 0.0, 100.0, "N m", "joint Coulomb friction [E]"),
    "human": HUMAN,
    "sensors": SENSORS,
}
# The supervisor's limits for this patient (exoctl.core_params.safety_params). Every run is
# supervised; "off" is for debugging a controller without it (injected faults still act, and
# metrics.json says the run was unsupervised). ISO/TS 15066's hand limit (140 N) bounds the cuff
# force limit.
SAFETY = {
    "enabled": S("on", ("on", "off"), doc="off: unsupervised (debugging only)"),
    "force_limit_n": F(
        30.0,
        0.1,
        140.0,
        "N",
        "cuff force limit, a fifth of ISO/TS 15066's hand limit [E]; a number for every cuff, or "
        "a table of one per force sensor by name",
        fills="SafetyParams.force_limit",
        per="sensor",
    ),
    "moment_limit_nm": F(
        1.8,
        1e-3,
        100.0,
        "N m",
        "cuff moment limit, below the Mini40's 2 N m full scale; a number, or a table by sensor",
        fills="SafetyParams.moment_limit",
        per="sensor",
    ),
    "velocity_limit_rad_s": F(
        3.0,
        1e-3,
        100.0,
        "rad/s",
        "joint speed limit [E]",
        fills="SafetyParams.velocity_limit",
        per="joint",
    ),
    "torque_rate_limit_nm_s": F(
        5000.0,
        1e-3,
        1e7,
        "N m/s",
        "commanded torque rate limit",
        fills="SafetyParams.torque_rate_limit",
        per="actuator",
    ),
    "rom_margin_deg": F(
        None,
        0.0,
        90.0,
        "deg",
        "patient range = robot range narrowed by this on each side "
        "(unset: the robot's own, exoctl_rom_margin_deg in its MJCF [E])",
        fills=("SafetyParams.joint_lower", "SafetyParams.joint_upper"),
        convert="deg",
        per="joint",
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
        fills="SafetyParams.force_jump",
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
        fills="SafetyParams.oscillation_limit",
        convert="unset-inf",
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
        fills="SafetyParams.oscillation_hold_stiffness",
        per="actuator-scaled",
    ),
    "oscillation_hold_damping_nm_s_rad": F(
        120.0,
        0.0,
        1e3,
        "N m s/rad",
        "damping of the oscillation hold above its corner, strongest actuator, scaled by torque "
        "limit [E] (BENCHMARKS.md issue 29; C++ default: hold_damping's)",
        fills="SafetyParams.oscillation_hold_damping",
        per="actuator-scaled",
    ),
    "oscillation_hold_corner_hz": F(
        1.0,
        0.0,
        100.0,  # as oscillation_low_hz's; the supervisor refuses a corner not below the band
        "Hz",
        "corner of the oscillation hold's damping, below oscillation_low_hz: above it the hold "
        "damps with oscillation_hold_damping, below it with the plain hold's damping, so a "
        "slow reach goes through [E] (BENCHMARKS.md issue 29; 0, the C++ default: "
        "oscillation_hold_damping at every frequency)",
        fills="SafetyParams.oscillation_hold_corner_hz",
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
        fills="SafetyParams.hold_damping",
        per="actuator-scaled",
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
        fills="SafetyParams.yield_gain",
    ),
    "rom_stiffness_nm_rad": F(
        400.0,
        0.0,
        1e5,
        "N m/rad",
        "one-sided spring stopping the yield at the patient's range [E]",
        fills="SafetyParams.rom_stiffness",
        per="actuator-scaled",
    ),
    "brake_zone_deg": F(
        40.0,
        0.0,
        90.0,
        "deg",
        "braking zone before each bound of the patient's range [E] (C++ default 0)",
        fills="SafetyParams.brake_zone",
        convert="deg",
    ),
    "brake_damping_nm_s_rad": F(
        5.0,
        0.0,
        1e4,
        "N m s/rad",
        "damping at the bound of the braking zone, strongest actuator [E]",
        fills="SafetyParams.brake_damping",
        per="actuator-scaled",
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

# The keys every scenario has; scenario.kind's choices are the registry's
# (exoctl.scenarios.kinds), each kind's own tables are declared in its module there.
SCENARIO = {
    "description": S("", doc="one line shown by `exoctl scenarios`"),
    "seed": I(0, 0, 2**63 - 1, "", "seed of every random number of the run"),
}


#: The tables every scenario has, whose declarations fill the structs of every run (the control
#: period among them); a kind's own tables (or a hardware file's) are given to `fill`.
COMMON = {"plant": PLANT, "safety": SAFETY}


def walk(tree: dict, prefix: str = ""):
    """(dotted key, Field) of every parameter of a declaration tree, in declaration order."""
    for key, value in tree.items():
        if isinstance(value, dict):
            yield from walk(value, f"{prefix}{key}.")
        else:
            yield prefix + key, value


def by_sensor(key: str, value, names) -> dict[str, float]:
    """A per-sensor parameter (Field.per == "sensor") for the sensors `names`, in their order: a
    number is every sensor's; a table must name each of them once, and only them."""
    names = list(names)
    if not isinstance(value, dict):
        return {name: value for name in names}
    missing = [n for n in names if n not in value]
    unknown = [n for n in value if n not in names]
    if missing or unknown:
        said = "; ".join(
            part
            for part in (
                f"missing {', '.join(missing)}" if missing else "",
                f"unknown {', '.join(unknown)}" if unknown else "",
            )
            if part
        )
        raise ConfigError(
            f"{key}: a table must name each force sensor of the robot ({', '.join(names)}): {said}"
        )
    return {name: value[name] for name in names}


def _struct_fields(tables: dict, struct: str):
    """(dotted key, Field, C++ field name) of every declaration in `tables` that fills a field of
    `struct`."""
    for key, field in walk(tables):
        for target in field.fills:
            owner, name = target.split(".")
            if owner == struct:
                yield key, field, name


def _config_value(config: dict, key: str):
    value = config
    for part in key.split("."):
        value = value[part]
    return value


#: The six task axes (x, y, z, rx, ry, rz) of a field declared per "axis", and the entries of its
#: "translation" and "rotation" halves.
TASK_AXES = 6
HALVES = {"translation": slice(0, 3), "rotation": slice(3, 6)}


def fill(params, config: dict, tables: dict | None = None, robot=None, actuated=()):
    """Sets every field of `params` (a bound C++ struct) that a declaration of COMMON or of
    `tables` (a kind's own) fills, from the validated `config`, converted and sized for `robot`
    (joints, `actuated`, sensors); returns `params`."""
    struct = type(params).__name__
    scale = None
    if robot is not None and len(actuated):
        limits = np.asarray(robot.torque_limits, float)[list(actuated)]
        scale = limits / limits.max()  # per actuator: its torque limit over the strongest one's
    halves: dict[str, np.ndarray] = {}  # six-axis fields filled half by half
    for key, field, name in _struct_fields({**COMMON, **(tables or {})}, struct):
        value = _config_value(config, key)
        if field.per == "sensor":
            per = by_sensor(key, value, [s.name for s in robot.sensors])
            setattr(params, name, np.array([field.to_cpp(v) for v in per.values()], float))
            continue
        value = field.to_cpp(value)
        if value is None:  # unset and unused (e.g. a TBG's t_b with no TBG): the struct's own
            continue
        if field.convert == "enum":
            value = getattr(type(getattr(params, name)), value)
        elif field.kind == "floats":  # a list, its length checked at load (exoctl.scenarios.schema)
            value = np.asarray(value, float)
        elif field.per == "joint":
            value = np.full(robot.nq, value, float)
        elif field.per == "actuator":
            value = np.full(len(actuated), value, float)
        elif field.per == "actuator-scaled":
            value = value * scale
        elif field.per == "axis":
            value = np.full(TASK_AXES, value, float)
        elif field.per in HALVES:
            halves.setdefault(name, np.full(TASK_AXES, np.nan))[HALVES[field.per]] = value
            continue
        setattr(params, name, value)
    for name, value in halves.items():
        assert not np.isnan(value).any(), f"{struct}.{name}: one half is not declared"
        setattr(params, name, value)
    return params
