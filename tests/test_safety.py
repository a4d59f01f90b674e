"""Safety supervisor from Python: exact thresholds through the bindings, the fault-injection
sweep (detection latency, safe state, peak force), a short fuzz run, bad input on the CLI/TOML."""

import json
import math

import numpy as np
import pytest

from exoctl import _core, cli, models, scenarios
from exoctl import safety_sweep as sweep
from exoctl.core_params import safety_params
from exoctl.errors import ConfigError
from exoctl.safety import FaultSpec
from exoctl.scenarios.kinds import KINDS, kind_of
from exoctl.sim.plant import MINI40_FULL_SCALE


def exo_supervisor(**limits):
    robot = models.load("exo-ul7")
    config = scenarios.schema.validate({"safety": limits})
    return _core.SafetySupervisor(safety_params(config, robot, list(range(7)), MINI40_FULL_SCALE))


def test_force_limit_exact_threshold_through_the_bindings():
    s = exo_supervisor(force_limit_n=25.0, bias_drift_limit_n=100.0)
    for force, level in (
        (25.0, _core.SafetyLevel.running),
        (math.nextafter(25.0, math.inf), _core.SafetyLevel.safe_stop),
    ):
        inp, state, out = _core.SafetyInput(s), _core.SafetyState(s), _core.SafetyOutput(s)
        inp.q = (np.asarray(s.params.joint_lower) + np.asarray(s.params.joint_upper)) / 2
        f = np.zeros((3, 3))
        f[1, 2] = force
        inp.force = f
        inp.gravity = np.full(7, 0.5)
        s.update(inp, state, out)
        assert out.level == level
    assert out.active == ["interaction_force"]
    np.testing.assert_array_equal(out.tau, np.full(7, 0.5))  # the hold: g(q) at rest
    [record] = state.faults()
    assert record["kind"] == "interaction_force" and record["index"] == 2
    assert record["value"] == math.nextafter(25.0, math.inf) and record["limit"] == 25.0
    assert record["action"] == "safe_stop" and record["cycle"] == 1


def test_sweep_detects_every_fault_within_one_cycle():
    report = sweep.run()
    rows = {r["kind"]: r for r in report["faults"]}
    assert set(rows) == set(sweep.SWEEP_KINDS)
    for kind, r in rows.items():
        if kind == "co-contraction":  # an oscillation that grows over swings (below)
            continue
        assert r["detected"], kind
        assert r["detection_latency_s"] <= r["control_period_s"], kind
        assert r["safe_state_latency_s"] <= sweep.SAFE_STATE_S, kind
    # Injected into what the supervisor sees, the sensor and timing faults never load the patient.
    for kind in set(rows) - {"spasm"}:
        assert rows[kind]["force_within_limit"], kind
    assert rows["encoder-nan"]["action"] == "emergency_stop"
    assert rows["actuator-saturation"]["safe_state_latency_s"] == pytest.approx(
        0.005
    )  # 5 clamped cycles
    assert rows["loop-overrun"]["safe_state_latency_s"] == pytest.approx(
        0.004
    )  # 2 overruns of 2 ms
    # The sweep's spasm (20 N m, 0.3 s) under the transient rule (BENCHMARKS.md): 72 ms above 30 N,
    # all of them while the spasm lasts (0.432-0.503 s); the patient's muscles then move the arm
    # back in the damped hold, which is no brake failure (main before: an emergency stop at 0.700 s
    # braking that motion, 137 ms above, 40.29 N).
    rule = rows["spasm"]["spasm_rule"]
    assert rule["rule_met"] and rows["spasm"]["targets_met"] and report["all_targets_met"]
    assert rule["emergency_stop_s"] is None and rule["final_level"] == "safe_stop"
    assert rule["time_above_s"] == pytest.approx(0.072) and rule["last_above_s"] == pytest.approx(
        0.503
    )
    assert rule["peak_n"] == pytest.approx(35.99, abs=0.01)
    # The co-contraction (1620 N/m): caught 0.433 s after the oscillation's onset, held at 21.01 N
    # (17.13 N with the hold that damped every frequency at 80; benchmarks/oscillation_hold.py has
    # the full scenario).
    oscillation = rows["co-contraction"]
    assert oscillation["targets_met"] and oscillation["oscillation_hold"]
    assert oscillation["detected_as"] == ["interaction_oscillation"]
    assert oscillation["detection_latency_s"] == pytest.approx(0.433)
    assert max(oscillation["peak_interaction_force_n"].values()) == pytest.approx(21.01, abs=0.01)


