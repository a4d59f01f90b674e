"""Admittance tuning from the human impedance (seed 000, Sec. III, Eq. 16) and its loop (Fig. 4).

Human impedance, the second-order model of seed 000 (after Eq. 15):

    f_d(s) = K_m / (T_m^2 s^2 + 2 xi_m T_m s + 1) * (r(s) - x_d(s))

K_m in N/m, T_m in s, xi_m dimensionless. PID admittance, Eq. (14) written as a PID:

    xdot_d(s) = K_c (1 + 1/(T_i s) + T_d s) f_d(s),   B_a = K_c,  D_a = B_a / T_i,  M_a = T_d B_a

Tuning rules (``RULES``):

* ``yu2011`` (Eq. 16): K_c = 20 xi_m T_m / K_m, T_i = 15 xi_m T_m, T_d = T_m^2 / 10.
* ``ziegler-nichols`` (as quoted by the seed): K_c = a T_m / (K_m tau_m), T_i = 2 tau_m,
  T_d = 0.5 tau_m. The seed leaves the constant a unnamed; read here as Ziegler and Nichols'
  1942 reaction-curve PID value a = 1.2 (their P and PI rows have a = 1 and 0.9, with other
  T_i, T_d), adjustable with ``zn_a``.
* ``cohen-coon`` (as quoted): K_c = T_m / (K_m tau_m) (4/3 + tau_m / (4 T_m)),
  T_i = tau_m (32 T_m + 6 tau_m) / (13 T_m + 8 tau_m), T_d = 4 T_m tau_m / (11 T_m + 2 tau_m).

Both process-control rules assume a first-order-plus-dead-time process of time constant T and
dead time tau; the seed substitutes T_m, and so does this module (xi_m is not used by them).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from exoctl.errors import ConfigError

RULES = ("yu2011", "ziegler-nichols", "cohen-coon")
ZIEGLER_NICHOLS_A = 1.2


@dataclass(frozen=True)
class HumanImpedance:
    """K_m (N/m), T_m (s), xi_m, and the dead time tau_m (s) the process-control rules need."""

    K_m: float
    T_m: float
    xi_m: float
    tau_m: float | None = None

    def __post_init__(self):
        for name in ("K_m", "T_m", "xi_m"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ConfigError(f"{name} must be a finite number > 0, got {value}")
        if self.tau_m is not None and not (math.isfinite(self.tau_m) and self.tau_m > 0):
            raise ConfigError(f"tau_m must be a finite number > 0, got {self.tau_m}")


@dataclass(frozen=True)
class AdmittanceGains:
    """PID form (K_c, T_i, T_d) and the Eq. (14) form (B_a, D_a, M_a) of one axis."""

    rule: str
    K_c: float
    T_i: float
    T_d: float
    B_a: float
    D_a: float
    M_a: float

    def as_dict(self) -> dict:
        return asdict(self)


def tune(
    human: HumanImpedance, rule: str = "yu2011", zn_a: float = ZIEGLER_NICHOLS_A
) -> AdmittanceGains:
    """Admittance gains from the human impedance by one of ``RULES``.

    Parameters
    ----------
    human : HumanImpedance
    rule : {"yu2011", "ziegler-nichols", "cohen-coon"}
    zn_a : float
        The constant a of the Ziegler-Nichols form.

    Returns
    -------
    AdmittanceGains
        B_a = K_c in (m/s)/N, D_a = B_a / T_i in m/(N s), M_a = T_d B_a in m/N.
    """
    K, T, xi, tau = human.K_m, human.T_m, human.xi_m, human.tau_m
    if rule == "yu2011":
        K_c, T_i, T_d = 20 * xi * T / K, 15 * xi * T, T**2 / 10
    elif rule in ("ziegler-nichols", "cohen-coon"):
        if tau is None:
            raise ConfigError(f"rule {rule} needs the dead time tau_m (--tau-m)")
        if rule == "ziegler-nichols":
            if not (math.isfinite(zn_a) and zn_a > 0):
                raise ConfigError(f"the Ziegler-Nichols constant a must be > 0, got {zn_a}")
            K_c, T_i, T_d = zn_a * T / (K * tau), 2 * tau, 0.5 * tau
        else:
            K_c = T / (K * tau) * (4 / 3 + tau / (4 * T))
            T_i = tau * (32 * T + 6 * tau) / (13 * T + 8 * tau)
            T_d = 4 * T * tau / (11 * T + 2 * tau)
    else:
        raise ConfigError(f"unknown rule '{rule}'; rules: {', '.join(RULES)}")
    return AdmittanceGains(rule, K_c, T_i, T_d, B_a=K_c, D_a=K_c / T_i, M_a=T_d * K_c)


def apparent_dead_time(human: HumanImpedance) -> float:
    """tau_m by Ziegler and Nichols' reaction curve: where the tangent at the inflection point of
    the human's unit step response K_m / (T_m^2 s^2 + 2 xi_m T_m s + 1) crosses zero, s.

    For xi_m < 1 the inflection (the peak of y' = K w_n / sqrt(1 - xi^2) e^(-xi w_n t) sin(w_d t))
    is at w_d t_i = atan(sqrt(1 - xi^2) / xi), and tau_m = t_i - y(t_i) / y'(t_i). Overdamped
    responses are read from a sampled step response.
    """
    import control

    if human.xi_m < 1:
        xi, wn = human.xi_m, 1.0 / human.T_m
        root = math.sqrt(1 - xi**2)
        wd = wn * root
        t_i = math.atan(root / xi) / wd
        decay = math.exp(-xi * wn * t_i)
        y = 1 - decay * (math.cos(wd * t_i) + xi / root * math.sin(wd * t_i))
        slope = wn / root * decay * math.sin(wd * t_i)
        return t_i - y / slope
    t = np.linspace(0, 20 * human.xi_m * human.T_m, 20001)
    y = np.squeeze(
        control.step_response(
            control.tf([1.0], [human.T_m**2, 2 * human.xi_m * human.T_m, 1]), T=t
        ).outputs
    )
    dy = np.gradient(y, t)
    i = int(np.argmax(dy))
    return float(t[i] - y[i] / dy[i])


def loop(human: HumanImpedance, gains: AdmittanceGains):
    """Transfer functions of the Fig. 4 loop (python-control).

    Admittance A(s) = x_d / f_d = (M_a s^2 + B_a s + D_a) / s^2 (Eq. 14 integrated once),
    human H(s) = K_m / (T_m^2 s^2 + 2 xi_m T_m s + 1), loop L = A H, and from the target r:
    x_d / r = L / (1 + L), f_d / r = H / (1 + L).

    Returns
    -------
    dict of str to control.TransferFunction
        ``admittance``, ``human``, ``open_loop``, ``position`` (x_d/r), ``force`` (f_d/r).
    """
    import control

    A = control.tf([gains.M_a, gains.B_a, gains.D_a], [1, 0, 0])
    H = control.tf([human.K_m], [human.T_m**2, 2 * human.xi_m * human.T_m, 1])
    L = A * H
    return {
        "admittance": A,
        "human": H,
        "open_loop": L,
        "position": control.feedback(L, 1),
        "force": control.feedback(H, A),
    }


def impedance_filter_loop(human: HumanImpedance, M_i: float, B_i: float, D_i: float):
    """The Fig. 4 loop with the impedance filter of Eq. (13) in place of the PID admittance.

    Filter F(s) = x_d / f_d = 1 / (M_i s^2 + B_i s + D_i), loop L = F H, x_d / r = L / (1 + L),
    f_d / r = H / (1 + L); with M_i = B_i = D_i = 0 read as F = 0 (a position hold: f_d / r = H).
    Same keys as `loop`, ``admittance`` being F.
    """
    import control

    F = (
        control.tf([1.0], [M_i, B_i, D_i])
        if (M_i, B_i, D_i) != (0, 0, 0)
        else control.tf([0.0], [1.0])
    )
    H = control.tf([human.K_m], [human.T_m**2, 2 * human.xi_m * human.T_m, 1])
    return {
        "admittance": F,
        "human": H,
        "open_loop": F * H,
        "position": control.feedback(F * H, 1),
        "force": control.feedback(H, F),
    }


def steady_force_per_offset(tfs: dict) -> float:
    """DC gain of f_d / r of a Fig. 4 loop (`loop` or `impedance_filter_loop`), N/m: the steady
    force per metre of a held offset between the user's intended and the device's position."""
    import control

    return float(np.real(control.dcgain(tfs["force"])))


def settling_time(human: HumanImpedance, gains: AdmittanceGains) -> float:
    """The designed 2 % settling time of x_d / r (`frequency_report`), s; ConfigError if the loop
    is unstable and has none."""
    report = frequency_report(human, gains)
    value = report["step"]["settling_time_s"]
    if value is None or not report["stable"]:
        raise ConfigError(
            f"the Fig. 4 loop with B_a = {gains.B_a:g}, D_a = {gains.D_a:g}, M_a = {gains.M_a:g} "
            "is unstable: it has no settling time"
        )
    return value


def frequency_report(human: HumanImpedance, gains: AdmittanceGains) -> dict:
    """`loop_report` of the PID admittance's Fig. 4 loop."""
    return loop_report(loop(human, gains))


def loop_report(tfs: dict) -> dict:
    """Stability margins of L (python-control), closed-loop poles and bandwidth, step-response
    figures of a Fig. 4 loop (`loop` or `impedance_filter_loop`).

    Returns
    -------
    dict
        gain_margin (ratio, inf when the phase never crosses -180 deg), gain_margin_db,
        phase_margin_deg, gain_crossover_rad_s, phase_crossover_rad_s, closed_loop_poles
        (list of [re, im]), stable, bandwidth_rad_s (x_d / r 3 dB below its DC gain), step
        (rise/settling time, overshoot of x_d for a unit r step).
    """
    import control

    gm, pm, wcg, wcp = control.margin(tfs["open_loop"])
    poles = np.asarray(control.poles(tfs["position"]))
    info = control.step_info(tfs["position"])

    def finite(v):
        v = float(v)
        return v if math.isfinite(v) else None

    return {
        "gain_margin": finite(gm),
        "gain_margin_db": finite(20 * math.log10(gm))
        if gm and math.isfinite(gm) and gm > 0
        else None,
        "phase_margin_deg": finite(pm),
        "phase_crossover_rad_s": finite(wcg),
        "gain_crossover_rad_s": finite(wcp),
        "closed_loop_poles": [[float(p.real), float(p.imag)] for p in poles],
        "stable": bool(np.all(poles.real < 0)),
        "bandwidth_rad_s": finite(control.bandwidth(tfs["position"])),
        "step": {
            "rise_time_s": finite(info["RiseTime"]),
            "settling_time_s": finite(info["SettlingTime"]),
            "overshoot_percent": finite(info["Overshoot"]),
            "steady_state": finite(info["SteadyStateValue"]),
        },
    }


MATCHES = {"bandwidth": "bandwidth_rad_s", "phase-margin": "phase_margin_deg"}


def match_impedance_filter(
    human: HumanImpedance,
    gains: AdmittanceGains,
    M_i: float,
    B_i: float,
    D_i: float,
    match: str = "bandwidth",
) -> float:
    """The gain g of the impedance filter g / (M_i s^2 + B_i s + D_i) whose Fig. 4 loop has the
    PID admittance loop's closed-loop bandwidth or phase margin (``MATCHES``): the filter keeps
    its shape (natural frequency, damping), its gain moves. Bracketed on a log grid of g in
    [1e-3, 1e3] (the first sign change from below), then solved by Brent's method (scipy).

    Raises ConfigError when no gain of that range matches.
    """
    import control
    from scipy.optimize import brentq

    key = MATCHES[match]
    goal = frequency_report(human, gains)[key]
    if goal is None:
        raise ConfigError(f"the PID admittance loop has no {key}")

    def miss(log_gain):
        g = 10.0**log_gain
        tfs = impedance_filter_loop(human, M_i / g, B_i / g, D_i / g)
        # Only the matched quantity, as loop_report computes it.
        value = float(
            control.margin(tfs["open_loop"])[1]
            if match == "phase-margin"
            else control.bandwidth(tfs["position"])
        )
        return value - goal if math.isfinite(value) else math.inf

    grid = np.linspace(-3, 3, 61)
    values = [miss(x) for x in grid]
    for a, b, fa, fb in zip(grid[:-1], grid[1:], values[:-1], values[1:], strict=True):
        if math.isfinite(fa) and math.isfinite(fb) and fa * fb <= 0:
            return 10.0 ** brentq(miss, a, b, xtol=1e-12)
    raise ConfigError(
        "no impedance filter gain in [1e-3, 1e3] matches "
        f"the PID admittance loop's {key} ({goal:.4g})"
    )


def save_figures(human: HumanImpedance, gains: AdmittanceGains, folder: str | Path) -> list[Path]:
    """Step response (x_d and f_d for a unit target step) and Bode plot of L, as PNG files."""
    import control
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = Path(folder)
    if not folder.is_dir():
        raise ConfigError(f"figures folder '{folder}' does not exist")
    tfs = loop(human, gains)
    settle = frequency_report(human, gains)["step"]["settling_time_s"] or 10 * human.T_m
    t = np.linspace(0, 3 * settle, 2000)
    position = control.step_response(tfs["position"], T=t)
    force = control.step_response(tfs["force"], T=t)
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(6, 5))
    axes[0].plot(position.time, np.squeeze(position.outputs))
    axes[0].set_ylabel("x_d / r")
    axes[1].plot(force.time, np.squeeze(force.outputs))
    axes[1].set_ylabel("f_d (N per m of r)")
    axes[1].set_xlabel("time (s)")
    axes[0].set_title(f"PID admittance loop, rule {gains.rule}: unit target step")
    for ax in axes:
        ax.grid(True)
    step_path = folder / "admittance_step.png"
    fig.tight_layout()
    fig.savefig(step_path, dpi=100)
    plt.close(fig)

    omega = np.logspace(-2, 3, 500) / human.T_m
    mag, phase, omega = control.frequency_response(tfs["open_loop"], omega)
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(6, 5))
    axes[0].semilogx(omega, 20 * np.log10(np.abs(mag)))
    axes[0].set_ylabel("|L| (dB)")
    axes[1].semilogx(omega, np.degrees(np.unwrap(phase)))
    axes[1].set_ylabel("phase L (deg)")
    axes[1].set_xlabel("frequency (rad/s)")
    axes[0].set_title("Open loop L = A H (admittance x human)")
    for ax in axes:
        ax.grid(True, which="both")
    bode_path = folder / "admittance_bode.png"
    fig.tight_layout()
    fig.savefig(bode_path, dpi=100)
    plt.close(fig)
    return [step_path, bode_path]
