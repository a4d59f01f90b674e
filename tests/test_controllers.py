"""Control core against independent numpy/scipy computations of the seeds' equations."""

import numpy as np
import pinocchio as pin
import pytest
from scipy import signal
from scipy.spatial.transform import Rotation

from exoctl import _core, ik, models
from exoctl.params import make

INF = np.inf


def run_admittance(admittance, forces, x0=None):
    axes = admittance.axes
    state, output = _core.PidAdmittanceState(axes), _core.ReferenceOutput(axes)
    admittance.reset(np.zeros(axes) if x0 is None else x0, state)
    xs = []
    for f in forces:
        admittance.update(np.atleast_1d(f).astype(float), state, output)
        xs.append(output.x_desired.copy())
    return np.array(xs)


def one_axis_admittance(dt, B, D, M, cutoff_hz):
    """The Eq. (14) admittance of one axis, no bounds."""
    return _core.PidAdmittance(
        make(
            _core.PidAdmittanceParams,
            dt=dt,
            B=np.array([B]),
            D=np.array([D]),
            M=np.array([M]),
            derivative_cutoff_hz=cutoff_hz,
        )
    )


def tustin(num, den, dt, u):
    b, a, _ = signal.cont2discrete((num, den), dt, method="bilinear")
    return signal.lfilter(np.ravel(b), a, u)


def test_pid_admittance_is_the_bilinear_transform_of_eq_14():
    dt, B, D, M, fc = 1e-3, 0.02, 0.3, 0.004, 15.0
    w = 2 * np.pi * fc
    admittance = one_axis_admittance(dt, B, D, M, fc)
    # B/s + D/s^2 + M w/(s + w) over the common denominator s^2 (s + w).
    num = [B + M * w, B * w + D, D * w]
    den = [1.0, w, 0.0, 0.0]
    u = np.random.default_rng(0).normal(size=2000)
    expected = tustin(num, den, dt, u)
    got = run_admittance(admittance, u)[:, 0]
    # lfilter's direct form accumulates round-off on the double pole at z = 1: ~1e-9 relative
    # here, while any other discretization (Euler, ZOH) differs by more than 1e-3.
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-8 * np.abs(expected).max())


# Closed-form responses of the one-axis admittance B, D, M, derivative filter w = 2 pi fc:
# (force f(t), x_d(t), tolerance relative to max |x_d|).
B_1, D_1, M_1, FC_1 = 0.02, 0.3, 0.004, 15.0
W_1 = 2 * np.pi * FC_1
RAMP_N_S, STEP_N = 2.0, 5.0
CLOSED_FORMS = {
    "ramp": (
        lambda t: RAMP_N_S * t,
        lambda t: (
            RAMP_N_S * (B_1 * t**2 / 2 + D_1 * t**3 / 6 + M_1 * (t - (1 - np.exp(-W_1 * t)) / W_1))
        ),
        2e-6,
    ),
    # The sampled step is integrated from half a sample earlier: an O(dt) offset.
    "step": (
        lambda t: np.full_like(t, STEP_N),
        lambda t: STEP_N * (B_1 * t + D_1 * t**2 / 2 + M_1 * (1 - np.exp(-W_1 * t))),
        1e-3,
    ),
}


@pytest.mark.parametrize("kind", CLOSED_FORMS)
def test_pid_admittance_matches_closed_form(kind):
    force, closed_form, tolerance = CLOSED_FORMS[kind]
    dt = 1e-4
    t = np.arange(20000) * dt
    got = run_admittance(one_axis_admittance(dt, B_1, D_1, M_1, FC_1), force(t))[:, 0]
    expected = closed_form(t)
    np.testing.assert_allclose(got, expected, rtol=0, atol=tolerance * np.abs(expected).max())


def test_impedance_filter_is_the_bilinear_transform_of_eq_13():
    dt, Mi, Bi, Di = 1e-3, 1.5, 12.0, 150.0
    f = _core.ImpedanceFilter(
        make(
            _core.ImpedanceFilterParams, dt=dt, M=np.array([Mi]), B=np.array([Bi]), D=np.array([Di])
        )
    )
    state, output = _core.ImpedanceFilterState(1), _core.ReferenceOutput(1)
    x0 = np.array([0.25])
    f.reset(x0, state)
    u = np.random.default_rng(1).normal(size=3000) * 10
    got = []
    for value in u:
        f.update(np.array([value]), state, output)
        got.append(output.x_desired[0])
    expected = x0[0] + tustin([1.0], [Mi, Bi, Di], dt, u)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-10)


def test_time_base_generator_error_at_tb():
    tbg = _core.TimeBaseGenerator(
        make(_core.TimeBaseGeneratorParams, convergence_time=0.5, alpha0=2.0, delta=0.02)
    )
    assert tbg.error_ratio(0.5) == pytest.approx((0.02 / 1.02) ** 2.0, rel=1e-14)
    assert tbg.alpha(0.0) == 0.0 and tbg.alpha(0.6) == 0.0
    # s = 0.5: xi = 0.5, xi_dot = 30 s^2 (1 - s)^2 / t_b = 3.75.
    assert tbg.alpha(0.25) == pytest.approx(2.0 * 3.75 / (1 - 0.5 + 0.02), rel=1e-15)


