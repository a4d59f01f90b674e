"""exoctl.design.stability: the coupled loop against an independent assembly from transfer
functions, closed forms of margins, the seed's Fig. 4 loop as a limit, and the CLI's errors."""

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.signal import residue

from cli_process import assert_one_line_error, exoctl_in_process
from exoctl.design import stability as st

PERSON = st.Person(K_m=135.0, T_m=0.0641, xi_m=0.373, endpoint_damping=6.45)
AXIS = st.AxisPlant(
    robot_mass=3.0,
    robot_damping=2.0,
    human_mass=0.8,
    coupling_stiffness=3000.0,
    coupling_damping=30.0,
)
PID = st.Controller(
    dt=1e-3,
    Kp=2000.0,
    Ki=2000.0,
    Kd=60.0,
    B_a=0.00354,
    D_a=0.00988,
    M_a=1.45e-6,
    derivative_cutoff_hz=20.0,
    velocity_cutoff_hz=50.0,
    velocity_order=2,
)


def zoh_response(num, den, dt):
    """z -> P_d(z), the zero-order-hold equivalent of num(s) / den(s), by partial fractions:
    P_d(z) = (1 - 1/z) sum_i r_i z / (z - e^{p_i dt}) over the simple poles p_i (and 0) of
    P(s) / s with residues r_i (scipy.signal.residue); evaluated term by term, which stays
    accurate where the poles crowd around z = 1."""
    r, p, k = residue(num, np.polymul(den, [1.0, 0.0]))
    assert len(k) == 0 and len(set(np.round(p, 9))) == len(p)

    def P(z):
        return (1 - 1 / z) * sum(
            ri * z / (z - np.exp(pi * dt)) for ri, pi in zip(r, p, strict=True)
        )

    return P


def return_ratio(axis, person, c):
    """L(z) of the loop broken at the actuator, written from the physics and evaluated point by
    point: the closed-loop poles are the roots of 1 - L(z) = 0 (u returns to itself through the
    plant, the delay and the controller).

    With H = T^2 s^2 + 2 xi T s + 1: Zr = m_r s^2 + b_r s, Zc = K_c + B_c s,
    Zh H = (m_h s^2 + B_e s) H + K_m; x_r = u (Zh + Zc) / den, F_c = -u Zc Zh / den,
    den = Zr (Zh + Zc) + Zc Zh (all multiplied by H), each held by a zero-order hold
    (`zoh_response`). The controller: the reference generator with Tustin's
    s = (2 / dt) (z - 1) / (z + 1), the velocity filter and the PID integral in their z forms,
    z^-d on both measurements."""
    dt, mul, add = c.dt, np.polymul, np.polyadd
    Hd = [person.T_m**2, 2 * person.xi_m * person.T_m, 1.0]
    Zr = [axis.robot_mass, axis.robot_damping, 0.0]
    Zc = [axis.coupling_damping, axis.coupling_stiffness]
    ZhH = add(mul([axis.human_mass, person.endpoint_damping, 0.0], Hd), [person.K_m])
    sumH = add(ZhH, mul(Zc, Hd))  # (Zh + Zc) H
    den = add(mul(Zr, sumH), mul(Zc, ZhH))
    P_x, P_f = zoh_response(sumH, den, dt), zoh_response(-mul(Zc, ZhH), den, dt)
    wc = 2 * math.pi * c.derivative_cutoff_hz
    a = 1 - math.exp(-2 * math.pi * c.velocity_cutoff_hz * dt)

    def L(z):
        s = 2 / dt * (z - 1) / (z + 1)
        if c.reference == "pid-admittance":
            v = c.B_a + c.D_a / s + c.M_a * wc * s / (s + wc)
        else:
            v = s / (c.M_i * s**2 + c.B_i * s + c.D_i)
        velocity = (z - 1) / (dt * z) * (a * z / (z - (1 - a))) ** c.velocity_order
        pid = c.Kp + c.Ki * dt * z / (z - 1)
        C_f, C_x = pid * v / s + c.Kd * v, -pid - c.Kd * velocity
        return z ** (-c.delay) * (C_f * P_f(z) + C_x * P_x(z))

    return L


def assert_poles_are_roots(axis, person, c, smallest=0.5):
    """Every closed-loop pole of the module with |z| > smallest solves 1 = L(z)."""
    L = return_ratio(axis, person, c)
    poles = np.linalg.eigvals(st.closed_loop(axis, person, c))
    checked = 0
    for z in poles[np.abs(poles) > smallest]:
        value = L(complex(z))
        assert abs(1 - value) < 1e-9 * (1 + abs(value)), (z, value)
        checked += 1
    assert checked >= 6


