"""Issue 14's experiments on seed 000's admittance claims: the Fig. 4 loop's steady force in closed
form, the experiment's limits, and a short steady-state run against the laws it must obey."""

import json
import math

import numpy as np
import pytest

from cli_process import assert_one_line_error, exoctl_in_process
from exoctl import scenarios
from exoctl.design import admittance
from exoctl.errors import ConfigError
from exoctl.scenarios import admittance_design
from exoctl.scenarios.kinds import exoul7_admittance_steady as steady
from exoctl.scenarios.kinds import exoul7_admittance_tuning as tuning

# The plant's default human (REFERENCE.md's trial M = 0.554 kg, B = 6.45 N s/m, K = 135 N/m).
HUMAN = admittance.HumanImpedance(
    K_m=135.0, T_m=math.sqrt(0.554 / 135.0), xi_m=6.45 / (2 * math.sqrt(135.0 * 0.554))
)


def quartic_stability_limit_D(human, B, M):
    """The integral gain D_a at which s^2 (T^2 s^2 + 2 xi T s + 1) + K (M s^2 + B s + D) loses
    stability (Routh-Hurwitz of a4 s^4 + a3 s^3 + a2 s^2 + a1 s + a0:
    (a3 a2 - a4 a1) a1 = a3^2 a0)."""
    a4, a3, a2, a1 = human.T_m**2, 2 * human.xi_m * human.T_m, 1 + human.K_m * M, human.K_m * B
    return (a3 * a2 - a4 * a1) * a1 / (a3**2 * human.K_m)


def test_steady_force_per_offset_of_each_reference_generator_in_closed_form():
    # PID admittance: A(s) has a double integrator, so f_d / r -> 0; impedance filter:
    # f = K (r - x), x = f / D  =>  f / r = K D / (K + D); position hold: f / r = K.
    assert admittance.steady_force_per_offset(admittance.loop(HUMAN, admittance.tune(HUMAN))) == 0.0
    for D in (50.0, 100.0, 400.0):
        tfs = admittance.impedance_filter_loop(HUMAN, 1.0, 20.0, D)
        assert admittance.steady_force_per_offset(tfs) == pytest.approx(
            135.0 * D / (135.0 + D), rel=1e-12
        )
    assert admittance.steady_force_per_offset(
        admittance.impedance_filter_loop(HUMAN, 0, 0, 0)
    ) == pytest.approx(135.0, rel=1e-12)


def test_settling_time_exists_just_inside_the_stability_limit_only():
    g = admittance.tune(HUMAN)
    limit = quartic_stability_limit_D(HUMAN, g.B_a, g.M_a)
    inside = admittance.AdmittanceGains("t", g.K_c, 0, 0, g.B_a, 0.99 * limit, g.M_a)
    outside = admittance.AdmittanceGains("t", g.K_c, 0, 0, g.B_a, 1.01 * limit, g.M_a)
    assert admittance.settling_time(HUMAN, inside) > 0
    with pytest.raises(ConfigError, match="is unstable: it has no settling time"):
        admittance.settling_time(HUMAN, outside)
    # Eq. (16)'s loop: the ~17 s that issue 14 quotes.
    assert admittance.settling_time(HUMAN, g) == pytest.approx(16.93, abs=0.01)


def test_offset_slope_is_the_least_squares_line():
    fit = steady.offset_slope([(0.0, 0.3), (0.01, 0.8), (0.02, 1.3)])
    assert fit["slope_n_per_m"] == pytest.approx(50.0, rel=1e-12)
    assert fit["intercept_n"] == pytest.approx(0.3, rel=1e-12)
    assert steady.offset_slope([(0.01, 0.8), (0.01, 0.9)]) is None


