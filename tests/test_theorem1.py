"""Theorem 1 (seed 000, Eq. 21) in use: one augmented task for the controller and the certifier,
region certificates against a plain pinocchio sampling, gains files named by a scenario."""

import itertools
import math
import re

import numpy as np
import pinocchio as pin
import pytest

from cli_process import assert_one_line_error, exoctl, exoctl_in_process
from exoctl import _core, models, scenarios
from exoctl.design import gains, theorem1
from exoctl.errors import ConfigError
from exoctl.scenarios.kinds import common, exoul7_regulation
from pinocchio_task import PinocchioTask

Q_TARGET = np.array([0.3, 0.4, 0.0, 1.2, 0.0, 0.0, 0.0])


def _controller_jacobian(config, q):
    """J = [J_1; hdot^T] that the scenario's pipeline computes at q (one control step)."""
    robot = models.load("exo-ul7")
    params = common.exo_pipeline_params(robot, config["controller"], config, "position-hold")
    pipeline = _core.TaskSpacePipeline(str(robot.mjcf_path), params)
    state, output = _core.TaskSpacePipelineState(pipeline), _core.TaskSpacePipelineOutput(pipeline)
    pipeline.reset(q, state)
    pipeline.update(q, np.zeros(7), np.zeros((3, 3)), np.zeros((3, 3)), state, output)
    return np.array(output.controller.augmentation.jacobian)


@pytest.mark.parametrize("b", [None, "0.3,0,-0.2,0.5,0,0.1,1"])
def test_controller_and_certifier_run_one_augmented_task(b):
    config = scenarios.load("exoul7-regulation", [f"controller.b=[{b}]"] if b else [])
    robot = models.load("exo-ul7")
    q = Q_TARGET + np.array([0.05, -0.1, 0.2, 0.1, -0.3, 0.2, 0.1])
    certifier_J, _, _ = common.exo_task(robot, config["controller"]).certifier().task_quantities(q)
    assert np.allclose(_controller_jacobian(config, q), certifier_J, rtol=0, atol=1e-12)
    # Independently: J_1 of the frame and hdot = (I - J_1^+ J_1) b with the scenario's b.
    model = robot.pinocchio_model()
    data = model.createData()
    frame = model.getFrameId("end_effector")
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    J1 = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)
    b_vector = np.array(config["controller"]["b"])
    hdot = (np.eye(7) - np.linalg.pinv(J1) @ J1) @ b_vector
    assert np.allclose(certifier_J, np.vstack([J1, hdot]), atol=1e-9)


def _pinocchio_constants(q_rows, b):
    """lambda_m, lambda_M of M_x = J^-T M J^-1 and k_g = |d(J^-T g)/dq J^-1|_2 (central
    differences) at each configuration, with J = [J_1; hdot^T]: pinocchio only."""
    task = PinocchioTask(b)

    def gx(q):
        return np.linalg.solve(
            task.jacobian(q).T, pin.computeGeneralizedGravity(task.model, task.data, q)
        )

    out = []
    for q in q_rows:
        Ji = np.linalg.inv(task.jacobian(q))
        M = task.inertia(q)
        eig = np.linalg.eigvalsh(Ji.T @ M @ Ji)
        h = 1e-6
        D = np.column_stack([(gx(q + h * d) - gx(q - h * d)) / (2 * h) for d in Ji.T])
        out.append((eig[0], eig[-1], np.linalg.norm(D, 2)))
    return np.array(out)


def test_augmented_row_of_e7_vanishes_at_the_regulation_pose():
    # J_1's null vector at q_target has no wrist_deviation component, so hdot = (I - J_1^+ J_1) e_7
    # is 0 there: the scenarios' default b makes J singular at their own working pose.
    robot = models.load("exo-ul7")
    task = theorem1.make_task(robot, center=Q_TARGET)
    assert abs(task.b[6]) < 1e-12 and np.linalg.norm(task.b) == pytest.approx(1.0)
    J, _, _ = theorem1.make_task(robot, b=np.eye(7)[6]).certifier().task_quantities(Q_TARGET)
    assert np.linalg.norm(J[6]) < 1e-12


