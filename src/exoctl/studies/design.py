"""Study files: a base scenario, factors and a design, validated, expanded into cases.

A study file (TOML, see data/*.toml):

    [study]   description, scenario (shipped name or file), set = [KEY=VALUE...], faults = [...]
    [design]  sampling = "lhs" | "sobol", cases = N, seed
    [[factors]]  name, key, and either values = [...] (a list)
                 or uniform / log_uniform = [low, high]
    [report]  group_by = a factor name, metrics = [metric paths, "{factor}" replaced by its value]

A factor's key is a scenario key by its `--set` path (`plant.human.K_m`), an element of a list
key (`plant.human.shoulder_offset_mm[0]`), or one of the derived keys of DERIVED (the person's
sex and height and mass percentiles through de Leva's model, an impedance sampled jointly by
co-contraction, a fault's kind and time). `scale = true` multiplies the base scenario's value.

Lists are crossed in full factorial; the distributions are sampled by a Latin hypercube or a
scrambled Sobol sequence of scipy.stats.qmc, one sample per N / (list combinations); each sample
is crossed with every list combination and gives its cases one seed, so the methods of a list
meet the same simulated people with the same noise.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import shlex
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import NoReturn

import numpy as np

from exoctl.errors import ConfigError
from exoctl.scenarios.schema import find_file, parse_file, shipped_files

DATA = Path(__file__).parent / "data"

# [E] REFERENCE.md "Populations": adult stature roughly normal, men 1.75 m (SD 0.07 m), women
# 1.62 m (SD 0.07 m); body mass men 80 kg (SD 14 kg), women 67 kg (SD 15 kg). A percentile p maps
# to mean + SD * Phi^-1(p / 100).
POPULATION = {
    "male": {"height_m": (1.75, 0.07), "mass_kg": (80.0, 14.0)},
    "female": {"height_m": (1.62, 0.07), "mass_kg": (67.0, 15.0)},
}
# [E] REFERENCE.md "Human arm impedance": endpoint stiffness 100-1000 N/m and damping 5-50 N s/m,
# correlated through co-contraction: c in [0, 1] gives K = 100 * 10^c N/m and B = 5 * 10^c N s/m
# together (c = 0.13 is the measured trial, K = 135 N/m, B = 6.7 N s/m); the effective mass is
# that trial's M = 0.554 kg [S]. Then K_m = K, T_m = sqrt(M / K), xi_m = B / (2 sqrt(K M)).
CO_STIFFNESS_N_M, CO_DAMPING_N_S_M, CO_MASS_KG = (100.0, 1000.0), (5.0, 50.0), 0.554

#: Derived keys: what a factor on each sets in the scenario.
DERIVED = {
    "human.sex": "plant.human.sex (and the population of the percentiles)",
    "human.height_percentile": "plant.human.height_m from the sex's stature distribution",
    "human.mass_percentile": "plant.human.mass_kg from the sex's body-mass distribution",
    "human.co_contraction": "plant.human.K_m, T_m, xi_m and endpoint_damping jointly (0 relaxed, 1 "
    "stiff)",
    "fault.kind": "the kind of one injected fault ('none': no fault)",
    "fault.time_s": "its time, s",
    "fault.param": "its parameter (the kind's default if absent)",
}

STUDY_KEYS = {
    "study": {"description", "scenario", "set", "faults"},
    "design": {"sampling", "cases", "seed"},
    "report": {"group_by", "metrics"},
}
FACTOR_KEYS = {"name", "key", "values", "uniform", "log_uniform", "scale", "note"}
SAMPLINGS = ("lhs", "sobol")


@dataclass(frozen=True)
class Factor:
    name: str
    key: str
    values: tuple | None = None  # a list factor
    uniform: tuple[float, float] | None = None
    log_uniform: tuple[float, float] | None = None
    scale: bool = False

    def from_unit(self, u: float) -> float:
        """The distribution's value at the unit-interval sample u."""
        if self.uniform is not None:
            low, high = self.uniform
            return low + (high - low) * u
        if self.log_uniform is None:
            raise ValueError(f"factor {self.name} is a list of values, not a distribution")
        low, high = self.log_uniform
        return math.exp(math.log(low) + (math.log(high) - math.log(low)) * u)