def test_the_hold_is_the_design_tools_settling_time_and_the_window_fits_in_it():
    config = scenarios.load("exoul7-admittance-steady")
    settling = admittance.settling_time(
        HUMAN, admittance.AdmittanceGains("t", 0, 0, 0, 0.00354, 0.00988, 1.45e-6)
    )
    assert admittance_design.hold_s(config) == pytest.approx(5.0 * settling, rel=1e-9)
    hold = admittance_design.hold_s(config)
    scenarios.load("exoul7-admittance-steady", [f"task.window_s={hold - 0.01}"])
    with pytest.raises(ConfigError, match="task.window_s: .* is longer than the hold"):
        scenarios.load("exoul7-admittance-steady", [f"task.window_s={hold + 0.01}"])
    scenarios.load("exoul7-admittance-steady", ["task.hold_settling_times=0.12"])
    with pytest.raises(ConfigError, match="task.hold_settling_times: must be >= 0.1"):
        scenarios.load("exoul7-admittance-steady", ["task.hold_settling_times=0.09"])
    limit = quartic_stability_limit_D(HUMAN, 0.00354, 1.45e-6)
    scenarios.load(
        "exoul7-admittance-steady",
        [f"controller.D_translation={0.99 * limit}", "task.window_s=0.5"],
    )
    with pytest.raises(
        ConfigError, match="controller.B_translation, D_translation, M_translation: .*unstable"
    ):
        scenarios.load("exoul7-admittance-steady", [f"controller.D_translation={1.01 * limit}"])


def test_an_unstable_design_is_one_line_status_2(tmp_path):
    result = exoctl_in_process(
        "run",
        "exoul7-admittance-steady",
        "--out",
        str(tmp_path / "r"),
        "--set",
        "controller.D_translation=1.0",
    )
    assert_one_line_error(result, "is unstable: it has no settling time")
    assert not (tmp_path / "r").exists()


# Eq. (16)'s B_a, D_a, M_a scaled by 10: the same loop shape settling in 1.58 s instead of 16.9 s,
# so a hold of 5 settling times is 7.9 s.
SHORT = [
    "controller.B_translation=0.0354",
    "controller.D_translation=0.0988",
    "controller.M_translation=1.45e-5",
    "task.methods=['pid-admittance', 'impedance-filter']",
    "task.offsets_mm=[[10.0, 0.0, 0.0]]",
    "task.move_time_s=1.0",
]


def test_steady_state_short(tmp_path):
    out = tmp_path / "steady"
    scenarios.run(scenarios.load("exoul7-admittance-steady", SHORT), out, progress=False)
    m = json.loads((out / "metrics.json").read_text())
    assert m["designed_settling_time_s"] == pytest.approx(1.584, abs=1e-3)
    assert m["duration_s"] == pytest.approx(2 * (1.0 + 5 * m["designed_settling_time_s"]), abs=2e-3)
    (pid,) = m["steady"]["pid-admittance"]
    (filt,) = m["steady"]["impedance-filter"]
    # The integral of Eq. (14) leaves no steady fused force; 0.02 N is a bound the filter fails by
    # 18x (under the shipped premise, no model: PID admittance 0.0004 N, filter 0.362 N; 0.015 N
    # and 0.817 N with the exact model and the 30 N integral bound).
    assert pid["fused_force_n"] < 0.02 < filt["fused_force_n"]
    # The filter's own static law x_d = f_d / D_i (D_i = 100 N/m): its steady force is D_i times
    # how far it moved the reference; a sign error in the filter or fusion would not settle there.
    assert filt["fused_force_n"] == pytest.approx(
        100.0 * filt["device_reference_displacement_m"], abs=0.01
    )
    assert filt["fused_force_n"] > 0.3
    # The linear Fig. 4 loop's values beside them: 0 and K D / (K + D) x 10 mm.
    assert pid["predicted_fused_force_n"] == 0.0
    assert filt["predicted_fused_force_n"] == pytest.approx(135.0 * 100.0 / 235.0 * 0.01, rel=1e-12)
    for e in (pid, filt):
        # At rest the voluntary human's muscle force is K_m (r - x_hand): 135 N/m x the distance.
        assert e["muscle_force_n"] == pytest.approx(135.0 * e["hand_to_intended_m"], rel=2e-3)
        assert e["cuff_force_cancelled_n"] == pytest.approx(
            sum(e["cuff_force_n"].values()) - e["fused_force_n"], abs=1e-12
        )
    # With w_i = 1 the cuffs carry forces that cancel in the sum: fused ~0, the cuffs not.
    assert min(pid["cuff_force_n"].values()) > 10 * pid["fused_force_n"]
    assert m["offset_slope"]["impedance-filter"]["predicted_n_per_m"] == pytest.approx(
        13500.0 / 235.0, rel=1e-12
    )
    assert m["offset_slope"]["impedance-filter"]["slope_n_per_m"] is None  # one offset: no line
    page = (out / "report.html").read_text()
    assert "Steady state (issue 14, E1 / E2)" in page and "hand to intended (mm)" in page
    assert "steady fused tared force, 10 mm offset" in page  # the key-results table
    assert {"steady_state.png", "offset_slope.png"} <= {p.name for p in out.glob("*.png")}
    (out / "report.html").unlink()
    scenarios.rebuild_report(out)
    assert "Steady state (issue 14, E1 / E2)" in (out / "report.html").read_text()


