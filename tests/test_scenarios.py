"""Scenarios: validation, `exoctl run` outputs and bad input, shortened runs against targets."""

import json
import shutil

import pytest

from browser import chromium
from cli_process import assert_one_line_error, exoctl_in_process
from exoctl import scenarios
from exoctl.errors import ConfigError
from exoctl.params import make
from exoctl.scenarios.kinds.lexos import SCHEMA as LEXOS_SCHEMA

SHIPPED = [
    "cuff-arm-admittance",
    "exoul7-admittance",
    "exoul7-admittance-feedthrough",
    "exoul7-admittance-matched",
    "exoul7-admittance-offsets",
    "exoul7-admittance-rotation",
    "exoul7-admittance-steady",
    "exoul7-admittance-tuning",
    "exoul7-regulation",
    "lexos-force-position",
    "lexos-reaching",
]


def test_shipped_scenarios_are_listed_and_valid():
    assert sorted(scenarios.list_scenarios()) == SHIPPED
    for name in SHIPPED:
        config = scenarios.load(name)
        assert config["scenario"]["kind"] in (
            "lexos",
            "exoul7-admittance",
            "exoul7-admittance-steady",
            "exoul7-admittance-tuning",
            "exoul7-admittance-matched",
            "exoul7-regulation",
        )
    paper = scenarios.load("lexos-reaching")
    assert paper["task"]["start_mm"] == [225.0, 663.0, 117.0]
    assert paper["task"]["end_mm"] == [188.0, 882.0, 219.0]
    assert (paper["task"]["move_time_s"], paper["task"]["repetitions"]) == (5.0, 10)
    gains = paper["controller"]
    assert (
        gains["Kd"],
        gains["alpha1"],
        gains["alpha2"],
        gains["rho_position"],
        gains["eta"],
        gains["beta"],
    ) == (10.0, 25.0, 4.0, 200.0, 3.1, 0.8)


@pytest.mark.parametrize(
    "override, message",
    [
        ("task.repetitons=2", "task.repetitons: unknown key"),
        ("task.repetitions=2.5", "task.repetitions: expected an integer, got 2.5"),
        ("controller.Kd=-1", "controller.Kd: must be >= 1e-06, got -1"),
        (
            "plant.human.mode=asleep",
            "plant.human.mode: expected one of passive, compliant, voluntary",
        ),
        ("task.start_mm=[1, 2]", "task.start_mm: expected a list of 3 numbers"),
        ("scenario.kind=dance", "scenario.kind: expected one of"),
        ("safety.brake_zone_deg=-1", "safety.brake_zone_deg: must be >= 0, got -1"),
        ("safety.brake_damping_nm_s_rad=-2", "safety.brake_damping_nm_s_rad: must be >= 0, got -2"),
    ],
)
def test_bad_values_name_the_key(override, message):
    with pytest.raises(ConfigError, match=message.replace("[", r"\[").replace("+", r"\+")):
        scenarios.load("lexos-reaching", [override])


def test_unknown_scenario_and_malformed_file(tmp_path):
    with pytest.raises(ConfigError, match="unknown scenario 'lexos-dance'"):
        scenarios.load("lexos-dance")
    bad = tmp_path / "bad.toml"
    bad.write_text("[scenario\nkind = 1")
    with pytest.raises(ConfigError, match="malformed TOML"):
        scenarios.load(str(bad))


@pytest.mark.parametrize(
    "args, message",
    [
        (["run", "nope"], "unknown scenario 'nope'"),
        (["run", "lexos-reaching", "--set", "task.nope=1"], "task.nope: unknown key"),
        (["run", "lexos-reaching", "--set", "novalue"], "expected KEY=VALUE"),
        (["run", "lexos-reaching", "--out", "/nonexistent/dir/run"], "does not exist"),
        (["report", "/tmp"], "not a run folder"),
        (
            ["run", "exoul7-admittance", "--set", "plant.human.mode=passive"],
            "needs a voluntary human",
        ),
        (
            ["run", "lexos-reaching", "--set", "controller.velocity_observer_hz=600"],
            "controller.velocity_observer_hz: must be below "
            "1 / (2 pi control_period_s) = 530.5 Hz, got 600",
        ),
        (
            ["run", "lexos-reaching", "--set", "controller.engage=approach"],
            'controller.engage: "approach" brings the handle onto the surface of force control',
        ),
    ],
)
def test_bad_input_is_one_line_status_2_and_overwrites_nothing(tmp_path, args, message):
    keep = tmp_path / "run"
    keep.mkdir()
    (keep / "metrics.json").write_text("previous")
    result = (
        exoctl_in_process(*args)
        if "--out" in args or args[0] == "report"
        else exoctl_in_process(*args, "--out", str(keep))
    )
    assert_one_line_error(result, message)
    assert (keep / "metrics.json").read_text() == "previous"
    assert sorted(p.name for p in keep.iterdir()) == ["metrics.json"]