def test_short_fuzz_keeps_every_guarantee_and_reaches_every_level():
    report = sweep.fuzz(20_000, seed=3)
    assert report["inputs"] == 20_000
    assert (
        report["violations"] == dict.fromkeys(report["violations"], 0)
        and len(report["violations"]) == 7
    )
    assert report["oscillation_hold"] > 0  # the oscillation's fault class reaches its hold
    assert report["max_torque_ratio"] <= 1.0
    levels = report["per_level"]
    assert sum(levels.values()) == 20_000
    for level in ("running", "degraded", "safe_stop"):
        assert levels[level] >= 0.25 * 20_000, levels
    assert levels["emergency_stop"] > 0


def test_fault_spec_parsing_and_validation():
    assert FaultSpec.parse("spasm@1.5:12:0.2") == FaultSpec("spasm", 1.5, 12.0, 0.2)
    with pytest.raises(ConfigError, match="unknown"):
        FaultSpec.parse("meteor@1")
    with pytest.raises(ConfigError, match="KIND@TIME"):
        FaultSpec.parse("spasm")
    with pytest.raises(ConfigError, match=r"faults\[0\]\.time_s: required"):
        scenarios.schema.validate({"scenario": {"kind": "lexos"}, "faults": [{"kind": "spasm"}]})
    with pytest.raises(ConfigError, match=r"faults\[0\]\.colour: unknown key"):
        scenarios.schema.validate({"faults": [{"kind": "spasm", "time_s": 1.0, "colour": 1}]})
    with pytest.raises(ConfigError, match=r"safety\.force_limit_n: must be <= 140"):
        scenarios.schema.validate({"safety": {"force_limit_n": 200.0}})


@pytest.mark.parametrize(
    "argv",
    [
        ["run", "lexos-reaching", "--fault", "meteor@1"],
        ["run", "lexos-reaching", "--fault", "spasm@soon"],
        ["run", "lexos-reaching", "--set", "safety.stale_cycles=-1"],
        ["safety", "fuzz", "--inputs", "0"],
    ],
)
def test_bad_fault_input_is_one_line_and_status_2(argv, capsys):
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("exoctl: error:") and "Traceback" not in err


def test_run_folder_records_faults(tmp_path):
    config = sweep.scenario("command-loss", 0.1, 0.3)
    metrics = scenarios.run(config, tmp_path / "run", progress=False)
    entry, record = metrics["faults"]
    assert entry["source"] == "injected"
    assert entry["kind"] == "command-loss" and entry["detected_as"] == ["command_loss"]
    assert entry["detection_latency_s"] == 0.0 and entry["action"] == "safe_stop"
    # The supervisor's own record of it, tied to the injection.
    assert (
        record["source"] == "supervisor"
        and record["kind"] == "command_loss"
        and record["injection"] == 0
    )
    assert record["time_s"] == pytest.approx(0.1) and record[
        "detection_latency_s"
    ] == pytest.approx(0.0)
    assert record["action"] == "safe_stop"
    assert metrics["supervisor_final_level"] == {"pid-admittance": "safe_stop"}
    assert "[[faults]]" in (tmp_path / "run" / "config.toml").read_text()

    def strict(constant):
        raise AssertionError(f"metrics.json holds {constant}, not valid JSON")

    written = json.loads((tmp_path / "run" / "metrics.json").read_text(), parse_constant=strict)
    assert written["faults"][0]["duration_s"] is None  # lasts to the end of the run


def test_a_spasm_within_the_limit_is_not_blamed_for_a_later_fault(tmp_path):
    overrides = [
        'task.methods=["pid-admittance"]',
        "task.targets_mm=[[60.0, 30.0, 40.0]]",
        "task.move_time_s=0.4",
        "task.hold_s=0.4",
        "scenario.seed=1",
    ]
    config = scenarios.load("exoul7-admittance", overrides, ["spasm@0.1:5:0.2", "sensor-nan@0.5"])
    metrics = scenarios.run(config, tmp_path / "run", progress=False)
    spasm, nan = [e for e in metrics["faults"] if e["source"] == "injected"]
    assert spasm["kind"] == "spasm" and spasm["limit_crossed_s"] is None
    assert (
        not spasm["detected"] and spasm["action"] == "none: the cuff force stayed within its limit"
    )
    assert nan["detected"] and nan["detection_latency_s"] == 0.0 and nan["action"] == "safe_stop"


