"""One declaration per parameter: C++ Params bound by name, defaults from one place, the rules
between fields checked at load, and bad input as one line with exit status 2."""

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest

from cli_process import assert_one_line_error, exoctl, exoctl_in_process
from exoctl import _core, cli, scenarios
from exoctl.params import FAULT, PLANT, SCENARIO, make, walk
from exoctl.scenarios import schema
from exoctl.scenarios.kinds import KINDS, schema_for

CPP = Path(__file__).parents[1] / "cpp"
# The core's headers, the device runtime's (bound in _core.device) and the simulation's (_core.sim).
HEADERS = {
    CPP / "include" / "exoctl": _core,
    CPP / "device" / "include" / "exoctl" / "device": _core.device,
    CPP / "sim" / "include" / "exoctl" / "sim": _core.sim,
}
# The structs filled from configuration: every `struct ...Params`, and those of the plant's parts.
PARAMS_STRUCT = r"\w*Params|ReferenceBounds|Coupling|ForceSensorModel|HumanModel"


def params_structs():
    """(module, struct, [field names]) of every struct of PARAMS_STRUCT in the headers, read from
    the C++ source (a member declaration ends at its `;`: clang-format may wrap it)."""
    found = []
    for folder, module in HEADERS.items():
        found += [(module, name, fields) for name, fields in _structs_in(folder)]
    return found


def _structs_in(folder):
    found = []
    for header in sorted(folder.glob("*.hpp")):
        text = header.read_text()
        for match in re.finditer(rf"^struct ({PARAMS_STRUCT}) \{{\n(.*?)^\}};", text, re.M | re.S):
            fields, code = [], ""
            for line in match.group(2).splitlines():
                code = f"{code} {line.split('//')[0].strip()}".strip()
                if code.endswith(";"):
                    fields += member_names(code, f"{header.name}: {match.group(1)}")
                    code = ""
            assert not code, f"{header.name}: {match.group(1)}: cannot read the member '{code}'"
            found.append((match.group(1), fields))
    return found


def member_names(code, where=""):
    """The names one member declaration line declares: `Type a = f(x, y), b, c = 1;` -> a, b, c."""
    assert code.endswith(";"), f"{where}: cannot read the member line '{code}'"
    declarators, depth, current = [], 0, ""
    for char in code[:-1]:
        depth += (char in "<({[") - (char in ">)}]")
        if char == "," and depth == 0:
            declarators.append(current)
            current = ""
        else:
            current += char
    declarators.append(current)
    names = []
    for k, declarator in enumerate(declarators):
        before_initializer = re.split(r"=|\{", declarator, maxsplit=1)[0]
        # The first declarator follows the type: "Type name"; the others are a name alone.
        name = re.fullmatch(
            r"\s*[\w:<>, ]+?\s+(\w+)\s*" if k == 0 else r"\s*(\w+)\s*", before_initializer
        )
        assert name, f"{where}: cannot read the member line '{code}'"
        names.append(name.group(1))
    return names


@pytest.mark.parametrize(
    "code, names",
    [
        ("double dt = 1e-3;", ["dt"]),
        ("Eigen::VectorXd Kp, Ki, Kd;", ["Kp", "Ki", "Kd"]),
        ("int robot_body = -1, human_body = -1;", ["robot_body", "human_body"]),
        (
            "Eigen::Matrix<double, 6, 1> full_scale = "
            "Eigen::Matrix<double, 6, 1>::Constant(1e9), bias;",
            ["full_scale", "bias"],
        ),
        (
            "std::vector<std::string> sensor_names, coupling_names;",
            ["sensor_names", "coupling_names"],
        ),
    ],
)
def test_member_names_reads_every_declarator(code, names):
    assert member_names(code) == names


# Structs built only on the C++ side (no Python construction path): from a robot model, the
# UDP link's, from RunnerParams and the --device address (bindings/expose_device.cpp), and the
# device sim's on a hardware file, from the file's drives, sensors and faults
# (bindings/expose_canopen.cpp's HardwareEndpoint).
NOT_BOUND = {"KinematicsParams", "UdpLinkParams", "HardwareEndpointParams"}


def test_every_params_field_is_bound_by_name():
    structs = params_structs()
    assert {name for _, name, _ in structs} >= {
        "SlidingModeParams",
        "TaskSpacePidParams",
        "SafetyParams",
        "PidAdmittanceParams",
        "ReferenceBounds",
        "RunnerParams",
        "RealTimeParams",
        "EndpointParams",
        "SimulationParams",
        "Coupling",
        "ForceSensorModel",
        "HumanModel",
    }
    missing = [
        f"{name}.{field}"
        for module, name, fields in structs
        if name not in NOT_BOUND
        for field in fields
        if not hasattr(getattr(module, name, None), field)
    ]
    assert not missing, f"C++ Params fields without a binding: {', '.join(missing)}"


