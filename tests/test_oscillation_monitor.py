"""The supervisor's interaction_oscillation in the EXO-UL7 closed loop (issue 29): a person beyond
the coupled loop's simulated stability boundary is caught within 0.5 s of the oscillation's onset
and before the cuff force limit; a voluntary reach and a 4-6 Hz tremor are not.

Onset is read from the log independently of the monitor: the first time the envelope (Hilbert) of
any cuff's true force, band-passed 1.5-8 Hz by a zero-phase Butterworth filter, exceeds 5 N, above
the largest in-band envelope of a voluntary reach (0.8 N) and of a 1 N m tremor (4.88 N at 4 Hz).
The simulated boundary for the shipped gains is 1261-1303 N/m (BENCHMARKS.md, issue 29): the
person here has 1600 N/m, 1.25x it.
"""

import numpy as np
import pytest
from scipy.signal import butter, hilbert, sosfiltfilt

from exoctl import scenarios
from exoctl.scenarios.runners import run_exoul7_admittance

SENSORS = ("upper_arm_sensor", "forearm_sensor", "handle_sensor")
ONSET_N = 5.0


def run(*overrides):
    config = scenarios.load("exoul7-admittance", ["task.methods=['pid-admittance']", *overrides])
    result = run_exoul7_admittance(config, lambda fraction: None)
    return config, result["logs"]["pid-admittance"], result["recorded_faults"]["pid-admittance"]


def oscillation_records(faults):
    return [f for f in faults if f["kind"] == "interaction_oscillation"]


def test_a_person_beyond_the_boundary_is_caught_within_half_a_second_under_the_force_limit():
    config, log, faults = run("plant.human.K_m=1600.0")
    t = log.time
    sos = butter(2, [1.5, 8.0], "bandpass", fs=1 / (t[1] - t[0]), output="sos")
    envelope = np.max(
        [
            np.max(
                np.abs(
                    hilbert(
                        sosfiltfilt(sos, log[f"sensors/{s}/wrench_true"][:, :3], axis=0), axis=0
                    )
                ),
                axis=1,
            )
            for s in SENSORS
        ],
        axis=0,
    )
    assert np.any(envelope > ONSET_N)
    onset = t[np.argmax(envelope > ONSET_N)]
    records = oscillation_records(faults)
    assert records, faults
    detected = records[0]["time"]
    assert records[0]["value"] > config["safety"]["oscillation_limit_n"]
    assert 0 < detected - onset <= 0.5
    force = np.max(
        [np.linalg.norm(log[f"sensors/{s}/wrench_true"][:, :3], axis=1) for s in SENSORS], axis=0
    )
    assert force[t <= detected].max() < config["safety"]["force_limit_n"]
    level = log["supervisor/level"]
    assert level[np.searchsorted(t, detected)] == 2  # the safe stop's damped hold


@pytest.mark.parametrize("hz", [4.0, 6.0])
def test_a_reach_with_a_tremor_is_not_flagged(hz):
    _, log, faults = run(f"plant.human.tremor_hz={hz}", "plant.human.tremor_amplitude_nm=1.0")
    assert oscillation_records(faults) == []
    assert log["supervisor/level"].max() == 0


def test_the_shipped_admittance_scenario_is_not_flagged():
    config = scenarios.load("exoul7-admittance")
    result = run_exoul7_admittance(config, lambda fraction: None)
    assert set(result["logs"]) == {"pid-admittance", "impedance-filter", "position-hold"}
    for method, faults in result["recorded_faults"].items():
        assert oscillation_records(faults) == [], method
