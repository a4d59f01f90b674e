"""The interaction_oscillation monitor and its oscillation hold in the EXO-UL7 closed loop
(issue 29).

    .venv/bin/python benchmarks/oscillation_hold.py [--quick] [--as-shipped]

exoul7-admittance with the PID admittance (the shipped four reaches, 12 s, the monitor on at the
scenario's limit; with the exact gravity model, labelled, or --as-shipped the scenario's own
premise, no model) and a person beyond the simulated stability boundary of the shipped gains
(1261-1303 N/m, benchmarks/coupled_stability.py): K_m 1350 (1.04x), 1450 (1.12x), 1600 (1.25x),
2000 (1.56x), 2500 (1.96x). Per person and hold: the oscillation's onset
(exoctl.safety.oscillation_onset, read from the true cuff forces), the detection and its latency,
the largest true cuff force before the detection and after it (and there, how far the person's
target leads the hand and their muscle force: what the person does against the hold), the time
above the force limit, whether the oscillation goes on around that peak and near the end
(band_rms), the final level and whether the oscillation hold holds at the end. The holds (N m
s/rad, N m/rad on the strongest actuator, scaled by torque limit; corner Hz, see safety.hpp):
the plain damped hold's 2, damping at every frequency, damping above a corner, a stiff hold.
Then the runs that must not be flagged: the shipped scenario (its three methods), and the PID
admittance with a 1 N m tremor at 4, 5 and 6 Hz. --quick: the shipped hold and 1.12x only.

    .venv/bin/python benchmarks/oscillation_hold.py --limits

The detection against the monitor's limit: the same runs with the monitor off (the safe stop then
comes from the force limit), their measured cuff forces replayed through the C++ supervisor (only
the monitor armed) at each limit: the latency after the onset per person, and per run that must
not be flagged the largest limit at which it is (bisected).
"""

import sys

import numpy as np

from exoctl import scenarios, sim
from exoctl.params import by_sensor
from exoctl.safety import oscillation_onset
from exoctl.safety.faults import ONSET_BAND_HZ
from exoctl.scenarios.kinds.common import supervise
from exoctl.scenarios.kinds.exoul7_admittance import run_exoul7_admittance

SENSORS = ("upper_arm_sensor", "forearm_sensor", "handle_sensor")
PERSONS = (1350.0, 1450.0, 1600.0, 2000.0, 2500.0)
# (label, stiffness N m/rad, damping N m s/rad on the strongest actuator, corner Hz); None: the
# shipped hold.
HOLDS = (
    ("plain damped hold", 0.0, 2.0, 0.0),
    ("damping 80 (before)", 0.0, 80.0, 0.0),
    ("damping 120", 0.0, 120.0, 0.0),
    ("damping 100, corner 1 Hz", 0.0, 100.0, 1.0),
    ("shipped (damping 120, corner 1 Hz)", None, None, None),
    ("damping 160, corner 1 Hz", 0.0, 160.0, 1.0),
    ("damping 200, corner 1 Hz", 0.0, 200.0, 1.0),
    ("damping 120, corner 0.75 Hz", 0.0, 120.0, 0.75),
    ("damping 120, corner 1.25 Hz", 0.0, 120.0, 1.25),
    ("stiffness 2000, damping 8", 2000.0, 8.0, 0.0),
)


def execute(config, label, plant, controller, duration, progress):
    """As kinds.common.simulate, but a diverging run keeps its log up to the divergence."""
    supervise(plant, config)
    parts, reason, done = [], None, 0.0
    while done < duration - 1e-9:
        chunk = min(0.5, duration - done)
        done += chunk
        try:
            parts.append(plant.run(controller, chunk))
        except sim.SimulationDiverged as error:
            reason = str(error)
            break
    log = sim.Log.joined(parts)
    log.attributes["diverged"] = reason
    return log, plant.safety_faults()


# The exact gravity model (Eq. 25, g_hat = g), labelled: BENCHMARKS.md's issue-29 numbers were
# measured with it. The scenario's default is now the paper's premise, no model.
EXACT_MODEL = "controller.gravity_compensation=true"
AS_SHIPPED = "--as-shipped" in sys.argv[1:]  # the scenario's own premise instead


def run(overrides):
    model = [] if AS_SHIPPED else [EXACT_MODEL]
    config = scenarios.load("exoul7-admittance", [*model, *overrides])
    result = run_exoul7_admittance(config, lambda fraction: None, execute)
    return config, result