@dataclass(frozen=True)
class Study:
    name: str
    description: str
    scenario: str
    base_set: tuple[str, ...]
    base_faults: tuple[str, ...]
    sampling: str
    cases: int
    seed: int
    factors: tuple[Factor, ...]
    group_by: str | None = None  # the report's distributions are per value of this factor
    metrics: tuple[str, ...] = ()  # the report's key metrics

    def metric_column(self, metric: str, factors: dict) -> str:
        """The metrics column of a key metric for a case with these factor values."""
        for name, value in factors.items():
            if isinstance(value, list) and len(value) == 1:
                value = value[0]
            metric = metric.replace("{" + name + "}", str(value))
        return metric

    @property
    def lists(self) -> tuple[Factor, ...]:
        return tuple(f for f in self.factors if f.values is not None)

    @property
    def list_values(self) -> tuple[tuple, ...]:
        """The values of each list factor, in the order of `lists`."""
        return tuple(f.values for f in self.lists if f.values is not None)

    @property
    def distributions(self) -> tuple[Factor, ...]:
        return tuple(f for f in self.factors if f.values is None)

    def identity(self) -> dict:
        """What makes two runs the same study (everything but the number of cases)."""
        return {
            "scenario": self.scenario,
            "set": list(self.base_set),
            "faults": list(self.base_faults),
            "sampling": self.sampling,
            "seed": self.seed,
            "factors": [{k: v for k, v in f.__dict__.items()} for f in self.factors],
        }


@dataclass(frozen=True)
class Case:
    index: int
    sample: int
    seed: int
    factors: dict  # factor name -> value
    overrides: tuple[str, ...]  # --set KEY=VALUE, base ones first
    faults: tuple[str, ...]  # --fault KIND@TIME[:PARAM]

    @property
    def key(self) -> str:
        """Content hash: a case is done when a case with the same settings is."""
        text = json.dumps([self.overrides, self.faults])
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def command(self, scenario: str) -> str:
        """The `exoctl run` line that reproduces this case."""
        words = ["exoctl", "run", scenario]
        for assignment in self.overrides:
            words += ["--set", assignment]
        for fault in self.faults:
            words += ["--fault", fault]
        return " ".join(shlex.quote(w) for w in words)


def list_studies() -> dict[str, str]:
    """Shipped study names and descriptions."""
    return shipped_files(DATA, "study")


def load(name_or_path: str, cases: int | None = None) -> Study:
    """A validated study; `cases` overrides the file's design.cases."""
    path = find_file(name_or_path, DATA, "study")
    study = _validate(path.stem, parse_file(path), path)
    if cases is not None:
        study = Study(**{**study.__dict__, "cases": cases})
    _check_cases(study, "--cases" if cases is not None else f"{path}: design.cases")
    return study