@pytest.mark.parametrize(
    "person, c",
    [
        (PERSON, PID),
        (replace(PERSON, K_m=900.0), PID),  # beyond the critical stiffness
        (PERSON, replace(PID, delay=4)),
        (
            replace(PERSON, K_m=400.0),
            replace(PID, reference="impedance-filter", M_i=1.0, B_i=20.0, D_i=100.0, delay=2),
        ),
    ],
)
def test_closed_loop_poles_solve_the_transfer_function_loop(person, c):
    assert_poles_are_roots(AXIS, person, c)


def test_critical_stiffness_puts_a_pole_of_the_transfer_function_loop_on_the_unit_circle():
    k = st.critical_stiffness(AXIS, PERSON, PID)["high"]
    person = replace(PERSON, K_m=k)
    poles = np.linalg.eigvals(st.closed_loop(AXIS, person, PID))
    z = complex(poles[np.argmax(np.abs(poles))])
    assert abs(z) == pytest.approx(1.0, abs=1e-7)
    value = return_ratio(AXIS, person, PID)(z)
    assert abs(1 - value) < 1e-6 * (1 + abs(value))
    assert st.stable(AXIS, replace(PERSON, K_m=0.99 * k), PID)
    assert not st.stable(AXIS, replace(PERSON, K_m=1.01 * k), PID)


def fig4_critical_stiffness(T, xi, B, D, M):
    """Routh-Hurwitz on the seed's Fig. 4 loop, 1 + A H = 0 with A = (M s^2 + B s + D) / s^2:
    T^2 s^4 + 2 xi T s^3 + (1 + K M) s^2 + K B s + K D, stable while a3 a2 a1 > a4 a1^2 + a3^2 a0,
    i.e. (dividing by K) a3 B + a3 M B K - T^2 B^2 K - a3^2 D > 0 with a3 = 2 xi T."""
    a3 = 2 * xi * T
    return (a3 * B - a3**2 * D) / (T**2 * B**2 - a3 * M * B)


def test_stiff_robot_and_rigid_cuffs_give_the_seed_fig4_loop():
    """A robot that tracks x_d (Kp = 1e6 on 1 kg, critically damped, sampled at 10 us), rigid
    cuffs (1e8 N/m on a 1 g hand) and no endpoint viscosity: the coupled loop is the Fig. 4
    loop of admittance x human, whose critical K_m has a closed form."""
    person = st.Person(K_m=135.0, T_m=0.0641, xi_m=0.373, endpoint_damping=0.0)
    axis = st.AxisPlant(1.0, 0.0, 1e-3, 1e8, 2e3)
    c = st.Controller(
        dt=1e-5,
        Kp=1e6,
        Ki=0.0,
        Kd=2e3,
        B_a=0.00354,
        D_a=0.00988,
        M_a=1.45e-6,
        derivative_cutoff_hz=2000.0,
    )
    expected = fig4_critical_stiffness(0.0641, 0.373, 0.00354, 0.00988, 1.45e-6)
    assert st.critical_stiffness(axis, person, c)["high"] == pytest.approx(expected, rel=0.01)


def integrator_loop(k, dt):
    """L(z) = k dt / (z - 1) as (A, B, C) with L = -C (zI - A)^-1 B."""
    return np.array([[1.0]]), np.array([[dt]]), np.array([[-k]])


def test_crossover_of_a_discrete_integrator():
    """|k dt / (e^{j w dt} - 1)| = 1 at w dt = 2 asin(k dt / 2); the phase of 1 / (e^{j th} - 1)
    is -(90 deg + th / 2), so PM = 90 deg - th / 2 and its delay PM / w."""
    k, dt = 50.0, 1e-3
    (crossing,) = st.crossovers(*integrator_loop(k, dt), dt)
    theta = 2 * math.asin(k * dt / 2)
    assert crossing["omega_rad_s"] == pytest.approx(theta / dt, rel=1e-5)
    assert crossing["phase_margin_deg"] == pytest.approx(90 - math.degrees(theta) / 2, abs=1e-3)
    assert crossing["delay_s"] == pytest.approx(
        math.radians(90 - math.degrees(theta) / 2) / (theta / dt), rel=1e-4
    )


def test_gain_margin_of_a_discrete_integrator():
    """Closed with gain g: z = 1 - g k dt, stable for 0 < g < 2 / (k dt)."""
    k, dt = 50.0, 1e-3
    m = st.gain_margins(*integrator_loop(k, dt))
    assert m["upper"] == pytest.approx(2 / (k * dt), rel=1e-7)
    assert m["lower"] is None  # stable for every gain down to the search bound


def test_delay_margin_is_the_first_unstable_delay():
    d = st.critical_delay(AXIS, PERSON, PID)
    assert d is not None
    assert st.stable(AXIS, PERSON, replace(PID, delay=d - 1))
    assert not st.stable(AXIS, PERSON, replace(PID, delay=d))
    assert st.margins(AXIS, PERSON, PID)["delay_margin_s"] == pytest.approx(d * PID.dt)


