"""exoctl.design: Eq. 16 by hand, gains files, identification, Theorem 1 certifier (closed-form
2-link arm, shipped robots), regulation in MuJoCo with certified gains, Remark 4.2."""

import math

import numpy as np
import pytest

from exoctl import models
from exoctl.design import admittance, gains, identify, sliding_mode, theorem1
from exoctl.errors import ConfigError

# ----------------------------------------------------------------------------- admittance


def test_eq16_by_hand():
    g = admittance.tune(admittance.HumanImpedance(K_m=135.0, T_m=0.5, xi_m=0.7))
    # K_c = 20 * 0.7 * 0.5 / 135 = 7/135; T_i = 15 * 0.7 * 0.5 = 5.25; T_d = 0.25 / 10 = 0.025
    assert g.K_c == pytest.approx(7 / 135, rel=1e-15)
    assert g.T_i == pytest.approx(5.25, rel=1e-15)
    assert g.T_d == pytest.approx(0.025, rel=1e-15)
    assert g.B_a == pytest.approx(7 / 135, rel=1e-15)
    assert g.D_a == pytest.approx(7 / 135 / 5.25, rel=1e-15)  # = 4/405
    assert g.D_a == pytest.approx(4 / 405, rel=1e-14)
    assert g.M_a == pytest.approx(0.025 * 7 / 135, rel=1e-15)  # = 7/5400


def test_process_control_rules_by_hand():
    human = admittance.HumanImpedance(K_m=100.0, T_m=0.4, xi_m=0.5, tau_m=0.05)
    zn = admittance.tune(human, "ziegler-nichols")
    # a = 1.2: K_c = 1.2 * 0.4 / (100 * 0.05) = 0.096, T_i = 0.1, T_d = 0.025
    assert (zn.K_c, zn.T_i, zn.T_d) == pytest.approx((0.096, 0.1, 0.025), rel=1e-14)
    cc = admittance.tune(human, "cohen-coon")
    # K_c = 0.4/5 (4/3 + 0.05/1.6) = 0.08 * 1.364583.. = 0.109166..; T_i = 0.05 * 13.1 / 5.6;
    # T_d = 0.08 / 4.5
    assert cc.K_c == pytest.approx(0.08 * (4 / 3 + 0.03125), rel=1e-14)
    assert cc.T_i == pytest.approx(0.05 * 13.1 / 5.6, rel=1e-14)
    assert cc.T_d == pytest.approx(0.08 / 4.5, rel=1e-14)
    with pytest.raises(ConfigError, match="needs the dead time tau_m"):
        admittance.tune(admittance.HumanImpedance(100.0, 0.4, 0.5), "cohen-coon")


def test_loop_poles_are_the_roots_of_the_characteristic_polynomial():
    human = admittance.HumanImpedance(K_m=135.0, T_m=0.5, xi_m=0.7)
    g = admittance.tune(human)
    report = admittance.frequency_report(human, g)
    # 1 + A H = 0  <=>  s^2 (T^2 s^2 + 2 xi T s + 1) + K (M s^2 + B s + D) = 0
    T, xi, K = 0.5, 0.7, 135.0
    poly = [T**2, 2 * xi * T, 1 + K * g.M_a, K * g.B_a, K * g.D_a]
    expected = np.sort_complex(np.roots(poly))
    got = np.sort_complex(np.array([complex(*p) for p in report["closed_loop_poles"]]))
    assert np.allclose(got, expected, rtol=1e-8)
    assert report["stable"] == bool(np.all(expected.real < 0))


# ----------------------------------------------------------------------------- gains files