# ----------------------------------------------------------------------------- E4: the tuning rule
def test_apparent_dead_time_is_the_inflection_tangent_of_a_sampled_step():
    import control

    for xi in (0.373, 0.7, 1.5):
        human = admittance.HumanImpedance(K_m=135.0, T_m=0.064, xi_m=xi)
        t = np.linspace(0, 0.3, 30001)
        y = np.squeeze(
            control.step_response(control.tf([1.0], [0.064**2, 2 * xi * 0.064, 1]), T=t).outputs
        )
        dy = np.gradient(y, t)
        i = int(np.argmax(dy))
        assert admittance.apparent_dead_time(human) == pytest.approx(t[i] - y[i] / dy[i], rel=1e-3)


def test_eq16_loop_gain_does_not_depend_on_the_reading_of_K_m():
    # K_c = 20 xi T / K_m: the designer's loop K_c K_m is the same under either K_m, so the design
    # tool predicts the same margins; on the simulated arm (135 N/m) the admittance reading's gains
    # are 135^2 times the loop gain.
    config = scenarios.load("exoul7-admittance-tuning")
    designs = {r: admittance.tune(tuning.reading_human(config, r)) for r in tuning.K_M_READINGS}
    assert designs["admittance"].B_a / designs["stiffness"].B_a == pytest.approx(
        135.0**2, rel=1e-12
    )
    reports = {
        r: admittance.frequency_report(tuning.reading_human(config, r), g)
        for r, g in designs.items()
    }
    assert reports["admittance"]["phase_margin_deg"] == pytest.approx(
        reports["stiffness"]["phase_margin_deg"], rel=1e-9
    )
    on_arm = admittance.frequency_report(HUMAN, designs["admittance"])
    assert (
        not on_arm["stable"] and admittance.frequency_report(HUMAN, designs["stiffness"])["stable"]
    )


def test_step_metrics_match_python_control_on_a_second_order_step():
    import control

    sys2 = control.tf(
        [4.0], [1.0, 0.8, 4.0]
    )  # w_n = 2, zeta = 0.2: overshoot exp(-pi 0.2 / sqrt(0.96))
    t = np.linspace(0, 60, 60001)
    y = np.squeeze(control.step_response(sys2, T=t).outputs)
    got = tuning.step_metrics(t, y, 2.0)
    info = control.step_info(sys2, T=t)
    assert got["overshoot_percent"] == pytest.approx(
        100 * math.exp(-math.pi * 0.2 / math.sqrt(0.96)), abs=1e-3
    )
    assert got["settling_time_s"] == pytest.approx(info["SettlingTime"], abs=2e-3)
    # A ramp reaching 1 at 1 s, then exactly 1: in the 2 % band from 0.98 s. A 3.0 s record
    # covers the 2 s window after it; a 2.9 s record does not, and shows no settling.
    ramp_t = np.arange(0, 3001) * 1e-3
    ramp = np.minimum(ramp_t, 1.0)
    assert tuning.step_metrics(ramp_t, ramp, 2.0)["settling_time_s"] == pytest.approx(
        0.981, abs=1e-9
    )
    assert tuning.step_metrics(ramp_t[:2901], ramp[:2901], 2.0)["settling_time_s"] is None