def numpy_fusion(rotations, positions, forces, torques, weights_f, weights_t, arm, reference):
    f0, t0 = np.zeros(3), np.zeros(3)
    for i in range(len(weights_f)):
        R = rotations[:, 3 * i : 3 * i + 3]
        f = R @ forces[:, i]
        t = R @ torques[:, i] + (np.cross(positions[:, i] - reference, f) if arm[i] else 0)
        f0 += weights_f[i] * f
        t0 += weights_t[i] * t
    return np.r_[f0, t0]


def test_fusion_against_numpy():
    rng = np.random.default_rng(2)
    wf, wt, arm = np.array([0.2, 0.3, 0.5]), np.array([1.0, 0.5, 2.0]), [True, True, False]
    fusion = _core.WrenchFusion(
        make(_core.WrenchFusionParams, force_weights=wf, torque_weights=wt, moment_arm=arm)
    )
    for _ in range(20):
        rotations = np.hstack([Rotation.random(random_state=rng).as_matrix() for _ in range(3)])
        positions, forces, torques = (
            rng.normal(size=(3, 3)),
            rng.normal(size=(3, 3)),
            rng.normal(size=(3, 3)),
        )
        reference = rng.normal(size=3)
        got = fusion.update(rotations, positions, forces, torques, reference)
        expected = numpy_fusion(rotations, positions, forces, torques, wf, wt, arm, reference)
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-14)


def numpy_augmented(J1, b):
    h = (np.eye(J1.shape[1]) - J1.T @ np.linalg.solve(J1 @ J1.T, J1)) @ b
    return np.vstack([J1, h]), h


def exo_state(q):
    robot = models.load("exo-ul7")
    kin = robot.kinematics(["end_effector"])
    state = _core.KinematicsState(kin)
    kin.update(q, state)
    return robot, state.position(0), state.rotation(0), state.jacobian(0)


def test_augmented_jacobian_against_numpy():
    rng = np.random.default_rng(3)
    b = rng.normal(size=7)
    aug = _core.AugmentedTaskSpace(6, 7, make(_core.AugmentedTaskSpaceParams, b=b))
    robot = models.load("exo-ul7")
    for q in rng.uniform(robot.joint_lower + 0.3, robot.joint_upper - 0.3, size=(20, 7)):
        _, _, _, J1 = exo_state(q)
        out = aug.update(J1)
        J, h = numpy_augmented(J1, b)
        np.testing.assert_allclose(out.jacobian, J, rtol=0, atol=1e-11)
        np.testing.assert_allclose(J1 @ out.null_row, 0, atol=1e-12)
        assert out.manipulability == pytest.approx(np.sqrt(np.linalg.det(J1 @ J1.T)), rel=1e-9)


def test_task_space_pid_against_numpy():
    """Eqs. (17)-(19) and (25) over 50 steps at random states of the EXO-UL7."""
    rng = np.random.default_rng(4)
    robot = models.load("exo-ul7")
    pm = robot.pinocchio_model()
    pd = pm.createData()
    dt = 1e-3
    Kp, Ki, Kd = rng.uniform(100, 500, 7), rng.uniform(1, 50, 7), rng.uniform(5, 30, 7)
    b = np.eye(7)[6]
    pid = _core.TaskSpacePid(
        7,
        make(
            _core.TaskSpacePidParams,
            dt=dt,
            Kp=Kp,
            Ki=Ki,
            Kd=Kd,
            torque_limit=np.full(7, 1e6),
            force_feedthrough=True,
            gravity_compensation=True,
            augmentation=make(_core.AugmentedTaskSpaceParams, b=b),
        ),
    )
    state, output = pid.make_state(), pid.make_output()
    integral, x_a = np.zeros(7), 0.0
    for _ in range(50):
        q = rng.uniform(robot.joint_lower + 0.3, robot.joint_upper - 0.3)
        dq, wrench = rng.normal(size=7), rng.normal(size=6)
        _, p, R, J1 = exo_state(q)
        p_d = p + rng.normal(scale=0.02, size=3)
        R_d = Rotation.from_rotvec(rng.normal(scale=0.2, size=3)).as_matrix() @ R
        twist_d = rng.normal(size=6)
        g = pin.computeGeneralizedGravity(pm, pd, q)
        pid.update(
            position=p,
            rotation=R,
            jacobian=J1,
            dq=dq,
            position_desired=p_d,
            rotation_desired=R_d,
            twist_desired=twist_d,
            wrench=wrench,
            gravity=g,
            state=state,
            output=output,
        )
        J, h = numpy_augmented(J1, b)
        x_a += dt * h @ dq
        error = np.r_[p_d - p, Rotation.from_matrix(R_d @ R.T).as_rotvec(), -x_a]
        error_rate = np.r_[twist_d, 0.0] - J @ dq
        integral += dt * Ki * error
        # Eq. (17)'s +f, with f the device's force on its environment (Eq. 2): the measured wrench
        # is the user's force on the device, f_h = -f.
        u_x = Kp * error + integral + Kd * error_rate - np.r_[wrench, 0.0]
        np.testing.assert_allclose(output.error, error, rtol=0, atol=1e-12)
        np.testing.assert_allclose(output.tau, J.T @ u_x + g, rtol=1e-12, atol=1e-9)