def test_a_spasm_is_yielded_to_within_the_force_limit():
    # 20 N m on the elbow for 0.1 s: short enough not to carry the elbow to its range of motion.
    # With the sweep's exact gravity model (labelled, safety_sweep.scenario): under the scenario's
    # default, the paper's premise, this spasm peaks at 29.86 N and trips nothing.
    config = scenarios.load(
        "exoul7-admittance",
        [
            "controller.gravity_compensation=true",
            'task.methods=["pid-admittance"]',
            "task.targets_mm=[[60.0, 30.0, 40.0]]",
            "task.move_time_s=0.3",
            "task.hold_s=0.2",
            "scenario.seed=1",
        ],
        ["spasm@0.3:20:0.1"],
    )
    result = KINDS["exoul7-admittance"].run(config, lambda f: None)
    [entry] = [
        e
        for e in scenarios.safety_metrics(config, result["logs"], result["recorded_faults"])[
            "faults"
        ]
        if e["source"] == "injected"
    ]
    assert entry["detected_as"] == ["interaction_force"] and entry["detection_latency_s"] == 0.0
    assert entry["action"] == "safe_stop" and entry["yielded"]
    # The sample that trips is over the limit by definition; from the next cycle on the yield
    # keeps every cuff under it.
    assert 30.0 < max(entry["peak_interaction_force_n"].values()) < 30.5
    assert entry["peak_force_in_safe_state_n"] <= 30.0


@pytest.mark.parametrize(
    "zone_deg, damping, expected_peak_n", [(0.0, 0.0, 45.80), (40.0, 5.0, 32.10)]
)
def test_the_braking_zone_softens_a_long_spasm(zone_deg, damping, expected_peak_n):
    # The sweep's 20 N m spasm of 0.3 s: it carries the yielding elbow to its range of motion.
    # Without the zone (the law before it) it arrives at 8.5 rad/s (45.8 N at the bound); with it,
    # the feed-through fades and the damping brakes over 40 deg (BENCHMARKS.md): below the plain
    # hold's 39.74 N.
    config = sweep.scenario("spasm", 0.3, 0.5)
    config["safety"].update(brake_zone_deg=zone_deg, brake_damping_nm_s_rad=damping)
    result = KINDS["exoul7-admittance"].run(config, lambda f: None)
    [entry] = [
        e
        for e in scenarios.safety_metrics(config, result["logs"], result["recorded_faults"])[
            "faults"
        ]
        if e["source"] == "injected"
    ]
    assert entry["yielded"] and entry["action"] == "safe_stop"
    assert max(entry["peak_interaction_force_n"].values()) == pytest.approx(
        expected_peak_n, abs=0.01
    )


def test_a_fault_the_supervisor_finds_on_its_own_is_in_metrics_and_report(tmp_path):
    # No injection; a patient limit of 1 N at the handle (one limit per cuff: the others at
    # ISO/TS 15066's 140 N) that the user's reach exceeds there.
    limits = "{upper_arm_sensor = 140.0, forearm_sensor = 140.0, handle_sensor = 1.0}"
    config = scenarios.load(
        "exoul7-admittance",
        [
            'task.methods=["pid-admittance"]',
            "task.targets_mm=[[60.0, 30.0, 40.0]]",
            "task.move_time_s=0.3",
            "task.hold_s=0.1",
            "scenario.seed=1",
            f"safety.force_limit_n={limits}",
        ],
    )
    metrics = scenarios.run(config, tmp_path / "run", progress=False)
    written = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert written["supervised"] and written["faults"] == metrics["faults"]
    first = written["faults"][0]
    assert first["source"] == "supervisor" and first["kind"] == "interaction_force"
    assert first["injection"] is None and first["detection_latency_s"] is None
    assert first["action"] == "safe_stop" and first["limit"] == 1.0 and first["value"] > 1.0
    assert first["index"] == 2  # the handle, the robot's third force sensor
    # The run's config.toml holds the table, and loads back to the same limits.
    again = scenarios.schema.validate(scenarios.schema.parse_file(tmp_path / "run" / "config.toml"))
    assert again["safety"]["force_limit_n"] == config["safety"]["force_limit_n"]
    # The time is the log's first safe-stop cycle.
    from exoctl.sim.log import Log

    log = Log.load(tmp_path / "run" / "log.h5")
    assert first["time_s"] == pytest.approx(log.time[np.argmax(log["supervisor/level"] >= 2)])
    page = (tmp_path / "run" / "report.html").read_text()
    assert "<h2>Safety</h2>" in page and "interaction_force" in page


