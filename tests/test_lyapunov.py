"""The Lyapunov function of Theorem 1's proof (seed 000, Eqs. 22-23) along logged runs: recomputed
here from log.h5's raw arrays with pinocchio (CRBA, gravity, potential energy, frame Jacobian)
and numpy, and judged non-increasing or not."""

import math
import tomllib

import h5py
import numpy as np
import pinocchio as pin
import pytest

from exoctl import models, scenarios
from exoctl.design import theorem1
from exoctl.scenarios.kinds import common, exoul7_regulation
from pinocchio_task import PinocchioTask

#: The near-continuous loop: 4 kHz control (the physics step), exact encoders, no velocity
#: low-pass. The shipped loop (1 kHz, 8192-count encoders, 50 Hz low-pass) is the other case.
FINE_LOOP = [
    "plant.control_period_s=0.00025",
    "plant.sensors.counts_per_revolution=0",
    "plant.sensors.velocity_cutoff_hz=0",
]
SHORT = ["task.runs=1", "task.duration_s=0.3"]


def _run(tmp_path_factory, name, settings):
    out = tmp_path_factory.mktemp(name) / "run"
    config = scenarios.load("exoul7-regulation", SHORT + settings)
    metrics = scenarios.run(config, out, progress=False)
    return config, metrics, out


@pytest.fixture(scope="module")
def fine_run(tmp_path_factory):
    return _run(tmp_path_factory, "fine", FINE_LOOP)


@pytest.fixture(scope="module")
def shipped_loop_run(tmp_path_factory):
    return _run(tmp_path_factory, "shipped", ['controller.variants=["pid-gravity"]'])


def _independent_V(config, out, variant, alpha, q_desired):
    """Eq. (22) term by term from log.h5's arrays: pinocchio's CRBA, J_1 and hdot^T =
    (I - J_1^+ J_1) b, g(q), the potential energy; numpy for the rest."""
    c = config["controller"]
    Kp, Ki, Kd = (np.array(c[k]) for k in ("Kp", "Ki", "Kd"))
    with h5py.File(out / "log.h5") as f:
        group = f[variant] if variant in f else f  # one logged run: no groups
        q, dq = group["q"][()], group["dq"][()]
        xt, xi = group["controller/task_error"][()], group["controller/integral"][()]
    task = PinocchioTask(c["b"])
    model, data = task.model, task.data

    def at(qk):
        J = task.jacobian(qk)
        Jinv = np.linalg.inv(J)
        return (
            J,
            Jinv.T @ task.inertia(qk) @ Jinv,
            Jinv.T @ pin.computeGeneralizedGravity(model, data, qk),
            pin.computePotentialEnergy(model, data, qk),
        )

    compensated = variant == "pid-gravity"
    _, _, g_d, U_d = at(np.asarray(q_desired))
    if compensated:  # g~ = g - g_hat = 0 and U~ = 0 with the model's own gravity compensation
        g_d, U_d = np.zeros(7), 0.0
    V = np.empty(len(q))
    for k in range(len(q)):
        J, Mx, _, U = at(q[k])
        v = -J @ dq[k]
        x, z = xt[k], xi[k] - g_d
        V[k] = (
            0.5 * v @ Mx @ v
            + 0.5 * x @ (Kp * x)
            + ((U - U_d) if not compensated else 0.0)
            + x @ g_d
            + 0.5 * alpha * z @ (z / Ki)
            + x @ z
            - alpha * x @ Mx @ v
            + 0.5 * alpha * x @ (Kd * x)
        )
    return V, q, xt


def _certified_alpha(config):
    """beta / lambda_M(M_x), beta = sqrt(lambda_m(M_x) lambda_m(K_p) / 3), from the gains file."""
    with open(config["controller"]["gains"], "rb") as f:
        cert = tomllib.load(f)["certificate"]
    kp = min(config["controller"]["Kp"])
    return math.sqrt(cert["lambda_min_Mx"] * kp / 3) / cert["lambda_max_Mx"], cert


