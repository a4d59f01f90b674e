"""Scenario files: TOML validated against the declarations of exoctl.params and of its kind
(exoctl.scenarios.kinds); errors name the key."""

from __future__ import annotations

import copy
import math
import tomllib
from pathlib import Path

from exoctl.errors import ConfigError
from exoctl.params import FAULT, FAULT_REQUIRED, Field, walk
from exoctl.scenarios.kinds import kind_of, schema_for


def _check(key: str, field: Field, value):
    def fail(expected):
        raise ConfigError(f"{key}: expected {expected}, got {value!r}")

    if field.per == "sensor" and isinstance(value, dict):
        # One value per force sensor, by name; exoctl.params.by_sensor checks the names against
        # the robot's sensors when the struct is built.
        if not value:
            fail("a number or a table of one number per force sensor")
        return {name: _check(f"{key}.{name}", field, v) for name, v in value.items()}
    if field.kind == "float":
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not math.isfinite(value)
        ):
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
        if field.choices and any(v not in field.choices for v in value):
            fail("items from " + ", ".join(field.choices))
        return value
    elif field.kind == "floats":
        if not isinstance(value, list) or any(
            isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
            for v in value
        ):
            fail("a list of numbers")
        if field.length is not None and len(value) != field.length:
            fail(f"a list of {field.length} numbers")
        for v in value:
            _bounds(key, field, v)
        return [float(v) for v in value]
    elif field.kind == "points":
        if (
            not isinstance(value, list)
            or not value
            or any(not isinstance(p, list) or len(p) != 3 for p in value)
        ):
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
    kind = kind_of(raw)
    raw = dict(raw)
    faults = raw.pop("faults", [])
    out = _validate_table("", schema_for(kind.name), raw)
    out["faults"] = _validate_faults(faults)
    _check_robot(out, kind)
    check_consistency(out)
    _apply_gains_file(out)
    return out


def _apply_gains_file(config: dict) -> None:
    """controller.gains: the file's [task_pid] (Kp, Ki, Kd and b) replaces the scenario's, so the
    controller and the Theorem 1 check run what `exoctl design` certified; the path is made
    absolute so that the run's config.toml names the file it ran."""
    controller = config.get("controller", {})
    if not controller.get("gains"):
        return
    from exoctl.design import gains

    path = Path(controller["gains"]).resolve()
    try:
        table = gains.load(path)
    except ConfigError as e:
        raise ConfigError(f"controller.gains: {e}") from None
    pid = table.get("task_pid")
    if pid is None:
        raise ConfigError(f"controller.gains: {path} has no [task_pid] table")
    from exoctl import models

    robot = models.load(config["scenario"]["robot"]).name
    if table.meta.get("robot", "exo-ul7") != robot:
        raise ConfigError(
            f"controller.gains: {path} holds gains for '{table.meta['robot']}', not {robot}"
        )
    for key, values in pid.items():
        if len(values) != len(controller[key]):
            raise ConfigError(
                f"controller.gains: {path}: task_pid.{key} has {len(values)} entries, "
                f"controller.{key} takes {len(controller[key])}"
            )
    controller.update({key: list(values) for key, values in pid.items()}, gains=str(path))


def _check_robot(config: dict, kind) -> None:
    """scenario.robot: loads, has the sites the kind needs, and every vector sized by the robot
    (a "floats" per joint or per actuated joint, Field.per) has its size. A file's path is made
    absolute, so that the run's config.toml names the file it ran."""
    from exoctl import models
    from exoctl.errors import ExoctlError

    name = config["scenario"]["robot"]
    if name not in models.shipped():
        name = config["scenario"]["robot"] = str(Path(name).resolve())
    try:
        robot = models.load(name)
    except ExoctlError as e:
        raise ConfigError(f"scenario.robot: {e}") from None
    sensors = {s.name for s in robot.sensors}
    missing = [kind.task_frame] if kind.task_frame not in robot.sites else []
    missing += [site for site, _ in kind.cuffs if site not in sensors]
    if missing:
        raise ConfigError(
            f"scenario.robot: {robot.name} lacks the sites kind {kind.name} needs: "
            + ", ".join(missing)
        )
    sizes = {
        "joint": (robot.nq, "joint"),
        "actuator": (len(robot.actuated_joints), "actuated joint"),
    }
    for key, field in walk(schema_for(kind.name)):
        if field.kind != "floats" or field.per not in sizes:
            continue
        value = config
        for part in key.split("."):
            value = value[part]
        size, what = sizes[field.per]
        if len(value) != size:
            raise ConfigError(
                f"{key}: expected {size} entries, one per {what} of {robot.name}, got {len(value)}"
            )


def check_consistency(config: dict) -> None:
    """The rules between fields, checked when the file is loaded (never mid-run): the period's,
    then the kind's own (its Kind.check)."""
    plant = config["plant"]
    dt, timestep = plant["control_period_s"], plant["timestep_s"]
    substeps = dt / timestep
    if abs(substeps - round(substeps)) > 1e-9 * substeps or round(substeps) < 1:
        raise ConfigError(
            f"plant.control_period_s: must be a whole number of plant.timestep_s "
            f"({timestep:g} s), got {dt:g} s ({substeps:.4g} timesteps)"
        )
    kind_of(config).check(config)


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
            out[key] = (
                _check(where, field, raw[key]) if key in raw else copy.deepcopy(field.default)
            )
    return out


def shipped_files(data: Path, table: str) -> dict[str, str]:
    """Names and descriptions of the TOML files shipped in `data` (`[table].description`)."""
    return {
        p.stem: parse_file(p).get(table, {}).get("description", "")
        for p in sorted(data.glob("*.toml"))
    }


def find_file(name_or_path: str, data: Path, table: str) -> Path:
    """A shipped file by name, or else a path; ConfigError naming the shipped ones otherwise."""
    path = data / f"{name_or_path}.toml"
    if path.is_file():
        return path
    if Path(name_or_path).is_file():
        return Path(name_or_path)
    known = ", ".join(shipped_files(data, table))
    raise ConfigError(
        f"unknown {table} '{name_or_path}': not a shipped {table} ({known}) and no such file"
    )


def parse_file(path: Path) -> dict:
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path}: malformed TOML: {e}") from None
    except OSError as e:
        raise ConfigError(f"{path}: cannot read: {e.strerror}") from None


def apply_override(raw: dict, assignment: str) -> None:
    """`a.b.c=VALUE` with VALUE in TOML syntax (a bare word is taken as a string), set in `raw`
    (a configuration just parsed: a study case applies ~16, and a copy of the whole for each
    was most of its load time)."""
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
    table = raw
    parts = key.split(".")
    for part in parts[:-1]:
        table = table.setdefault(part, {})
        if not isinstance(table, dict):
            raise ConfigError(f"--set {key}: {part} is not a table")
    table[parts[-1]] = value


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

    arrays = {
        k: v
        for k, v in config.items()
        if isinstance(v, list) and v and all(isinstance(x, dict) for x in v)
    }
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
