"""The linearised coupled loop's stability boundary against the MuJoCo closed loop (issue 29).

    .venv/bin/python benchmarks/coupled_stability.py [--quick]

For points on the boundary `exoctl design stability` predicts (axis x of exoul7-admittance, the
PID admittance), runs the simulation with a person of 0.8x and 1.25x the predicted critical
stiffness K_m (and that point's delay): a 10 mm voluntary reach along x, then a hold. The
supervisor is off (the loop itself is measured, not the safety stop), and so are the F/T noise
and quantization, so that what grows is the loop's own mode. Growth is the ratio of the RMS of
the end effector's x, high-passed at 0.5 Hz, over the last 2 s of the hold to that over the 2 s
after the reach: < 1 decays, > 1 grows. A run that diverges (the plant's divergence check) grows.
The simulated boundary is bisected (6 steps in log K_m between 0.5x and 4x), with the shipped
plant and, to tell what the linear model leaves out, with its Coulomb friction off.
Prints one Markdown table row per point.
"""

import math
import sys
from dataclasses import replace

import numpy as np
from scipy.signal import butter, sosfiltfilt

from exoctl import scenarios
from exoctl.design import stability
from exoctl.scenarios import stability as scenario_stability
from exoctl.scenarios.kinds.exoul7_admittance import run_exoul7_admittance

BASE = [
    # The exact gravity model (Eq. 25, g_hat = g), labelled: BENCHMARKS.md's boundaries were
    # measured with it. The scenario's default is now the paper's premise, no model.
    "controller.gravity_compensation=true",
    "task.methods=['pid-admittance']",
    "task.targets_mm=[[10.0, 0.0, 0.0]]",
    "task.move_time_s=0.5",
    "safety.enabled=off",
    "plant.sensors.noise=false",
    "plant.sensors.adc_bits=0",
    "plant.sensors.counts_per_revolution=0",
]
# (label, overrides): the points of the boundary.
POINTS = [
    ("nominal person", []),
    ("xi_m = 0.15", ["plant.human.xi_m=0.15"]),
    ("xi_m = 0.8", ["plant.human.xi_m=0.8"]),
    ("T_m = 0.1 s", ["plant.human.T_m=0.1"]),
    ("T_m = 0.04 s", ["plant.human.T_m=0.04"]),
    # The translational loop's prediction with a delay; the orientation rows' own inner loop
    # (exoctl design stability: inner_loop_critical_delay_samples) is unstable at 2-6 samples.
    ("delay 8 samples (8 ms)", ["plant.sensors.delay_samples=8"]),
]
SCALES = (0.8, 1.25)


def predicted(config) -> tuple[float, float]:
    """The critical K_m of axis x and the frequency (Hz) of the pole that crosses there."""
    from dataclasses import replace

    axis = scenario_stability.scenario_axes(config)[0]
    person = scenario_stability.scenario_person(config)
    c = scenario_stability.scenario_controller(config, 0, "pid-admittance")
    k = stability.critical_stiffness(axis, person, c)["high"]
    if k is None:
        raise SystemExit("the predicted loop is stable over the whole K_m range: no boundary")
    z = np.linalg.eigvals(stability.closed_loop(axis, replace(person, K_m=k), c))
    crossing = z[np.argmax(np.abs(z))]
    return k, abs(np.angle(crossing)) / (2 * math.pi * c.dt)


def predicted_whole_arm(config) -> float | None:
    """The whole arm's lowest unstable K_m from 1 N/m; None when unstable already there."""
    loop = scenario_stability.multibody_loop(config)
    person = scenario_stability.scenario_person(config)
    delay = config["plant"]["sensors"]["delay_samples"]
    r = stability.stable_interval(
        lambda k: loop.stable(replace(person, K_m=k), delay), 1.0, (1.0, stability.K_M_RANGE[1])
    )
    return r["high"] if r["nominal_stable"] else None


