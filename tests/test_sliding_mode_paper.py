"""Seed 003's whole force/position law, Eqs. (8)-(16), written from the paper's text and compared
with the C++ controller step by step at 1e-9.

Written from the print, not from sliding_mode.cpp: the torque is Eq. (16)'s first form,

    tau = -K_d S_r + J_phi^T / (J_phi J_phi^T)
                     (-lambda_d + eta S_vF + eta S_dF + eta tanh(mu S_qF)),

which the controller does not compute (it uses the second form, where S_dF cancels), and S_dF is
Eq. (15), S_F(t0) exp(-rho_1 (t - t0)), with S_F(t0) the force surface of the first sample.

Sampling: every integral from t0 is the rectangle sum that includes the current sample,
int_{t0}^{t_k} f = sum_{j<=k} dt f(t_j). So at the first sample Delta_F = dt (lambda - lambda_d)
and S_F(t0) = dt (1 + alpha_2 dt) (lambda - lambda_d)(t0): not 0 unless the force starts on target.

Readings shared with the header of sliding_mode.hpp (each stated there with its reason): J_phi^I
is J_phi^T; ||J_phi J_phi^T|| of the 1 x n row J_phi is the scalar J_phi J_phi^T; (9)'s sign of
beta; p_0 in (13) is rho_0; the two lower limits of Delta_F2 coincide; with the time-base
generator alpha_1(t) = alpha_1 + a(t), alpha_2(t) = alpha_2 + a(t), with a(t) from Parra-Vega's
formula (shared/REFERENCE.md) recomputed here; and, only where J_phi changes between samples,
gamma_1 int(sgn(S_qp)) is kept tangent (Q applied to it every sample). With a constant J_phi
that reading changes nothing, and the first case below uses the print alone.
"""

import numpy as np
import pytest

from exoctl import _core
from exoctl.params import make

N, DT = 4, 3e-4
K_D = np.array([10.0, 8.0, 12.0, 6.0])
ALPHA_1 = np.array([25.0, 20.0, 30.0, 25.0])
GAMMA_1 = np.array([0.5, 0.3, 0.8, 0.4])
ALPHA_2, GAMMA_2, RHO_0, ETA, BETA, MU = 4.0, 0.05, 200.0, 3.1, 0.8, 10.0
TBG = {"convergence_time": 0.02, "alpha0": 1.5, "delta": 0.01}


def tbg_alpha(t):
    """Parra-Vega's time-base generator: alpha0 xi_dot / (1 - xi + delta), xi = 10s^3-15s^4+6s^5."""
    tb, a0, delta = TBG["convergence_time"], TBG["alpha0"], TBG["delta"]
    if t >= tb:
        return 0.0
    s = t / tb
    xi = 10 * s**3 - 15 * s**4 + 6 * s**5
    xi_dot = (30 * s**2 - 60 * s**3 + 30 * s**4) / tb
    return a0 * xi_dot / (1 - xi + delta)


def paper_law(steps, rho_1, use_tbg, tangent):
    sgn_p = np.zeros(N)  # int sgn(S_qp)
    dF = dF2 = sgn_F = 0.0
    t0 = S_p0 = S_F0 = None
    out = []
    for t, q, dq, qd, dqd, lam, lamd, J in steps:
        a = tbg_alpha(0.0 if t0 is None else t - t0) if use_tbg else 0.0
        alpha_1, alpha_2 = ALPHA_1 + a, ALPHA_2 + a
        # (12), (13)
        S_p = (dq - dqd) + alpha_1 * (q - qd)
        # Delta_F, Delta_F2 and (14)
        dF += DT * (lam - lamd)
        dF2 += DT * dF
        S_F = dF + alpha_2 * dF2
        if t0 is None:
            t0, S_p0, S_F0 = t, S_p.copy(), S_F
        S_dp = S_p0 * np.exp(-RHO_0 * (t - t0))
        S_qp = S_p - S_dp
        # (15)
        S_dF = S_F0 * np.exp(-rho_1 * (t - t0))
        S_qF = S_F - S_dF
        Q = np.eye(N) - np.outer(J, J) / (J @ J)
        sgn_p += DT * np.sign(S_qp)
        if tangent:
            sgn_p = Q @ (GAMMA_1 * sgn_p) / GAMMA_1
        sgn_F += DT * np.sign(S_qF)
        # (10), (11)
        S_vp = S_qp + GAMMA_1 * sgn_p
        S_vF = S_qF + GAMMA_2 * sgn_F
        # (9) and (8) with (9)'s sign of beta
        S_r = Q @ S_vp - BETA * J * S_vF
        qdot_r = Q @ (dqd - alpha_1 * (q - qd) + S_dp - GAMMA_1 * sgn_p) + BETA * J * S_vF
        # (16), first form
        tau = -K_D * S_r + J / (J @ J) * (
            -lamd + ETA * S_vF + ETA * S_dF + ETA * np.tanh(MU * S_qF)
        )
        out.append(
            {"tau": tau, "S_dF": S_dF, "S_qF": S_qF, "S_vF": S_vF, "S_r": S_r, "qdot_r": qdot_r}
        )
    return out


