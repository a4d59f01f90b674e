"""Theorem 1 of seed 000 (Eq. 21): certified task-space PID gains over a joint-space workspace.

Conditions on diagonal gains (Eq. 21), beta = sqrt(lambda_m(M_x) lambda_m(K_p) / 3):

    lambda_m(K_p) >= 3/2 k_g
    lambda_M(K_i) <= beta lambda_m(K_p) / lambda_M(M_x)
    lambda_m(K_d) >= beta + lambda_M(M_x)

with M_x = J^-T M J^-1 (P1, Eq. 6), k_g the Lipschitz constant of g_x = J^-T g (P3, Eq. 10) and
k_c the Coriolis bound |C_x xdot| <= k_c |xdot|^2 (P2, Eq. 7). The proof's ball (after Eq. 24):
sigma = lambda_M(M_x) / (alpha k_c), with alpha the largest value for which V >= 0,
alpha = sqrt(lambda_m(M_x) lambda_m(K_p) / 3) / lambda_M(M_x) = beta / lambda_M(M_x).

Estimation (``estimate``): the C++ core (exoctl/certify.hpp) evaluates lambda_m(M_x),
lambda_M(M_x), k_g(q), |C_x u| for a random unit u, max |m_ij| and sigma_min(J) at N uniform
random configurations of the box; local optimisation (scipy Nelder-Mead with the box as bounds)
from the 4 most extreme samples of each quantity refines the extremes; the design values carry a
safety margin m: lambda_m / (1 + m), lambda_M (1 + m), k_g (1 + m), k_c (1 + m).

Singularities: lambda_M(M_x) is unbounded where J loses rank (EXO-UL7: elbow_flexion = 0 makes
J_1 singular; the augmented row vanishes where b lies in the row space of J_1). The workspace is
the box minus the configurations with sigma_min(J) < f max_box sigma_min(J) (f = 0.25 by
default); the excluded fraction and the largest lambda_M(M_x) met there are reported.

Proposed gains (``propose``): K_p = kp_factor 3/2 k_g I (kp_factor = 2 by default),
K_i = beta lambda_m(K_p) / (3 lambda_M(M_x)) I, a third of Eq. (21)'s bound, so that the
proof's interval for alpha, 3 lambda_M(K_i) / lambda_m(K_p) <= alpha <= beta / lambda_M(M_x), is
not empty (Eq. 21's bound alone does not guarantee it), and K_d = (beta + lambda_M(M_x)) I.

Remark 1: lambda_M(M_x) <= n max_ij |m_ij| for the n x n M_x, reported as a check. Remark 2
(gravity compensation, Eq. 25): k_g is replaced by the Lipschitz constant of g_x - g_hat_x; for a
model whose masses are all scaled by s (g_hat = s g, g linear in the masses) it is exactly
|1 - s| k_g. The remark prints the integral bound as (3 beta / 2) k~_g / lambda_M(M); that bound
vanishes with the model error, which contradicts the remark's aim (a smaller K_i is needed
*less*), so it is reported as printed and the Eq. (21) form with k~_g is used for the check.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from exoctl.design import gains
from exoctl.errors import ConfigError

COLUMNS = ("lambda_min", "lambda_max", "k_g", "k_c", "max_abs_entry", "sigma_min_J")


@dataclass(frozen=True)
class Task:
    """What the certifier and the controller share.

    Attributes
    ----------
    mjcf_path : str
    frame : str
        Task frame (a site, or a body: a URDF link).
    kind : {"pose", "position", "planar"}
    rows : tuple of int
        Rows of the geometric Jacobian [v; w] forming J_1.
    joint_names : tuple of str
    dof : tuple of int
        Velocity indices of the moving (actuated) joints.
    q_fixed : ndarray, shape (nq,)
        Values of the other joints (passive joints held there).
    b : ndarray, shape (n,) or None
        Eq. (4)'s vector when the Jacobian is augmented.
    """

    mjcf_path: str
    frame: str
    kind: str
    rows: tuple
    joint_names: tuple
    dof: tuple
    q_fixed: np.ndarray
    b: np.ndarray | None

    @property
    def n(self) -> int:
        return len(self.dof)

    @property
    def augmented(self) -> bool:
        return self.n == len(self.rows) + 1

    def certifier(self):
        from exoctl import _core
        from exoctl.params import make

        augmentation = make(
            _core.AugmentedTaskSpaceParams, **({"b": self.b} if self.b is not None else {})
        )
        try:
            return _core.Certifier(
                self.mjcf_path,
                make(
                    _core.CertifierParams,
                    frame=self.frame,
                    task_rows=list(self.rows),
                    joints=list(self.dof),
                    q_fixed=self.q_fixed,
                    augmentation=augmentation,
                ),
            )
        except ValueError as e:
            raise ConfigError(f"certifier: {e}") from None


def make_task(robot, frame: str | None = None, b=None, center=None) -> Task:
    """The task of a robot: pose (6 rows) for 6-7 actuated joints, position (3 rows) for 3-4,
    planar (the two position rows that move most) for 2; augmented when one joint is left.

    Passive joints are held at 0 (clipped into their range). Default b: the unit null vector of
    J_1 at ``center`` (the box centre), sign fixed by its largest entry, so that |hdot| is 1 there
    and stays away from 0 around it.
    """
    actuated = robot.actuated_joints
    n = len(actuated)
    kinds = {
        7: ("pose", 6),
        6: ("pose", 6),
        4: ("position", 3),
        3: ("position", 3),
        2: ("planar", 2),
    }
    if n not in kinds:
        raise ConfigError(
            f"model '{robot.name}' has {n} actuated joints; the certifier takes 2, 3, "
            "4, 6 or 7 (pose task for 6-7, position for 3-4, planar for 2)"
        )
    kind, m = kinds[n]
    if frame is None:
        # The last site or, without sites (a URDF), the last body: the tip of the chain in file
        # order.
        frame = (
            "end_effector" if "end_effector" in robot.sites else (robot.sites or robot.bodies)[-1]
        )
    elif frame not in robot.sites and frame not in robot.bodies:
        raise ConfigError(f"model '{robot.name}' has no site or body '{frame}'")
    q_fixed = np.zeros(robot.nq)
    for j in robot.passive_joints:
        q_fixed[j.qpos_index] = min(max(0.0, j.range[0]), j.range[1])
    dof = tuple(j.dof_index for j in actuated)
    if center is None:
        center = np.array([_mid(j.range) for j in actuated])
    elif len(center) != n:
        raise ConfigError(
            f"working pose must have {n} entries (joints {', '.join(j.name for j in actuated)}), "
            f"got {len(center)}"
        )
    rows = tuple(range(m))
    if kind == "planar":
        q = q_fixed.copy()
        for j, value in zip(actuated, center, strict=True):
            q[j.qpos_index] = value
        J = _frame_jacobian(robot, frame, q)[:3][:, list(dof)]
        rows = tuple(sorted(int(i) for i in np.argsort(-np.linalg.norm(J, axis=1))[:2]))
    if n == m + 1:
        if b is None:
            q = q_fixed.copy()
            for j, value in zip(actuated, center, strict=True):
                q[j.qpos_index] = value
            J1 = _frame_jacobian(robot, frame, q)[list(rows)][:, list(dof)]
            null = np.linalg.svd(J1)[2][-1]
            b = null * np.sign(null[np.argmax(np.abs(null))])
        b = np.asarray(b, dtype=float)
        if b.shape != (n,) or not np.all(np.isfinite(b)) or np.linalg.norm(b) == 0:
            raise ConfigError(f"b must have {n} finite entries, not all zero, got {b.tolist()}")
    else:
        b = None
    return Task(
        str(robot.mjcf_path), frame, kind, rows, tuple(j.name for j in actuated), dof, q_fixed, b
    )


def _mid(r):
    lo, hi = r
    lo, hi = max(lo, -math.pi), min(hi, math.pi)
    return 0.5 * (lo + hi)


def _frame_jacobian(robot, frame, q):
    from exoctl import _core

    k = _core.Kinematics(str(robot.mjcf_path), [frame])
    s = _core.KinematicsState(k)
    k.update(q, s)
    return np.asarray(s.jacobian(0))


@dataclass(frozen=True)
class Workspace:
    """Joint box of the moving joints and the singularity exclusion."""

    lower: np.ndarray
    upper: np.ndarray
    joint_limit_margin: float
    singularity_fraction: float


def make_workspace(
    robot,
    task: Task,
    margin: float = 0.05,
    lower=None,
    upper=None,
    singularity_fraction: float = 0.25,
) -> Workspace:
    """Default box: the joint limits of the task's joints shrunk by ``margin`` rad on each side
    (unlimited joints: [-pi, pi]); ``lower``/``upper`` replace it."""
    if not (math.isfinite(margin) and margin >= 0):
        raise ConfigError(f"margin must be >= 0 rad, got {margin}")
    if not (0 <= singularity_fraction < 1):
        raise ConfigError(f"singularity fraction must be in [0, 1), got {singularity_fraction}")
    joints = [robot.joint(name) for name in task.joint_names]
    lo = np.array([max(j.range[0], -math.pi) for j in joints]) + margin
    hi = np.array([min(j.range[1], math.pi) for j in joints]) - margin
    if lower is not None:
        lo = np.asarray(lower, dtype=float)
    if upper is not None:
        hi = np.asarray(upper, dtype=float)
    for name, v in (("lower", lo), ("upper", hi)):
        if v.shape != (task.n,):
            raise ConfigError(
                f"box {name} must have {task.n} entries (joints {', '.join(task.joint_names)}), "
                f"got {v.size}"
            )
    bad = [
        f"{n}: [{a:g}, {b:g}]"
        for n, a, b in zip(task.joint_names, lo, hi, strict=True)
        if not a < b
    ]
    if bad:
        raise ConfigError("empty box (lower must be < upper; margin too large?): " + "; ".join(bad))
    return Workspace(lo, hi, margin, singularity_fraction)


@dataclass
class Estimate:
    """Sampled, refined and design (with the safety margin) values of the Theorem 1 constants."""

    task: Task
    workspace: Workspace
    samples: int
    seconds: float
    threads: int
    safety_margin: float
    sigma_threshold: float
    excluded_fraction: float
    lambda_max_excluded: float
    worst_configuration: list
    sampled: dict
    refined: dict
    remark1_bound: float
    extremes: dict = field(default_factory=dict)

    @property
    def design(self) -> dict:
        m = self.safety_margin
        r = self.refined
        return {
            "lambda_min_Mx": r["lambda_min_Mx"] / (1 + m),
            "lambda_max_Mx": r["lambda_max_Mx"] * (1 + m),
            "k_g": r["k_g"] * (1 + m),
            "k_c": r["k_c"] * (1 + m),
        }


_QUANTITIES = (  # name, column, sign (+1: maximise)
    ("lambda_min_Mx", 0, -1),
    ("lambda_max_Mx", 1, +1),
    ("k_g", 2, +1),
    ("k_c", 3, +1),
)


def estimate(
    task: Task,
    workspace: Workspace,
    samples: int = 100_000,
    seed: int = 0,
    threads: int = 2,
    refine: bool = True,
    safety_margin: float = 0.1,
    starts: int = 4,
    max_evaluations: int = 400,
) -> Estimate:
    """Sample the workspace in C++, refine the extremes, apply the safety margin."""
    if samples < 1:
        raise ConfigError(f"samples must be >= 1, got {samples}")
    if not (math.isfinite(safety_margin) and safety_margin >= 0):
        raise ConfigError(f"safety margin must be >= 0, got {safety_margin}")
    certifier = task.certifier()
    rng = np.random.default_rng(seed)
    lo, hi = workspace.lower, workspace.upper
    start = time.perf_counter()
    q = lo + (hi - lo) * rng.random((samples, task.n))
    u = rng.normal(size=(samples, task.n))
    u /= np.linalg.norm(u, axis=1)[:, None]
    out = certifier.evaluate(q, u, threads)
    seconds = time.perf_counter() - start

    sigma = out[:, 5]
    threshold = workspace.singularity_fraction * float(np.nanmax(sigma))
    finite = np.all(np.isfinite(out), axis=1) & (out[:, 0] > 0)
    keep = finite & (sigma >= threshold)
    if not np.any(keep):
        raise ConfigError(
            "no sampled configuration is away from singularities; check the box and b"
        )
    excluded = ~keep
    worst = int(np.argmax(np.where(np.isfinite(out[:, 1]), out[:, 1], np.inf)))
    sampled = {}
    extremes = {}
    for name, col, sign in _QUANTITIES:
        values = np.where(keep, sign * out[:, col], -np.inf)
        order = np.argsort(-values)[:starts]
        sampled[name] = float(sign * values[order[0]])
        extremes[name] = (order, sign, col)
    refined = dict(sampled)
    if refine:
        for name, (order, sign, col) in extremes.items():
            best = _refine(
                certifier,
                q[order],
                u[order],
                col,
                sign,
                lo,
                hi,
                threshold,
                coriolis=(name == "k_c"),
                max_evaluations=max_evaluations,
            )
            if sign * best > sign * refined[name]:
                refined[name] = best
    return Estimate(
        task=task,
        workspace=workspace,
        samples=samples,
        seconds=seconds,
        threads=threads,
        safety_margin=safety_margin,
        sigma_threshold=threshold,
        excluded_fraction=float(np.mean(excluded)),
        lambda_max_excluded=float(np.max(out[excluded, 1]))
        if np.any(excluded & np.isfinite(out[:, 1]))
        else 0.0,
        worst_configuration=q[worst].tolist(),
        sampled=sampled,
        refined=refined,
        remark1_bound=float(task.n * np.max(out[keep, 4])),
    )


def _refine(certifier, q0, u0, col, sign, lo, hi, threshold, coriolis, max_evaluations):
    """Best feasible value met by Nelder-Mead runs from each start (the box as bounds)."""
    from scipy import optimize

    n = lo.size
    best = -np.inf

    def value(z):
        nonlocal best
        q = np.clip(z[:n], lo, hi)
        u = z[n:] if coriolis else u0[0]
        if coriolis and not np.any(u):
            return np.inf
        row = certifier.evaluate(q[None, :], np.asarray(u, dtype=float)[None, :], 1)[0]
        if not np.all(np.isfinite(row)) or row[5] < threshold or row[0] <= 0:
            return np.inf
        v = sign * row[col]
        best = max(best, v)
        return -v

    for q_start, u_start in zip(q0, u0, strict=True):
        z0 = np.concatenate([q_start, u_start]) if coriolis else q_start
        bounds = list(zip(lo, hi, strict=True)) + ([(-1.0, 1.0)] * n if coriolis else [])
        optimize.minimize(
            value,
            z0,
            method="Nelder-Mead",
            bounds=bounds,
            options={"maxfev": max_evaluations, "xatol": 1e-7, "fatol": 1e-10},
        )
    return sign * best


def _beta(lambda_min_Mx: float, kp_min: float) -> float:
    return math.sqrt(lambda_min_Mx * kp_min / 3)


def conditions(design: dict, Kp, Ki, Kd, k_g: float | None = None) -> list[dict]:
    """Eq. (21) condition by condition, plus the proof's requirement that alpha exist.

    Parameters
    ----------
    design : dict
        lambda_min_Mx, lambda_max_Mx, k_g (design values).
    Kp, Ki, Kd : array_like, shape (n,)
        Diagonal gains.
    k_g : float, optional
        Replaces design["k_g"] (Remark 2's k~_g).
    """
    Kp, Ki, Kd = (np.asarray(v, dtype=float) for v in (Kp, Ki, Kd))
    lm, lM = design["lambda_min_Mx"], design["lambda_max_Mx"]
    kg = design["k_g"] if k_g is None else k_g
    kp_min = float(Kp.min())
    beta = _beta(lm, kp_min)
    rows = [
        ("Kp", "lambda_m(Kp) >= 3/2 k_g", kp_min, 1.5 * kg, ">="),
        (
            "Ki",
            "lambda_M(Ki) <= beta lambda_m(Kp) / lambda_M(Mx)",
            float(Ki.max()),
            beta * kp_min / lM,
            "<=",
        ),
        ("Kd", "lambda_m(Kd) >= beta + lambda_M(Mx)", float(Kd.min()), beta + lM, ">="),
        (
            "alpha",
            "3 lambda_M(Ki) / lambda_m(Kp) <= beta / lambda_M(Mx) (proof: alpha exists)",
            3 * float(Ki.max()) / kp_min,
            beta / lM,
            "<=",
        ),
    ]
    return [
        {
            "name": name,
            "inequality": text,
            "lhs": lhs,
            "rhs": rhs,
            "beta": beta,
            "holds": _holds(lhs, rhs, op),
            "eq21": name != "alpha",
        }
        for name, text, lhs, rhs, op in rows
    ]


def _holds(lhs: float, rhs: float, op: str) -> bool:
    """lhs >= rhs (or <=) up to a relative 1e-12, so gains set at a bound pass in floating point."""
    slack = 1e-12 * max(abs(lhs), abs(rhs))
    return bool(lhs >= rhs - slack if op == ">=" else lhs <= rhs + slack)


def propose(
    design: dict, n: int, kp: float | None = None, kp_factor: float = 2.0, k_g: float | None = None
) -> dict:
    """Diagonal K_p, K_i, K_d satisfying Eq. (21) (see the module docstring), and sigma."""
    kg = design["k_g"] if k_g is None else k_g
    lm, lM, kc = design["lambda_min_Mx"], design["lambda_max_Mx"], design["k_c"]
    if kp is None:
        if not kp_factor >= 1:
            raise ConfigError(f"kp factor must be >= 1, got {kp_factor}")
        kp = kp_factor * 1.5 * kg
    if not (math.isfinite(kp) and kp > 0):
        raise ConfigError(f"Kp must be a finite number > 0, got {kp} (k_g = {kg:g})")
    beta = _beta(lm, kp)
    ki = beta * kp / (3 * lM)
    kd = beta + lM
    return {"Kp": [kp] * n, "Ki": [ki] * n, "Kd": [kd] * n, **ball(design, kp, kd, kc)}


def ball(design: dict, kp_min: float, kd_min: float, k_c: float | None = None) -> dict:
    """alpha (largest admissible), beta, sigma = lambda_M / (alpha k_c) and the radius the
    derivative bound gives for a larger K_d, (lambda_m(K_d) - alpha lambda_M) / (alpha k_c)."""
    lm, lM = design["lambda_min_Mx"], design["lambda_max_Mx"]
    kc = design["k_c"] if k_c is None else k_c
    beta = _beta(lm, kp_min)
    alpha = beta / lM
    return {
        "alpha": alpha,
        "beta": beta,
        "sigma": lM / (alpha * kc),
        "sigma_with_Kd": max(0.0, (kd_min - alpha * lM) / (alpha * kc)),
    }


def report(
    est: Estimate,
    kp: float | None = None,
    kp_factor: float = 2.0,
    mass_scale: float = 0.9,
    check=None,
) -> dict:
    """The full certificate as a JSON-ready dict (keys listed in the module docstring)."""
    if not (math.isfinite(mass_scale) and mass_scale > 0):
        raise ConfigError(f"mass scale must be a finite number > 0, got {mass_scale}")
    design = est.design
    n = est.task.n
    gains = propose(design, n, kp=kp, kp_factor=kp_factor)
    conds = conditions(design, gains["Kp"], gains["Ki"], gains["Kd"])
    kg_tilde = abs(1 - mass_scale) * design["k_g"]
    lm, lM = design["lambda_min_Mx"], design["lambda_max_Mx"]
    comp_conds = conditions(design, gains["Kp"], gains["Ki"], gains["Kd"], k_g=kg_tilde)
    comp = {
        "mass_scale": mass_scale,
        "model_error": "g_hat = mass_scale * g (every mass scaled); k~_g = |1 - s| k_g exactly",
        "k_g_tilde": kg_tilde,
        "Kp_min": 1.5 * kg_tilde,
        "conditions_for_proposed_gains": comp_conds,
        "remark2_printed_Ki_bound": 1.5 * _beta(lm, gains["Kp"][0]) * kg_tilde / lM,
    }
    if kg_tilde > 0:
        comp["proposed"] = propose(design, n, kp_factor=kp_factor, k_g=kg_tilde)
    task = est.task
    result = {
        "robot_mjcf": task.mjcf_path,
        "frame": task.frame,
        "task": task.kind,
        "task_rows": list(task.rows),
        "augmented": task.augmented,
        "joints": list(task.joint_names),
        "b": None if task.b is None else task.b.tolist(),
        "passive_joints_fixed_at": task.q_fixed.tolist(),
        "workspace": {
            "lower": est.workspace.lower.tolist(),
            "upper": est.workspace.upper.tolist(),
            "joint_limit_margin_rad": est.workspace.joint_limit_margin,
            "singularity_exclusion": {
                "rule": "sigma_min(J) >= fraction * max over the box of sigma_min(J)",
                "fraction": est.workspace.singularity_fraction,
                "sigma_min_J_threshold": est.sigma_threshold,
                "excluded_fraction": est.excluded_fraction,
                "lambda_max_Mx_in_excluded_region": est.lambda_max_excluded,
                "largest_lambda_max_configuration": est.worst_configuration,
                "note": "lambda_max(M_x) is unbounded as J loses rank (e.g. the EXO-UL7's elbow "
                "straight, elbow_flexion = 0); the certificate holds on the box minus the "
                "excluded configurations",
            },
        },
        "samples": est.samples,
        "threads": est.threads,
        "sampling_seconds": est.seconds,
        "safety_margin": est.safety_margin,
        "sampled": est.sampled,
        "refined": est.refined,
        **design,
        "remark1": {
            "bound": est.remark1_bound,
            "lambda_max_Mx_refined": est.refined["lambda_max_Mx"],
            "holds": bool(est.remark1_bound >= est.refined["lambda_max_Mx"]),
            "inequality": "lambda_M(M_x) <= n max_ij |m_ij|",
        },
        **gains,
        "conditions": conds,
        "all_hold": all(c["holds"] for c in conds),
        "gravity_compensated": comp,
    }
    if check is not None:
        Kp, Ki, Kd = (np.asarray(check[k], dtype=float) for k in ("Kp", "Ki", "Kd"))
        for name, v in (("Kp", Kp), ("Ki", Ki), ("Kd", Kd)):
            if v.size != n:
                raise ConfigError(
                    f"task_pid.{name} must have {n} entries (task coordinates), got {v.size}"
                )
        user = conditions(design, Kp, Ki, Kd)
        result["check"] = {
            "Kp": Kp.tolist(),
            "Ki": Ki.tolist(),
            "Kd": Kd.tolist(),
            "conditions": user,
            "all_hold": all(c["holds"] for c in user),
            "gravity_compensated_conditions": conditions(design, Kp, Ki, Kd, k_g=kg_tilde),
            **ball(design, float(Kp.min()), float(Kd.min())),
        }
    return result


# ----------------------------------------------------------------------------- regions
def box_around(
    robot, task: Task, center, radius: float, singularity_fraction: float = 0.25
) -> Workspace:
    """The joint box center +- radius (rad, every moving joint), cut to the joint limits: the
    region around a working pose (a patient's range of motion, the configurations a scenario
    visits) that a certificate holds on."""
    center = np.asarray(center, dtype=float)
    if center.shape != (task.n,) or not np.all(np.isfinite(center)):
        raise ConfigError(
            f"working pose must have {task.n} finite entries (joints "
            f"{', '.join(task.joint_names)}), got {center.tolist()}"
        )
    if not (math.isfinite(radius) and radius > 0):
        raise ConfigError(f"region radius must be a finite number > 0 rad, got {radius}")
    joints = [robot.joint(name) for name in task.joint_names]
    limit_lo = np.array([j.range[0] for j in joints])
    limit_hi = np.array([j.range[1] for j in joints])
    outside = [
        name
        for name, c, a, b in zip(task.joint_names, center, limit_lo, limit_hi, strict=True)
        if not a <= c <= b
    ]
    if outside:
        raise ConfigError(f"working pose outside the joint limits at {', '.join(outside)}")
    lo, hi = np.maximum(center - radius, limit_lo), np.minimum(center + radius, limit_hi)
    return make_workspace(
        robot, task, margin=0.0, lower=lo, upper=hi, singularity_fraction=singularity_fraction
    )


def margin(conds: list[dict]) -> float:
    """The smallest relative slack of the conditions, (lhs - rhs) / |rhs| for >=, (rhs - lhs) /
    |rhs| for <=: > 0 when every one holds strictly, < 0 when some fails."""
    out = math.inf
    for c in conds:
        sign = 1.0 if ">=" in c["inequality"] else -1.0
        out = min(out, sign * (c["lhs"] - c["rhs"]) / abs(c["rhs"]))
    return out


def at_configurations(task: Task, q, seed: int = 0) -> dict:
    """lambda_m(M_x), lambda_M(M_x), k_g and k_c (random unit directions) over the given
    configurations (N, n) exactly as sampled, no margin: what a run's log visited."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    rng = np.random.default_rng(seed)
    u = rng.normal(size=q.shape)
    u /= np.linalg.norm(u, axis=1)[:, None]
    out = task.certifier().evaluate(q, u, 1)
    return {
        "lambda_min_Mx": float(out[:, 0].min()),
        "lambda_max_Mx": float(out[:, 1].max()),
        "k_g": float(out[:, 2].max()),
        "k_c": float(out[:, 3].max()),
        "sigma_min_J": float(out[:, 5].min()),
    }


def largest_region(
    robot,
    task: Task,
    center,
    gains: dict,
    radius_max: float,
    samples: int = 4000,
    seed: int = 0,
    tolerance: float = 1e-3,
    safety_margin: float = 0.1,
) -> dict:
    """The largest radius r <= radius_max (rad) for which ``gains`` (Kp, Ki, Kd) satisfy Eq. (21)
    and the proof's alpha condition on box_around(center, r).

    The Kp, Ki and alpha conditions only get harder as the box grows (k_g and lambda_M(M_x) grow,
    lambda_m(M_x) shrinks), so one of them failing at the working pose itself (exact values, no
    margin) means no box: radius 0 at once. Otherwise bisection on sampled estimates (``samples``
    each, no refinement), then the found box is estimated again with refinement and shrunk by
    ``tolerance`` steps until it holds there too. Returns {"radius" (0.0: none), "lower",
    "upper", "conditions", "reason"}."""
    at_pose = conditions(
        at_configurations(task, np.asarray(center, dtype=float)[None, :], seed=seed),
        gains["Kp"],
        gains["Ki"],
        gains["Kd"],
    )
    failing = [c["name"] for c in at_pose if c["name"] != "Kd" and not c["holds"]]
    if failing:
        return {
            "radius": 0.0,
            "lower": None,
            "upper": None,
            "conditions": at_pose,
            "reason": f"{', '.join(failing)} fails at the working pose itself",
        }

    def holds(r, refine):
        est = estimate(
            task,
            box_around(robot, task, center, r),
            samples=samples,
            seed=seed,
            refine=refine,
            safety_margin=safety_margin,
            max_evaluations=150,
        )
        conds = conditions(est.design, gains["Kp"], gains["Ki"], gains["Kd"])
        return all(c["holds"] for c in conds), est, conds

    lo, hi = 0.0, radius_max
    if holds(radius_max, refine=False)[0]:
        lo = radius_max
    while hi - lo > tolerance:
        mid = 0.5 * (lo + hi)
        if holds(mid, refine=False)[0]:
            lo = mid
        else:
            hi = mid
    while lo > 0:
        ok, est, conds = holds(lo, refine=True)
        if ok:
            return {
                "radius": lo,
                "lower": est.workspace.lower.tolist(),
                "upper": est.workspace.upper.tolist(),
                "conditions": conds,
                "reason": "bisection, confirmed with refinement",
            }
        lo = lo - tolerance if lo > tolerance else 0.0
    return {
        "radius": 0.0,
        "lower": None,
        "upper": None,
        "conditions": at_pose,
        "reason": f"no box down to {tolerance:g} rad",
    }


def certify(
    robot,
    *,
    frame: str | None,
    b,
    lower,
    upper,
    around,
    radius: float | None,
    limit_margin: float,
    singularity_fraction: float,
    samples: int,
    seed: int,
    threads: int,
    refine: bool,
    safety_margin: float,
    kp: float | None,
    kp_factor: float,
    mass_scale: float,
    check: dict | None,
    out: str | None,
    source: str,
) -> tuple[dict, Task]:
    """The certification workflow of `exoctl design theorem1`: the task; its workspace (the joint
    limits less `limit_margin`, the box lower..upper, or the box of `radius` around a working
    pose); the estimates; the proposed gains; the check of given gains (and, around a pose, the
    largest region that certifies them); the gains file at `out`. Returns the report and task."""
    if (around is None) != (radius is None):
        raise ConfigError("a box around a working pose takes both its pose and its radius")
    center = around
    if lower is not None and upper is not None and len(lower) == len(upper):
        center = [0.5 * (a + c) for a, c in zip(lower, upper, strict=True)]
    task = make_task(robot, frame=frame, b=b, center=center)
    if around is not None and radius is not None:
        workspace = box_around(
            robot, task, around, radius, singularity_fraction=singularity_fraction
        )
    else:
        workspace = make_workspace(
            robot,
            task,
            margin=limit_margin,
            lower=lower,
            upper=upper,
            singularity_fraction=singularity_fraction,
        )
    est = estimate(
        task,
        workspace,
        samples=samples,
        seed=seed,
        threads=threads,
        refine=refine,
        safety_margin=safety_margin,
    )
    result = report(est, kp=kp, kp_factor=kp_factor, mass_scale=mass_scale, check=check)
    if check is not None:
        result["check"]["margin"] = margin(result["check"]["conditions"])
        if around is not None and radius is not None and not result["check"]["all_hold"]:
            result["check"]["largest_region"] = largest_region(
                robot, task, around, check, radius, seed=seed, safety_margin=safety_margin
            )
    if out:
        table = {"Kp": result["Kp"], "Ki": result["Ki"], "Kd": result["Kd"]}
        if task.b is not None:
            table["b"] = task.b.tolist()
        g = gains.make(
            {
                "robot": robot.name,
                "rule": "theorem1",
                "task": task.kind,
                "frame": task.frame,
                "joints": list(task.joint_names),
                "source": source,
            },
            task_pid=table,
            certificate=certificate_table(est),
        )
        result["written"] = str(gains.write(g, out))
    return result, task


def certificate_table(est: Estimate) -> dict:
    """The gains file's [certificate]: the box and the design constants of ``est``."""
    design = est.design
    return {
        "lower": est.workspace.lower.tolist(),
        "upper": est.workspace.upper.tolist(),
        **{key: float(design[key]) for key in ("lambda_min_Mx", "lambda_max_Mx", "k_g", "k_c")},
    }


# ----------------------------------------------------------------------------- Lyapunov function
#: V increments at or below this fraction of max |V| along the run count as rounding, not as an
#: increase: V's terms are evaluated to ~1e-15 relative, their sum to ~1e-13; 1e-9 leaves room.
LYAPUNOV_RTOL = 1e-9


def lyapunov(
    task: Task, log, Kp, Ki, Kd, alpha: float, q_desired, gravity_compensated: bool
) -> dict:
    """The proof's Lyapunov function V of Eqs. (22)-(23) along a logged run of the task-space PID
    in regulation (Eq. 19: xdot_d = 0, so xt_dot = -xdot = -J dq).

    Per logged sample, from the log's channels:
      q, dq                    "q", "dq" (the plant's joint state, the model's qpos order)
      xt = x_d - x             "controller/task_error" (Eq. 19's xt as the controller computed
                               it: p_d - p, log(R_d R^T), -x_a)
      xi                       "controller/integral" (Eq. 19's xi, xi_dot = K_i xt)
      xt_dot = -J(q) dq        J = [J_1; hdot^T] of Eqs. (3)-(4), the task's augmented Jacobian
      M_x(q) = J^-T M(q) J^-1  Eq. (5), M the robot model's inertia matrix (CRBA, armature included)
    with J, M_x and g_x = J^-T g from the certifier's task_quantities (the same quantities Eq. (21)
    is certified on) and U_x(x) = P(q), the robot's gravitational potential energy (pinocchio):
    d/dt P = dq^T g = xdot^T g_x, which is the proof's defining property of U_x.

    Eq. (22), term by term (xi~ = xi - g_x(x^d), the equilibrium of Eq. 20 at xi = g_x(x^d)):
      kinetic      1/2 xt_dot^T M_x xt_dot
      proportional 1/2 xt^T K_p xt
      potential    U_x(x) - k_u
      gravity      xt^T g_x(x^d) + 3/2 g_x(x^d)^T K_p^-1 g_x(x^d)
      integral     alpha/2 xi~^T K_i^-1 xi~ + xt^T xi~
      cross        -alpha xt^T M_x xt_dot
      damping      alpha/2 xt^T K_d xt
    Eq. (23) splits the same sum into V_1..V_4 (returned as well). The proof defines k_u twice
    (min U_x, and "such that V(0) = 0"); the second is used, k_u = U_x(x^d) + 3/2 g_x^T K_p^-1 g_x,
    so V = 0 at the equilibrium. A constant changes neither V_dot nor monotonicity.

    x^d's configuration ``q_desired`` (n,): the augmented coordinate x_a is the integral of
    hdot^T dq along the path, so the configuration where xt = 0 is where the run settles, not a
    function of the pose alone. With gravity compensation (Eq. 25, the controller adds g_hat(q) of
    this same model) the proof runs with g~_x = g_x - g_hat_x = 0 and U~_x = 0: the potential and
    gravity terms vanish and xi~ = xi.

    Returns {"time", "V", "terms" {name: (N,)}, "V1".."V4", "task_error_norm", "q" (N, n)}.
    """
    import pinocchio as pin

    from exoctl import models

    Kp, Ki, Kd = (np.asarray(v, dtype=float) for v in (Kp, Ki, Kd))
    if not (math.isfinite(alpha) and alpha > 0):
        raise ConfigError(f"alpha must be a finite number > 0, got {alpha}")
    if np.any(Ki <= 0):
        raise ConfigError("the Lyapunov function needs K_i > 0 (its K_i^-1 term)")
    q_all, dq_all = np.asarray(log["q"], dtype=float), np.asarray(log["dq"], dtype=float)
    xt, xi = (
        np.asarray(log["controller/task_error"], dtype=float),
        np.asarray(log["controller/integral"], dtype=float),
    )
    columns = list(task.dof)
    if xt.shape[1] != task.n or xi.shape[1] != task.n:
        raise ConfigError(
            f"the log's controller/task_error has {xt.shape[1]} coordinates, the task {task.n}"
        )
    certifier = task.certifier()
    model = models.load(task.mjcf_path).pinocchio_model()
    data = model.createData()

    def full(q_joints):
        q = task.q_fixed.copy()
        q[columns] = q_joints
        return q

    q_desired = np.asarray(q_desired, dtype=float)
    _, _, g_d = certifier.task_quantities(q_desired)
    g_d = np.zeros(task.n) if gravity_compensated else np.asarray(g_d)
    U_d = 0.0 if gravity_compensated else pin.computePotentialEnergy(model, data, full(q_desired))
    gravity_constant = 1.5 * g_d @ (g_d / Kp)
    k_u = U_d + gravity_constant

    N = len(xt)
    xt_dot = np.empty((N, task.n))
    Mx_xt_dot = np.empty((N, task.n))
    U = np.zeros(N)
    q = q_all[:, columns]
    for k in range(N):
        J, Mx, _ = certifier.task_quantities(q[k])
        xt_dot[k] = -J @ dq_all[k, columns]
        Mx_xt_dot[k] = Mx @ xt_dot[k]
        if not gravity_compensated:
            U[k] = pin.computePotentialEnergy(model, data, q_all[k])
    xi_t = xi - g_d

    def quad(K, v):  # v_k^T diag(K) v_k for every row k
        return np.einsum("ij,j,ij->i", v, K, v)

    terms = {
        "kinetic": 0.5 * np.einsum("ij,ij->i", xt_dot, Mx_xt_dot),
        "proportional": 0.5 * quad(Kp, xt),
        "potential": U - k_u,
        "gravity": xt @ g_d + gravity_constant,
        "integral": 0.5 * alpha * quad(1 / Ki, xi_t) + np.einsum("ij,ij->i", xt, xi_t),
        "cross": -alpha * np.einsum("ij,ij->i", xt, Mx_xt_dot),
        "damping": 0.5 * alpha * quad(Kd, xt),
    }
    sixth = quad(Kp, xt) / 6
    parts = {  # Eq. (23)
        "V1": sixth + xt @ g_d + gravity_constant,
        "V2": sixth + np.einsum("ij,ij->i", xt, xi_t) + 0.5 * alpha * quad(1 / Ki, xi_t),
        "V3": sixth + terms["cross"] + terms["kinetic"],
        "V4": terms["potential"] + terms["damping"],
    }
    return {
        "time": np.asarray(log["time"], dtype=float),
        "V": sum(terms.values()),
        "terms": terms,
        **parts,
        "task_error_norm": np.linalg.norm(xt, axis=1),
        "q": q,
    }


def lyapunov_verdict(time, V, inside, rtol: float = LYAPUNOV_RTOL) -> dict:
    """Whether V is non-increasing between consecutive samples that both lie inside the proof's
    region (``inside``, bool (N,)): an increment counts as an increase when it exceeds
    rtol * max |V| (rounding, LYAPUNOV_RTOL). Also the largest increment there, when it happened
    and how many samples were inside; non_increasing_inside_sigma is None when no two
    consecutive samples are inside."""
    time, V, inside = (
        np.asarray(time, dtype=float),
        np.asarray(V, dtype=float),
        np.asarray(inside, dtype=bool),
    )
    step = np.diff(V)
    both = inside[1:] & inside[:-1]
    tolerance = rtol * float(np.max(np.abs(V)))
    rising = both & (step > tolerance)
    out = {
        "non_increasing_inside_sigma": bool(not np.any(rising)) if np.any(both) else None,
        "samples": int(V.size),
        "samples_inside_sigma": int(np.count_nonzero(inside)),
        "increases_inside_sigma": int(np.count_nonzero(rising)),
        "tolerance": tolerance,
        "max_increase": None,
        "max_increase_time_s": None,
        "max_increase_relative_to_V0": None,
        "V0": float(V[0]),
        "V_final": float(V[-1]),
        "V_min": float(V.min()),
    }
    if np.any(both):
        worst = int(np.argmax(np.where(both, step, -np.inf)))
        out.update(
            max_increase=float(step[worst]),
            max_increase_time_s=float(time[worst + 1]),
            max_increase_relative_to_V0=float(step[worst] / abs(V[0])) if V[0] != 0 else None,
        )
    return out
