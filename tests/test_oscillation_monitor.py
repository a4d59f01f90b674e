"""The supervisor's interaction_oscillation in the EXO-UL7 closed loop (issue 29): a person who
stiffens beyond the coupled loop's simulated stability boundary is caught within 0.5 s of the
oscillation's onset, and the oscillation hold keeps the cuff forces under their limit (the plain
damped hold does not); a voluntary reach and a 4-6 Hz tremor are not flagged.

The onset is read from the log independently of the monitor (exoctl.safety.oscillation_onset: a
zero-phase Butterworth band and a Hilbert envelope of the true cuff forces). The runs are the fault
sweep's short reach (benchmarks/oscillation_hold.py has the full scenario's).
"""

import numpy as np
import pytest

from exoctl import safety_sweep as sweep
from exoctl import scenarios
from exoctl.params import by_sensor
from exoctl.scenarios.kinds.exoul7_admittance import run_exoul7_admittance

SENSORS = ("upper_arm_sensor", "forearm_sensor", "handle_sensor")
TIME = 0.3  # the co-contraction's injection, s


def co_contraction_run(*overrides):
    config = sweep.scenario("co-contraction", TIME, TIME + sweep.OSCILLATION_RUN_S, None, overrides)
    result = run_exoul7_admittance(config, lambda fraction: None)
    return config, result["logs"]["pid-admittance"], result["recorded_faults"]["pid-admittance"]


def force_over_limit(log, config):
    """Per sample, the largest true cuff force over its cuff's own limit."""
    limits = by_sensor("safety.force_limit_n", config["safety"]["force_limit_n"], SENSORS)
    return np.max(
        [
            np.linalg.norm(log[f"sensors/{s}/wrench_true"][:, :3], axis=1) / limits[s]
            for s in SENSORS
        ],
        axis=0,
    )


def test_a_co_contraction_is_caught_within_half_a_second_and_held_under_the_force_limit():
    from exoctl.safety import oscillation_onset

    config, log, faults = co_contraction_run()
    t = log.time
    [record] = [f for f in faults if f["kind"] == "interaction_oscillation"]
    onset = oscillation_onset(log, TIME, record["time"])
    assert onset is not None and 0 < record["time"] - onset <= sweep.OSCILLATION_DETECTION_S
    assert record["value"] > config["safety"]["oscillation_limit_n"]
    held = t > record["time"]
    assert log["supervisor/oscillation_hold"][held].min() == 1.0
    assert log["supervisor/level"][held].min() == 2
    assert force_over_limit(log, config).max() < 1.0
    # The plain damped hold instead: the person drives the arm through the cuff force limit.
    damped_config, damped, _ = co_contraction_run(
        "safety.oscillation_hold_damping_nm_s_rad=2.0",
        "safety.oscillation_hold_stiffness_nm_rad=0.0",
    )
    assert force_over_limit(damped, damped_config).max() > 1.0


@pytest.mark.parametrize("hz", [4.0, 6.0])
def test_a_reach_with_a_tremor_is_not_flagged(hz):
    config = scenarios.load(
        "exoul7-admittance",
        [
            "task.methods=['pid-admittance']",
            "task.targets_mm=[[80.0, 40.0, 60.0]]",
            "task.move_time_s=1.5",
            "task.hold_s=1.0",
            f"plant.human.tremor_hz={hz}",
            "plant.human.tremor_amplitude_nm=1.0",
        ],
    )
    result = run_exoul7_admittance(config, lambda fraction: None)
    assert result["recorded_faults"]["pid-admittance"] == []
    assert result["logs"]["pid-admittance"]["supervisor/level"].max() == 0