def simulated_boundary(overrides, k, hold_s, steps) -> tuple[float, float]:
    """The K_m where the simulated growth crosses 1, bisected in log between 0.5 k and 4 k."""
    lo, hi = 0.5 * k, 4.0 * k
    for _ in range(steps):
        mid = math.sqrt(lo * hi)
        run = scenarios.load("exoul7-admittance", overrides + [f"plant.human.K_m={mid}"])
        if growth(run, hold_s)[0] > 1:
            hi = mid
        else:
            lo = mid
    return lo, hi


def growth(config, hold_s: float) -> tuple[float, str]:
    config = dict(config)
    config["task"] = dict(config["task"], hold_s=hold_s)
    try:
        result = run_exoul7_admittance(config, lambda fraction: None)
    except Exception as e:  # the plant's divergence check
        return math.inf, f"diverged ({str(e).splitlines()[0][:60]})"
    log = result["logs"]["pid-admittance"]
    t, x = log.time, log["task/position"][:, 0]
    dt = t[1] - t[0]
    sos = butter(2, 0.5, "highpass", fs=1 / dt, output="sos")
    y = sosfiltfilt(sos, x)
    start = 0.5 + 1.0  # after the reach and a second of settling
    early = (t >= start) & (t < start + 2.0)
    late = t >= t[-1] - 2.0
    rms_early, rms_late = (float(np.sqrt(np.mean(y[m] ** 2))) for m in (early, late))
    peak_force = max(
        float(np.max(np.linalg.norm(log[f"sensors/{s}/wrench_true"][:, :3], axis=1)))
        for s in ("upper_arm_sensor", "forearm_sensor", "handle_sensor")
    )
    return rms_late / rms_early, f"peak cuff force {peak_force:.1f} N"


def boundary_cell(overrides, k, hold_s, steps) -> str:
    lo, hi = simulated_boundary(overrides, k, hold_s, steps)
    if lo == 0.5 * k:  # never stable: unstable at every K_m tried
        return f"< {hi:.0f} (< {hi / k:.2f}x)"
    return f"{lo:.0f}-{hi:.0f} ({lo / k:.2f}-{hi / k:.2f}x)"


def main(quick: bool) -> None:
    hold_s = 6.0 if quick else 10.0
    steps = 3 if quick else 6
    print(
        "| point | per-axis K_m* (N/m), f (Hz) | whole-arm K_m* (N/m) | 0.8 K_m*: growth "
        "| 1.25 K_m*: growth | simulated boundary | simulated, Coulomb friction off |"
    )
    print("|---|---|---|---|---|---|---|")
    for label, overrides in POINTS[: 2 if quick else None]:
        config = scenarios.load("exoul7-admittance", BASE + overrides)
        k_axis, hz = predicted(config)
        k_arm = predicted_whole_arm(config)
        # The runs around the whole arm's prediction; around the per-axis one where the whole arm
        # is unstable for every person.
        k = k_arm if k_arm is not None else k_axis
        cells = []
        for scale in SCALES:
            run = scenarios.load(
                "exoul7-admittance", BASE + overrides + [f"plant.human.K_m={scale * k}"]
            )
            g, note = growth(run, hold_s)
            verdict = "grows" if g > 1 else "decays"
            expected = "decays" if scale < 1 else "grows"
            mark = "" if verdict == expected else ", **not as predicted**"
            cells.append(f"{g:.3g} ({verdict}{mark}; {note})")
        shipped = boundary_cell(BASE + overrides, k, hold_s, steps)
        frictionless = boundary_cell(
            BASE + overrides + ["plant.coulomb_friction_nm=0.0"], k, hold_s, steps
        )
        arm = f"{k_arm:.0f}" if k_arm is not None else "unstable for every K_m"
        print(
            f"| {label} | {k_axis:.0f}, {hz:.2f} | {arm} | {cells[0]} | {cells[1]} "
            f"| {shipped} | {frictionless} |",
            flush=True,
        )


if __name__ == "__main__":
    main("--quick" in sys.argv[1:])