def band_forces(log, after_s: float):
    """Each cuff's force after `after_s` in oscillation_onset's band (the same zero-phase
    Butterworth): (times, one array per sensor)."""
    from scipy.signal import butter, sosfiltfilt

    t = log.time
    part = t > after_s
    sos = butter(2, ONSET_BAND_HZ, "bandpass", fs=1 / (t[1] - t[0]), output="sos")
    return t[part], [
        sosfiltfilt(sos, log[f"sensors/{s}/wrench_true"][part, :3], axis=0) for s in SENSORS
    ]


def band_rms(bands, start_s: float, end_s: float) -> float:
    """Whether the oscillation goes on: the largest cuff's RMS band force from start_s to end_s."""
    t, forces = bands
    window = (t >= start_s) & (t < end_s)
    return max(float(np.sqrt(np.mean(np.sum(f[window] ** 2, axis=1)))) for f in forces)


def oscillation_row(config, log, faults) -> dict:
    t = log.time
    limits = by_sensor("safety.force_limit_n", config["safety"]["force_limit_n"], SENSORS)
    per_sensor = np.array(
        [np.linalg.norm(log[f"sensors/{s}/wrench_true"][:, :3], axis=1) for s in SENSORS]
    )
    over = (per_sensor > np.array([limits[s] for s in SENSORS])[:, None]).any(axis=0)
    force = per_sensor.max(axis=0)
    records = [f for f in faults if f["kind"] == "interaction_oscillation"]
    detected = records[0]["time"] if records else None
    onset = oscillation_onset(log, until_s=detected)
    before = force[t <= detected] if detected is not None else force
    after = force[t > detected] if detected is not None else np.zeros(0)
    # Where and when the peak after the detection is: in the oscillation's last swings, or later.
    peak = int(np.argmax(np.where(t > detected, force, -1.0))) if len(after) else None
    # What the person does there: how far their target leads the hand, and their muscle force.
    lead = log["human/target"] - log["human/hand_position"]
    bands = None if detected is None else band_forces(log, detected)
    return {
        "onset_s": onset,
        "detected_s": detected,
        "latency_s": None if detected is None or onset is None else detected - onset,
        "peak_before_n": float(before.max()),
        "peak_after_n": float(after.max()) if len(after) else None,
        "peak_after_s": None if peak is None else float(t[peak] - detected),
        "peak_after_sensor": None if peak is None else SENSORS[int(np.argmax(per_sensor[:, peak]))],
        "peak_lead_mm": None if peak is None else float(1e3 * np.linalg.norm(lead[peak])),
        "peak_muscle_n": None
        if peak is None
        else float(np.linalg.norm(log["human/muscle_force"][peak])),
        "time_above_s": float(over.sum() * config["plant"]["control_period_s"]),
        # Around the peak, and in the second before the last 0.5 s (clear of the filter's edge).
        "band_rms_peak_n": None if peak is None else band_rms(bands, t[peak] - 0.5, t[peak] + 0.5),
        "band_rms_end_n": None if bands is None else band_rms(bands, t[-1] - 1.5, t[-1] - 0.5),
        "final_level": int(log["supervisor/level"][-1]),
        "holding_at_end": bool(log["supervisor/oscillation_hold"][-1]),
        "diverged": log.attributes["diverged"],
    }


def negatives() -> list:
    """(label, overrides) of the runs that must not be flagged."""
    return [("shipped scenario", [])] + [
        (
            f"tremor 1 N m at {hz:g} Hz",
            [
                "task.methods=['pid-admittance']",
                f"plant.human.tremor_hz={hz}",
                "plant.human.tremor_amplitude_nm=1.0",
            ],
        )
        for hz in (4.0, 5.0, 6.0)
    ]


def fmt(value, spec=".3f"):
    return "-" if value is None else format(value, spec)


