"""Any robot in a scenario (issue 25 part 2): scenario.robot, what a kind needs of the robot, and
vectors sized by it; seed 000's admittance on an arm that is not the EXO-UL7."""

from pathlib import Path

import pytest

from cli_process import assert_one_line_error, exoctl_in_process
from exoctl import scenarios
from exoctl.errors import ConfigError

CUFF_ARM = Path(scenarios.DATA / "robots" / "cuff-arm.xml").resolve()


def test_a_robot_without_the_kinds_sites_is_refused_naming_them(tmp_path):
    # The L-Exos has the task frame and the handle sensor, not the two arm cuffs' sensors.
    result = exoctl_in_process(
        "run", "exoul7-admittance", "--set", "scenario.robot=l-exos", "--out", str(tmp_path / "r")
    )
    assert_one_line_error(result, "")
    assert result.stderr.strip() == (
        "exoctl: error: scenario.robot: l-exos lacks the sites kind exoul7-admittance needs: "
        "upper_arm_sensor, forearm_sensor"
    )
    assert list(tmp_path.iterdir()) == []


def test_a_robot_with_the_sites_a_kind_needs_loads():
    # The regulation kind needs only the task frame, which the L-Exos has: the next check is the
    # vectors' sizes, by its 5 joints and 4 actuated ones (passing the joints', failing the gains').
    five = "[0.0, 0.3, 0.0, 1.0, 0.0]"
    with pytest.raises(ConfigError) as raised:
        scenarios.load("exoul7-regulation", ["scenario.robot=l-exos", f"task.q_target={five}"])
    assert str(raised.value) == (
        "controller.Kp: expected 4 entries, one per actuated joint of l-exos, got 7"
    )


def test_vectors_are_sized_by_the_robot_one_line_exit_2(tmp_path):
    result = exoctl_in_process(
        "run", "exoul7-regulation", "--set", "scenario.robot=l-exos", "--out", str(tmp_path / "r")
    )
    assert_one_line_error(
        result, "task.q_target: expected 5 entries, one per joint of l-exos, got 7"
    )


def test_an_unreadable_robot_is_one_line(tmp_path):
    result = exoctl_in_process(
        "run",
        "exoul7-admittance",
        "--set",
        f"scenario.robot={tmp_path / 'no-such-arm.xml'}",
        "--out",
        str(tmp_path / "r"),
    )
    assert_one_line_error(result, "exoctl: error: scenario.robot: ")


def test_the_shipped_robot_file_is_named_from_the_scenarios_folder():
    config = scenarios.load("cuff-arm-admittance")
    assert config["scenario"]["robot"] == str(CUFF_ARM)
    # --set names a file from the current folder, made absolute the same way.
    assert scenarios.load("exoul7-admittance")["scenario"]["robot"] == "exo-ul7"


def test_admittance_on_another_arm_follows_the_users_force():
    """Seed 000's PID admittance on the three-cuff test arm: the user reaches 60 mm forward and the
    arm follows, forward (a sign error in the admittance would move it back, against the force);
    with the position hold it stays. The person is strapped to the arm's own cuff bodies."""
    config = scenarios.load(
        "cuff-arm-admittance",
        ["task.targets_mm=[[60.0, 0.0, 0.0]]", "task.move_time_s=1.0", "task.hold_s=0.5"],
    )
    result, metrics = scenarios.evaluate(config)
    moved = {}
    for method, log in result["logs"].items():
        assert (
            "couplings/grip/wrench_on_robot" in log
            and "couplings/upper_cuff/wrench_on_robot" in log
        )
        moved[method] = (log["task/position"][-1] - log["task/position"][0]) * 1000  # mm
    # Measured 2026-12-24 under the paper's premise (plain Eq. 19, no model, the default): +33.8 mm
    # forward with the PID admittance (+33.3 mm with the exact model), of the user's intended
    # 60 mm (the voluntary user's K_m spring is what pushes); the hold 1.3 mm (its cuffs' give).
    # Reversed, the admittance would drive x_d backwards, away from the user's force.
    assert moved["pid-admittance"][0] > 20.0
    assert abs(moved["position-hold"][0]) < 3.0
    assert metrics["faults"] == []


def test_a_gains_file_of_another_robot_is_refused():
    with pytest.raises(ConfigError, match="holds gains for 'exo-ul7', not cuff-arm"):
        scenarios.load(
            "cuff-arm-admittance",
            [f"controller.gains={scenarios.DATA / 'gains' / 'exoul7-admittance.toml'}"],
        )