def numpy_sliding_mode(steps, gains, dt, tbg=None):
    """Eqs. (8)-(16) as written in sliding_mode.hpp's reading, step by step."""
    Kd, a1, g1, a2, g2, r0, r1, eta, beta, mu = gains
    out = []
    sgn_p = np.zeros(len(Kd))
    dF = dF2 = sgn_F = 0.0
    t0 = Sp0 = SF0 = None
    for t, q, dq, qd, dqd, lam, lamd, Jphi in steps:
        shaping = (
            0.0 if tbg is None or t0 is None else tbg(t - t0)
        )  # Remark 4.5: alpha_1 and alpha_2
        alpha1, alpha2 = a1 + shaping, a2 + shaping
        e = q - qd
        S_p = dq - dqd + alpha1 * e
        first = t0 is None
        if first:
            t0, Sp0 = t, S_p.copy()
        S_dp = Sp0 * np.exp(-r0 * (t - t0))
        S_qp = S_p - S_dp
        sgn_p = sgn_p + dt * np.sign(S_qp)
        gram = Jphi @ Jphi
        w = g1 * sgn_p
        sgn_p = (w - Jphi * (Jphi @ w) / gram) / g1  # the integral kept tangent to the surface
        S_vp = S_qp + g1 * sgn_p
        dF += dt * (lam - lamd)
        dF2 += dt * dF
        S_F = dF + alpha2 * dF2
        if first:
            SF0 = S_F
        S_qF = S_F - SF0 * np.exp(-r1 * (t - t0))  # (14), (15)
        sgn_F += dt * np.sign(S_qF)
        S_vF = S_qF + g2 * sgn_F
        gram = Jphi @ Jphi
        Q = np.eye(len(Kd)) - np.outer(Jphi, Jphi) / gram
        assert np.allclose(Q @ Jphi, 0, atol=1e-15)
        S_r = Q @ S_vp - beta * Jphi * S_vF
        tau = -Kd * S_r + Jphi / gram * (
            -lamd + eta * (dF + alpha2 * dF2) + eta * np.tanh(mu * S_qF) + eta * g2 * sgn_F
        )
        out.append((tau, S_p, S_qp, S_vp, S_qF, S_vF, S_r, Q))
    return out


