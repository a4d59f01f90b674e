"""Scenario files: TOML validated against a schema; errors name the key."""

from __future__ import annotations

import copy
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from exoctl.errors import ConfigError
from exoctl.safety.faults import FAULT_KINDS


@dataclass(frozen=True)
class Field:
    kind: str                     # "float", "int", "bool", "str", "floats" (list), "points" (list of 3-lists)
    default: object
    low: float | None = None
    high: float | None = None
    choices: tuple | None = None
    length: int | None = None     # for "floats"


def F(default, low=None, high=None):
    return Field("float", default, low, high)


def I(default, low=None, high=None):
    return Field("int", default, low, high)


def B(default):
    return Field("bool", default)


def S(default, choices=None):
    return Field("str", default, choices=choices)


def V(default, length=None, low=None, high=None):
    return Field("floats", default, low, high, length=length)


HUMAN = {
    "mode": S("passive", ("passive", "compliant", "voluntary")),
    "height_m": F(1.75, 0.5, 2.5), "mass_kg": F(75.0, 10.0, 300.0), "sex": S("male", ("male", "female")),
    "joint_stiffness": F(2.0, 0.0, 1e3), "joint_damping": F(0.5, 0.0, 1e2),
    "endpoint_damping": F(6.45, 0.0, 1e3),
    "K_m": F(135.0, 1e-3, 1e5), "T_m": F(math.sqrt(0.554 / 135.0), 1e-4, 10.0),
    "xi_m": F(6.45 / (2.0 * math.sqrt(135.0 * 0.554)), 1e-3, 10.0),
    "tremor_hz": F(0.0, 0.0, 20.0), "tremor_amplitude_nm": F(0.0, 0.0, 10.0),
    "tremor_wander_hz": F(1.5, 0.0, 5.0),
}
SENSORS = {
    "noise": B(True), "adc_bits": I(14, 0, 32), "tare": B(True),
    "counts_per_revolution": F(8192.0, 0.0, 1e7), "gear_ratio": F(20.0, 1e-3, 1e4),
    "velocity_cutoff_hz": F(50.0, 0.0, 1e4), "velocity_filter_order": I(1, 1, 4), "delay_samples": I(0, 0, 1000),
}
PLANT = {
    "control_period_s": F(1e-3, 1e-5, 0.1), "timestep_s": F(2.5e-4, 1e-6, 0.01),
    "coupling_stiffness": F(2000.0, 1.0, 1e6), "coupling_damping": F(20.0, 0.0, 1e4),
    "coulomb_friction_nm": F(0.05, 0.0, 100.0),
    "human": HUMAN, "sensors": SENSORS,
}
# The supervisor's limits for this patient (exoctl.safety.SafetyConfig). Every run is
# supervised; "off" is for debugging a controller without it (injected faults still act, and
# metrics.json says the run was unsupervised). ISO/TS 15066's hand limit (140 N) bounds the cuff
# force limit. rom_margin_deg: unset, the robot's own (its MJCF, models.SafetyModel).
SAFETY = {
    "enabled": S("on", ("on", "off")),
    "force_limit_n": F(30.0, 0.1, 140.0), "moment_limit_nm": F(1.8, 1e-3, 100.0),
    "velocity_limit_rad_s": F(3.0, 1e-3, 100.0), "torque_rate_limit_nm_s": F(5000.0, 1e-3, 1e7),
    "rom_margin_deg": F(None, 0.0, 90.0), "encoder_jump_rad": F(0.05, 1e-6, 10.0),
    "force_jump_n": F(20.0, 1e-3, 1e4),
    "bias_drift_limit_n": F(10.0, 1e-3, 1e3), "bias_time_constant_s": F(10.0, 1e-3, 1e4),
    "stale_cycles": I(0, 0, 10000), "command_timeout_cycles": I(0, 0, 10000),
    "overrun_tolerance": F(0.5, 0.0, 100.0), "overrun_limit": I(2, 0, 10000),
    "saturation_limit": I(5, 0, 10000), "hold_damping_nm_s_rad": F(2.0, 0.0, 1e3),
    "brake_time_s": F(0.2, 1e-3, 60.0), "switch_time_s": F(0.05, 0.0, 10.0),
    "yield_gain": F(2.0, 0.0, 100.0), "rom_stiffness_nm_rad": F(400.0, 0.0, 1e5),
    "brake_zone_deg": F(40.0, 0.0, 90.0), "brake_damping_nm_s_rad": F(5.0, 0.0, 1e4),
}
# One [[faults]] entry; param and duration_s default per kind (exoctl.safety.FAULT_KINDS).
FAULT = {"kind": S(None, tuple(FAULT_KINDS)), "time_s": F(None, 0.0, 1e6), "param": F(None),
         "duration_s": F(None, 1e-9, 1e6), "index": I(0, 0, 1000)}
