"""One path from a declared parameter to its C++ field (issue 25, part 3): every field of each
struct exoctl.core_params builds is filled from a declaration, from the robot, or listed as
internal; each declaration reaches its field; per-cuff force limits at their bound."""

import math

import numpy as np
import pytest

from cli_process import assert_one_line_error, exoctl_in_process
from exoctl import _core, hardware, models, scenarios
from exoctl.core_params import BUILDER, ELSEWHERE, INTERNAL, safety_params
from exoctl.errors import ConfigError
from exoctl.params import CONTROL_PERIOD_FIELDS, SAFETY, core_struct, walk
from exoctl.scenarios.kinds import KINDS, schema_for
from exoctl.sim.plant import MINI40_FULL_SCALE

EXO_CUFFS = ["upper_arm_sensor", "forearm_sensor", "handle_sensor"]


#: Every declaration tree that fills C++ fields: each kind's and a hardware file's.
DECLARED = [schema_for(kind) for kind in KINDS] + [
    {"bus": hardware.BUS, "drive": hardware.DRIVE, "sensors": hardware.SENSOR}
]


def declared_fields(struct: str) -> set[str]:
    return {
        target.split(".")[1]
        for tree in DECLARED
        for _, field in walk(tree)
        for target in field.fills
        if target.split(".")[0] == struct
    }


@pytest.mark.parametrize("struct", sorted(BUILDER))
def test_every_field_is_declared_from_the_robot_or_internal(struct):
    fields = set(core_struct(struct).FIELDS)
    declared = declared_fields(struct)
    robot, internal = set(BUILDER[struct]), set(INTERNAL[struct])
    assert not (declared & robot) and not (declared & internal) and not (robot & internal)
    assert declared | robot | internal == fields, {
        "not filled": sorted(fields - declared - robot - internal),
        "no such field": sorted((declared | robot | internal) - fields),
    }


def test_every_bound_struct_is_built_here_or_says_where_it_is_filled():
    bound = {
        name
        for module in (_core, _core.sim, _core.device, _core.device.canopen)
        for name in dir(module)
        if isinstance(getattr(module, name), type) and hasattr(getattr(module, name), "FIELDS")
    }
    assert set(BUILDER) == set(INTERNAL) and not set(BUILDER) & set(ELSEWHERE)
    assert bound == set(BUILDER) | set(ELSEWHERE), {
        "neither built nor listed": sorted(bound - set(BUILDER) - set(ELSEWHERE)),
        "listed, not bound": sorted((set(BUILDER) | set(ELSEWHERE)) - bound),
    }


def test_every_fill_names_a_field_of_a_bound_struct():
    targets = {t for tree in DECLARED for _, f in walk(tree) for t in f.fills}
    assert set(CONTROL_PERIOD_FIELDS) <= targets
    for target in targets:
        struct, name = target.split(".")
        assert name in core_struct(struct).FIELDS, target


def exo_params(**safety):
    robot = models.load("exo-ul7")
    config = scenarios.schema.validate({"safety": safety})
    return robot, safety_params(config, robot, list(range(7)), MINI40_FULL_SCALE)


@pytest.mark.parametrize(
    "key", [k for k, f in SAFETY.items() if any(t.startswith("SafetyParams.") for t in f.fills)]
)
def test_each_safety_declaration_reaches_its_field(key):
    field = SAFETY[key]
    # A value other than the default, inside the bounds.
    value = 0.5 * (field.low + min(field.high, 2 * (field.default or field.low) + 1))
    if field.kind == "int":
        value = int(value) + 1
    if key == "oscillation_hold_corner_hz":  # below the band's 1.5 Hz (the supervisor's check)
        value = 0.5
    robot, p = exo_params(**{key: value})
    torque = np.asarray(robot.torque_limits, float)
    expected = {
        "": lambda v: v,
        "joint": lambda v: np.full(7, v),
        "actuator": lambda v: np.full(7, v),
        "actuator-scaled": lambda v: v * torque / torque.max(),
        "sensor": lambda v: np.full(3, v),
    }[field.per](math.radians(value) if field.unit == "deg" else value)
    if key == "rom_margin_deg":  # the patient's range: the robot's narrowed on each side
        np.testing.assert_allclose(p.joint_lower, robot.joint_lower + expected, rtol=0, atol=1e-15)
        np.testing.assert_allclose(p.joint_upper, robot.joint_upper - expected, rtol=0, atol=1e-15)
        return
    (target,) = field.fills
    np.testing.assert_allclose(getattr(p, target.split(".")[1]), expected, rtol=1e-15)