def test_bound_fields_are_the_structs_own():
    """bind_params binds a field as def_rw does: a nested struct is its parent's own, not a copy,
    and a value of the wrong type is refused."""
    p = _core.TaskSpacePipelineParams()
    p.admittance.bounds.deadband = np.array([0.5, 1.5])
    p.controller.augmentation.damping_max = 0.25
    assert p.admittance.bounds.deadband.tolist() == [0.5, 1.5]
    assert p.controller.augmentation.damping_max == 0.25
    assert (
        _core.TaskSpacePipelineParams().controller.augmentation.damping_max == 0.05
    )  # C++ default
    with pytest.raises(TypeError):
        p.admittance.dt = "1 ms"


def test_make_sets_fields_by_name_and_refuses_unknown_ones():
    p = make(_core.SlidingModeParams, alpha2=7.5, mu=3.0)
    assert (p.alpha2, p.mu, p.eta) == (7.5, 3.0, 3.1)  # eta: the C++ default
    with pytest.raises(TypeError, match="SlidingModeParams has no field 'alpah2'"):
        make(_core.SlidingModeParams, alpah2=1.0)


def test_empty_bounds_mean_none_in_cpp():
    admittance = _core.PidAdmittance(
        make(_core.PidAdmittanceParams, dt=1e-3, B=np.ones(1), D=np.zeros(1), M=np.zeros(1))
    )
    state, output = _core.PidAdmittanceState(1), _core.ReferenceOutput(1)
    admittance.reset(np.zeros(1), state)
    for _ in range(3):
        admittance.update(np.full(1, 1e6), state, output)
    # No velocity bound: xdot_d = B f exactly, x_d its trapezoidal integral (first sample from 0).
    assert output.xdot_desired[0] == 1e6 and output.x_desired[0] == pytest.approx(1e-3 * 1e6 * 2.5)


def test_defaults_linked_to_cpp_equal_the_cpp_defaults():
    linked = 0
    for kind in KINDS:
        for key, field in walk(schema_for(kind)):
            if field.cpp:
                struct, name = field.cpp.split(".")
                assert field.default == getattr(getattr(_core, struct)(), name), key
                linked += 1
    assert linked >= 20


def test_every_shipped_scenario_loads_and_describes_every_key():
    for name in scenarios.list_scenarios():
        config = scenarios.load(name)
        rows = scenarios.describe(name)
        keys = [row["key"] for row in rows]
        assert keys == [key for key, _ in walk(schema_for(config["scenario"]["kind"]))]
        assert all(row["description"] for row in rows), [
            r["key"] for r in rows if not r["description"]
        ]
        units = {row["key"]: row["unit"] for row in rows}
        assert units["plant.control_period_s"] == "s" and units["safety.force_limit_n"] == "N"


def test_simulation_defaults_come_from_the_declarations():
    from exoctl import sim

    human, sensors = sim.HumanConfig(), sim.SensorConfig()
    for key, field in walk({"human": PLANT["human"], "sensors": PLANT["sensors"]}):
        group, name = key.split(".")
        config = human if group == "human" else sensors
        if hasattr(config, name):
            assert getattr(config, name) == field.default, key
    assert sim.PlantConfig().control_period == PLANT["control_period_s"].default
    assert SCENARIO["seed"].default == 0 and FAULT["index"].default == 0


def test_describe_prints_value_default_unit_bounds_and_description():
    result = exoctl("scenarios", "describe", "lexos-force-position")
    assert result.returncode == 0, result.stderr
    rows = {line.split()[0]: line.split("  ") for line in result.stdout.splitlines()}

    def cells(key):
        return [cell.strip() for cell in rows[key] if cell.strip()]

    assert cells("key")[:5] == ["key", "value", "default", "unit", "bounds"]
    assert cells("plant.human.K_m") == [
        "plant.human.K_m",
        "135.0",
        "N/m",
        "[0.001, 100000]",
        "K_m of the Fig. 4 human impedance (REFERENCE.md)",
    ]
    assert cells("controller.gamma2")[:3] == [
        "controller.gamma2",
        "0.08",
        "0.0",
    ]  # value, then default
    assert cells("controller.eta")[-1].endswith("[C++ SlidingModeParams.eta]")
    assert len(rows) == 1 + len(scenarios.describe("lexos-force-position"))


def along_normal_mm(distance_mm):
    """An offset `distance_mm` along the force-position plane's normal, as TOML."""
    config = schema.parse_file(scenarios.DATA / "lexos-force-position.toml")
    start, end = np.array(config["task"]["start_mm"]), np.array(config["task"]["end_mm"])
    direction = (end - start) / np.linalg.norm(end - start)
    up = np.array([0.0, 0.0, 1.0])
    normal = up - (up @ direction) * direction
    return repr([float(x) for x in distance_mm * normal / np.linalg.norm(normal)])