FAULT_REQUIRED = ("kind", "time_s")

SCENARIO = {
    "kind": S("lexos", ("lexos", "exoul7-admittance", "exoul7-regulation")),
    "description": S(""), "seed": I(0, 0, 2**63 - 1),
}

KINDS = {
    "lexos": {
        "task": {
            "start_mm": V([225.0, 663.0, 117.0], 3), "end_mm": V([188.0, 882.0, 219.0], 3),
            "move_time_s": F(5.0, 0.1, 600.0), "repetitions": I(10, 1, 1000), "hold_s": F(1.0, 0.0, 60.0),
            "force_control": B(False), "force_constant_n": F(2.5, 0.0, 100.0),
            "force_amplitude_n": F(0.23, 0.0, 100.0), "force_period_s": F(6.0, 0.01, 600.0),
            "settle_s": F(2.0, 0.0, 600.0),
            "initial_offset_mm": V([0.0, 0.0, 0.0], 3, -200.0, 200.0), "position_tolerance_mm": F(1.0, 1e-6, 100.0),
        },
        "controller": {
            "Kd": F(10.0, 1e-6, 1e4), "alpha1": F(25.0, 1e-6, 1e4), "alpha2": F(4.0, 1e-6, 1e4),
            "gamma1": F(0.5, 0.0, 1e4), "gamma2": F(0.01, 0.0, 1e4), "rho_position": F(200.0, 1e-6, 1e5),
            "rho_force": F(200.0, 1e-6, 1e5), "eta": F(3.1, 1e-6, 1e4), "beta": F(0.8, 1e-6, 1e4),
            "mu": F(10.0, 1e-6, 1e5), "tbg_convergence_time_s": F(0.0, 0.0, 600.0),
            "tbg_alpha0": F(1.5, 1e-6, 100.0), "tbg_delta": F(1e-3, 1e-9, 0.999),
            "velocity_observer_hz": F(0.0, 0.0, 1e4),
        },
        "targets": {
            "position_rmse_m": F(0.002, 0.0), "force_rmse_n": F(0.05, 0.0), "constraint_max_m": F(0.001, 0.0),
        },
    },
    "exoul7-admittance": {
        "task": {
            "targets_mm": Field("points", [[80.0, 40.0, 60.0], [0.0, 0.0, 0.0]]),
            "move_time_s": F(2.0, 0.1, 60.0), "hold_s": F(1.0, 0.0, 60.0),
            "q0": V([0.3, 0.4, 0.0, 1.2, 0.0, 0.0, 0.0], 7),
            "methods": Field("strs", ["pid-admittance", "impedance-filter", "position-hold"],
                             choices=("pid-admittance", "impedance-filter", "position-hold")),
        },
        "controller": {
            "B_translation": F(0.00354, 0.0, 10.0), "D_translation": F(0.00988, 0.0, 100.0),
            "M_translation": F(1.45e-6, 0.0, 1.0), "B_rotation": F(0.2, 0.0, 100.0),
            "D_rotation": F(0.0, 0.0, 1000.0), "M_rotation": F(0.0, 0.0, 10.0),
            "derivative_cutoff_hz": F(20.0, 1e-3, 499.0), "deadband_n": F(0.0, 0.0, 100.0),
            "velocity_limit_m_s": F(0.5, 1e-6, 10.0),
            "impedance_M": F(1.0, 1e-6, 1e3), "impedance_B": F(20.0, 0.0, 1e5), "impedance_D": F(100.0, 0.0, 1e6),
            "impedance_M_rotation": F(0.01, 1e-6, 1e3), "impedance_B_rotation": F(0.5, 0.0, 1e5),
            "impedance_D_rotation": F(2.0, 0.0, 1e6),
            "Kp": V([2000.0] * 3 + [60.0] * 3 + [30.0], 7, 0.0), "Ki": V([2000.0] * 3 + [60.0] * 3 + [30.0], 7, 0.0),
            "Kd": V([60.0] * 3 + [1.5] * 3 + [0.5], 7, 0.0), "integral_limit": F(30.0, 1e-9, 1e6),
            "gravity_compensation": B(True),
        },
        "targets": {},
    },
    "exoul7-regulation": {
        "task": {
            "runs": I(20, 1, 1000), "duration_s": F(4.0, 0.1, 600.0),
            "q_target": V([0.3, 0.4, 0.0, 1.2, 0.0, 0.0, 0.0], 7),
            "initial_offset_m": F(0.05, 0.0, 1.0), "tolerance_m": F(1e-3, 0.0, 1.0),
        },
        "controller": {
            "Kp": V([2000.0] * 3 + [60.0] * 3 + [30.0], 7, 0.0), "Ki": V([2000.0] * 3 + [60.0] * 3 + [30.0], 7, 0.0),
            "Kd": V([60.0] * 3 + [1.5] * 3 + [0.5], 7, 0.0), "integral_limit": F(30.0, 1e-9, 1e6),
            "variants": Field("strs", ["pid", "pid-gravity"], choices=("pid", "pid-gravity")),
        },
        "targets": {},
    },
}