@pytest.mark.parametrize("use_tbg", [False, True])
def test_sliding_mode_against_numpy(use_tbg):
    rng = np.random.default_rng(5)
    n, dt = 4, 3e-4
    gains = (
        np.full(n, 10.0),
        np.full(n, 25.0),
        rng.uniform(0.1, 1, n),
        4.0,
        0.05,
        200.0,
        200.0,
        3.1,
        0.8,
        10.0,
    )
    Kd, a1, g1, a2, g2, r0, r1, eta, beta, mu = gains
    tbg_params = make(_core.TimeBaseGeneratorParams, convergence_time=0.01, alpha0=1.5, delta=0.01)
    smc = _core.SlidingModeForcePosition(
        n,
        make(
            _core.SlidingModeParams,
            dt=dt,
            Kd=Kd,
            alpha1=a1,
            gamma1=g1,
            alpha2=a2,
            gamma2=g2,
            rho_position=r0,
            rho_force=r1,
            eta=eta,
            beta=beta,
            mu=mu,
            force_control=True,
            torque_limit=np.full(n, 1e6),
            use_time_base_generator=use_tbg,
            time_base_generator=tbg_params,
        ),
    )
    tbg = _core.TimeBaseGenerator(tbg_params) if use_tbg else None
    steps = [
        (
            0.2 + k * dt,
            rng.normal(size=n),
            rng.normal(size=n),
            rng.normal(size=n),
            rng.normal(size=n),
            2.5 + rng.normal(),
            2.5,
            rng.normal(size=n),
        )
        for k in range(60)
    ]
    expected = numpy_sliding_mode(steps, gains, dt, None if tbg is None else tbg.alpha)
    state, output = _core.SlidingModeState(n), _core.SlidingModeOutput(n)
    for step, (tau, S_p, S_qp, S_vp, S_qF, S_vF, S_r, Q) in zip(steps, expected, strict=True):
        t, q, dq, qd, dqd, lam, lamd, Jphi = step
        smc.update(
            time=t,
            q=q,
            dq=dq,
            q_desired=qd,
            dq_desired=dqd,
            lambda_measured=lam,
            lambda_desired=lamd,
            constraint_jacobian=Jphi,
            state=state,
            output=output,
        )
        np.testing.assert_allclose(output.S_p, S_p, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(output.S_qp, S_qp, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(output.S_vp, S_vp, rtol=1e-12, atol=1e-12)
        assert output.S_qF == pytest.approx(S_qF, rel=1e-12, abs=1e-15)
        assert output.S_vF == pytest.approx(S_vF, rel=1e-12, abs=1e-15)
        np.testing.assert_allclose(output.S_r, S_r, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(output.tau, tau, rtol=1e-11, atol=1e-10)
        # The C++ projection: qdot_r - beta S_vF J_phi lies in the null space of J_phi, and
        # S_r = dq - qdot_r wherever the measured velocity is tangent (J_phi dq = 0).
        assert (
            abs(Jphi @ (output.qdot_r - beta * output.S_vF * Jphi))
            < 1e-12 * np.abs(output.qdot_r).max() + 1e-13
        )
        np.testing.assert_allclose(output.S_r, Q @ dq - output.qdot_r, rtol=1e-12, atol=1e-12)


def test_sliding_mode_engage_solves_for_a_general_jacobian():
    """engage() on a non-unit J_phi with unequal K_d: the first command is the given torque,
    checked by solving the (n + 1) linear conditions with numpy."""
    n = 4
    Kd, g1 = np.array([10.0, 8.0, 12.0, 5.0]), np.array([0.5, 0.4, 0.3, 0.6])
    eta, beta, g2 = 3.1, 0.8, 1.0
    smc = _core.SlidingModeForcePosition(
        n,
        make(
            _core.SlidingModeParams,
            dt=3e-4,
            Kd=Kd,
            alpha1=np.full(n, 25.0),
            gamma1=g1,
            alpha2=4.0,
            gamma2=g2,
            rho_position=200.0,
            rho_force=200.0,
            eta=eta,
            beta=beta,
            mu=10.0,
            force_control=True,
            torque_limit=np.full(n, 1e6),
        ),
    )
    J = np.array([0.3, -0.2, 0.45, 0.1])
    hold = np.array([-5.0, 11.0, -1.5, 0.2])
    state, output = _core.SlidingModeState(n), _core.SlidingModeOutput(n)
    smc.engage(torque=hold, constraint_jacobian=J, lambda_desired=2.5, state=state)
    # Unknowns w = gamma1 int sgn(S_qp) (n) and I = int sgn(S_qF):
    # -Kd w + I v - J lambda_d / gram = hold, J.w = 0.
    gram = J @ J
    v = g2 * (beta * Kd * J + eta * J / gram)
    A = np.zeros((n + 1, n + 1))
    A[:n, :n], A[:n, n], A[n, :n] = -np.diag(Kd), v, J
    x = np.linalg.solve(A, np.r_[hold + 2.5 * J / gram, 0.0])
    np.testing.assert_allclose(g1 * np.array(state.sign_integral_position), x[:n], rtol=1e-12)
    assert state.sign_integral_force == pytest.approx(x[n], rel=1e-12)
    q = np.array([0.1, 0.2, -0.1, 0.3])
    smc.update(
        time=0.0,
        q=q,
        dq=np.zeros(n),
        q_desired=q,
        dq_desired=np.zeros(n),
        lambda_measured=2.5,
        lambda_desired=2.5,
        constraint_jacobian=J,
        state=state,
        output=output,
    )
    np.testing.assert_allclose(output.tau, hold, rtol=1e-12, atol=1e-12)


def test_sliding_mode_position_only_is_pd_like():
    """Without force control: tau = -Kd (dq - dq_d + alpha1 e - S_dp + gamma1 int sgn)."""
    n = 2
    smc = _core.SlidingModeForcePosition(
        n,
        make(
            _core.SlidingModeParams,
            dt=1e-3,
            Kd=np.full(n, 10.0),
            alpha1=np.full(n, 25.0),
            gamma1=np.zeros(n),
            alpha2=4.0,
            gamma2=0.0,
            rho_position=200.0,
            rho_force=200.0,
            eta=3.1,
            beta=0.8,
            mu=10.0,
            force_control=False,
            torque_limit=np.full(n, 1e6),
        ),
    )
    state, output = _core.SlidingModeState(n), _core.SlidingModeOutput(n)
    q, qd = np.array([0.1, -0.05]), np.zeros(n)
    smc.update(
        time=0.0,
        q=q,
        dq=np.zeros(n),
        q_desired=qd,
        dq_desired=np.zeros(n),
        state=state,
        output=output,
    )
    np.testing.assert_allclose(output.tau, 0.0, atol=1e-15)  # S_qp(t0) = 0 by construction
    smc.update(
        time=0.01,
        q=q,
        dq=np.zeros(n),
        q_desired=qd,
        dq_desired=np.zeros(n),
        state=state,
        output=output,
    )
    S_dp = 25.0 * q * np.exp(-200 * 0.01)
    np.testing.assert_allclose(output.tau, -10.0 * (25.0 * q - S_dp), rtol=1e-13)


def test_model_impedance_against_numpy():
    rng = np.random.default_rng(6)
    robot = models.load("exo-ul7")
    pm = robot.pinocchio_model()
    pd = pm.createData()
    Mi, Bi, Di = rng.uniform(1, 3, 7), rng.uniform(10, 30, 7), rng.uniform(100, 300, 7)
    b = np.eye(7)[6]
    dt = 1e-3
    imp = _core.ModelImpedance(
        7,
        make(
            _core.ModelImpedanceParams,
            dt=dt,
            M=Mi,
            B=Bi,
            D=Di,
            torque_limit=np.full(7, 1e6),
            augmentation=make(_core.AugmentedTaskSpaceParams, b=b),
        ),
    )
    state, output = _core.ModelImpedanceState(6, 7), _core.ModelImpedanceOutput(7)
    q = rng.uniform(robot.joint_lower + 0.3, robot.joint_upper - 0.3)
    dq = rng.normal(size=7)
    _, p, R, J1 = exo_state(q)
    p_d = p + rng.normal(scale=0.01, size=3)
    R_d = Rotation.from_rotvec(rng.normal(scale=0.1, size=3)).as_matrix() @ R
    v_d, a_d, f, jdot_dq = (
        rng.normal(size=6),
        rng.normal(size=6),
        rng.normal(size=6),
        rng.normal(size=6),
    )
    M = pin.crba(pm, pd, q)
    M = np.triu(M) + np.triu(M, 1).T
    nle = pin.nonLinearEffects(pm, pd, q, dq)
    imp.update(
        position=p,
        rotation=R,
        jacobian=J1,
        jacobian_dot_dq=jdot_dq,
        dq=dq,
        position_desired=p_d,
        rotation_desired=R_d,
        twist_desired=v_d,
        acceleration_desired=a_d,
        wrench=f,
        mass=M,
        nonlinear=nle,
        state=state,
        output=output,
    )
    J, h = numpy_augmented(J1, b)
    xdot = J @ dq
    offset = np.r_[p - p_d, Rotation.from_matrix(R @ R_d.T).as_rotvec()]
    a = a_d - jdot_dq + (Bi[:6] * (v_d - xdot[:6]) - Di[:6] * offset + f) / Mi[:6]
    x_a = dt * xdot[6]
    a = np.r_[a, -(Bi[6] * xdot[6] + Di[6] * x_a) / Mi[6]]
    expected = M @ np.linalg.solve(J, a) + nle - J1.T @ f
    np.testing.assert_allclose(output.tau, expected, rtol=1e-10, atol=1e-9)


def test_joint_pd_gravity_by_hand():
    pd = _core.JointPdGravity(
        make(
            _core.JointPdGravityParams,
            Kp=np.array([100.0]),
            Kd=np.array([10.0]),
            torque_limit=np.array([50.0]),
        )
    )
    tau, flags = pd.update(
        q=np.array([0.1]),
        dq=np.array([0.2]),
        q_desired=np.array([0.3]),
        dq_desired=np.array([0.0]),
        gravity=np.array([1.0]),
    )
    assert tau[0] == pytest.approx(100 * 0.2 - 10 * 0.2 + 1.0) and not flags.saturated


def exo_pipeline():
    """The benchmark's seed-000 pipeline and, built from the same Params, each of its components."""
    from exoctl import bench

    robot, params, pipeline = bench.build_pipeline(gravity_compensation=True)
    return (
        robot,
        list(params.sensor_frames),
        _core.WrenchFusion(params.fusion),
        _core.PidAdmittance(params.admittance),
        _core.TaskSpacePid(7, params.controller),
        pipeline,
    )


def test_pipeline_equals_its_components_composed():
    robot, sensors, fusion, admittance, controller, pipeline = exo_pipeline()
    pm = robot.pinocchio_model()
    pd = pm.createData()
    kin = robot.kinematics(["end_effector", *sensors])
    ks = _core.KinematicsState(kin)
    state, output = _core.TaskSpacePipelineState(pipeline), _core.TaskSpacePipelineOutput(pipeline)
    rng = np.random.default_rng(7)
    q = np.clip(np.full(7, 0.4), robot.joint_lower, robot.joint_upper)
    pipeline.reset(q, state)
    kin.update(q, ks)
    R0 = ks.rotation(0)
    a_state, a_out = _core.PidAdmittanceState(6), _core.ReferenceOutput(6)
    admittance.reset(np.r_[ks.position(0), 0, 0, 0], a_state)
    c_state, c_out = controller.make_state(), controller.make_output()
    for _ in range(30):
        q = q + rng.normal(scale=0.01, size=7)
        dq = rng.normal(scale=0.1, size=7)
        forces, torques = rng.normal(size=(3, 3)), rng.normal(scale=0.1, size=(3, 3))
        pipeline.update(q, dq, forces, torques, state, output)
        kin.update(q, ks)
        rotations = np.hstack([ks.rotation(i) for i in (1, 2, 3)])
        positions = np.column_stack([ks.position(i) for i in (1, 2, 3)])
        wrench = fusion.update(rotations, positions, forces, torques)
        admittance.update(wrench, a_state, a_out)
        R_d = pin.exp3(a_out.x_desired[3:]) @ R0
        controller.update(
            position=ks.position(0),
            rotation=ks.rotation(0),
            jacobian=ks.jacobian(0),
            dq=dq,
            position_desired=a_out.x_desired[:3],
            rotation_desired=R_d,
            twist_desired=a_out.xdot_desired,
            wrench=wrench,
            gravity=pin.computeGeneralizedGravity(pm, pd, q),
            state=c_state,
            output=c_out,
        )
        np.testing.assert_allclose(output.wrench_base, wrench, rtol=0, atol=1e-14)
        np.testing.assert_allclose(output.tau, c_out.tau, rtol=0, atol=1e-11)


@pytest.mark.parametrize("scale", [0.8, 1.2])
def test_pipeline_gravity_mass_scale_is_remark_2s_approximate_gravity(scale):
    """At rest on its own reference the task command is 0, so the torque is g_hat(q) alone:
    pinocchio's g(q) of the unscaled model times the mass scale (g is linear in the masses)."""
    from exoctl import bench

    robot, params, _ = bench.build_pipeline(gravity_compensation=True)
    params.gravity_mass_scale = scale
    pipeline = _core.TaskSpacePipeline(str(robot.mjcf_path), params)
    state, output = _core.TaskSpacePipelineState(pipeline), _core.TaskSpacePipelineOutput(pipeline)
    q = np.clip(np.full(7, 0.4), robot.joint_lower, robot.joint_upper)
    pipeline.reset(q, state)
    pipeline.update(q, np.zeros(7), np.zeros((3, 3)), np.zeros((3, 3)), state, output)
    pm = robot.pinocchio_model()
    g = pin.computeGeneralizedGravity(pm, pm.createData(), q)
    assert np.max(np.abs(g)) > 1.0  # a pose where gravity loads the joints
    np.testing.assert_allclose(output.tau, scale * g, rtol=1e-12, atol=1e-12)


def test_non_finite_inputs_never_give_non_finite_torque():
    robot, sensors, *_, pipeline = exo_pipeline()
    state, output = _core.TaskSpacePipelineState(pipeline), _core.TaskSpacePipelineOutput(pipeline)
    rng = np.random.default_rng(8)
    specials = np.array([np.nan, np.inf, -np.inf, 1e15, -1e15, 5e-324])
    pipeline.reset(np.full(7, 0.4), state)
    limits = robot.torque_limits
    for _ in range(3000):
        q, dq = rng.normal(size=7), rng.normal(size=7)
        forces, torques = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
        for array in (q, dq, forces.ravel(), torques.ravel()):
            if rng.random() < 0.3:
                array[rng.integers(array.size)] = rng.choice(specials)
        forces, torques = forces.reshape(3, 3), torques.reshape(3, 3)
        pipeline.update(q, dq, forces, torques, state, output)
        assert np.all(np.isfinite(output.tau))
        assert np.all(np.abs(output.tau) <= limits)


def test_ik_follows_the_lexos_reaching_line():
    robot = models.load("l-exos")
    x0, x1 = np.array([0.225, 0.663, 0.117]), np.array([0.188, 0.882, 0.219])
    path = x0 + np.linspace(0, 1, 50)[:, None] * (x1 - x0)
    q = ik.solve_path(robot, "end_effector", path)
    kin = robot.kinematics(["end_effector"])
    state = _core.KinematicsState(kin)
    for qk, target in zip(q, path, strict=True):
        kin.update(qk, state)
        assert np.linalg.norm(state.position(0) - target) < 1e-9
    assert np.abs(np.diff(q, axis=0)).max() < 0.05  # continuous: no branch switch along the path
    with pytest.raises(ik.IKError, match="point 0 .* out of reach"):
        ik.solve_path(robot, "end_effector", [[2.0, 0.0, 0.0]])


def test_bad_parameters_name_the_field():
    with pytest.raises(ValueError, match="D must have 6 entries, got 5"):
        _core.PidAdmittance(
            make(_core.PidAdmittanceParams, dt=1e-3, B=np.ones(6), D=np.ones(5), M=np.ones(6))
        )
    with pytest.raises(ValueError, match=r"Kd\[1\] must be > 0, got -1"):
        _core.TaskSpacePid(
            3,
            make(
                _core.TaskSpacePidParams,
                dt=1e-3,
                Kp=np.ones(3),
                Ki=np.ones(3),
                Kd=np.array([1.0, -1, 1]),
                torque_limit=np.ones(3),
                task=_core.TaskKind.position,
            ),
        )
    with pytest.raises(ValueError, match="joints must be task rows or task rows \\+ 1"):
        _core.TaskSpacePid(
            9,
            make(
                _core.TaskSpacePidParams,
                dt=1e-3,
                Kp=np.ones(8),
                Ki=np.ones(8),
                Kd=np.ones(8),
                torque_limit=np.ones(9),
            ),
        )


def test_numpy_benchmark_pipeline_computes_the_same_torque():
    """The numpy version timed by `exoctl bench` is the same step as the C++ pipeline."""
    from exoctl import bench

    robot, _, pipeline = bench.build_pipeline()
    reference = bench.NumpyAdmittancePipeline(robot)
    q, dq, forces, torques = bench.samples(robot, 200)
    state, output = _core.TaskSpacePipelineState(pipeline), _core.TaskSpacePipelineOutput(pipeline)
    pipeline.reset(q[0], state)
    reference.reset(q[0])
    for i in range(200):
        f = np.ascontiguousarray(forces[i].reshape(3, 3).T)
        t = np.ascontiguousarray(torques[i].reshape(3, 3).T)
        pipeline.update(q[i], dq[i], f, t, state, output)
        np.testing.assert_allclose(
            reference.update(q[i], dq[i], f, t), output.tau, rtol=1e-10, atol=1e-10
        )


def numpy_velocity_observer(model, frame, gains, dt, q_measured, tau, force):
    """The recursion of exoctl/velocity_observer.hpp, with pinocchio's Python bindings."""
    data = model.createData()
    alpha, beta, gamma = gains
    q, v, d = q_measured[0].copy(), np.zeros(model.nv), np.zeros(model.nv)
    estimates = []
    for k in range(len(q_measured)):
        e = q_measured[k] - q
        q, v, d = q + alpha * e, v + beta / dt * e, d + 2 * gamma / dt**2 * e
        estimates.append(v.copy())
        J = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL)
        a = d + pin.aba(model, data, q, v, tau[k] - model.damping * v + J[:3].T @ force[k])
        q, v = q + dt * v + 0.5 * dt * dt * a, v + dt * a
    return np.array(estimates)


def test_velocity_observer_against_numpy():
    path, dt = str(models.load("l-exos").mjcf_path), 3e-4
    observer = _core.VelocityObserver(
        path,
        make(_core.VelocityObserverParams, dt=dt, bandwidth_hz=10.0, force_frame="handle_sensor"),
    )
    # Its error poles: the characteristic polynomial of the error recursion is (z - p)^3.
    alpha, beta, gamma = observer.gains
    A = np.array([[1, dt, dt * dt / 2], [0, 1, dt], [0, 0, 1]])
    E = (np.eye(3) - np.outer([alpha, beta / dt, 2 * gamma / dt**2], [1, 0, 0])) @ A
    p = np.exp(-2 * np.pi * 10.0 * dt)
    np.testing.assert_allclose(np.poly(E), [1, -3 * p, 3 * p * p, -(p**3)], atol=1e-12)
    # Quantized sinusoids, random torques and forces.
    rng = np.random.default_rng(3)
    t = np.arange(2000) * dt
    step = 2 * np.pi / 163840
    q_measured = (
        np.round((0.5 + 0.3 * np.sin(np.outer(t, [1.0, 1.3, 0.7, 2.0, 0.4]))) / step) * step
    )
    tau = rng.normal(0, 2, (len(t), 5))
    force = rng.normal(0, 3, (len(t), 3))
    state = _core.VelocityObserverState(observer)
    observer.reset(q_measured[0], state)
    estimates = []
    for k in range(len(t)):
        observer.correct(q_measured[k], state)
        estimates.append(state.v)
        observer.predict(tau[k], force[k], state)
    model = models.load("l-exos").pinocchio_model()
    expected = numpy_velocity_observer(
        model, model.getFrameId("handle_sensor"), (alpha, beta, gamma), dt, q_measured, tau, force
    )
    np.testing.assert_allclose(np.array(estimates), expected, rtol=0, atol=1e-9)
    with pytest.raises(ValueError, match="tau must have 5 entries, got 4"):
        observer.predict(np.zeros(4), np.zeros(3), state)


def numpy_levant(f, dt, order, lipschitz, lambdas):
    """Levant's differentiator (2003, Eq. 6) sampled as Livne and Levant (2014) say, written from
    the papers in numpy: z (steps, signals, order + 1) after each reading of f (steps, signals)."""
    from math import factorial

    z = np.zeros((f.shape[1], order + 1))
    z[:, 0] = f[0]
    out = []
    for reading in f:
        v = np.zeros_like(z)
        previous = reading
        for i in range(order):
            e = z[:, i] - previous
            layer = order + 1 - i
            v[:, i] = (
                -lambdas[order - i]
                * lipschitz ** (1 / layer)
                * np.abs(e) ** ((layer - 1) / layer)
                * np.sign(e)
                + z[:, i + 1]
            )
            previous = v[:, i]
        v[:, order] = -lambdas[0] * lipschitz * np.sign(z[:, order] - previous)
        z = (
            z
            + dt * v
            + np.stack(
                [
                    sum(dt**m / factorial(m) * z[:, i + m] for m in range(2, order + 1 - i))
                    + np.zeros(len(reading))
                    for i in range(order + 1)
                ],
                axis=1,
            )
        )
        out.append(z.copy())
    return np.array(out)


@pytest.mark.parametrize("order", [1, 2, 3, 5])
def test_levant_differentiator_against_numpy(order):
    dt, lipschitz = 3e-4, 200.0
    assert list(_core.LevantDifferentiator.lambdas) == [
        1.1,
        1.5,
        2.0,
        3.0,
        5.0,
        8.0,
    ]  # Levant 2003 Sec. 5
    d = _core.LevantDifferentiator(
        3, make(_core.LevantDifferentiatorParams, dt=dt, order=order, lipschitz=lipschitz)
    )
    t = np.arange(3000) * dt
    step = 2 * np.pi / 163840
    f = np.round((0.2 + 0.3 * np.sin(np.outer(t, [1.0, 2.3, 4.1]))) / step) * step
    state = _core.LevantDifferentiatorState(d)
    d.reset(f[0], state)
    got = []
    for reading in f:
        d.update(reading, state)
        got.append(state.z)
    np.testing.assert_allclose(
        np.array(got),
        numpy_levant(f, dt, order, lipschitz, _core.LevantDifferentiator.lambdas),
        rtol=1e-10,
        atol=1e-10,
    )
    with pytest.raises(ValueError, match="f must have 3 entries, got 2"):
        d.update(np.zeros(2), state)


@pytest.mark.parametrize("sensor", [0, 1, 2])
def test_eq17s_f_is_the_end_effector_contact_wrench(sensor):
    """Seed 000 Eq. (2): f is "the contact force and torque in the end-effector" and enters the
    dynamics as -J_1^T f; Eq. (17) adds f to u_x, and u = J^T u_x (18), so the torque changes by
    J_1^T f = -J_1^T f_h for the user's wrench f_h on the handle (Force Sensor-3, "mounted on the
    handle at the hand", at the task frame), and by nothing for a cuff's: the fused f_d of the
    three sensors is the reference generator's input (Sec. III), not Eq. (17)'s f. A fixed
    reference, so the fused wrench moves nothing else. J_1 from pinocchio, not the pipeline."""
    from exoctl import bench

    robot, params, _ = bench.build_pipeline()
    params.reference = _core.ReferenceKind.fixed
    params.controller.force_feedthrough = True
    params.contact_sensor = 2
    pipeline = _core.TaskSpacePipeline(str(robot.mjcf_path), params)
    q = np.clip(
        np.array([0.3, 0.4, 0.1, 1.2, 0.2, -0.1, 0.1]), robot.joint_lower, robot.joint_upper
    )
    wrench = np.array([[1.5, -0.7, 2.0], [0.05, 0.1, -0.08]])  # force N, torque N m, sensor frame

    def tau(forces, torques):
        state, out = _core.TaskSpacePipelineState(pipeline), _core.TaskSpacePipelineOutput(pipeline)
        pipeline.reset(q, state)
        pipeline.update(q, np.zeros(7), forces, torques, state, out)
        assert not out.fault
        return out.tau.copy()

    forces, torques = np.zeros((3, 3)), np.zeros((3, 3))
    forces[:, sensor], torques[:, sensor] = wrench
    change = tau(forces, torques) - tau(np.zeros((3, 3)), np.zeros((3, 3)))
    pm = robot.pinocchio_model()
    pd = pm.createData()
    pin.framesForwardKinematics(pm, pd, q)
    if sensor != 2:
        np.testing.assert_array_equal(change, 0.0)
        return
    R = pd.oMf[pm.getFrameId("handle_sensor")].rotation
    J1 = pin.computeFrameJacobian(pm, pd, q, pm.getFrameId("end_effector"), pin.LOCAL_WORLD_ALIGNED)
    f_h = np.r_[R @ wrench[0], R @ wrench[1]]
    assert np.max(np.abs(J1.T @ f_h)) > 0.1  # the handle's wrench loads the joints
    np.testing.assert_allclose(change, -J1.T @ f_h, rtol=0, atol=1e-12)


def test_force_feedthrough_needs_the_end_effector_sensor():
    from exoctl import bench

    robot, params, _ = bench.build_pipeline()
    params.controller.force_feedthrough = True
    for contact in (-1, 3):
        params.contact_sensor = contact
        with pytest.raises(ValueError, match="contact_sensor"):
            _core.TaskSpacePipeline(str(robot.mjcf_path), params)
    params.contact_sensor = 2
    _core.TaskSpacePipeline(str(robot.mjcf_path), params)