def run_scenario(tmp_path, name, *overrides):
    out = tmp_path / name
    args = ["run", name, "--out", str(out), "--quiet"]
    for o in overrides:
        args += ["--set", o]
    result = exoctl_in_process(*args)
    assert result.returncode == 0, result.stderr
    assert {"config.toml", "log.h5", "metrics.json", "report.html"} <= {
        p.name for p in out.iterdir()
    }
    assert not list(tmp_path.glob(f".{name}.*"))  # the temporary folder was moved into place

    def strict(constant):
        raise AssertionError(f"metrics.json holds {constant}, not valid JSON")

    return out, json.loads((out / "metrics.json").read_text(), parse_constant=strict)


def _assert_peak_times(out, m, start_s):
    """The peaks and their task times against the log: |f| of the coupling's wrench."""
    import h5py
    import numpy as np

    with h5py.File(out / "log.h5") as f:
        user = np.linalg.norm(np.asarray(f["couplings/handle/wrench_on_robot"])[:, :3], axis=1)
        task_time = np.asarray(f["time"]).ravel() - start_s
    for key, sel in (
        ("user_force_max_with_startup", task_time > -np.inf),
        ("user_force_max", task_time >= 2.0 - 1e-9),
    ):
        k = np.argmax(np.where(sel, user, -1.0))
        assert m[f"{key}_n"] == pytest.approx(user[k], rel=1e-12)
        assert m[f"{key}_time_s"] == pytest.approx(task_time[k], abs=1e-6)


def test_lexos_reaching_short(tmp_path):
    # One move: the 1 s hold and the first 5 s move of the paper's reaching (the round trip's
    # second move, 11 s in all, added 1.0 CPU s and no peak: the user force peaks in this one).
    out, m = run_scenario(tmp_path, "lexos-reaching", "task.repetitions=1")
    for key in (
        "duration_s",
        "control_period_s",
        "wall_time_s",
        "realtime_factor",
        "position_rmse_m",
        "position_max_error_m",
        "interaction_force_max_n",
        "user_force_max_n",
    ):
        assert key in m
    assert m["control_period_s"] == 0.0003
    assert m["duration_s"] == pytest.approx(6.0, abs=1e-3)
    # No model at all: the arm sags at t0 until the sign integral carries gravity; these 6 s
    # gave 5.87 mm RMS after the 2 s settling (a measured value, pinned: 3.9 mm over the round
    # trip's 11 s, 1.68 mm over the full 61 s run), 0.18 mm with the model's g(q0). A sign error in
    # the differentiator or the law diverges: the applied torque negated (every motor's gear -1 in
    # a copy of the model) gave 0.499 m and safe stops.
    assert 0.005 < m["position_rmse_m"] < 0.007
    # The paper's peak user force without force control (Sec. VI-A), 3.75 N, after the 2 s
    # settling: 3.50 N here. Over the whole run it is not met: the model-free start's sag puts
    # 11.86 N on the user's hand at 0.08 s (the gap, 8.1 N, issue 26).
    assert 3.0 < m["user_force_max_n"] < 3.75 and m["user_force_max_time_s"] >= 2.0
    assert 11.0 < m["user_force_max_with_startup_n"] < 13.0
    assert 0.0 <= m["user_force_max_with_startup_time_s"] < 0.2
    assert m["user_force_max_from_engage_n"] == m["user_force_max_with_startup_n"]
    _assert_peak_times(out, m, start_s=0.0)
    assert m["uses_plant_model"] is False and m["plant_model_uses"] == []


@pytest.fixture(scope="module")
def lexos_force_position_short(tmp_path_factory):
    """One run for the tests below: the costliest of this file's runs, made once."""
    return run_scenario(
        tmp_path_factory.mktemp("run"), "lexos-force-position", "task.repetitions=1"
    )