def main(quick: bool) -> None:
    persons = (1450.0,) if quick else PERSONS
    holds = [h for h in HOLDS if h[1] is None] if quick else HOLDS
    print(
        "| hold | K_m (N/m) | onset (s) | detected (s) | latency (s) | peak before (N) | "
        "peak after (N), s after the detection, sensor | there: target ahead of the hand (mm), "
        "muscle force (N) | above limit (s) | band RMS around the peak, near the end (N) | "
        "final level, hold | "
        "diverged |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for label, stiffness, damping, corner in holds:
        hold = []
        if stiffness is not None:
            hold = [
                f"safety.oscillation_hold_stiffness_nm_rad={stiffness}",
                f"safety.oscillation_hold_damping_nm_s_rad={damping}",
                f"safety.oscillation_hold_corner_hz={corner}",
            ]
        for k in persons:
            config, result = run(["task.methods=['pid-admittance']", f"plant.human.K_m={k}", *hold])
            r = oscillation_row(
                config,
                result["logs"]["pid-admittance"],
                result["recorded_faults"]["pid-admittance"],
            )
            print(
                f"| {label} | {k:g} | {fmt(r['onset_s'])} | {fmt(r['detected_s'])} | "
                f"{fmt(r['latency_s'])} | {r['peak_before_n']:.1f} | "
                f"{fmt(r['peak_after_n'], '.1f')}, {fmt(r['peak_after_s'], '.2f')}, "
                f"{r['peak_after_sensor'] or '-'} | "
                f"{fmt(r['peak_lead_mm'], '.1f')}, {fmt(r['peak_muscle_n'], '.1f')} | "
                f"{r['time_above_s']:.3f} | "
                f"{fmt(r['band_rms_peak_n'], '.2f')}, {fmt(r['band_rms_end_n'], '.2f')} | "
                f"{r['final_level']}, {int(r['holding_at_end'])} | "
                f"{r['diverged'] or 'no'} |",
                flush=True,
            )
    for label, overrides in negatives():
        _, result = run(overrides)
        flagged = {
            method: sum(f["kind"] == "interaction_oscillation" for f in faults)
            for method, faults in result["recorded_faults"].items()
        }
        levels = {m: int(log["supervisor/level"].max()) for m, log in result["logs"].items()}
        print(
            f"{label}: interaction_oscillation records {flagged}, highest level {levels}",
            flush=True,
        )


def first_detection(log, limit: float, until: float | None = None) -> float | None:
    """The first time the C++ monitor at `limit` trips on the log's measured cuff forces."""
    from exoctl import _core

    p = _core.SafetyParams()
    p.dt = float(log.time[1] - log.time[0])
    p.torque_limit, p.velocity_limit = np.ones(1), np.full(1, 1e9)
    p.force_limit, p.bias_drift_limit, p.encoder_jump = np.full(3, 1e9), 1e9, 1e9
    p.oscillation_limit = limit
    supervisor = _core.SafetySupervisor(p)
    inp, state, out = (
        _core.SafetyInput(supervisor),
        _core.SafetyState(supervisor),
        _core.SafetyOutput(supervisor),
    )
    forces = np.stack([log[f"sensors/{s}/wrench_measured"][:, :3] for s in SENSORS], axis=2)
    t = log.time
    for k in range(len(t) if until is None else int(np.searchsorted(t, until))):
        inp.time, inp.sensor_counter, inp.command_counter = t[k], k + 1, k + 1
        inp.force = forces[k]
        supervisor.update(inp, state, out)
        if "interaction_oscillation" in out.active:
            return float(t[k])
    return None


def limits() -> None:
    off = ["task.methods=['pid-admittance']", "safety.oscillation_limit_n=10000.0"]
    print("| limit (N) | " + " | ".join(f"latency at {k:g} N/m (s)" for k in PERSONS[:3]) + " |")
    print("|---|---|---|---|")
    beyond = []
    for k in PERSONS[:3]:
        _, result = run([*off, f"plant.human.K_m={k}"])
        log = result["logs"]["pid-admittance"]
        stop = float(log.time[np.argmax(log["supervisor/level"] >= 2)])  # the force limit's
        beyond.append((log, stop, oscillation_onset(log, until_s=stop)))
    for limit in (3.25, 3.4, 3.5, 3.6, 3.75, 4.0, 4.5):
        cells = []
        for log, stop, onset in beyond:
            detected = first_detection(log, limit, stop + 0.01)
            cells.append(fmt(None if detected is None else detected - onset))
        print(f"| {limit:g} | " + " | ".join(cells) + " |", flush=True)
    for label, overrides in negatives():
        _, result = run([*overrides, "safety.oscillation_limit_n=10000.0"])
        for method, log in result["logs"].items():
            low, high = 1.0, 4.5
            for _ in range(8):
                middle = (low + high) / 2
                low, high = (middle, high) if first_detection(log, middle) else (low, middle)
            flagged = f"up to a limit of {low:.3f} N" if low > 1.0 else "at no limit down to 1 N"
            print(f"{label}, {method}: flagged {flagged}", flush=True)


if __name__ == "__main__":
    if "--limits" in sys.argv[1:]:
        limits()
    else:
        main("--quick" in sys.argv[1:])