def test_gains_roundtrip_and_rejections(tmp_path):
    g = gains.make(
        {"robot": "l-exos", "rule": "theorem1"},
        task_pid={"Kp": [1.0, 2.0], "Ki": [0.1, 0.2], "Kd": [3.0, 4.0]},
        sliding_mode={"Kd": [10.0], "alpha1": [25.0], "gamma1": [0.0], "alpha2": 4},
    )
    path = gains.write(g, tmp_path / "g.toml")
    back = gains.load(path)
    assert back.get("task_pid")["Kp"] == (1.0, 2.0)
    assert back.get("sliding_mode")["alpha2"] == 4.0
    assert back.meta["robot"] == "l-exos"
    cases = [
        ("[task_pid]\nKp = [1.0]\nKi = [1.0]\nKd = [1.0]\nKq = [1.0]\n", "unknown key task_pid.Kq"),
        (
            "[task_pid]\nKp = [1.0]\nKi = [0.0]\nKd = [1.0]\n",
            "task_pid.Ki[0] must be finite and > 0, got 0",
        ),
        (
            "[task_pid]\nKp = [1.0]\nKi = ['a']\nKd = [1.0]\n",
            "task_pid.Ki[0] must be a number, got str",
        ),
        ("[task_pid]\nKp = [1.0, 2.0]\nKi = [1.0]\nKd = [1.0]\n", "must have one length"),
        ("[pid]\nKp = 1\n", "unknown table [pid]"),
        ("[admittance]\nB = [1.0]\nD = [1.0]\n", "misses admittance.M"),
        (
            "[sliding_mode]\nKd = [1.0]\nalpha1 = [1.0]\neta = -3.1\n",
            "sliding_mode.eta must be finite and > 0",
        ),
        (
            "[meta]\nrobot = 3\n[admittance]\nB = [1.0]\nD = [1.0]\nM = [1.0]\n",
            "meta.robot must be a string",
        ),
        ("[task_pid\n", "not valid TOML"),
    ]
    for i, (text, message) in enumerate(cases):
        p = tmp_path / f"bad{i}.toml"
        p.write_text(text)
        with pytest.raises(ConfigError) as e:
            gains.load(p)
        assert message in str(e.value) and str(p) in str(e.value)


# ----------------------------------------------------------------------------- identification

TRUE = {"K_m": 180.0, "T_m": 0.12, "xi_m": 0.45}


def _simulated_human(seed=3, T=20.0, dt=5e-3):
    from scipy import signal

    rng = np.random.default_rng(seed)
    t = np.arange(0, T, dt)
    # A rich target: a sum of sines from 0.1 to 5 Hz, 5 cm amplitude, and a slow hand follow-up.
    freqs = np.array([0.1, 0.23, 0.5, 0.9, 1.7, 2.9, 4.3])
    phases = rng.uniform(0, 2 * np.pi, freqs.size)
    target = 0.3 + 0.05 * np.sin(2 * np.pi * freqs[:, None] * t + phases[:, None]).sum(0) / 3
    position = 0.3 + 0.6 * (target - 0.3) * np.cos(0.3 * t) ** 2
    K, Tm, xi = TRUE["K_m"], TRUE["T_m"], TRUE["xi_m"]
    system = signal.TransferFunction([K], [Tm**2, 2 * xi * Tm, 1])
    _, force, _ = signal.lsim(system, target - position, t)
    noise = 0.02 * np.std(force)
    return t, target, position, force + noise * rng.normal(size=t.size)


def _check_estimate(result):
    for name, value in TRUE.items():
        got = getattr(result, name)
        assert abs(got - value) <= 0.05 * value, (name, got, value)
        assert 0 < result.std[name] < 0.05 * value


def test_identify_from_csv(tmp_path):
    t, r, x, f = _simulated_human()
    path = tmp_path / "human.csv"
    np.savetxt(
        path,
        np.column_stack([t, r, x, f]),
        delimiter=",",
        header="time,target,position,force",
        comments="",
    )
    _check_estimate(identify.identify(identify.read(path)))


def test_identify_from_hdf5(tmp_path):
    import h5py

    t, r, x, f = _simulated_human(seed=4)
    n = t.size
    path = tmp_path / "log.h5"
    with h5py.File(path, "w") as h:
        h["time"] = t
        target = np.zeros((n, 3))
        target[:, 1] = r
        target[:, 0] = 0.01  # noqa: E702
        position = np.zeros((n, 3))
        position[:, 1] = x  # noqa: E702
        h["human/target"] = target
        h["task/position"] = position
        wrench = np.zeros((n, 6))
        wrench[:, 1] = f  # noqa: E702
        h["sensors/handle_sensor/wrench_base"] = wrench
        h["sensors/upper_arm_sensor/wrench_base"] = np.zeros((n, 6))
    record = identify.read(path, sensor="handle_sensor")
    assert record.axis == "y"  # the axis with the largest target motion
    _check_estimate(identify.identify(record))
    with pytest.raises(ConfigError, match="no sensor 'forearm'"):
        identify.read(path, sensor="forearm")


# ----------------------------------------------------------------------------- Theorem 1