def test_region_certificate_against_pinocchio_sampling():
    robot = models.load("exo-ul7")
    task = theorem1.make_task(robot, center=Q_TARGET)  # b: J_1's null vector at the working pose
    radius = 0.1
    ws = theorem1.box_around(robot, task, Q_TARGET, radius, singularity_fraction=0.0)
    assert np.allclose(ws.lower, Q_TARGET - radius) and np.allclose(ws.upper, Q_TARGET + radius)
    est = theorem1.estimate(task, ws, samples=4000, seed=3, max_evaluations=200)
    # The same box sampled here: its 128 corners and 200 uniform points.
    corners = np.array(list(itertools.product(*zip(ws.lower, ws.upper, strict=True))))
    rng = np.random.default_rng(11)
    q = np.vstack([corners, ws.lower + (ws.upper - ws.lower) * rng.random((200, 7))])
    truth = _pinocchio_constants(q, task.b)
    lam_min, lam_max, k_g = truth[:, 0].min(), truth[:, 1].max(), truth[:, 2].max()
    r = est.refined
    # Sound: no configuration of the box is more extreme than the certificate (to FD error) ...
    assert r["lambda_min_Mx"] <= lam_min * (1 + 1e-6)
    assert r["lambda_max_Mx"] >= lam_max * (1 - 1e-6)
    assert r["k_g"] >= k_g * (1 - 1e-4)
    # ... and tight: within 10 % of what the plain sampling meets.
    assert r["lambda_min_Mx"] >= 0.9 * lam_min
    assert r["lambda_max_Mx"] <= 1.1 * lam_max
    assert r["k_g"] <= 1.1 * k_g
    # The design values carry the 10 % safety margin; Eq. (21) on them, from the pinocchio numbers:
    # gains at Ki's bound pass, 1 % above it fail (Kp, Kd with room).
    design = {"lambda_min_Mx": lam_min / 1.1, "lambda_max_Mx": lam_max * 1.1, "k_g": k_g * 1.1}
    kp = 3 * design["k_g"]
    beta = math.sqrt(design["lambda_min_Mx"] * kp / 3)
    ki_bound = beta * kp / design["lambda_max_Mx"]
    for scale, holds in ((1.0, True), (1.01, False)):
        conds = theorem1.conditions(
            design, [kp] * 7, [scale * ki_bound] * 7, [2 * (beta + design["lambda_max_Mx"])] * 7
        )
        assert {c["name"]: c["holds"] for c in conds}["Ki"] is holds


def test_largest_region_of_gains_certified_on_a_smaller_box():
    robot = models.load("exo-ul7")
    task = theorem1.make_task(robot, center=Q_TARGET)
    design = theorem1.estimate(
        task,
        theorem1.box_around(robot, task, Q_TARGET, 0.05),
        samples=4000,
        seed=0,
        max_evaluations=150,
    ).design
    proposed = theorem1.propose(design, 7)
    region = theorem1.largest_region(
        robot, task, Q_TARGET, proposed, radius_max=0.8, tolerance=0.01
    )
    # Certified on +- 0.05 rad (the same sampling), not on the whole +- 0.8 rad box.
    assert 0.05 - 0.01 <= region["radius"] < 0.8
    assert all(c["holds"] for c in region["conditions"])
    # Gains that fail Eq. (21) at the working pose itself have no region.
    bad = dict(proposed, Ki=[100 * v for v in proposed["Ki"]])
    none = theorem1.largest_region(robot, task, Q_TARGET, bad, radius_max=0.8, tolerance=0.05)
    assert none["radius"] == 0.0 and none["reason"] == "Ki, alpha fails at the working pose itself"