def _validate(name: str, raw: dict, path: Path) -> Study:
    def fail(message: str) -> NoReturn:
        raise ConfigError(f"{path}: {message}")

    for key in raw:
        if key not in ("study", "design", "factors", "report"):
            fail(f"{key}: unknown table (known: study, design, factors, report)")
    raw = {"report": {}, **raw}
    for table, known in STUDY_KEYS.items():
        if not isinstance(raw.get(table), dict):
            fail(f"[{table}]: required table")
        for key in raw[table]:
            if key not in known:
                fail(f"{table}.{key}: unknown key (known: {', '.join(sorted(known))})")
    study, design = raw["study"], raw["design"]
    scenario = study.get("scenario")
    if not isinstance(scenario, str):
        fail("study.scenario: expected a scenario name or file")
    from exoctl import scenarios

    if not (scenarios.DATA / f"{scenario}.toml").is_file() and (path.parent / scenario).is_file():
        scenario = str((path.parent / scenario).resolve())  # a scenario file next to the study file
    base_set, base_faults = study.get("set", []), study.get("faults", [])
    for key, value in (("set", base_set), ("faults", base_faults)):
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            fail(f"study.{key}: expected a list of strings")
    sampling = design.get("sampling", "lhs")
    if sampling not in SAMPLINGS:
        fail(f"design.sampling: expected one of {', '.join(SAMPLINGS)}, got {sampling!r}")
    cases, seed = design.get("cases"), design.get("seed", 0)
    for key, value in (("cases", cases), ("seed", seed)):
        if (
            isinstance(value, bool)
            or not isinstance(value, int)
            or value < (1 if key == "cases" else 0)
        ):
            fail(
                f"design.{key}: expected an integer >= {1 if key == 'cases' else 0}, got {value!r}"
            )
    factors = raw.get("factors", [])
    if (
        not isinstance(factors, list)
        or not factors
        or not all(isinstance(f, dict) for f in factors)
    ):
        fail("factors: expected at least one [[factors]] table")
    parsed = tuple(_factor(i, f, fail) for i, f in enumerate(factors))
    names = [f.name for f in parsed]
    if len(set(names)) != len(names):
        fail(f"factors: names must be unique, got {names}")
    keys = [f.key for f in parsed]
    if len(set(keys)) != len(keys):
        fail(f"factors: each key may be varied by one factor only, got {keys}")
    if any(k.startswith("fault.") for k in keys) and not {"fault.kind", "fault.time_s"} <= set(
        keys
    ):
        fail("factors: a varied fault needs both a fault.kind and a fault.time_s factor")
    group_by, metrics = raw["report"].get("group_by"), raw["report"].get("metrics", [])
    if group_by is not None and group_by not in names:
        fail(f"report.group_by: expected a factor name ({', '.join(names)}), got {group_by!r}")
    if not isinstance(metrics, list) or not all(isinstance(m, str) for m in metrics):
        fail("report.metrics: expected a list of metric names")
    result = Study(
        name,
        study.get("description", ""),
        scenario,
        tuple(base_set),
        tuple(base_faults),
        sampling,
        cases,
        seed,
        parsed,
        group_by,
        tuple(metrics),
    )
    _check_base(result, fail)
    return result


def _factor(i: int, raw: dict, fail: Callable[[str], NoReturn]) -> Factor:
    where = f"factors[{i}]"
    for key in raw:
        if key not in FACTOR_KEYS:
            fail(f"{where}.{key}: unknown key (known: {', '.join(sorted(FACTOR_KEYS))})")
    name, key = raw.get("name"), raw.get("key")
    if not isinstance(name, str) or not name:
        fail(f"{where}.name: required (a string)")
    if not isinstance(key, str) or not key:
        fail(f"{where}.key: required (a --set path or one of {', '.join(DERIVED)})")
    if key.split(".")[0] in ("human", "fault") and key not in DERIVED:
        fail(f"{where}.key: unknown derived key {key!r} (known: {', '.join(DERIVED)})")
    given = [k for k in ("values", "uniform", "log_uniform") if k in raw]
    if len(given) != 1:
        fail(f"{where}: give exactly one of values, uniform, log_uniform")
    scale = raw.get("scale", False)
    if not isinstance(scale, bool):
        fail(f"{where}.scale: expected true or false")
    if given[0] == "values":
        values = raw["values"]
        if not isinstance(values, list) or not values:
            fail(f"{where}.values: expected a non-empty list")
        return Factor(name, key, values=tuple(values), scale=scale)
    bounds = raw[given[0]]
    if (
        not isinstance(bounds, list)
        or len(bounds) != 2
        or any(
            isinstance(b, bool) or not isinstance(b, (int, float)) or not math.isfinite(b)
            for b in bounds
        )
        or not bounds[0] < bounds[1]
    ):
        fail(f"{where}.{given[0]}: expected [low, high] with low < high, got {bounds!r}")
    if given[0] == "log_uniform" and bounds[0] <= 0:
        fail(f"{where}.log_uniform: bounds must be positive, got {bounds!r}")
    if key in ("human.sex", "fault.kind"):
        fail(f"{where}: {key} takes a list of values, not a distribution")
    if key in ("human.height_percentile", "human.mass_percentile") and not (
        0 < bounds[0] and bounds[1] < 100
    ):
        fail(f"{where}.{given[0]}: percentiles lie strictly between 0 and 100, got {bounds!r}")
    if key == "human.co_contraction" and not (0 <= bounds[0] and bounds[1] <= 1):
        fail(f"{where}.{given[0]}: co-contraction lies in [0, 1], got {bounds!r}")
    return Factor(name, key, **{given[0]: (float(bounds[0]), float(bounds[1]))}, scale=scale)