def test_tuning_short(tmp_path):
    out = tmp_path / "tuning"
    scenarios.run(
        scenarios.load(
            "exoul7-admittance-tuning",
            ["task.rules=['yu2011']", "task.km_readings=['stiffness']", "task.hold_max_s=2"],
        ),
        out,
        progress=False,
    )
    m = json.loads((out / "metrics.json").read_text())
    e = m["designs"]["yu2011-stiffness"]
    assert (e["B_a"], e["D_a"]) == pytest.approx(
        (
            20 * HUMAN.xi_m * HUMAN.T_m / 135.0,
            20 * HUMAN.xi_m * HUMAN.T_m / 135.0 / (15 * HUMAN.xi_m * HUMAN.T_m),
        ),
        rel=1e-12,
    )
    assert e["hold_s"] == 2.0 and e["safe_stop_at_s"] is None
    assert e["design"]["phase_margin_deg"] == pytest.approx(20.09, abs=0.01)
    assert m["duration_s"] == pytest.approx(4.0, abs=2e-3)  # the step run and the rest run
    assert 0 < e["simulated"]["final_value"] < 1.5
    assert "Tuning rule (issue 14, E4)" in (out / "report.html").read_text()
    assert "phase margin on the simulated arm" in (out / "report.html").read_text()
    assert (out / "tuning_steps.png").is_file()


# ----------------------------------------------------------------------------- E3: matched design
def numpy_loop(human, num, den):
    """L(jw) = A(jw) H(jw) with A = num / den, by numpy polynomials (no python-control)."""

    def L(w):
        s = 1j * w
        H = human.K_m / (human.T_m**2 * s**2 + 2 * human.xi_m * human.T_m * s + 1)
        return np.polyval(num, s) / np.polyval(den, s) * H

    return L


def numpy_phase_margin(L):
    w = np.logspace(-2, 3, 200001)
    crossing = int(np.argmin(np.abs(np.abs(L(w)) - 1)))
    return 180.0 + np.degrees(np.angle(L(w[crossing])))


def test_the_matched_filter_has_the_pid_admittance_loops_phase_margin_by_numpy():
    g = admittance.tune(HUMAN)
    gain = admittance.match_impedance_filter(HUMAN, g, 1.0, 20.0, 100.0, "phase-margin")
    pid_pm = numpy_phase_margin(numpy_loop(HUMAN, [g.M_a, g.B_a, g.D_a], [1, 0, 0]))
    filter_pm = numpy_phase_margin(numpy_loop(HUMAN, [gain], [1.0, 20.0, 100.0]))
    assert pid_pm == pytest.approx(20.085, abs=0.01)
    assert filter_pm == pytest.approx(pid_pm, abs=0.01)


def test_bandwidth_matches_only_a_filter_slow_enough():
    g = admittance.tune(HUMAN)
    with pytest.raises(ConfigError, match="no impedance filter gain in"):
        admittance.match_impedance_filter(HUMAN, g, 1.0, 20.0, 100.0, "bandwidth")  # w_n = 10 rad/s
    gain = admittance.match_impedance_filter(
        HUMAN, g, 100.0, 200.0, 100.0, "bandwidth"
    )  # w_n = 1 rad/s
    # x_d / r = L / (1 + L): 3 dB below its DC value at the PID admittance loop's bandwidth.
    L = numpy_loop(HUMAN, [gain], [100.0, 200.0, 100.0])
    T = lambda w: np.abs(L(w) / (1 + L(w)))  # noqa: E731
    w_b = admittance.frequency_report(HUMAN, g)["bandwidth_rad_s"]
    # (python-control finds the bandwidth to 0.1 %.)
    assert T(w_b) == pytest.approx(T(1e-9) / math.sqrt(2), rel=3e-3)