# (override, error): each rule between fields just outside its bound; the case just inside
# is in test_rules_between_fields_just_inside.
OUTSIDE = [
    (
        "lexos-reaching",
        ["plant.timestep_s=0.00007"],
        "plant.control_period_s: must be a whole number of plant.timestep_s",
    ),
    ("lexos-reaching", ["plant.timestep_s=0.01"], "plant.control_period_s: must be a whole number"),
    (
        "lexos-reaching",
        ["controller.velocity_observer_hz=530.5165"],
        "controller.velocity_observer_hz: must be below 1 / (2 pi control_period_s) = 530.5 Hz",
    ),
    (
        "lexos-reaching",
        ["task.repetitions=1", "task.settle_s=5.9997"],
        "task.settle_s: 5.9997 s leaves nothing",
    ),
    (
        "lexos-reaching",
        ["controller.engage=kinematic", "controller.model_mass_scale=1.0001"],
        "controller.model_mass_scale: the controller uses no dynamic model to make wrong (it needs "
        'velocity_estimate = "model-observer" or engage = "model-gravity")',
    ),
    (
        "lexos-reaching",
        ["controller.engage=kinematic", "controller.model_com_shift_mm=[0, 0, 0.001]"],
        "controller.model_com_shift_mm: the controller uses no dynamic model to make wrong",
    ),
    (
        "lexos-force-position",
        ["task.initial_offset_mm=" + along_normal_mm(0.0501)],
        "task.initial_offset_mm: with force control the start must lie on the plane",
    ),
    (
        "lexos-force-position",
        ["controller.model_mass_scale=1.0001"],
        "controller.model_mass_scale: the controller uses no dynamic model to make wrong",
    ),
    (
        "lexos-force-position",
        ["task.force_control=false"],
        'controller.engage: "approach" brings the handle onto the surface of force control',
    ),
    (
        "exoul7-admittance",
        ["plant.human.mode=passive"],
        "plant.human.mode: exoul7-admittance needs a voluntary",
    ),
]
INSIDE = [
    ("lexos-reaching", ["plant.timestep_s=0.00005"]),
    ("lexos-reaching", ["controller.velocity_observer_hz=530.5"]),
    ("lexos-reaching", ["task.repetitions=1", "task.settle_s=5.9996"]),
    ("lexos-reaching", ["controller.engage=kinematic", "controller.model_mass_scale=1.0"]),
    (
        "lexos-reaching",
        [
            "controller.engage=kinematic",
            "controller.velocity_estimate=model-observer",
            "controller.model_mass_scale=1.0001",
            "controller.model_com_shift_mm=[0, 0, 0.001]",
        ],
    ),
    (
        "lexos-force-position",
        ["controller.engage=model-gravity", "controller.model_mass_scale=1.0001"],
    ),
    ("lexos-force-position", ["task.force_control=false", "controller.engage=kinematic"]),
    ("lexos-force-position", ["task.initial_offset_mm=" + along_normal_mm(0.0499)]),
]


@pytest.mark.parametrize("name, overrides", INSIDE)
def test_rules_between_fields_just_inside(name, overrides):
    scenarios.load(name, overrides)


@pytest.mark.parametrize("name, overrides, message", OUTSIDE)
def test_rules_between_fields_at_load_one_line_exit_2_nothing_written(
    tmp_path, name, overrides, message
):
    args = ["run", name, "--out", str(tmp_path / "out")]
    for o in overrides:
        args += ["--set", o]
    result = exoctl_in_process(*args)
    assert_one_line_error(result, message)
    assert list(tmp_path.iterdir()) == []


def test_unwritable_out_fails_before_the_run(tmp_path, monkeypatch, capsys):
    def must_not_run(config, progress):
        raise AssertionError("the simulation ran before --out was checked")

    monkeypatch.setitem(KINDS, "lexos", dataclasses.replace(KINDS["lexos"], run=must_not_run))
    # /proc takes no new folders, not even from root (for whom os.access always says yes).
    assert cli.main(["run", "lexos-reaching", "--out", "/proc/exoctl-run", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(
        "exoctl: error: --out /proc/exoctl-run: not writable"
    ), err


def test_the_plane_rule_and_the_runner_share_one_normal():
    """The plane is n . x = offset, n the upward vertical made orthogonal to the reaching line."""
    from exoctl.scenarios.kinds.lexos import lexos_plane

    config = scenarios.load("lexos-force-position")
    start, end = (
        np.array(config["task"]["start_mm"]) / 1000,
        np.array(config["task"]["end_mm"]) / 1000,
    )
    normal, offset = lexos_plane(start, end)
    direction = (end - start) / np.linalg.norm(end - start)
    up = np.array([0.0, 0.0, 1.0])
    expected = (up - (up @ direction) * direction) / np.linalg.norm(
        up - (up @ direction) * direction
    )
    np.testing.assert_allclose(normal, expected, rtol=0, atol=1e-15)
    assert offset == pytest.approx(expected @ end, abs=1e-15)
