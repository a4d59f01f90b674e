"""Tuning guide of the sliding-mode force/position controller (seed 003, Remark 4.2).

The remark's procedure ("with an abuse of the mathematical notation"):

    K_d,i = 2 sqrt(alpha_1,i)        |K_d,i| >> |gamma_1,i|        rho_1 ~ rho_2 in [20, 300]
    |alpha_2| > |eta| > |beta| >> |gamma_2|

">>" is read as a factor of at least ``much`` (10 by default); "K_d,i = 2 sqrt(alpha_1,i)" holds
within a relative ``tolerance`` (1 % by default). The seed's Sec. VI gains (K_d = 10,
alpha_1 = 25, alpha_2 = 4, rho_1 = rho_2 = 200, eta = 3.1, beta = 0.8; gamma_1, gamma_2 not
given) satisfy every condition that they determine. Reaching time and chattering at the control
period are simulation results, left to the simulation (issue 4).
"""

from __future__ import annotations

import math

import numpy as np

from exoctl.errors import ConfigError

#: Seed 003, Sec. VI (position control).
PAPER = {
    "Kd": 10.0,
    "alpha1": 25.0,
    "alpha2": 4.0,
    "eta": 3.1,
    "beta": 0.8,
    "rho_position": 200.0,
    "rho_force": 200.0,
}
RHO_RANGE = (20.0, 300.0)


def _vector(name, value, n):
    v = np.atleast_1d(np.asarray(value, dtype=float))
    if v.size == 1:
        v = np.full(n, float(v[0]))
    if v.size != n:
        raise ConfigError(f"{name} must have 1 or {n} entries, got {v.size}")
    if not np.all(np.isfinite(v)) or np.any(v < 0):
        raise ConfigError(f"{name} must be finite and >= 0, got {v.tolist()}")
    return v


def propose(
    joints: int = 4,
    alpha1=25.0,
    alpha2: float = 4.0,
    eta: float = 3.1,
    beta: float = 0.8,
    rho: float = 200.0,
    much: float = 10.0,
) -> dict:
    """Gains by the procedure: K_d = 2 sqrt(alpha_1), gamma_1 = K_d / (2 much),
    gamma_2 = beta / (2 much), rho_1 = rho_2 = rho; alpha_2, eta, beta as given (the seed's)."""
    a1 = _vector("alpha1", alpha1, joints)
    if np.any(a1 <= 0):
        raise ConfigError(f"alpha1 must be > 0, got {a1.tolist()}")
    Kd = 2 * np.sqrt(a1)
    return {
        "Kd": Kd.tolist(),
        "alpha1": a1.tolist(),
        "gamma1": (Kd / (2 * much)).tolist(),
        "alpha2": float(alpha2),
        "gamma2": float(beta) / (2 * much),
        "eta": float(eta),
        "beta": float(beta),
        "rho_position": float(rho),
        "rho_force": float(rho),
    }


def check(
    gains: dict, joints: int | None = None, much: float = 10.0, tolerance: float = 0.01
) -> list[dict]:
    """The Remark 4.2 conditions one by one; a condition whose gains are absent is "not given".

    Parameters
    ----------
    gains : dict
        Keys of the [sliding_mode] table (Kd, alpha1, gamma1 per joint or scalar; alpha2, gamma2,
        eta, beta, rho_position, rho_force).
    """
    if not (math.isfinite(much) and much >= 1):
        raise ConfigError(f"the '>>' factor must be >= 1, got {much}")
    n = joints or max(
        (np.size(gains[k]) for k in ("Kd", "alpha1", "gamma1") if k in gains), default=1
    )
    v: dict[str, np.ndarray] = {}  # the per-joint gains
    g: dict[str, float] = {}  # the scalar ones
    for k, value in gains.items():
        if k in ("Kd", "alpha1", "gamma1"):
            v[k] = _vector(k, value, n)
        else:
            g[k] = float(value)
    out = []

    def add(name, text, holds, values):
        out.append({"name": name, "condition": text, "holds": holds, **values})

    if "Kd" in v and "alpha1" in v:
        target = 2 * np.sqrt(v["alpha1"])
        rel = np.abs(v["Kd"] - target) / np.maximum(target, 1e-300)
        add(
            "Kd_2sqrt_alpha1",
            f"K_d,i = 2 sqrt(alpha_1,i) within {tolerance:.0%}",
            bool(np.all(rel <= tolerance)),
            {"Kd": v["Kd"].tolist(), "2sqrt_alpha1": target.tolist()},
        )
    else:
        add("Kd_2sqrt_alpha1", "K_d,i = 2 sqrt(alpha_1,i)", None, {"note": "not given"})
    if "Kd" in v and "gamma1" in v:
        add(
            "Kd_gg_gamma1",
            f"|K_d,i| >= {much:g} |gamma_1,i|",
            bool(np.all(np.abs(v["Kd"]) >= much * np.abs(v["gamma1"]))),
            {"Kd": v["Kd"].tolist(), "gamma1": v["gamma1"].tolist()},
        )
    else:
        add("Kd_gg_gamma1", "|K_d| >> |gamma_1|", None, {"note": "gamma1 not given"})
    for key in ("rho_position", "rho_force"):
        if key in g:
            add(
                key,
                f"{key} in [{RHO_RANGE[0]:g}, {RHO_RANGE[1]:g}]",
                bool(RHO_RANGE[0] <= g[key] <= RHO_RANGE[1]),
                {key: g[key]},
            )
        else:
            add(key, f"{key} in [20, 300]", None, {"note": "not given"})
    if "rho_position" in g and "rho_force" in g:
        ratio = max(g["rho_position"], g["rho_force"]) / min(g["rho_position"], g["rho_force"])
        add("rho_equal", "rho_1 ~ rho_2 (ratio <= 2)", bool(ratio <= 2), {"ratio": ratio})
    chain = [k for k in ("alpha2", "eta", "beta") if k in g]
    if len(chain) == 3:
        add(
            "alpha2_eta_beta",
            "|alpha_2| > |eta| > |beta|",
            bool(abs(g["alpha2"]) > abs(g["eta"]) > abs(g["beta"])),
            {"alpha2": g["alpha2"], "eta": g["eta"], "beta": g["beta"]},
        )
    else:
        add("alpha2_eta_beta", "|alpha_2| > |eta| > |beta|", None, {"note": "not all given"})
    if "beta" in g and "gamma2" in g:
        add(
            "beta_gg_gamma2",
            f"|beta| >= {much:g} |gamma_2|",
            bool(abs(g["beta"]) >= much * abs(g["gamma2"])),
            {"beta": g["beta"], "gamma2": g["gamma2"]},
        )
    else:
        add("beta_gg_gamma2", "|beta| >> |gamma_2|", None, {"note": "gamma2 not given"})
    return out