@pytest.mark.parametrize(
    "override, message",
    [
        ("task.gain_scales=[]", "task.gain_scales: expected at least one scale"),
        ("task.gain_scales=[0.0009]", "task.gain_scales: must be >= 0.001"),
    ],
)
def test_matched_limits(override, message):
    scenarios.load("exoul7-admittance-matched", ["task.gain_scales=[0.001]"])
    with pytest.raises(ConfigError, match=message):
        scenarios.load("exoul7-admittance-matched", [override])


def test_steady_offsets_must_not_all_be_zero():
    scenarios.load(
        "exoul7-admittance-steady", ["task.offsets_mm=[[0.0, 0.0, 0.0], [0.0, 0.0, 0.1]]"]
    )
    with pytest.raises(ConfigError, match="task.offsets_mm: at least one offset must be non-zero"):
        scenarios.load("exoul7-admittance-steady", ["task.offsets_mm=[[0.0, 0.0, 0.0]]"])


def test_matched_short(tmp_path):
    out = tmp_path / "matched"
    scenarios.run(
        scenarios.load(
            "exoul7-admittance-matched",
            [
                "task.gain_scales=[1.0]",
                "task.targets_mm=[[40.0, 20.0, 30.0]]",
                "task.move_time_s=1.0",
                "task.hold_s=0.5",
            ],
        ),
        out,
        progress=False,
    )
    m = json.loads((out / "metrics.json").read_text())
    (pid,) = m["sweep"]["pid-admittance"]
    (filt,) = m["sweep"]["impedance-filter"]
    assert filt["phase_margin_deg"] == pytest.approx(pid["phase_margin_deg"], abs=1e-6)
    assert m["duration_s"] == pytest.approx(2 * 1.5, abs=2e-3)
    for p in (pid, filt):
        assert (
            p["force_rms_motion_n"] > 0
            and 0 < p["hand_tracking_rmse_m"] < 0.04
            and p["safe_stop_at_s"] is None
        )
    assert "Dynamics at matched design (issue 14, E3)" in (out / "report.html").read_text()
    assert "x1: force RMS during motion" in (out / "report.html").read_text()
    assert (out / "pareto.png").is_file()


def test_position_hold_offset_slope_is_K_m():
    # E2's fit on the method whose steady force the Fig. 4 loop gives exactly: with x_d held, the
    # user at rest pushes K_m (r - x_hand) into the cuffs, 135 N/m; the 0 mm hold takes up the
    # force no offset causes. (84.6 s holds: 134.99 N/m, BENCHMARKS.md; this 1.6 s hold: 132.9
    # without the model, as shipped, 132.4 with it, the hand still yielding into the cuffs.) The
    # impedance filter's 41 N/m would fail it.
    # The Fig. 4 loop holds x_d rigidly: the hand-chosen stiff task PID (K_i 2000) is run. The
    # certified gains' integral (K_i / K_p = 0.04 1/s) has not taken the load up in this 1.6 s
    # hold: 104 N/m (132.4 N/m after 84.6 s, BENCHMARKS.md issue 26).
    config = scenarios.load(
        "exoul7-admittance-steady",
        SHORT[:3]
        + [
            'controller.gains=""',
            "task.methods=['position-hold']",
            "task.offsets_mm=[[0.0, 0.0, 0.0], [10.0, 0.0, 0.0]]",
            "task.move_time_s=1.0",
            "task.hold_settling_times=1.0",
            "task.window_s=0.5",
        ],
    )
    _, m = scenarios.evaluate(config)
    fit = m["offset_slope"]["position-hold"]
    assert fit["predicted_n_per_m"] == pytest.approx(135.0, rel=1e-12)
    assert fit["slope_n_per_m"] == pytest.approx(135.0, rel=0.03)