def _check_base(study: Study, fail: Callable[[str], NoReturn]):
    """The base scenario loads, and every list value and both ends of every distribution give a
    valid scenario (the other factors at their first value or mid-range): a typo in a key or a
    value out of the scenario's bounds fails here, at once."""
    from exoctl import scenarios

    try:
        base = scenarios.load(study.scenario, list(study.base_set), list(study.base_faults))
    except ConfigError as e:
        fail(f"study: the base scenario: {e}")
    typical = {
        f.name: f.values[0] if f.values is not None else f.from_unit(0.5) for f in study.factors
    }
    for factor in study.factors:
        if factor.values is not None:
            probes = factor.values
        else:
            probes = (factor.from_unit(0.0), factor.from_unit(1.0))
        for value in probes:
            try:
                overrides, faults = _settings(
                    study, base, {**typical, factor.name: value}, seed=None
                )
                scenarios.load(study.scenario, overrides, faults)
            except ConfigError as e:
                fail(f"factor {factor.name} = {value!r}: {e}")


def _check_cases(study: Study, where: str):
    combos = math.prod(len(values) for values in study.list_values)
    if study.cases % combos:
        raise ConfigError(
            f"{where}: {study.cases} cases is not a multiple of the {combos} combinations of "
            "the list factors"
        )
    samples = study.cases // combos
    if study.sampling == "sobol" and study.distributions and samples & (samples - 1):
        raise ConfigError(
            f"{where}: Sobol sampling needs a power of 2 of samples per list combination, "
            f"got {samples} ({study.cases} cases / {combos} combinations)"
        )


def unit_samples(study: Study) -> np.ndarray:
    """The design's samples in the unit hypercube, shape (samples, distributions)."""
    from scipy.stats import qmc

    combos = math.prod(len(values) for values in study.list_values)
    n, d = study.cases // combos, len(study.distributions)
    if d == 0:
        return np.zeros((n, 0))
    if study.sampling == "lhs":
        return qmc.LatinHypercube(d=d, seed=study.seed).random(n)
    return qmc.Sobol(d=d, scramble=True, seed=study.seed).random(n)


def expand(study: Study) -> list[Case]:
    """Every case of the design, in order: sample-major, the list combinations within."""
    from exoctl import scenarios

    base = scenarios.load(study.scenario, list(study.base_set), list(study.base_faults))
    units = unit_samples(study)
    combos = list(itertools.product(*study.list_values))
    cases: list[Case] = []
    for sample, u in enumerate(units):
        seed = int(
            np.random.SeedSequence([study.seed, sample]).generate_state(1, np.uint64)[0] >> 1
        )
        drawn = {
            f.name: _plain(f.from_unit(float(x)))
            for f, x in zip(study.distributions, u, strict=True)
        }
        for combo in combos:
            values = {**{f.name: v for f, v in zip(study.lists, combo, strict=True)}, **drawn}
            values = {f.name: values[f.name] for f in study.factors}
            overrides, faults = _settings(study, base, values, seed)
            cases.append(Case(len(cases), sample, seed, values, tuple(overrides), tuple(faults)))
    return cases


