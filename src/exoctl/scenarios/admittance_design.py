"""The design tool's reading of an admittance scenario: its human impedance, PID admittance gains,
designed settling time and hold length (exoctl.design.admittance on the scenario's numbers).

Below the admittance kinds (exoctl.scenarios.kinds), which check the holds at load and run them.
"""

from __future__ import annotations

from exoctl.design import admittance


def human_impedance(config: dict) -> admittance.HumanImpedance:
    """The plant's voluntary human as the Fig. 4 human impedance (K_m, T_m, xi_m)."""
    h = config["plant"]["human"]
    return admittance.HumanImpedance(h["K_m"], h["T_m"], h["xi_m"])


def scenario_gains(config: dict) -> admittance.AdmittanceGains:
    """The scenario's translational PID admittance (B_a, D_a, M_a) in the design tool's form."""
    c = config["controller"]
    B, D, M = c["B_translation"], c["D_translation"], c["M_translation"]
    return admittance.AdmittanceGains(
        "scenario",
        K_c=B,
        T_i=B / D if D else float("inf"),
        T_d=M / B if B else 0.0,
        B_a=B,
        D_a=D,
        M_a=M,
    )


def designed_settling_time_s(config: dict) -> float:
    """The design tool's settling time of the scenario's PID admittance loop.

    Raises ConfigError if the loop has none.
    """
    return admittance.settling_time(human_impedance(config), scenario_gains(config))


def hold_s(config: dict) -> float:
    """Length of each hold: task.hold_settling_times designed settling times."""
    return config["task"]["hold_settling_times"] * designed_settling_time_s(config)
