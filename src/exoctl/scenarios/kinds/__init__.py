"""The registry of scenario kinds: one module per kind below it, each declaring its KIND
(exoctl.scenarios.kinds.common.Kind). Every table of kinds derives from this one: the choices of
scenario.kind, each kind's parameter schema, its runner and report, which run on a device.

A new kind is one module here and a TOML in exoctl/scenarios/data/: every module of this package
but `common` is a kind, found by its file.
"""

from __future__ import annotations

import importlib
import pkgutil

from exoctl.errors import ConfigError
from exoctl.params import PLANT, SAFETY, SCENARIO, S
from exoctl.scenarios.kinds.common import Kind

KINDS: dict[str, Kind] = {}
for _module in pkgutil.iter_modules(__path__):
    if _module.name != "common":
        _kind = importlib.import_module(f"{__name__}.{_module.name}").KIND
        KINDS[_kind.name] = _kind
#: scenario.kind's declaration: the registry's names; unset, a scenario is seed 003's.
KIND_FIELD = S("lexos", tuple(KINDS), doc="which experiment runs")


def kind_of(config: dict) -> Kind:
    """The Kind of a configuration's scenario.kind; ConfigError naming the known ones."""
    name = config.get("scenario", {}).get("kind", KIND_FIELD.default)
    if name not in KINDS:
        raise ConfigError(f"scenario.kind: expected one of {', '.join(KINDS)}, got {name!r}")
    return KINDS[name]


def schema_for(name: str) -> dict:
    """The declaration tree of one scenario kind: the shared tables and the kind's own."""
    kind = KINDS[name]
    robot = S(
        kind.robot,
        doc="the robot: a shipped name or an MJCF or URDF file, as `exoctl models show` takes "
        f"(relative: from the scenario's folder); it needs the site {kind.task_frame}"
        + "".join(f" and the sensor site {site}" for site, _ in kind.cuffs),
    )
    return {
        "scenario": {"kind": KIND_FIELD, "robot": robot, **SCENARIO},
        "plant": PLANT,
        "safety": SAFETY,
        **kind.schema,
    }


def device_kinds() -> list[str]:
    """The kinds whose runner takes a device's `execute`."""
    return [name for name, kind in KINDS.items() if kind.on_device]