def controller(rho_1, use_tbg):
    return _core.SlidingModeForcePosition(
        N,
        make(
            _core.SlidingModeParams,
            dt=DT,
            Kd=K_D,
            alpha1=ALPHA_1,
            gamma1=GAMMA_1,
            alpha2=ALPHA_2,
            gamma2=GAMMA_2,
            rho_position=RHO_0,
            rho_force=rho_1,
            eta=ETA,
            beta=BETA,
            mu=MU,
            force_control=True,
            torque_limit=np.full(N, 1e9),
            use_time_base_generator=use_tbg,
            time_base_generator=make(_core.TimeBaseGeneratorParams, **TBG),
        ),
    )


def trajectory(seed, moving_jacobian, samples=200):
    """A smooth arm motion with a force that starts far from lambda_d (0 against 2.5 N, as when
    the hand has not pressed yet) and approaches it, plus a little noise."""
    rng = np.random.default_rng(seed)
    J0, dJ = rng.normal(size=N), rng.normal(size=N)
    q0, w = rng.normal(size=N), rng.uniform(1, 5, N)
    steps = []
    for k in range(samples):
        t = 0.5 + k * DT
        s = k * DT
        q = q0 + 0.05 * np.sin(w * s)
        dq = 0.05 * w * np.cos(w * s) + 1e-3 * rng.normal(size=N)
        qd, dqd = q0 + 0.01, np.zeros(N)
        lamd = 2.5 + 0.23 * np.sin(2 * np.pi * t / 6)
        lam = 2.5 * (1 - np.exp(-s / 0.01)) + 0.05 * rng.normal()
        J = J0 + (0.2 * np.sin(3 * s) * dJ if moving_jacobian else 0.0)
        steps.append((t, q, dq, qd, dqd, lam, lamd, J))
    return steps


def run(smc, steps):
    state, output = _core.SlidingModeState(N), _core.SlidingModeOutput(N)
    rows = []
    for t, q, dq, qd, dqd, lam, lamd, J in steps:
        smc.update(
            time=t,
            q=q,
            dq=dq,
            q_desired=qd,
            dq_desired=dqd,
            lambda_measured=lam,
            lambda_desired=lamd,
            constraint_jacobian=J,
            state=state,
            output=output,
        )
        rows.append(
            {
                "tau": np.array(output.tau),
                "S_dF": output.S_dF,
                "S_qF": output.S_qF,
                "S_vF": output.S_vF,
                "S_r": np.array(output.S_r),
                "qdot_r": np.array(output.qdot_r),
            }
        )
    return rows


@pytest.mark.parametrize(
    "moving_jacobian, use_tbg, rho_1",
    [(False, False, 200.0), (True, False, 200.0), (True, True, 200.0), (True, False, 20.0)],
)
def test_whole_law_against_the_papers_text(moving_jacobian, use_tbg, rho_1):
    steps = trajectory(7, moving_jacobian)
    expected = paper_law(steps, rho_1, use_tbg, tangent=moving_jacobian)
    got = run(controller(rho_1, use_tbg), steps)
    lam0, lamd0 = steps[0][5], steps[0][6]
    alpha_2_t0 = ALPHA_2 + (tbg_alpha(0.0) if use_tbg else 0.0)
    # S_F(t0) = dt (1 + alpha_2 dt) (lambda - lambda_d)(t0), by hand.
    assert expected[0]["S_dF"] == pytest.approx(
        DT * (1 + alpha_2_t0 * DT) * (lam0 - lamd0), rel=1e-12
    )
    for k, (e, g) in enumerate(zip(expected, got, strict=True)):
        for key in ("S_dF", "S_qF", "S_vF"):
            assert g[key] == pytest.approx(e[key], rel=1e-9, abs=1e-13), (k, key)
        for key in ("S_r", "qdot_r", "tau"):
            np.testing.assert_allclose(g[key], e[key], rtol=1e-9, atol=1e-9, err_msg=f"{k} {key}")
    # S_qF(t0) = 0: no reaching phase for the force surface, as S_qp(t0) = 0 for the position.
    assert got[0]["S_qF"] == 0.0


def test_rho_1_changes_the_torque():
    steps = trajectory(11, moving_jacobian=True)
    torques = {}
    for rho_1 in (1.0, 200.0, 1e4):
        got = run(controller(rho_1, False), steps)
        expected = paper_law(steps, rho_1, False, tangent=True)
        for e, g in zip(expected, got, strict=True):
            np.testing.assert_allclose(g["tau"], e["tau"], rtol=1e-9, atol=1e-9)
        torques[rho_1] = np.array([g["tau"] for g in got])
    # S_F(t0) = -2.5 N x 3e-4 s: S_qF differs by up to 7.5e-4 N s between the rho_1, which
    # moves eta tanh(mu S_qF) / |J_phi|^2 and beta K_d S_vF by far more than rounding.
    for a, b in ((1.0, 200.0), (200.0, 1e4), (1.0, 1e4)):
        assert np.abs(torques[a] - torques[b]).max() > 1e-3, (a, b)
