"""The command line: output, and one clear line with exit status 2 on bad input."""

import pytest

from cli_process import assert_one_line_error, exoctl, exoctl_in_process


def test_models_lists_shipped():
    result = exoctl("models")
    assert result.returncode == 0
    names = [line.split()[0] for line in result.stdout.splitlines()]
    assert names == ["exo-ul7", "l-exos"]


def test_models_show():
    result = exoctl("models", "show", "l-exos")
    assert result.returncode == 0
    assert "total moving mass 11.000 kg, 5 joints (4 actuated, 1 passive)" in result.stdout
    assert "q5                   passive" in result.stdout
    assert "handle_sensor        3-axis force on body handle" in result.stdout


def test_human_arm_to_file(tmp_path):
    out = tmp_path / "arm.xml"
    result = exoctl(
        "models", "human-arm", "--height", "1.6", "--mass", "60", "--sex", "female", "-o", str(out)
    )
    assert result.returncode == 0, result.stderr
    shown = exoctl("models", "show", str(out))
    assert shown.returncode == 0
    assert f"total moving mass {(0.0255 + 0.0138 + 0.0056) * 60:.3f} kg" in shown.stdout


@pytest.mark.parametrize(
    "args, message",
    [
        (["models", "show", "nope"], "unknown model 'nope'"),
        (["models", "human-arm", "--height", "9", "--mass", "70"], "height_m must be a number"),
        (
            ["models", "human-arm", "--height", "1.7", "--mass", "70", "-o", "/nonexistent/a.xml"],
            "folder '/nonexistent' does not exist",
        ),
    ],
)
def test_bad_input_is_one_line_and_status_2(args, message):
    assert_one_line_error(exoctl_in_process(*args), message)


def test_existing_file_survives_a_failed_write(tmp_path):
    out = tmp_path / "arm.xml"
    out.write_text("keep me")
    assert_one_line_error(
        exoctl("models", "human-arm", "--height", "1.7", "--mass", "-3", "-o", str(out)),
        "mass_kg must be a number in [10, 300], got -3.0",
    )
    assert out.read_text() == "keep me"


def test_bench_reports_every_stage_as_json():
    import json

    result = exoctl("bench", "--steps", "2000", "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert set(report["cpp"]) == {
        "pipeline",
        "kinematics",
        "fusion",
        "admittance",
        "task_pid",
        "saturation",
        "pipeline_gravity_compensated",
        "impedance_filter",
        "sliding_mode_4dof",
        "velocity_observer_5dof",
    }
    for section in ("cpp", "python", "numpy"):
        for s in report[section].values():
            # The numpy step, ~100x the C++ one, runs a tenth of the steps.
            assert s["steps"] == (200 if section == "numpy" else 2000)
            assert 0 < s["median_us"] <= s["p99_us"] <= s["p99_9_us"]
            assert 0 < s["block_median_min_us"] <= s["block_median_max_us"] <= s["p99_9_us"]
    assert report["speedup_cpp_over_numpy"] == pytest.approx(
        report["numpy"]["pipeline"]["median_us"] / report["cpp"]["pipeline"]["median_us"]
    )


@pytest.mark.parametrize(
    "args, message",
    [
        (["--steps", "10"], "--steps must be at least 1000"),
        (["--cpu", "99"], "--cpu must be one of"),
    ],
)
def test_bench_bad_arguments(args, message):
    result = exoctl("bench", *args)
    assert result.returncode == 2 and message in result.stderr
