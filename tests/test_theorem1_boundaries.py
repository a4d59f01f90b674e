"""Each of Eq. (21)'s inequalities (seed 000, Theorem 1) and the proof's alpha interval at its
boundary: a case just inside and one just outside, with every bound recomputed here from the
paper's text, not from ``theorem1``:

    lambda_m(K_p) >= 3/2 k_g
    lambda_M(K_i) <= beta lambda_m(K_p) / lambda_M(M_x)
    lambda_m(K_d) >= beta + lambda_M(M_x),        beta = sqrt(lambda_m(M_x) lambda_m(K_p) / 3)

and, after Eq. (22)-(24), the interval for alpha that the proof needs:
3 / (lambda_m(K_i^-1) lambda_m(K_p)) <= alpha <= beta / lambda_M(M_x), with
lambda_m(K_i^-1) = 1 / lambda_M(K_i).

The gains are unequal diagonals, so that min and max are not interchangeable, and a step of
1e-9 relative (above ``theorem1``'s 1e-12 rounding slack) separates inside from outside.
"""

import math

import numpy as np
import pytest

from exoctl.design import theorem1

# Made-up constants [E]: only the arithmetic is under test.
LAMBDA_MIN_MX, LAMBDA_MAX_MX, K_G, K_C = 2.0, 5.0, 10.0, 3.0
DESIGN = {"lambda_min_Mx": LAMBDA_MIN_MX, "lambda_max_Mx": LAMBDA_MAX_MX, "k_g": K_G, "k_c": K_C}
STEP = 1e-9


def paper_beta(kp_min):
    return math.sqrt(LAMBDA_MIN_MX * kp_min / 3)


def verdict(Kp, Ki, Kd, **kw):
    return {c["name"]: c["holds"] for c in theorem1.conditions(DESIGN, Kp, Ki, Kd, **kw)}


def gains(kp_min):
    """Gains that satisfy everything with room, for lambda_m(K_p) = kp_min: K_i a tenth of the
    alpha interval's bound (beta lambda_m(K_p) / (3 lambda_M(M_x))), K_d twice its bound."""
    beta = paper_beta(kp_min)
    ki_alpha = beta * kp_min / (3 * LAMBDA_MAX_MX)
    return (
        np.array([kp_min, 2.5 * kp_min, 4 * kp_min]),
        np.array([0.01, 0.05, 0.1]) * ki_alpha,
        np.array([4.0, 2.0, 3.0]) * (beta + LAMBDA_MAX_MX),
    )


ALL = {"Kp": True, "Ki": True, "Kd": True, "alpha": True}


def test_kp_condition_at_three_halves_k_g():
    bound = 1.5 * K_G
    for factor, holds in ((1 + STEP, True), (1.0, True), (1 - STEP, False)):
        Kp, Ki, Kd = gains(bound * factor)
        assert verdict(Kp, Ki, Kd) == {**ALL, "Kp": holds}, factor
    # The example: K_p = 1.2 k_g fails the K_p condition alone.
    Kp, Ki, Kd = gains(1.2 * K_G)
    assert verdict(Kp, Ki, Kd) == {**ALL, "Kp": False}
    # Only lambda_m(K_p) counts: a larger entry elsewhere does not rescue it.
    Kp[1] = 100 * K_G
    assert verdict(Kp, Ki, Kd)["Kp"] is False


def test_kp_condition_with_remark_2s_k_g_tilde():
    # Remark 2: with gravity compensation the condition reads lambda_m(K_p) >= 3/2 k~_g.
    k_g_tilde = 0.1 * K_G
    for factor, holds in ((1 + STEP, True), (1 - STEP, False)):
        Kp, Ki, Kd = gains(1.5 * k_g_tilde * factor)
        assert verdict(Kp, Ki, Kd, k_g=k_g_tilde) == {**ALL, "Kp": holds}, factor


@pytest.mark.parametrize("kp_min", [16.0, 40.0])
def test_ki_condition_at_beta_kp_over_lambda_max(kp_min):
    Kp, Ki, Kd = gains(kp_min)
    bound = paper_beta(kp_min) * kp_min / LAMBDA_MAX_MX
    for factor, holds in ((1 - STEP, True), (1.0, True), (1 + STEP, False)):
        Ki_case = np.array([0.2 * bound, bound * factor, 0.5 * bound])  # lambda_M is the middle
        # The alpha interval needs K_i three times smaller: it fails on both sides here.
        assert verdict(Kp, Ki_case, Kd) == {**ALL, "Ki": holds, "alpha": False}, factor


@pytest.mark.parametrize("kp_min", [16.0, 40.0])
def test_kd_condition_at_beta_plus_lambda_max(kp_min):
    Kp, Ki, Kd = gains(kp_min)
    bound = paper_beta(kp_min) + LAMBDA_MAX_MX
    for factor, holds in ((1 + STEP, True), (1.0, True), (1 - STEP, False)):
        Kd_case = np.array([3 * bound, bound * factor, 2 * bound])  # lambda_m is the middle
        assert verdict(Kp, Ki, Kd_case) == {**ALL, "Kd": holds}, factor


@pytest.mark.parametrize("kp_min", [16.0, 40.0])
def test_alpha_interval_at_a_third_of_the_ki_bound(kp_min):
    Kp, Ki, Kd = gains(kp_min)
    # 3 lambda_M(K_i) / lambda_m(K_p) <= beta / lambda_M(M_x)
    bound = paper_beta(kp_min) * kp_min / (3 * LAMBDA_MAX_MX)
    for factor, holds in ((1 - STEP, True), (1.0, True), (1 + STEP, False)):
        Ki_case = np.array([bound * factor, 0.1 * bound, 0.3 * bound])
        assert verdict(Kp, Ki_case, Kd) == {**ALL, "alpha": holds}, factor


def test_beta_uses_lambda_min_of_kp_and_mx():
    Kp, Ki, Kd = gains(20.0)
    for c in theorem1.conditions(DESIGN, Kp, Ki, Kd):
        assert c["beta"] == pytest.approx(math.sqrt(LAMBDA_MIN_MX * 20.0 / 3), rel=1e-15)


def test_proposed_gains_sit_on_the_stated_bounds():
    # propose(): K_p = kp_factor 3/2 k_g, K_i a third of Eq. (21)'s bound (the alpha interval's
    # edge), K_d = beta + lambda_M(M_x), sigma = lambda_M(M_x) / (alpha k_c),
    # alpha = beta / lambda_M(M_x).
    p = theorem1.propose(DESIGN, 3, kp_factor=1.0)
    kp = 1.5 * K_G
    beta = paper_beta(kp)
    assert p["Kp"] == pytest.approx([kp] * 3, rel=1e-15)
    assert p["Ki"] == pytest.approx([beta * kp / (3 * LAMBDA_MAX_MX)] * 3, rel=1e-15)
    assert p["Kd"] == pytest.approx([beta + LAMBDA_MAX_MX] * 3, rel=1e-15)
    alpha = beta / LAMBDA_MAX_MX
    assert p["alpha"] == pytest.approx(alpha, rel=1e-15)
    assert p["sigma"] == pytest.approx(LAMBDA_MAX_MX / (alpha * K_C), rel=1e-15)
    assert verdict(p["Kp"], p["Ki"], p["Kd"]) == ALL
    assert theorem1.propose(DESIGN, 3)["Kp"] == pytest.approx([2 * kp] * 3, rel=1e-15)