def test_the_control_period_is_the_plants():
    _, p = exo_params()
    assert p.dt == 1e-3
    robot = models.load("exo-ul7")
    config = scenarios.schema.validate({"plant": {"control_period_s": 5e-4}})
    assert safety_params(config, robot, list(range(7)), MINI40_FULL_SCALE).dt == 5e-4


def test_force_limit_per_cuff_by_name():
    limits = {"handle_sensor": 30.0, "upper_arm_sensor": 20.0, "forearm_sensor": 25.0}
    robot, p = exo_params(force_limit_n=limits, moment_limit_nm=1.5)
    assert [s.name for s in robot.sensors] == EXO_CUFFS
    np.testing.assert_array_equal(p.force_limit, [20.0, 25.0, 30.0])  # the robot's sensor order
    np.testing.assert_array_equal(p.moment_limit, [1.5, 1.5, 1.5])


@pytest.mark.parametrize(
    "table, said",
    [
        ({"handle_sensor": 30.0, "forearm_sensor": 25.0}, "missing upper_arm_sensor"),
        (
            {"handle_sensor": 30.0, "forearm_sensor": 25.0, "upper_arm_sensor": 20.0, "wrist": 9.0},
            "unknown wrist",
        ),
    ],
)
def test_a_table_names_every_cuff_and_only_them(table, said):
    with pytest.raises(
        ConfigError,
        match=f"^safety.force_limit_n: a table must name each force "
        f"sensor of the robot \\(upper_arm_sensor, forearm_sensor, handle_sensor\\): "
        f"{said}$",
    ):
        exo_params(force_limit_n=table)


def test_each_entry_of_a_table_is_bounded():
    field = SAFETY["force_limit_n"]
    scenarios.schema.validate({"safety": {"force_limit_n": {"handle_sensor": field.high}}})
    with pytest.raises(ConfigError, match=r"^safety\.force_limit_n\.handle_sensor: must be <= 140"):
        scenarios.schema.validate(
            {"safety": {"force_limit_n": {"handle_sensor": math.nextafter(field.high, math.inf)}}}
        )
    with pytest.raises(
        ConfigError, match=r"^safety\.force_limit_n\.handle_sensor: expected a number"
    ):
        scenarios.schema.validate({"safety": {"force_limit_n": {"handle_sensor": "x"}}})


def trips(supervisor, sensor: int, force: float):
    """The level after one update with `force` N along z on `sensor`, everything else at rest."""
    inp = _core.SafetyInput(supervisor)
    state, out = _core.SafetyState(supervisor), _core.SafetyOutput(supervisor)
    inp.q = (
        np.asarray(supervisor.params.joint_lower) + np.asarray(supervisor.params.joint_upper)
    ) / 2
    f = np.zeros((3, 3))
    f[2, sensor] = force
    inp.force = f
    inp.gravity = np.zeros(7)
    supervisor.update(inp, state, out)
    return out.level


def test_each_cuff_trips_at_its_own_limit():
    limits = {"upper_arm_sensor": 20.0, "forearm_sensor": 25.0, "handle_sensor": 30.0}
    _, p = exo_params(force_limit_n=limits, bias_drift_limit_n=100.0)
    s = _core.SafetySupervisor(p)
    running, safe_stop = _core.SafetyLevel.running, _core.SafetyLevel.safe_stop
    for sensor, limit in enumerate(limits.values()):
        assert trips(s, sensor, limit) == running
        assert trips(s, sensor, math.nextafter(limit, math.inf)) == safe_stop
    assert trips(s, 0, 25.0) == safe_stop  # the forearm's limit is past the upper arm's