def test_port_admittance_of_a_free_mass():
    """No control: Y(z) = ((1 - e^{-b dt/m}) / b) / (z - e^{-b dt/m}) for a held force."""
    m, b, dt = 3.0, 2.0, 1e-3
    c = st.Controller(dt=dt, Kp=0.0, Ki=0.0, Kd=0.0, reference="position-hold")
    Y = st.port_admittance(st.AxisPlant(m, b, 1.0, 1.0, 0.0), c)
    a = math.exp(-b * dt / m)
    for w in (1.0, 100.0, 3000.0):
        z = np.exp(1j * w * dt)
        assert complex(Y(z)) == pytest.approx((1 - a) / b / (z - a), rel=1e-9)


def test_stable_interval_brackets_the_change():
    r = st.stable_interval(lambda v: 2.0 < v < 7.0, 3.0, (1e-3, 1e3))
    assert r["nominal_stable"]
    assert r["low"] == pytest.approx(2.0, rel=1e-6) and r["high"] == pytest.approx(7.0, rel=1e-6)
    assert st.stable_interval(lambda v: True, 3.0, (1e-3, 1e3))["high"] is None
    assert not st.stable_interval(lambda v: v > 5, 3.0, (1e-3, 1e3))["nominal_stable"]


def test_bad_inputs_are_one_line_errors():
    assert_one_line_error(
        exoctl_in_process("design", "stability", "exoul7-regulation"), "has no admittance"
    )
    assert_one_line_error(
        exoctl_in_process(
            "design", "stability", "exoul7-admittance", "--set", "plant.human.K_m=-1"
        ),
        "K_m",
    )
    with pytest.raises(st.ConfigError, match="delay"):
        replace(PID, delay=-1)
    with pytest.raises(st.ConfigError, match="unknown reference"):
        replace(PID, reference="spring")


def test_non_passive_band_of_a_known_admittance():
    """Y(z) = 1 - 2 / z: Re Y = 1 - 2 cos(w dt) < 0 exactly for w dt < pi / 3."""
    import control

    dt = 1e-3
    Y = control.ss([[0.0]], [[1.0]], [[-2.0]], [[1.0]], dt)
    omega = np.geomspace(1.0, math.pi / dt, 2000)
    ((start, end),) = st.non_passive_bands(Y, omega)
    edge = math.pi / 3 / dt
    assert start == omega[0]
    assert end == omega[omega < edge][-1]
    assert st.non_passive_bands(control.ss([[0.0]], [[1.0]], [[0.5]], [[1.0]], dt), omega) == []


def test_the_whole_arm_prediction_against_the_frictionless_simulation():
    """The whole-arm loop's critical K_m against MuJoCo's closed loop (an independent, nonlinear
    computation) with the one thing the linear model leaves out switched off, Coulomb friction:
    the person at 0.9x decays, at 1.1x grows (BENCHMARKS.md, issue 29: the simulated boundary
    is 1.02-1.06x the prediction; with the friction on it moves to 1.24-1.28x)."""
    import sys
    from pathlib import Path

    from exoctl import scenarios

    sys.path.insert(0, str(Path(__file__).parents[1] / "benchmarks"))
    import coupled_stability as bench

    base = [*bench.BASE, "plant.coulomb_friction_nm=0.0"]
    config = scenarios.load("exoul7-admittance", base)
    from exoctl.scenarios import stability as scenario_stability

    loop = scenario_stability.multibody_loop(config)
    k = loop.critical_stiffness(scenario_stability.scenario_person(config))["high"]
    assert 950 < k < 1100  # the value of BENCHMARKS.md's table, 1016 N/m
    for scale, grows in ((0.9, False), (1.1, True)):
        run = scenarios.load("exoul7-admittance", [*base, f"plant.human.K_m={scale * k}"])
        growth, _ = bench.growth(run, 10.0)
        assert (growth > 1) == grows, (scale, growth)


def test_a_critical_value_is_shown_in_words_when_there_is_none():
    # A person the loop is unstable with has no critical K_m above its own (the search's nominal
    # point fails); a loop stable up to the searched bound has none below it. Neither is "nan".
    def shown(v):
        return f"{v:.3g}"

    assert st.critical_text(None, False, shown) == (
        "beyond the boundary: unstable at this person's own K_m"
    )
    assert st.critical_text(math.nan, False, shown) == st.BEYOND_BOUNDARY
    assert st.critical_text(None, True, shown) == "none up to K_m 100000 N/m"
    assert st.critical_text(7.52, True, shown) == "7.52"