L1, L2, LC1, LC2, M1, M2, I1, I2, G = 0.4, 0.3, 0.2, 0.15, 2.0, 1.5, 0.03, 0.015, 9.81

TWO_LINK = f"""
<mujoco model="two-link">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option gravity="0 0 -{G}"/>
  <worldbody>
    <body name="link1">
      <joint name="q1" type="hinge" axis="0 1 0" range="-3 3"/>
      <inertial pos="{LC1} 0 0" mass="{M1}" diaginertia="{I1} {I1} {I1}"/>
      <body name="link2" pos="{L1} 0 0">
        <joint name="q2" type="hinge" axis="0 1 0" range="-3 3"/>
        <inertial pos="{LC2} 0 0" mass="{M2}" diaginertia="{I2} {I2} {I2}"/>
        <site name="end_effector" pos="{L2} 0 0"/>
      </body>
    </body>
  </worldbody>
  <actuator><motor joint="q1"/><motor joint="q2"/></actuator>
</mujoco>
"""


def _two_link_closed_form(q1, q2):
    """M, the Christoffel form h(q, dq) = C dq, g and J, Jdot of the planar arm (x, z rows).

    Rotation about +y turns x towards -z: tip (x, z) = (l1 c1 + l2 c12, -(l1 s1 + l2 s12)).
    """
    c2, s2 = np.cos(q2), np.sin(q2)
    a = I1 + I2 + M1 * LC1**2 + M2 * (L1**2 + LC2**2)
    m11 = a + 2 * M2 * L1 * LC2 * c2
    m12 = I2 + M2 * (LC2**2 + L1 * LC2 * c2)
    m22 = np.full_like(c2, I2 + M2 * LC2**2)  # like q2: the forms take arrays of poses too
    M = np.array([[m11, m12], [m12, m22]])
    hh = -M2 * L1 * LC2 * s2

    def coriolis(dq):
        return np.array([hh * (2 * dq[0] * dq[1] + dq[1] ** 2), -hh * dq[0] ** 2])

    c1, s1 = np.cos(q1), np.sin(q1)
    c12, s12 = np.cos(q1 + q2), np.sin(q1 + q2)
    # U = g (m1 z1 + m2 z2), z1 = -lc1 s1, z2 = -(l1 s1 + lc2 s12)
    g = -G * np.array([(M1 * LC1 + M2 * L1) * c1 + M2 * LC2 * c12, M2 * LC2 * c12])
    J = np.array([[-L1 * s1 - L2 * s12, -L2 * s12], [-L1 * c1 - L2 * c12, -L2 * c12]])

    def jdot(dq):  # (2, 2) or, for dq (2, K), (2, 2, K)
        w1, w12 = dq[0], dq[0] + dq[1]
        return np.array(
            [
                [-L1 * c1 * w1 - L2 * c12 * w12, -L2 * c12 * w12],
                [L1 * s1 * w1 + L2 * s12 * w12, L2 * s12 * w12],
            ]
        )

    return M, coriolis, g, J, jdot


def _two_link_truth(lo, hi):
    """Sup/inf over a fine grid of the closed forms (independent of pinocchio and the C++)."""
    lam_min, lam_max, kc = np.inf, 0.0, 0.0
    thetas = np.linspace(0, np.pi, 721)  # h is even in u
    for q2 in np.linspace(lo[1], hi[1], 1201):  # lambda and k_c do not depend on q1
        M, cor, _, J, jdot = _two_link_closed_form(0.0, q2)
        Ji = np.linalg.inv(J)
        ev = np.linalg.eigvalsh(Ji.T @ M @ Ji)
        lam_min, lam_max = min(lam_min, ev[0]), max(lam_max, ev[1])
        U = np.vstack([np.cos(thetas), np.sin(thetas)])
        dq = Ji @ U
        jd_dq = np.einsum("ijk,jk->ik", jdot(dq), dq)
        h = Ji.T @ (cor(dq) - M @ Ji @ jd_dq)
        kc = max(kc, np.linalg.norm(h, axis=0).max())
    # k_g: the largest ||d(J^-T g)/dx||_2 over a 161 x 161 grid of poses, all poses at once; the
    # derivative's columns are central differences along the columns of J^-1.
    q1, q2 = (
        a.ravel()
        for a in np.meshgrid(
            np.linspace(lo[0], hi[0], 161), np.linspace(lo[1], hi[1], 161), indexing="ij"
        )
    )

    def gx(q1, q2):  # (poses, 2)
        _, _, g, J, _ = _two_link_closed_form(q1, q2)
        return np.linalg.solve(np.moveaxis(J, 2, 0).transpose(0, 2, 1), g.T[..., None])[..., 0]

    Ji = np.linalg.inv(np.moveaxis(_two_link_closed_form(q1, q2)[3], 2, 0))  # (poses, 2, 2)
    h = 1e-6
    D = np.stack(
        [
            (gx(q1 + h * d[:, 0], q2 + h * d[:, 1]) - gx(q1 - h * d[:, 0], q2 - h * d[:, 1]))
            / (2 * h)
            for d in (Ji[:, :, 0], Ji[:, :, 1])
        ],
        axis=2,
    )
    kg = np.linalg.norm(D, 2, axis=(1, 2)).max()
    return lam_min, lam_max, kg, kc


