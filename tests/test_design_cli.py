"""`exoctl design ...`: JSON output with the numbers, gains files, one-line errors with status 2."""

import json

import pytest

from cli_process import assert_one_line_error, exoctl, exoctl_in_process


def test_admittance_json_toml_and_figures(tmp_path):
    out = tmp_path / "adm.toml"
    r = exoctl(
        "design",
        "admittance",
        "--km",
        "135",
        "--tm",
        "0.5",
        "--xi",
        "0.7",
        "--json",
        "--out",
        str(out),
        "--figures",
        str(tmp_path),
        "--axes",
        "3",
    )
    assert r.returncode == 0, r.stderr
    report = json.loads(r.stdout)
    assert report["B_a"] == pytest.approx(7 / 135, rel=1e-15)
    assert report["D_a"] == pytest.approx(4 / 405, rel=1e-14)
    assert report["M_a"] == pytest.approx(7 / 5400, rel=1e-14)
    assert "phase_margin_deg" in report["frequency"] and report["frequency"]["stable"] in (
        True,
        False,
    )
    from exoctl.design import gains

    table = gains.load(out).get("admittance")
    assert table["B"] == (7 / 135,) * 3
    assert (tmp_path / "admittance_step.png").stat().st_size > 1000
    assert (tmp_path / "admittance_bode.png").stat().st_size > 1000


def test_theorem1_json_keys_and_check(tmp_path):
    out = tmp_path / "pid.toml"
    r = exoctl(
        "design", "theorem1", "--robot", "l-exos", "--samples", "5000", "--json", "--out", str(out)
    )
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    for key in ("lambda_min_Mx", "lambda_max_Mx", "k_g", "k_c", "beta", "sigma", "Kp", "Ki", "Kd"):
        assert key in rep
    assert [c["holds"] for c in rep["conditions"]] == [True] * 4
    checked = exoctl(
        "design",
        "theorem1",
        "--robot",
        "l-exos",
        "--samples",
        "5000",
        "--json",
        "--check",
        str(out),
    )
    assert json.loads(checked.stdout)["check"]["all_hold"] is True


def test_sliding_mode_paper_gains():
    r = exoctl("design", "sliding-mode", "--kd", "10", "--alpha1", "25", "--json")
    assert r.returncode == 0, r.stderr
    conds = {c["name"]: c["holds"] for c in json.loads(r.stdout)["given_conditions"]}
    assert conds["Kd_2sqrt_alpha1"] and conds["alpha2_eta_beta"] and conds["rho_position"]


@pytest.mark.parametrize(
    "args, message",
    [
        (
            ["design", "admittance", "--km", "-1", "--tm", "1", "--xi", "1"],
            "K_m must be a finite number > 0",
        ),
        (
            ["design", "admittance", "--km", "x", "--tm", "1", "--xi", "1"],
            "invalid float value: 'x'",
        ),
        (
            ["design", "admittance", "--km", "1", "--tm", "1", "--xi", "1", "--rule", "cohen-coon"],
            "needs the dead time tau_m",
        ),
        (["design", "theorem1", "--robot", "nope"], "unknown model 'nope'"),
        (["design", "theorem1", "--robot", "l-exos", "--margin", "2"], "empty box"),
        (
            ["design", "theorem1", "--robot", "l-exos", "--lower", "0,0"],
            "box lower must have 4 entries",
        ),
        (["design", "identify", "/nonexistent.csv"], "log '/nonexistent.csv' does not exist"),
        (["design", "sliding-mode", "--alpha1", "a,b"], "--alpha1 must be comma-separated numbers"),
        (["design", "sliding-mode", "--check", "/nonexistent.toml"], "does not exist"),
    ],
)
def test_bad_input_is_one_line_and_status_2(args, message):
    assert_one_line_error(exoctl_in_process(*args), message)


def test_bad_gains_file_is_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[task_pid]\nKp = [1.0]\nKi = [1.0]\nKd = [-1.0]\n")
    r = exoctl_in_process(
        "design", "theorem1", "--robot", "l-exos", "--samples", "100", "--check", str(bad)
    )
    assert r.returncode == 2
    assert (
        r.stderr.strip() == f"exoctl: error: {bad}: task_pid.Kd[0] must be finite and > 0, got -1"
    )


def test_bad_csv_is_one_line(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("time,force\n0,1\n")
    r = exoctl_in_process("design", "identify", str(bad))
    assert r.returncode == 2 and "header must be time,target,position,force" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