@pytest.fixture(scope="module")
def lexos_plant():
    from exoctl import sim

    return sim.Plant(sim.PlantConfig(robot="l-exos", human=None, control_period=1e-3))


@pytest.mark.parametrize("offset_ns", [0.0, 0.49, -0.49])
def test_a_controller_of_the_loops_period_runs(lexos_plant, offset_ns):
    log = lexos_plant.run(_core.ConstantTorque(np.zeros(4), 1e-3 + offset_ns * 1e-9), 3e-3)
    assert len(log.time) == 3


@pytest.mark.parametrize("period", [1e-3 + 0.51e-9, 1e-3 - 0.51e-9, 5e-4, 2e-3])
def test_a_controller_of_another_period_is_refused_in_one_line(lexos_plant, period):
    with pytest.raises(ConfigError) as refused:
        lexos_plant.run(_core.ConstantTorque(np.zeros(4), period), 3e-3)
    assert str(refused.value) == (
        f"the controller was built for a period of {period:.12g} s, the loop runs every 0.001 s"
    )


def test_a_table_that_misses_a_cuff_is_one_line_before_anything_is_written(tmp_path):
    result = exoctl_in_process(
        "run",
        "exoul7-admittance",
        "--set",
        "safety.force_limit_n={handle_sensor=20.0}",
        "--out",
        str(tmp_path / "run"),
        "--quiet",
    )
    assert_one_line_error(
        result, "safety.force_limit_n: a table must name each force sensor of the robot"
    )
    assert "missing upper_arm_sensor, forearm_sensor" in result.stderr
    assert not (tmp_path / "run").exists()


def test_the_lexos_law_is_its_declarations():
    from exoctl.core_params import sliding_mode_law
    from exoctl.scenarios.kinds import lexos

    robot = models.load("l-exos")
    actuated = [i for i, j in enumerate(robot.joints) if j.actuated]
    n = len(actuated)
    config = scenarios.load(
        "lexos-force-position",
        [
            "plant.control_period_s=0.0005",
            "controller.Kd=12.5",
            "controller.alpha1=30.0",
            "controller.gamma1=0.75",
            "controller.mu=12.0",
            "controller.tbg_convergence_time_s=2.5",
            "controller.tbg_alpha0=1.25",
        ],
    )
    law = sliding_mode_law(config, lexos.SCHEMA, robot, actuated)
    assert law.dt == 5e-4 and law.mu == 12.0 and law.force_control
    np.testing.assert_array_equal(law.Kd, np.full(n, 12.5))
    np.testing.assert_array_equal(law.alpha1, np.full(n, 30.0))
    np.testing.assert_array_equal(law.gamma1, np.full(n, 0.75))
    np.testing.assert_array_equal(law.torque_limit, np.asarray(robot.torque_limits)[actuated])
    tbg = law.time_base_generator
    assert law.use_time_base_generator and tbg.convergence_time == 2.5 and tbg.alpha0 == 1.25
    # No TBG (t_b = 0): off, and its t_b left at the struct's own (unused).
    config = scenarios.load("lexos-force-position", ["controller.tbg_convergence_time_s=0.0"])
    law = sliding_mode_law(config, lexos.SCHEMA, robot, actuated)
    assert not law.use_time_base_generator
    assert (
        law.time_base_generator.convergence_time == _core.TimeBaseGeneratorParams().convergence_time
    )
    assert law.dt == 3e-4 and law.force_control


def test_every_controller_of_a_run_has_the_plants_period():
    from exoctl.scenarios.kinds import common

    robot = models.load("exo-ul7")
    config = scenarios.load("exoul7-admittance", ["plant.control_period_s=0.0005"])
    for method in ("pid-admittance", "impedance-filter", "position-hold"):
        p = common.exo_pipeline_params(robot, config["controller"], config, method)
        assert p.controller.dt == p.admittance.dt == p.impedance_filter.dt == 5e-4