def test_two_link_certifier_matches_closed_forms(tmp_path):
    path = tmp_path / "two_link.xml"
    path.write_text(TWO_LINK)
    robot = models.load(path)
    task = theorem1.make_task(robot)
    assert task.kind == "planar" and task.rows == (0, 2) and not task.augmented
    lo, hi = np.array([-1.0, 0.4]), np.array([1.0, 2.4])
    ws = theorem1.make_workspace(robot, task, lower=lo, upper=hi, singularity_fraction=0.0)
    est = theorem1.estimate(task, ws, samples=100_000, seed=1)
    lam_min, lam_max, kg, kc = _two_link_truth(lo, hi)
    r = est.refined
    assert r["lambda_min_Mx"] == pytest.approx(lam_min, rel=0.01)
    assert r["lambda_max_Mx"] == pytest.approx(lam_max, rel=0.01)
    assert r["k_g"] == pytest.approx(kg, rel=0.01)
    assert r["k_c"] == pytest.approx(kc, rel=0.01)
    # Pointwise, the C++ M_x equals the closed form to rounding.
    J, Mx, gx = task.certifier().task_quantities(np.array([0.3, 1.1]))
    M, _, g, Jc, _ = _two_link_closed_form(0.3, 1.1)
    Ji = np.linalg.inv(Jc)
    assert np.allclose(Mx, Ji.T @ M @ Ji, rtol=1e-10, atol=1e-12)
    assert np.allclose(gx, Ji.T @ g, rtol=1e-10, atol=1e-12)
    # The design values carry the 10 % margin.
    assert est.design["lambda_max_Mx"] == pytest.approx(1.1 * r["lambda_max_Mx"], rel=1e-15)
    assert est.design["lambda_min_Mx"] == pytest.approx(r["lambda_min_Mx"] / 1.1, rel=1e-15)


def _independent_conditions(rep):
    """Eq. 21 recomputed from the report's constants and gains."""
    lm, lM, kg = rep["lambda_min_Mx"], rep["lambda_max_Mx"], rep["k_g"]
    Kp, Ki, Kd = (np.array(rep[k]) for k in ("Kp", "Ki", "Kd"))
    beta = math.sqrt(lm * Kp.min() / 3)
    return {
        "Kp": Kp.min() >= 1.5 * kg,
        "Ki": Ki.max() <= beta * Kp.min() / lM * (1 + 1e-12),
        "Kd": Kd.min() >= (beta + lM) * (1 - 1e-12),
        "alpha": 3 * Ki.max() / Kp.min() <= beta / lM * (1 + 1e-12),
    }, beta


@pytest.mark.parametrize("name, coordinates", [("exo-ul7", 7), ("l-exos", 4)])
def test_certified_gains_satisfy_every_inequality(name, coordinates):
    robot = models.load(name)
    task = theorem1.make_task(robot)
    assert task.n == coordinates and task.augmented
    est = theorem1.estimate(task, theorem1.make_workspace(robot, task), samples=20_000, seed=2)
    rep = theorem1.report(est)
    independent, beta = _independent_conditions(rep)
    assert all(independent.values()), independent
    assert {c["name"]: c["holds"] for c in rep["conditions"]} == independent
    assert rep["beta"] == pytest.approx(beta, rel=1e-14)
    assert rep["alpha"] == pytest.approx(beta / rep["lambda_max_Mx"], rel=1e-14)
    assert rep["sigma"] == pytest.approx(
        rep["lambda_max_Mx"] / (rep["alpha"] * rep["k_c"]), rel=1e-14
    )
    assert rep["remark1"]["holds"]
    assert len(rep["Kp"]) == coordinates
    # Remark 2 with g_hat = 0.9 g: k~_g = 0.1 k_g.
    assert rep["gravity_compensated"]["k_g_tilde"] == pytest.approx(0.1 * rep["k_g"], rel=1e-12)
    # A user's gains with Kd 1 % short fail exactly that condition.
    bad = {"Kp": rep["Kp"], "Ki": rep["Ki"], "Kd": [0.99 * v for v in rep["Kd"]]}
    checked = theorem1.report(est, check=bad)["check"]
    assert {c["name"]: c["holds"] for c in checked["conditions"]} == {
        "Kp": True,
        "Ki": True,
        "Kd": False,
        "alpha": True,
    }