def test_lexos_force_position_short(lexos_force_position_short):
    # The default, no dynamic model anywhere: Levant's differentiator for the velocity, and the
    # start above the surface, set on it by the law position-only, engaged from the measured
    # applied torque (4.5 s before the task). These 6 s of task (one move) gave force RMS 0.0430 N
    # and position RMS 0.062 mm (11 s: 0.0424 N, 0.079 mm); a sign error in the differentiator, the
    # law or the engaged hold loses the surface: with the applied torque negated (every motor's
    # gear -1) 3.23 N and an emergency stop, with the plane's normal negated in the law's set-up
    # 0.80 N. It runs clean under the supervisor.
    out, m = lexos_force_position_short
    assert m["faults"] == [] and m["supervisor_final_level"] == {"run": "running"}
    assert m["start_s"] == pytest.approx(4.5, abs=1e-9)
    assert m["duration_s"] == pytest.approx(4.5 + 6.0, abs=1e-3)
    assert 0.035 < m["force_rmse_n"] < 0.050 and m["force_max_error_n"] >= m["force_rmse_n"]
    assert m["position_rmse_m"] < 0.0002
    assert m["constraint_max_m"] <= 0.001
    assert m["uses_plant_model"] is False and m["plant_model_uses"] == []
    # The paper's 3.75 N holds from the task's engagement on (first 2 s included: 3.47 N here);
    # the cost of the model-free start is in the 4.5 s before it: the user's hand takes the sag of
    # its first 0.2 s (12.6 N at -4.31 s, 8.9 N over the paper's bound).
    assert m["user_force_max_n"] < 3.75 and m["user_force_max_from_engage_n"] < 3.75
    assert 8.0 < m["user_force_max_with_startup_n"] < 16.0
    assert -4.5 <= m["user_force_max_with_startup_time_s"] < -4.2
    _assert_peak_times(out, m, start_s=4.5)
    # Theorem 3.1's regime on S_qF: within 1 / mu with its 0.1 s mean rate within the force target
    # from 0.05 s on (these 6 s: 0.0522 s, |S_qF| <= 0.017 N s after it, not 0: the force
    # integrals carry the normal load).
    regime = m["force_sliding_regime"]
    assert regime["surface_band_n_s"] == pytest.approx(1 / 30) and regime["rate_band_n"] == 0.05
    assert 0.0 < regime["time_s"] < 0.2
    assert 0.005 < regime["surface_max_n_s"] < 1 / 30 and regime["rate_max_n"] <= 0.05
    report = (out / "report.html").read_text()
    assert "force_rmse_n" in report and "against the target 0.05: met" in report
    assert (
        "Joint velocity here: Levant&#x27;s differentiator of the encoder positions (no model)"
        in report
    )
    assert "The controller uses no dynamic model of the robot." in report
    assert "The start (no model): the handle starts 30 mm above the surface" in report


def test_lexos_force_position_short_with_the_model_observer_and_the_model_gravity_start(tmp_path):
    # The model-based options, labelled as such: the observer on the plant's own model and the
    # start on the surface holding g(q0). 0.0294 N over these 6 s (0.0296 N over 11 s; the applied
    # torque negated: 2.91 N); no start before the task.
    out, m = run_scenario(
        tmp_path,
        "lexos-force-position",
        "task.repetitions=1",
        "controller.velocity_estimate=model-observer",
        "controller.engage=model-gravity",
    )
    assert m["faults"] == [] and 0 < m["force_rmse_n"] <= 0.035 and m["position_rmse_m"] < 0.0001
    assert "start_s" not in m and m["duration_s"] == pytest.approx(6.0, abs=1e-3)
    assert m["uses_plant_model"] is True
    assert m["plant_model_uses"] == [
        "model-based velocity observer (pinocchio ABA on the plant's model)",
        "g(q0) from the plant's model for the bumpless start (engage)",
    ]


def test_exoul7_regulation_short(tmp_path):
    # The hand-chosen gains (the shipped scenario runs certified ones: tests/test_theorem1.py).
    out, m = run_scenario(
        tmp_path, "exoul7-regulation", 'controller.gains=""', "task.runs=3", "task.duration_s=3.0"
    )
    assert m["all_converged"] == {"pid": True, "pid-gravity": True}
    assert m["uses_plant_model"] is True
    assert max(m["final_error_max_m"].values()) < 1e-3
    # They are not certified anywhere: Ki = 2000 fails Eq. (21) at q_target itself.
    t1 = m["theorem1"]
    assert t1["certified"] is False and t1["gains_file"] is None and t1["margin"] < 0
    assert {c["name"]: c["holds"] for c in t1["conditions"]}["Ki"] is False
    assert t1["region"]["radius_rad"] == 0.0
    assert "NOT certified" in (out / "report.html").read_text()
    # No certified region, so no sample is inside the proof's sigma: V is not judged.
    verdicts = {v: e["non_increasing_inside_sigma"] for v, e in t1["lyapunov"].items()}
    assert verdicts == {"pid": None, "pid-gravity": None}
    assert (
        "cannot be judged: no logged sample lies inside sigma" in (out / "report.html").read_text()
    )