def schema_for(kind: str) -> dict:
    return {"scenario": SCENARIO, "plant": PLANT, "safety": SAFETY, **KINDS[kind]}


def _check(key: str, field: Field, value):
    def fail(expected):
        raise ConfigError(f"{key}: expected {expected}, got {value!r}")

    if field.kind == "float":
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            fail("a number")
        value = float(value)
    elif field.kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            fail("an integer")
    elif field.kind == "bool":
        if not isinstance(value, bool):
            fail("true or false")
    elif field.kind == "str":
        if not isinstance(value, str):
            fail("a string")
        if field.choices and value not in field.choices:
            fail("one of " + ", ".join(field.choices))
        return value
    elif field.kind == "strs":
        if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
            fail("a non-empty list of strings")
        bad = [v for v in value if field.choices and v not in field.choices]
        if bad:
            fail("items from " + ", ".join(field.choices))
        return value
    elif field.kind == "floats":
        if (not isinstance(value, list) or any(isinstance(v, bool) or not isinstance(v, (int, float))
                                               or not math.isfinite(v) for v in value)):
            fail("a list of numbers")
        if field.length is not None and len(value) != field.length:
            fail(f"a list of {field.length} numbers")
        for v in value:
            _bounds(key, field, v)
        return [float(v) for v in value]
    elif field.kind == "points":
        if (not isinstance(value, list) or not value
                or any(not isinstance(p, list) or len(p) != 3 for p in value)):
            fail("a non-empty list of [x, y, z] points")
        return [[float(v) for v in p] for p in value]
    _bounds(key, field, value)
    return value


def _bounds(key, field, value):
    if field.low is not None and value < field.low:
        raise ConfigError(f"{key}: must be >= {field.low:g}, got {value!r}")
    if field.high is not None and value > field.high:
        raise ConfigError(f"{key}: must be <= {field.high:g}, got {value!r}")