def test_every_shipped_scenario_is_supervised_by_default():
    for name in scenarios.list_scenarios():
        assert scenarios.load(name)["safety"]["enabled"] == "on", name


def test_fault_kinds_and_levels_are_the_cpp_enums():
    from exoctl.safety import FAULT_KINDS, LEVELS

    kinds = _core.sim.FaultInjection.Kind
    assert list(FAULT_KINDS) == [k.name.replace("_", "-") for k in kinds]
    assert all(FAULT_KINDS[k.name.replace("_", "-")][0] == k for k in kinds)
    assert LEVELS == ("running", "degraded", "safe_stop", "emergency_stop")
    assert [_core.SafetyLevel[name].value for name in LEVELS] == [0, 1, 2, 3]
    # The hardware's faults (the device sim's on a hardware file) are the C++ HardwareFault kinds.
    from exoctl.safety.faults import HARDWARE_FAULT_KINDS

    hardware_kinds = _core.device.canopen.HARDWARE_FAULT_KINDS
    assert list(HARDWARE_FAULT_KINDS) == [k.replace("_", "-") for k in hardware_kinds]
    assert scenarios.schema.FAULT["kind"].choices == (*FAULT_KINDS, *HARDWARE_FAULT_KINDS)
    assert sweep.SWEEP_KINDS == tuple(k for k in FAULT_KINDS if k != "bias-drift")


def test_the_robots_safety_model_comes_from_its_mjcf():
    exo = models.load("exo-ul7")
    assert exo.safety.rom_margin_deg == 2.0
    assert exo.safety.short_circuit_damping == (20.0, 20.0, 10.0, 10.0, 2.5, 2.5, 2.5)
    assert exo.safety.holding_brake_torque == tuple(1.5 * t for t in exo.torque_limits)
    assert exo.safety.holding_brake_stiffness == tuple(100.0 * t for t in exo.torque_limits)
    assert exo.safety.holding_brake_delay_s == 0.05
    s = exo_supervisor()
    np.testing.assert_allclose(
        np.asarray(s.params.joint_upper), exo.joint_upper - math.radians(2.0), rtol=0, atol=1e-15
    )
    assert s.params.holding_brake_delay == 0.05
    s = exo_supervisor(rom_margin_deg=10.0)
    np.testing.assert_allclose(
        np.asarray(s.params.joint_lower), exo.joint_lower + math.radians(10.0), rtol=0, atol=1e-15
    )


def _estop_run(monkeypatch=None, brakes=True):
    """The sweep's run with a joint reading lost at 0.3 s (emergency stop), 0.6 s long."""
    from dataclasses import replace

    if not brakes:
        load = models.load
        monkeypatch.setattr(
            models,
            "load",
            lambda name: replace(load(name), safety=models.SafetyModel(rom_margin_deg=2.0)),
        )
    config = sweep.scenario("encoder-nan", 0.3, 0.6)
    result = KINDS["exoul7-admittance"].run(config, lambda f: None)
    return next(iter(result["logs"].values()))