def test_a_run_whose_controller_has_another_period_is_one_line_exit_2(
    monkeypatch, capsys, tmp_path
):
    # Every struct's period is the plant's, so only a broken builder can make them differ: one is
    # made here (the law at twice the period), and the loop refuses it before its first step.
    from exoctl import cli
    from exoctl.scenarios.kinds import lexos

    built = lexos.sliding_mode_law

    def twice_the_period(*args):
        law = built(*args)
        law.dt = 2 * law.dt
        return law

    monkeypatch.setattr(lexos, "sliding_mode_law", twice_the_period)
    argv = ["run", "lexos-reaching", "--set", "task.repetitions=1", "--set", "task.move_time_s=0.5"]
    argv += ["--set", "task.settle_s=0.1"]
    assert cli.main([*argv, "--out", str(tmp_path / "run"), "--quiet"]) == 2
    assert capsys.readouterr().err.splitlines() == [
        "exoctl: error: the controller was built for a period of 0.0006 s, the loop runs every "
        "0.0003 s"
    ]
    assert not (tmp_path / "run").exists()


def test_the_pipeline_is_its_declarations():
    from exoctl.scenarios.kinds import common

    robot = models.load("exo-ul7")
    config = scenarios.load(
        "exoul7-admittance",
        [
            "plant.control_period_s=0.0005",
            "controller.B_translation=0.002",
            "controller.B_rotation=0.03",
            "controller.D_translation=0.004",
            "controller.D_rotation=0.05",
            "controller.M_translation=1e-6",
            "controller.M_rotation=0.002",
            "controller.derivative_cutoff_hz=15.0",
            "controller.impedance_M=2.0",
            "controller.impedance_M_rotation=0.5",
            "controller.impedance_B=30.0",
            "controller.impedance_B_rotation=0.75",
            "controller.impedance_D=150.0",
            "controller.impedance_D_rotation=3.0",
            "controller.deadband_n=0.25",
            "controller.velocity_limit_m_s=0.4",
            "controller.force_weights=[1.0, 0.5, 0.25]",
            "controller.torque_weights=[0.0, 1.0, 2.0]",
            "controller.Kp=[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]",
            "controller.Ki=[8.0, 9.0, 10.0, 11.0, 12.0, 13.0, 14.0]",
            "controller.Kd=[0.5, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5]",
            "controller.b=[0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 1.0]",
            "controller.integral_limit=12.0",
            "controller.anti_windup=true",
            "controller.gravity_compensation=false",
            "controller.gravity_mass_scale=0.8",
            "controller.force_feedthrough=true",
            "controller.torque_reference=task-frame",
        ],
    )
    p = common.exo_pipeline_params(robot, config["controller"], config, "pid-admittance")
    assert p.task_frame == "end_effector" and p.sensor_frames == EXO_CUFFS
    assert p.contact_sensor == 2 and p.reference == _core.ReferenceKind.pid_admittance
    assert p.torque_reference == _core.TorqueReference.task_frame and p.gravity_mass_scale == 0.8
    np.testing.assert_array_equal(p.fusion.force_weights, [1.0, 0.5, 0.25])
    np.testing.assert_array_equal(p.fusion.torque_weights, [0.0, 1.0, 2.0])
    assert p.fusion.moment_arm == [True, True, False]  # the handle's: the end effector's
    a, i = p.admittance, p.impedance_filter
    assert a.dt == i.dt == p.controller.dt == 5e-4 and a.derivative_cutoff_hz == 15.0
    np.testing.assert_array_equal(a.B, [0.002] * 3 + [0.03] * 3)
    np.testing.assert_array_equal(a.D, [0.004] * 3 + [0.05] * 3)
    np.testing.assert_array_equal(a.M, [1e-6] * 3 + [0.002] * 3)
    np.testing.assert_array_equal(i.M, [2.0] * 3 + [0.5] * 3)
    np.testing.assert_array_equal(i.B, [30.0] * 3 + [0.75] * 3)
    np.testing.assert_array_equal(i.D, [150.0] * 3 + [3.0] * 3)
    for bounds in (a.bounds, i.bounds):
        np.testing.assert_array_equal(bounds.deadband, np.full(6, 0.25))
        np.testing.assert_array_equal(bounds.velocity_limit, np.full(6, 0.4))
        assert bounds.workspace_lower.size == bounds.workspace_upper.size == 0
    c = p.controller
    assert c.task == _core.TaskKind.pose
    np.testing.assert_array_equal(c.Kp, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0])
    np.testing.assert_array_equal(c.Ki, [8.0, 9.0, 10.0, 11.0, 12.0, 13.0, 14.0])
    np.testing.assert_array_equal(c.Kd, [0.5, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5])
    np.testing.assert_array_equal(c.integral_limit, np.full(7, 12.0))
    np.testing.assert_array_equal(c.torque_limit, robot.torque_limits)
    assert c.anti_windup and c.force_feedthrough and not c.gravity_compensation
    np.testing.assert_array_equal(c.augmentation.b, [0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 1.0])
    assert [
        common.exo_pipeline_params(robot, config["controller"], config, m).reference
        for m in ("impedance-filter", "position-hold")
    ] == [_core.ReferenceKind.impedance_filter, _core.ReferenceKind.fixed]


