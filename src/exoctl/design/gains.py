"""Gains files: the TOML that ``exoctl design`` writes and scenarios and controllers read.

Schema (every table optional, at least one gains table; unknown tables and keys are rejected)::

    [meta]                      # strings only: where the gains came from
    robot = "exo-ul7"
    rule = "theorem1"           # yu2011 | ziegler-nichols | cohen-coon | theorem1 | remark-4.2 ...
    source = "exoctl design theorem1 --robot exo-ul7"
    task = "pose"               # pose | position | planar
    frame = "end_effector"
    joints = ["q1", "q2"]       # the joints the task-space gains act through
    note = "..."

    [admittance]                # seed 000, Eq. (14): xdot_d = (M s + B + D / s) f_d, per axis
    B = [..]                    # B_a, (m/s)/N (rad/s per N m for orientation axes)
    D = [..]                    # D_a, m/(N s)
    M = [..]                    # M_a, m/N

    [task_pid]                  # seed 000, Eqs. (17)-(19): one entry per task coordinate
    Kp = [..]                   # N/m (N m/rad)
    Ki = [..]                   # N/(m s)
    Kd = [..]                   # N s/m
    b = [..]                    # optional: Eq. (4)'s vector the gains were certified with; a
                                # scenario running the file's gains runs this b too

    [certificate]               # optional, with [task_pid]: where Theorem 1 (Eq. 21) was certified
    lower = [..]                # joint box of the moving joints, rad
    upper = [..]
    lambda_min_Mx = 0.1         # design constants of the box (safety margin included)
    lambda_max_Mx = 5.0
    k_g = 100.0
    k_c = 10.0

    [sliding_mode]              # seed 003, Eqs. (8)-(16), Remark 4.2
    Kd = [..]                   # per joint, N m s/rad
    alpha1 = [..]               # per joint, 1/s
    gamma1 = [..]               # per joint, >= 0
    alpha2 = 4.0
    gamma2 = 0.0                # >= 0
    eta = 3.1
    beta = 0.8
    rho_position = 200.0
    rho_force = 200.0

Every gain is finite and > 0, except gamma1 and gamma2 which may be 0 (the controller's sign
integral switched off), and b, lower and upper, which are signed. Lists within a table have one
length.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import tomli_w

from exoctl.errors import ConfigError

_META_KEYS = {"robot", "rule", "source", "task", "frame", "joints", "note"}
#: table -> {key: "vector" | "scalar"}
_GAIN_TABLES = {
    "admittance": {"B": "vector", "D": "vector", "M": "vector"},
    "task_pid": {"Kp": "vector", "Ki": "vector", "Kd": "vector", "b": "vector"},
    "sliding_mode": {
        "Kd": "vector",
        "alpha1": "vector",
        "gamma1": "vector",
        "alpha2": "scalar",
        "gamma2": "scalar",
        "eta": "scalar",
        "beta": "scalar",
        "rho_position": "scalar",
        "rho_force": "scalar",
    },
    "certificate": {
        "lower": "vector",
        "upper": "vector",
        "lambda_min_Mx": "scalar",
        "lambda_max_Mx": "scalar",
        "k_g": "scalar",
        "k_c": "scalar",
    },
}
_MAY_BE_ZERO = {("sliding_mode", "gamma1"), ("sliding_mode", "gamma2")}
_SIGNED = {("task_pid", "b"), ("certificate", "lower"), ("certificate", "upper")}
_REQUIRED = {
    "admittance": {"B", "D", "M"},
    "task_pid": {"Kp", "Ki", "Kd"},
    "sliding_mode": {"Kd", "alpha1"},
    "certificate": {"lower", "upper", "lambda_min_Mx", "lambda_max_Mx", "k_g", "k_c"},
}


@dataclass(frozen=True)
class Gains:
    """Validated gains: ``tables[name][key]`` is a tuple of floats (vector) or a float (scalar).

    Attributes
    ----------
    meta : dict of str to str or list of str
    tables : dict of str to dict
        Present gains tables only (``admittance``, ``task_pid``, ``sliding_mode``).
    """

    meta: dict = field(default_factory=dict)
    tables: dict = field(default_factory=dict)

    def get(self, table: str) -> dict | None:
        return self.tables.get(table)

    def to_toml(self) -> str:
        document: dict = {}
        if self.meta:
            document["meta"] = dict(self.meta)
        for name, values in self.tables.items():
            document[name] = {k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}
        return tomli_w.dumps(document)


def _number(where: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{where} must be a number, got {type(value).__name__} {value!r}")
    return float(value)


def _check_gain(where: str, value: float, may_be_zero: bool) -> float:
    if not math.isfinite(value) or value < 0 or (value == 0 and not may_be_zero):
        bound = ">= 0" if may_be_zero else "> 0"
        raise ConfigError(f"{where} must be finite and {bound}, got {value:g}")
    return value


def validate(document: dict, origin: str = "gains") -> Gains:
    """Check a parsed gains document against the schema of this module.

    Raises
    ------
    ConfigError
        Unknown table or key, wrong type, non-positive or non-finite gain, missing key, or
        lists of different lengths; the message names ``origin``, the table and the key.
    """
    if not isinstance(document, dict):
        raise ConfigError(f"{origin}: the document must be a table")
    known = {"meta", *_GAIN_TABLES}
    for name in document:
        if name not in known:
            raise ConfigError(
                f"{origin}: unknown table [{name}]; known: {', '.join(sorted(known))}"
            )
    meta = document.get("meta", {})
    if not isinstance(meta, dict):
        raise ConfigError(f"{origin}: [meta] must be a table")
    for key, value in meta.items():
        if key not in _META_KEYS:
            raise ConfigError(
                f"{origin}: unknown key meta.{key}; known: {', '.join(sorted(_META_KEYS))}"
            )
        ok = isinstance(value, str) or (
            key == "joints" and isinstance(value, list) and all(isinstance(v, str) for v in value)
        )
        if not ok:
            raise ConfigError(
                f"{origin}: meta.{key} must be a string"
                + (" or a list of strings" if key == "joints" else "")
                + f", got {value!r}"
            )
    tables = {}
    for name, schema in _GAIN_TABLES.items():
        if name not in document:
            continue
        table = document[name]
        if not isinstance(table, dict):
            raise ConfigError(f"{origin}: [{name}] must be a table")
        values: dict = {}
        for key, value in table.items():
            if key not in schema:
                raise ConfigError(f"{origin}: unknown key {name}.{key}; known: {', '.join(schema)}")
            where = f"{origin}: {name}.{key}"
            zero_ok = (name, key) in _MAY_BE_ZERO
            if schema[key] == "scalar":
                values[key] = _check_gain(where, _number(where, value), zero_ok)
                continue
            if not isinstance(value, list) or not value:
                raise ConfigError(f"{where} must be a non-empty list of numbers, got {value!r}")
            if (name, key) in _SIGNED:
                values[key] = tuple(_number(f"{where}[{i}]", v) for i, v in enumerate(value))
                if not all(math.isfinite(v) for v in values[key]) or (
                    key == "b" and not any(values[key])
                ):
                    raise ConfigError(
                        f"{where} must be finite{' and not all zero' if key == 'b' else ''}, "
                        f"got {list(value)}"
                    )
                continue
            values[key] = tuple(
                _check_gain(f"{where}[{i}]", _number(f"{where}[{i}]", v), zero_ok)
                for i, v in enumerate(value)
            )
        missing = sorted(_REQUIRED[name] - set(values))
        if missing:
            raise ConfigError(
                f"{origin}: [{name}] misses {', '.join(f'{name}.{k}' for k in missing)}"
            )
        lengths = {k: len(v) for k, v in values.items() if isinstance(v, tuple)}
        if len(set(lengths.values())) > 1:
            shown = ", ".join(f"{name}.{k} has {n}" for k, n in lengths.items())
            raise ConfigError(f"{origin}: lists of [{name}] must have one length: {shown}")
        tables[name] = values
    if not set(tables) - {"certificate"}:
        raise ConfigError(f"{origin}: no gains table ([admittance], [task_pid] or [sliding_mode])")
    if "certificate" in tables:
        cert = tables["certificate"]
        if "task_pid" not in tables:
            raise ConfigError(f"{origin}: [certificate] certifies [task_pid], which is missing")
        bad = [
            i
            for i, (a, b) in enumerate(zip(cert["lower"], cert["upper"], strict=True))
            if not a < b
        ]
        if bad:
            raise ConfigError(
                f"{origin}: certificate.lower must be < certificate.upper, not at {bad}"
            )
    return Gains(meta=dict(meta), tables=tables)


def load(path: str | Path) -> Gains:
    """Read and validate a gains TOML file (see the module docstring for the schema)."""
    path = Path(path)
    try:
        with path.open("rb") as f:
            document = tomllib.load(f)
    except FileNotFoundError:
        raise ConfigError(f"gains file '{path}' does not exist") from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"gains file '{path}' is not valid TOML: {e}") from None
    return validate(document, origin=str(path))


def make(meta: dict | None = None, **tables: dict) -> Gains:
    """Validated Gains from plain tables, e.g. ``make(task_pid={"Kp": [...], ...})``."""
    document = {"meta": dict(meta or {})}
    for name, values in tables.items():
        document[name] = {
            k: [float(x) for x in v]
            if isinstance(v, list | tuple) or hasattr(v, "tolist")
            else float(v)
            for k, v in values.items()
        }
    return validate(document, origin="gains")


def write(gains: Gains, path: str | Path) -> Path:
    """Write gains as TOML; the folder must exist. Returns the path."""
    path = Path(path)
    if not path.parent.is_dir():
        raise ConfigError(f"cannot write '{path}': folder '{path.parent}' does not exist")
    path.write_text(gains.to_toml())
    return path


def merge(first: Gains, second: Gains) -> Gains:
    """Tables of ``second`` replace those of ``first``; meta entries likewise."""
    return Gains(meta={**first.meta, **second.meta}, tables={**first.tables, **second.tables})