def validate(raw: dict) -> dict:
    """A complete, checked configuration: defaults filled in, unknown keys rejected."""
    if not isinstance(raw.get("scenario", {}), dict):
        raise ConfigError("scenario: expected a table")
    kind = raw.get("scenario", {}).get("kind", "lexos")
    if kind not in KINDS:
        raise ConfigError(f"scenario.kind: expected one of {', '.join(KINDS)}, got {kind!r}")
    raw = dict(raw)
    faults = raw.pop("faults", [])
    out = _validate_table("", schema_for(kind), raw)
    out["faults"] = _validate_faults(faults)
    return out


def _validate_faults(faults) -> list[dict]:
    if not isinstance(faults, list) or not all(isinstance(f, dict) for f in faults):
        raise ConfigError("faults: expected an array of tables ([[faults]])")
    out = []
    for i, fault in enumerate(faults):
        where = f"faults[{i}]"
        for key in FAULT_REQUIRED:
            if key not in fault:
                raise ConfigError(f"{where}.{key}: required")
        entry = _validate_table(where + ".", FAULT, fault)
        out.append({k: v for k, v in entry.items() if v is not None})
    return out


def _validate_table(prefix: str, spec: dict, raw: dict) -> dict:
    out = {}
    for key in raw:
        if key not in spec:
            where = f"{prefix}{key}"
            raise ConfigError(f"{where}: unknown key (known: {', '.join(spec) or 'none'})")
    for key, field in spec.items():
        where = f"{prefix}{key}"
        if isinstance(field, dict):
            value = raw.get(key, {})
            if not isinstance(value, dict):
                raise ConfigError(f"{where}: expected a table")
            out[key] = _validate_table(where + ".", field, value)
        else:
            out[key] = _check(where, field, raw[key]) if key in raw else copy.deepcopy(field.default)
    return out


def parse_file(path: Path) -> dict:
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path}: malformed TOML: {e}") from None
    except OSError as e:
        raise ConfigError(f"{path}: cannot read: {e.strerror}") from None


def apply_override(raw: dict, assignment: str) -> dict:
    """`a.b.c=VALUE` with VALUE in TOML syntax (a bare word is taken as a string)."""
    if "=" not in assignment:
        raise ConfigError(f"--set {assignment}: expected KEY=VALUE")
    key, text = assignment.split("=", 1)
    key = key.strip()
    if not key or any(not part for part in key.split(".")):
        raise ConfigError(f"--set {assignment}: empty key")
    try:
        value = tomllib.loads(f"v = {text.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = text.strip()
    result = copy.deepcopy(raw)
    table = result
    parts = key.split(".")
    for part in parts[:-1]:
        table = table.setdefault(part, {})
        if not isinstance(table, dict):
            raise ConfigError(f"--set {key}: {part} is not a table")
    table[parts[-1]] = value
    return result


def to_toml(config: dict) -> str:
    """TOML text of a validated configuration (tables after values, as TOML requires)."""
    lines = []

    def emit(prefix, table):
        # None: a default resolved later (safety.rom_margin_deg: the robot's own); left out.
        scalars = {k: v for k, v in table.items() if not isinstance(v, dict) and v is not None}
        tables = {k: v for k, v in table.items() if isinstance(v, dict)}
        if prefix and scalars:
            lines.append(f"\n[{prefix}]")
        for k, v in scalars.items():
            lines.append(f"{k} = {_toml_value(v)}")
        for k, v in tables.items():
            emit(f"{prefix}.{k}" if prefix else k, v)

    arrays = {k: v for k, v in config.items() if isinstance(v, list) and v and all(isinstance(x, dict) for x in v)}
    emit("", {k: v for k, v in config.items() if k not in arrays})
    for key, entries in arrays.items():
        for entry in entries:
            lines.append(f"\n[[{key}]]")
            lines.extend(f"{k} = {_toml_value(v)}" for k, v in entry.items())
    return "\n".join(lines).lstrip() + "\n"


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(type(v))