def test_design_writes_a_certificate_that_a_scenario_runs(tmp_path):
    out = tmp_path / "certified.toml"
    result = exoctl(
        "design",
        "theorem1",
        "--robot",
        "exo-ul7",
        "--around",
        ",".join(map(str, Q_TARGET)),
        "--radius",
        "0.1",
        "--samples",
        "3000",
        "-o",
        str(out),
    )
    assert result.returncode == 0, result.stderr
    written = gains.load(out)
    cert = written.get("certificate")
    assert np.allclose(cert["lower"], Q_TARGET - 0.1) and np.allclose(cert["upper"], Q_TARGET + 0.1)
    b = np.array(written.get("task_pid")["b"])
    assert np.allclose(b, theorem1.make_task(models.load("exo-ul7"), center=Q_TARGET).b, atol=1e-12)
    config = scenarios.load(
        "exoul7-regulation",
        [
            f'controller.gains="{out}"',
            "task.runs=1",
            "task.duration_s=0.3",
            'controller.variants=["pid-gravity"]',
        ],
    )
    assert config["controller"]["Kp"] == list(written.get("task_pid")["Kp"])
    t1 = scenarios.run(config, tmp_path / "run", progress=False)["theorem1"]
    assert t1["gains_file"] == str(out)
    assert t1["region"]["lower"] == list(cert["lower"])
    # The visited configurations, recomputed with pinocchio from the logged q.
    (log,) = scenarios.load_run_logs(tmp_path / "run").values()
    q = np.asarray(log["q"])[:: exoul7_regulation.THEOREM1_LOG_STRIDE]
    truth = _pinocchio_constants(q, b)
    assert t1["visited"]["lambda_min_Mx"] == pytest.approx(truth[:, 0].min(), rel=1e-9)
    assert t1["visited"]["lambda_max_Mx"] == pytest.approx(truth[:, 1].max(), rel=1e-9)
    assert t1["visited"]["k_g"] == pytest.approx(truth[:, 2].max(), rel=1e-5)
    inside = bool(np.all(q >= np.array(cert["lower"])) and np.all(q <= np.array(cert["upper"])))
    assert t1["certificate"]["visited_inside_region"] is inside
    assert t1["certified"] is (
        inside
        and all(c["holds"] for c in t1["conditions"])
        and all(c["holds"] for c in t1["certificate"]["conditions"])
    )


@pytest.mark.parametrize(
    "content, message",
    [
        (None, "does not exist"),
        ("Kp = [", "not valid TOML"),
        ("[task_pid]\nKp = [1.0]\nKi = [1.0]\nKd = [1.0]\n", "task_pid.Kp has 1 entries"),
        ("[admittance]\nB = [1.0]\nD = [1.0]\nM = [1.0]\n", "no [task_pid]"),
    ],
)
def test_scenario_gains_file_bad_input(tmp_path, content, message):
    path = tmp_path / "gains.toml"
    if content is not None:
        path.write_text(content)
    with pytest.raises(ConfigError, match=f"controller.gains: .*{re.escape(message)}"):
        scenarios.load("exoul7-regulation", [f'controller.gains="{path}"'])


def test_run_with_a_missing_gains_file_is_one_line_and_writes_nothing(tmp_path):
    path, message = tmp_path / "gains.toml", "does not exist"
    assert_one_line_error(
        exoctl(
            "run",
            "exoul7-regulation",
            "--set",
            f'controller.gains="{path}"',
            "--out",
            str(tmp_path / "run"),
        ),
        message,
    )
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize(
    "args, message",
    [
        (["--around", "0.3,0.4", "--radius", "0.2"], "working pose must have 7 entries"),
        (["--around", "0.3,0.4,0,1.2,0,0,0"], "--around and --radius go together"),
        (
            ["--around", "0.3,0.4,0,1.2,0,0,0", "--radius", "-1"],
            "region radius must be a finite number > 0",
        ),
    ],
)
def test_design_region_bad_input(args, message):
    assert_one_line_error(
        exoctl_in_process("design", "theorem1", "--robot", "exo-ul7", *args), message
    )