def test_certifier_agrees_with_pinocchio_on_l_exos():
    import pinocchio as pin

    robot = models.load("l-exos")
    task = theorem1.make_task(robot)
    q = np.array([0.2, 0.4, -0.3, 1.3])
    J, Mx, gx = task.certifier().task_quantities(q)
    model = robot.pinocchio_model()
    data = model.createData()
    qf = np.zeros(model.nq)
    qf[list(task.dof)] = q
    M = pin.crba(model, data, qf)
    M = np.triu(M) + np.triu(M, 1).T
    g = pin.computeGeneralizedGravity(model, data, qf)
    idx = list(task.dof)
    Ji = np.linalg.inv(J)
    assert np.allclose(Mx, Ji.T @ M[np.ix_(idx, idx)] @ Ji, rtol=1e-10, atol=1e-12)
    assert np.allclose(gx, Ji.T @ g[idx], rtol=1e-10, atol=1e-12)
    # Augmented row: hdot = (I - J1^+ J1) b with the default b, the null vector at the box centre.
    J1 = J[:3]
    hdot = (np.eye(4) - np.linalg.pinv(J1) @ J1) @ task.b
    assert np.allclose(J[3], hdot, atol=1e-10)


# ----------------------------------------------------------------------------- regulation


@pytest.mark.parametrize("variant", ["eq19", "eq25"])
def test_regulation_with_certified_gains_converges(variant):
    # 4 starts per variant, each run as long as in benchmarks/certified_regulation.py (10 s),
    # which runs 20; a sign error in the law diverges from the first start.
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parents[1] / "benchmarks"))
    import certified_regulation as bench

    robot, task, design, proposed, k_g = bench.certified(variant)
    conds = theorem1.conditions(design, proposed["Kp"], proposed["Ki"], proposed["Kd"], k_g=k_g)
    assert all(c["holds"] for c in conds)
    scale = bench.VARIANTS[variant]
    for q0 in bench.starts(robot, task, proposed["sigma"], 4):
        initial, final, final_aug, speed = bench.regulate(
            robot, task, proposed, q0, bench.Q_GOAL, scale
        )
        assert initial <= proposed["sigma"]
        assert final < 1e-5, (q0, initial, final)
        assert final_aug < 1e-6 and speed < 1e-4


# ----------------------------------------------------------------------------- Remark 4.2


def test_sliding_mode_paper_gains_satisfy_remark_4_2():
    conds = {c["name"]: c["holds"] for c in sliding_mode.check(sliding_mode.PAPER, joints=4)}
    assert conds == {
        "Kd_2sqrt_alpha1": True,
        "Kd_gg_gamma1": None,
        "rho_position": True,
        "rho_force": True,
        "rho_equal": True,
        "alpha2_eta_beta": True,
        "beta_gg_gamma2": None,
    }
    p = sliding_mode.propose(4, alpha1=[25, 16, 9, 4])
    assert p["Kd"] == [10.0, 8.0, 6.0, 4.0]
    assert p["gamma1"] == [0.5, 0.4, 0.3, 0.2] and p["gamma2"] == pytest.approx(0.04)
    assert all(c["holds"] for c in sliding_mode.check(p, 4))
    bad = dict(sliding_mode.PAPER, eta=5.0, rho_force=400.0, gamma1=2.0)
    conds = {c["name"]: c["holds"] for c in sliding_mode.check(bad, 4)}
    assert conds["alpha2_eta_beta"] is False and conds["rho_force"] is False
    assert conds["Kd_gg_gamma1"] is False