def test_exoul7_regulation_joint_box_starts_and_the_paper_law():
    # Starts across the certified box (run k of N at (k+1)/N x start_radius_rad, max norm) and
    # Eq. (19) as printed: no anti-windup unless asked for. A sign error in the law makes |xt|
    # grow; here it falls to below a fifth in 0.5 s.
    config = scenarios.load(
        "exoul7-regulation",
        [
            "task.start=joint-box",
            "task.start_radius_rad=0.1",
            "task.runs=2",
            "task.duration_s=0.5",
            'controller.variants=["pid-gravity"]',
        ],
    )
    _, m = scenarios.evaluate(config)
    assert m["anti_windup"] is False and config["controller"]["anti_windup"] is False
    runs = m["per_run"]["pid-gravity"]["runs"]
    assert [r["start_offset_rad"] for r in runs] == pytest.approx([0.05, 0.1], abs=1e-12)
    for r in runs:
        assert r["final_task_error"] < 0.2 * r["initial_task_error"]
        assert r["lyapunov"]["non_increasing_inside_sigma"] is not None


def test_exoul7_admittance_short_and_report_rebuild(tmp_path):
    out, m = run_scenario(
        tmp_path,
        "exoul7-admittance",
        "task.targets_mm=[[60.0, 30.0, 40.0]]",
        "task.move_time_s=1.0",
        "task.hold_s=0.5",
    )
    assert set(m["interaction_force_rms_n"]) == {
        "pid-admittance",
        "impedance-filter",
        "position-hold",
    }
    # The oscillation monitor is on in this scenario: no method trips it (issue 29).
    assert m["faults"] == []
    assert set(m["supervisor_final_level"].values()) == {"running"}
    (out / "report.html").unlink()
    result = exoctl_in_process("report", str(out))
    assert result.returncode == 0, result.stderr
    assert (out / "report.html").is_file()
    compare = exoctl_in_process("compare", str(out), str(out))
    assert compare.returncode == 0 and "realtime_factor" in compare.stdout


@pytest.mark.skipif(shutil.which("chromium") is None, reason="chromium is installed by make test")
def test_report_renders_in_headless_chromium(tmp_path, lexos_force_position_short):
    out, _ = lexos_force_position_short
    figures = len(list(out.glob("*.png")))
    result = chromium(
        tmp_path / "profile",
        "--virtual-time-budget=5000",
        "--dump-dom",
        (out / "report.html").as_uri(),
    )
    assert f"figures decoded: {figures}/{figures}" in result.stdout, result.stderr[-2000:]
    assert figures >= 4


def test_settle_time_longer_than_the_run_is_one_line(tmp_path):
    result = exoctl_in_process(
        "run",
        "lexos-reaching",
        "--out",
        str(tmp_path / "r"),
        "--set",
        "task.repetitions=1",
        "--set",
        "task.move_time_s=1",
        "--set",
        "task.hold_s=0",
    )
    assert_one_line_error(result, "task.settle_s")
    assert not (tmp_path / "r").exists()


def test_an_initial_offset_off_the_plane_is_refused_in_one_line(tmp_path):
    result = exoctl_in_process(
        "run",
        "lexos-force-position",
        "--out",
        str(tmp_path / "r"),
        "--set",
        "task.initial_offset_mm=[0.0, 0.0, 5.0]",
    )
    assert_one_line_error(result, "task.initial_offset_mm")
    assert "along its normal" in result.stderr
    assert not (tmp_path / "r").exists()