def _plain(x: float) -> float:
    """Twelve significant digits: the value printed in the reproduction line is the value run."""
    return float(f"{x:.12g}")


def _settings(
    study: Study, base: dict, values: dict, seed: int | None
) -> tuple[list[str], list[str]]:
    """(--set assignments, --fault specs) of one case: the base ones, then the factors'."""
    by_key = {f.key: (f, values[f.name]) for f in study.factors if f.name in values}
    assignments: dict[str, object] = {}
    for key, (factor, value) in by_key.items():
        if key in DERIVED:
            continue
        path, index = key, None
        if key.endswith("]") and "[" in key:
            path, index_text = key[:-1].split("[", 1)
            if not index_text.isdigit():
                raise ConfigError(f"factor {factor.name}: bad element index in {key!r}")
            index = int(index_text)
        current = assignments.get(path, _lookup(base, path, factor.name))
        if index is not None:
            if not isinstance(current, list) or index >= len(current):
                raise ConfigError(f"factor {factor.name}: {path} has no element {index}")
            element = current[index] * value if factor.scale else value
            current = [*current[:index], _plain(element), *current[index + 1 :]]
        elif factor.scale:
            if isinstance(current, list):
                current = [_plain(v * value) for v in current]
            else:
                current = _plain(current * value)
        else:
            current = value
        assignments[path] = current
    human = base["plant"]["human"]
    sex = by_key.get("human.sex", (None, human["sex"]))[1]
    if "human.sex" in by_key:
        if sex not in POPULATION:
            raise ConfigError(
                f"factor {by_key['human.sex'][0].name}: sex must be male or female, got {sex!r}"
            )
        assignments["plant.human.sex"] = sex
    from scipy.stats import norm

    for derived, target in (
        ("human.height_percentile", "height_m"),
        ("human.mass_percentile", "mass_kg"),
    ):
        if derived in by_key:
            mean, sd = POPULATION[sex][target]
            assignments[f"plant.human.{target}"] = _plain(
                mean + sd * norm.ppf(by_key[derived][1] / 100.0)
            )
    if "human.co_contraction" in by_key:
        c = by_key["human.co_contraction"][1]
        (k0, k1), (b0, b1), m = CO_STIFFNESS_N_M, CO_DAMPING_N_S_M, CO_MASS_KG
        k, b = k0 * (k1 / k0) ** c, b0 * (b1 / b0) ** c
        assignments.update(
            {
                "plant.human.K_m": _plain(k),
                "plant.human.T_m": _plain(math.sqrt(m / k)),
                "plant.human.xi_m": _plain(b / (2.0 * math.sqrt(k * m))),
                "plant.human.endpoint_damping": _plain(b),
            }
        )
    if seed is not None:
        assignments["scenario.seed"] = seed
    overrides = list(study.base_set) + [f"{k}={_toml(v)}" for k, v in assignments.items()]
    faults = list(study.base_faults)
    if "fault.kind" in by_key and by_key["fault.kind"][1] != "none":
        spec = f"{by_key['fault.kind'][1]}@{_plain(by_key['fault.time_s'][1])}"
        if "fault.param" in by_key:
            spec += f":{by_key['fault.param'][1]}"
        faults.append(spec)
    return overrides, faults


def _lookup(config: dict, path: str, factor: str):
    table = config
    for part in path.split("."):
        if not isinstance(table, dict) or part not in table:
            raise ConfigError(f"factor {factor}: {path} is not a key of the scenario")
        table = table[part]
    return table


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    raise ConfigError(f"cannot write {value!r} as a --set value")