def test_a_kind_that_declares_part_of_the_pipeline_runs_the_rest_at_their_defaults():
    from exoctl.scenarios.kinds import common

    robot = models.load("exo-ul7")
    config = scenarios.load("exoul7-regulation", ["controller.anti_windup=true"])
    assert "torque_reference" not in config["controller"]
    gains = dict(config["controller"], gravity_compensation=False)  # its variant "pid"
    p = common.exo_pipeline_params(robot, gains, config, "position-hold")
    assert p.reference == _core.ReferenceKind.fixed and not p.controller.gravity_compensation
    assert p.controller.anti_windup and not p.controller.force_feedthrough
    assert p.torque_reference == _core.TorqueReference.base and p.gravity_mass_scale == 1.0
    np.testing.assert_array_equal(p.controller.integral_limit, np.full(7, 30.0))


def test_each_hardware_declaration_reaches_its_field():
    # A value other than the default for every key that fills a C++ field.
    bus = {"sync_period": 2e-3, "sdo_timeout": 0.2, "boot_timeout": 3.0, "enable_timeout": 1.5}
    bus |= {"tpdo_window": 0.6, "tolerance_cycles": 7, "lockstep": True}
    drive = {"joint": "q2", "node": 5, "mode": "csp", "gear_ratio": 50.0, "counts_per_rev": 2048.0}
    drive |= {"rated_torque": 0.5, "direction": -1, "zero_offset": 0.1, "torque_limit": 3.0}
    drive |= {"position_min": -1.0, "position_max": 1.5, "heartbeat_period": 0.05}
    drive |= {"heartbeat_timeout": 0.2, "device_type": 0x20192, "vendor_id": 9, "product_code": 11}
    sensor = {"name": "s1", "counts_per_force": 2e6, "counts_per_torque": 3e6, "tare": True}
    for table, given in ((hardware.BUS, bus), (hardware.DRIVE, drive), (hardware.SENSOR, sensor)):
        assert {key for key, field in table.items() if field.fills} == set(given)
    hw = hardware.validate({"bus": bus, "drive": [drive], "sensors": [sensor]}, "test")
    config, (d,) = hardware.to_cpp(hw, ["q1", "q2"], [0])
    (s,) = hardware.sensors_to_cpp(hw, ["s1"])
    for struct, given in ((config, bus), (d, drive), (s, sensor)):
        for key, value in given.items():
            expected = 8 if key == "mode" else value  # CiA 402: cyclic synchronous position
            assert getattr(struct, key) == expected, key
    assert (d.joint_index, d.actuator, s.sensor) == (1, -1, 0)