def test_an_initial_offset_in_the_plane_converges(tmp_path):
    # 10 mm behind X(t0) along the reaching line (in the plane); the time-base generator's t_b
    # is 1 s. The differentiator at the scenario's L = 1 rad/s^2 does not follow this start (a safe
    # stop at 4.7-5.1 s); L = 3 does.
    out, m = run_scenario(
        tmp_path,
        "lexos-force-position",
        "task.repetitions=1",
        "task.initial_offset_mm=[1.52, -8.97, -4.18]",
        "controller.differentiator_lipschitz=3",
    )
    assert m["faults"] == []
    assert m["position_convergence_time_s"] is not None and m["position_convergence_time_s"] <= 1.0
    assert (
        m["position_rmse_m"] <= 0.0005
    )  # after the 2 s settling: as small as from a start on the path


def test_the_sliding_mode_controller_uses_the_observed_velocity():
    # Re-running the observer on what the log says the controller read (encoder positions, the
    # handle force, the torque the actuators applied) gives the velocity it used, sample for
    # sample. The 0.5 s reach is fast enough for the supervisor to limit the torque rate.
    import numpy as np

    from exoctl import _core, models
    from exoctl.scenarios.kinds import lexos

    config = scenarios.load(
        "lexos-force-position",
        [
            "task.repetitions=1",
            "task.move_time_s=0.5",
            "task.hold_s=0",
            "task.settle_s=0.1",
            "controller.velocity_estimate=model-observer",
        ],
    )
    log = lexos.run_lexos(config, lambda fraction: None)["logs"]["run"]
    observer = _core.VelocityObserver(
        str(models.load("l-exos").mjcf_path),
        make(
            _core.VelocityObserverParams,
            dt=3e-4,
            bandwidth_hz=config["controller"]["velocity_observer_hz"],
            force_frame="handle_sensor",
        ),
    )
    state = _core.VelocityObserverState(observer)
    q, force = log["q_measured"], log["sensors/handle_sensor/wrench_measured"][:, :3]
    tau = np.zeros_like(q)
    tau[:, :4] = log["tau_applied"]
    assert np.abs(log["supervisor/tau_controller"] - log["tau_command"]).max() > 1.0
    observer.reset(q[0], state)
    used = []
    for k in range(len(q)):
        if k > 0:  # the log's tau_applied[k] is the actuator force over the period before sample k
            observer.predict(tau[k], force[k - 1], state)
        observer.correct(q[k], state)
        used.append(state.v[:4])
    np.testing.assert_allclose(log["controller/dq"], np.array(used), rtol=0, atol=1e-12)
    assert (
        np.abs(log["controller/dq"] - log["dq_measured"][:, :4]).max() > 1e-3
    )  # not the filtered one


def test_the_sliding_mode_controller_uses_the_differentiated_velocity():
    # Levant's differentiator re-run in numpy (test_controllers.numpy_levant, from the papers) on
    # the encoder positions the log says the controller read gives the velocity it used, sample
    # for sample: the default path's velocity comes from the encoders alone.
    import numpy as np

    from exoctl import _core
    from exoctl.scenarios.kinds import lexos
    from test_controllers import numpy_levant

    config = scenarios.load(
        "lexos-force-position",
        ["task.repetitions=1", "task.move_time_s=0.5", "task.hold_s=0", "task.settle_s=0.1"],
    )
    log = lexos.run_lexos(config, lambda fraction: None)["logs"]["run"]
    c = config["controller"]
    z = numpy_levant(
        log["q_measured"],
        3e-4,
        c["differentiator_order"],
        c["differentiator_lipschitz"],
        _core.LevantDifferentiator.lambdas,
    )
    np.testing.assert_allclose(log["controller/dq"], z[:, :4, 1], rtol=0, atol=1e-9)
    assert (
        np.abs(log["controller/dq"] - log["dq_measured"][:, :4]).max() > 1e-3
    )  # not the filtered one


@pytest.mark.parametrize("choice", LEXOS_SCHEMA["controller"]["velocity_estimate"].choices)
def test_every_lexos_velocity_estimate_builds_its_controller(choice):
    # Each choice the schema offers reaches the C++ factory under its own name ("encoder-filter"
    # once ended in a traceback: the factory knew it as "measured").
    from exoctl.scenarios.kinds import kind_of

    # A short task: the path's IK is the runner's cost before it builds the controller.
    config = scenarios.load(
        "lexos-force-position",
        [f"controller.velocity_estimate={choice}", "task.repetitions=1", "task.settle_s=0.1"],
    )
    built = []

    def grab(config, label, plant, controller, duration, progress):
        built.append(controller)
        return None, []

    kind_of(config).run(config, lambda fraction: None, execute=grab)
    assert built[0].setup.velocity_estimate == choice