def test_an_emergency_stop_brakes_the_arm_instead_of_dropping_it(monkeypatch):
    log = _estop_run()
    level, t, dq = log["supervisor/level"], log.time, np.abs(log["dq"])
    stop = t[np.argmax(level == 3)]
    assert stop == pytest.approx(0.3, abs=1.5e-3) and level[-1] == 3
    late = t >= stop + sweep.ESTOP_SETTLE_S
    braked = dq[late].max()
    assert braked <= 0.1 * sweep.ESTOP_SPEED_RAD_S  # measured 0.03 rad/s: the brakes hold the arm
    # Without the drives' braking (zero torque, a limp arm) the same stop lets the arm sink
    # (measured 0.90 rad/s in these 0.2 s).
    limp = np.abs(_estop_run(monkeypatch, brakes=False)["dq"])[late].max()
    assert limp > 0.5 * sweep.ESTOP_SPEED_RAD_S and limp > 10 * braked


def test_short_spasm_grid_against_the_transient_rule():
    rows = sweep.spasm_grid(sweep.SHORT_GRID)
    got = {(r["rom_margin_deg"], r["magnitude_nm"], r["duration_s"]): r["rule_met"] for r in rows}
    # Measured (BENCHMARKS.md): a 5 N m spasm never loads a cuff past 30 N, a 30 N m one breaks the
    # rule at either margin and length.
    assert got == {
        (m, magnitude, d): magnitude == 5.0
        for m in (2.0, 10.0)
        for magnitude in (5.0, 30.0)
        for d in (0.1, 1.0)
    }
    for r in rows:
        # The rule from each case's own numbers.
        settled = r["last_above_s"] is None or (
            r["last_above_s"] < r["spasm_end_s"] + sweep.SETTLE_S and r["safe_state_at_settle"]
        )
        braked = (
            r["emergency_stop_s"] is None or r["estop_max_speed_rad_s"] <= sweep.ESTOP_SPEED_RAD_S
        )
        assert r["rule_met"] == (
            r["peak_n"] <= 2 * r["limit_n"]
            and r["time_above_s"] <= 0.1 + 1e-12
            and settled
            and braked
        ), r
        assert r["run_end_s"] >= r["spasm_end_s"] + sweep.SETTLE_S
        if r["magnitude_nm"] == 5.0:
            assert (
                r["peak_n"] < r["limit_n"]
                and r["time_above_s"] == 0.0
                and r["final_level"] == "running"
            )
        else:
            assert r["time_above_s"] > sweep.TRANSIENT_TIME_S  # 178-217 ms measured


def test_a_co_contraction_needs_a_positive_factor():
    from exoctl.errors import ExoctlError

    for factor, refused in ((0.0, True), (1e-9, False)):
        config = sweep.scenario("co-contraction", 0.05, 0.1, f"co-contraction@0.05:{factor}")
        if refused:
            with pytest.raises(
                ExoctlError, match=r"fault 0: the stiffness factor must be > 0, got 0$"
            ):
                kind_of(config).run(config, lambda fraction: None)
        else:
            kind_of(config).run(config, lambda fraction: None)


@pytest.mark.parametrize(
    "setting, message",
    [
        (
            "safety.oscillation_hold_corner_hz=1.5",
            "exoctl: error: safety: oscillation_hold_corner_hz must be in [0, oscillation_low_hz "
            "= 1.5) Hz, got 1.5\n",
        ),
        (
            "safety.oscillation_low_hz=8.0",
            "exoctl: error: safety: the oscillation band needs 0 < oscillation_low_hz < "
            "oscillation_high_hz < the Nyquist frequency 500 Hz, got 8 and 8\n",
        ),
    ],
)
def test_the_supervisors_own_checks_across_fields_are_one_line_and_status_2(
    setting, message, tmp_path, capsys
):
    # Each value is inside its own declared bounds; only the supervisor sees it against another
    # field (these ended in a traceback).
    assert (
        cli.main(["run", "exoul7-admittance", "--set", setting, "--out", str(tmp_path / "r")]) == 2
    )
    assert capsys.readouterr().err == message
    assert not (tmp_path / "r").exists()


def test_a_corner_just_below_the_band_is_taken():
    from exoctl.sim.plant import MINI40_FULL_SCALE

    config = scenarios.load("exoul7-admittance", ["safety.oscillation_hold_corner_hz=1.4999999"])
    robot = models.load(config["scenario"]["robot"])
    actuated = [i for i, j in enumerate(robot.joints) if j.actuated]
    p = safety_params(config, robot, actuated, MINI40_FULL_SCALE)
    assert p.oscillation_hold_corner_hz == 1.4999999