@pytest.mark.parametrize("variant", ["pid", "pid-gravity"])
def test_V_recomputed_from_the_log_matches_and_is_non_increasing_in_the_fine_loop(
    fine_run, variant
):
    config, metrics, out = fine_run
    entry = metrics["theorem1"]["lyapunov"][variant]
    alpha, cert = _certified_alpha(config)
    assert entry["alpha"] == pytest.approx(alpha, rel=1e-12)
    sigma = cert["lambda_max_Mx"] / (alpha * cert["k_c"])
    assert entry["sigma"] == pytest.approx(sigma, rel=1e-12)
    V, q, xt = _independent_V(config, out, variant, alpha, entry["q_desired"])
    # x^d's configuration: one Newton step from the last logged q along the last task error.
    J = PinocchioTask(config["controller"]["b"]).jacobian(q[-1])
    assert np.allclose(entry["q_desired"], q[-1] + np.linalg.solve(J, xt[-1]), rtol=0, atol=1e-9)

    (log,) = [run for label, run in scenarios.load_run_logs(out).items() if label == variant]
    series, inside = exoul7_regulation.lyapunov_series(
        models.load("exo-ul7"), config["controller"], entry, log
    )
    assert np.allclose(series["V"], V, rtol=0, atol=1e-9 * np.max(np.abs(V)))
    assert np.allclose(
        sum(series[f"V{i}"] for i in range(1, 5)), V, rtol=0, atol=1e-9 * np.max(np.abs(V))
    )
    # Every sample is inside sigma and the certified box, and V falls at every one of them here.
    box = np.all((q >= cert["lower"]) & (q <= cert["upper"]), axis=1)
    assert inside.all() and box.all() and np.max(np.linalg.norm(xt, axis=1)) < sigma
    assert np.max(np.diff(V)) < 0
    assert entry["non_increasing_inside_sigma"] is True and entry["increases_inside_sigma"] == 0
    assert entry["samples_inside_sigma"] == len(V) == 1200
    assert entry["V0"] == pytest.approx(V[0], rel=1e-9) and entry["max_increase"] == pytest.approx(
        np.max(np.diff(V)), rel=1e-6
    )
    report = (out / "report.html").read_text()
    assert f"{variant}: the Lyapunov function V of Eqs. (22)-(23)" in report
    assert "is non-increasing at every one of the 1200 samples inside sigma" in report
    assert (out / f"lyapunov_{variant}.png").is_file()


def test_V_rises_in_the_shipped_1khz_loop(shipped_loop_run):
    # At 1 kHz with the 50 Hz velocity low-pass, K_d dt / lambda_m(M_x) = 5.79e-3 / 0.00165 = 3.5:
    # the wrist directions chatter at the torque limits and V rises at many samples.
    config, metrics, out = shipped_loop_run
    entry = metrics["theorem1"]["lyapunov"]["pid-gravity"]
    alpha, _ = _certified_alpha(config)
    V, _, _ = _independent_V(config, out, "pid-gravity", alpha, entry["q_desired"])
    rises = np.diff(V) > theorem1.LYAPUNOV_RTOL * np.max(np.abs(V))
    assert entry["non_increasing_inside_sigma"] is False
    assert entry["increases_inside_sigma"] == int(rises.sum()) > 10
    assert entry["max_increase"] == pytest.approx(np.max(np.diff(V)), rel=1e-6)
    assert entry["V_final"] < 0.01 * entry["V0"]  # while it falls over the run
    assert "is NOT non-increasing inside sigma" in (out / "report.html").read_text()
    # `exoctl report DIR` draws the figure again from log.h5, config.toml and metrics.json.
    (out / "lyapunov.png").unlink()
    scenarios.rebuild_report(out)
    assert (out / "lyapunov.png").is_file() and "lyapunov.png" in (out / "report.html").read_text()


def test_injected_energy_in_a_log_is_detected(fine_run):
    """The fine run's log with one velocity sample kicked (0.5 rad/s on every joint at 0.15 s):
    V jumps there, and only there."""
    config, metrics, out = fine_run
    entry = metrics["theorem1"]["lyapunov"]["pid"]
    (log,) = [run for label, run in scenarios.load_run_logs(out).items() if label == "pid"]
    kicked = {
        name: np.array(log[name])
        for name in ("time", "q", "dq", "controller/task_error", "controller/integral")
    }
    k = 600
    kicked["dq"][k] += 0.5
    task = common.exo_task(models.load("exo-ul7"), config["controller"])
    c = config["controller"]
    series = theorem1.lyapunov(
        task, kicked, c["Kp"], c["Ki"], c["Kd"], entry["alpha"], entry["q_desired"], False
    )
    verdict = theorem1.lyapunov_verdict(series["time"], series["V"], np.ones(1200, bool))
    assert (
        verdict["non_increasing_inside_sigma"] is False and verdict["increases_inside_sigma"] == 1
    )
    assert verdict["max_increase_time_s"] == pytest.approx(kicked["time"][k], abs=1e-12)
    # Outside the region the same jump does not count.
    outside = np.ones(1200, bool)
    outside[k] = False
    assert (
        theorem1.lyapunov_verdict(series["time"], series["V"], outside)[
            "non_increasing_inside_sigma"
        ]
        is True
    )


def test_verdict_threshold_just_inside_and_just_outside():
    t = np.arange(6) * 1e-3
    V = np.array([10.0, 8.0, 6.0, 6.0, 4.0, 2.0])
    tolerance = theorem1.LYAPUNOV_RTOL * 10.0
    inside = np.ones(6, bool)
    for bump, expected in ((0.99 * tolerance, True), (1.01 * tolerance, False)):
        W = V.copy()
        W[3] += bump
        verdict = theorem1.lyapunov_verdict(t, W, inside)
        assert verdict["tolerance"] == tolerance
        assert verdict["non_increasing_inside_sigma"] is expected
        assert verdict["max_increase"] == pytest.approx(bump, rel=1e-6)
        assert verdict["max_increase_time_s"] == t[3]
    assert theorem1.lyapunov_verdict(t, V, np.zeros(6, bool))["non_increasing_inside_sigma"] is None
    # One sample inside is no step inside either.
    assert (
        theorem1.lyapunov_verdict(t, V, np.eye(6, dtype=bool)[2])["non_increasing_inside_sigma"]
        is None
    )
