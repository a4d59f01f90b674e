"""Coupled stability of the admittance-controlled exoskeleton with the person in the loop.

One task axis e (x, y or z of the base frame) at the working pose, linearised:

    robot   m_r xddot_r = u + F_c - b_r xdot_r
    cuffs   F_c = K_c (x_h - x_r) + B_c (xdot_h - xdot_r)          (what the sensors read)
    person  m_h xddot_h = f_m - B_e xdot_h - F_c
            f_m = K_m / (T_m^2 s^2 + 2 xi_m T_m s + 1) (r - x_h)     (seed 000, after Eq. 15)

m_r = e^T Lambda e with Lambda = (J M^-1 J^T)^-1 of the controller's pose rows (pinocchio's CRBA,
armature included; the augmented row is left out, see `scenario_axes`), b_r = e^T J#^T B_0 J# e
from the joints' viscous friction B_0, J# = M^-1 J^T Lambda. m_h, K_c, B_c are the
plant's arm and cuffs lumped at the hand (`lumped_person`): m_h the free arm's apparent mass at
the hand, K_c and B_c the hand's stiffness and damping against a held robot through all cuffs
and the arm's passive joints. B_e is the arm's endpoint viscosity. Coulomb friction, gravity
(compensated), saturation and the posture's change are left out: that is what linear means.

The controller runs at the period dt (zero-order hold on u; the plant is discretised exactly)
and sees every measurement `delay` whole samples late, as the simulation's delay line does:

    reference (PID admittance, Eq. 14, Tustin, derivative through omega_c s / (s + omega_c)):
        v_d = B_a f + D_a int f + M_a fdot_filtered,   x_d = int v_d
    or (impedance filter, Eq. 13, Tustin):  M_i xddot_d + B_i xdot_d + D_i x_d = f
    or (position hold):  x_d = 0
    velocity estimate:  v_hat = the backward difference of x through `velocity_order` first-order
                        stages of cut-off velocity_cutoff_hz (the plant's encoder filter)
    task PID (Eqs. 17-19):  e = x_d - x,  xi += dt K_i e,  u = K_p e + xi + K_d (v_d - v_hat)

These are the difference equations of cpp/src/admittance.cpp, task_pid.cpp and the plant's
sampling, written again here (`controller_matrices`); tests/test_stability.py checks the closed
loop against one assembled from transfer functions with python-control.

Margins: the loop broken at the actuator (u), L_u = -C(z) z^-delay P(z), gives the gain, phase
and delay margins of the whole coupled loop (the delay margin is extra measurement delay, as
the plant's ``delay_samples``); broken at the force input of the reference generator, L_f, its
gain margin is the factor by which the admittance (B_a, D_a, M_a together) can grow.
Port admittance: Y(z) = xdot_r / F for a force F applied at the sensor with no person (the
robot and its controller as the person feels them); Re Y < 0 marks where the port is not
passive (Colgate & Hogan 1988).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.linalg import expm

from exoctl.errors import ConfigError

REFERENCES = ("pid-admittance", "impedance-filter", "position-hold")
AXES = ("x", "y", "z")
# Declared bounds of the person's parameters (exoctl.params.HUMAN): the searches stay inside.
K_M_RANGE = (1e-3, 1e5)
T_M_RANGE = (1e-4, 10.0)
XI_M_RANGE = (1e-3, 10.0)
BISECTIONS = 30
# A person whose own K_m is already unstable has no critical K_m above it, hence no margin.
BEYOND_BOUNDARY = "beyond the boundary: unstable at this person's own K_m"


def critical_text(value, stable: bool, shown) -> str:
    """A critical K_m (or its margin) as a report shows it: `shown(value)`; BEYOND_BOUNDARY for
    a person the loop is unstable with (no critical value: `stable_interval`'s nominal point is
    unstable); "none up to" the searched bound for a loop stable to it."""
    if not stable:
        return BEYOND_BOUNDARY
    if value is None or not math.isfinite(value):
        return f"none up to K_m {K_M_RANGE[1]:g} N/m"
    return shown(value)


@dataclass(frozen=True)
class Person:
    """The Fig. 4 human impedance: K_m (N/m), T_m (s), xi_m, and the arm's endpoint viscosity
    B_e (N s/m)."""

    K_m: float
    T_m: float
    xi_m: float
    endpoint_damping: float = 0.0


@dataclass(frozen=True)
class AxisPlant:
    """The robot and the person's arm along one axis (the module docstring's symbols)."""

    robot_mass: float  # m_r, kg
    robot_damping: float  # b_r, N s/m
    human_mass: float  # m_h, kg
    coupling_stiffness: float  # K_c, N/m
    coupling_damping: float  # B_c, N s/m


@dataclass(frozen=True)
class Controller:
    """One axis of the pipeline: reference generator, task PID, sampling and delay."""

    dt: float
    Kp: float
    Ki: float
    Kd: float
    reference: str = "pid-admittance"
    B_a: float = 0.0  # (m/s)/N
    D_a: float = 0.0  # m/(N s)
    M_a: float = 0.0  # m/N
    derivative_cutoff_hz: float = 20.0
    M_i: float = 1.0  # kg
    B_i: float = 0.0  # N s/m
    D_i: float = 0.0  # N/m
    velocity_cutoff_hz: float = 0.0  # 0: the raw backward difference
    velocity_order: int = 1
    delay: int = 0  # whole samples

    def __post_init__(self):
        if self.reference not in REFERENCES:
            raise ConfigError(
                f"unknown reference '{self.reference}'; references: {', '.join(REFERENCES)}"
            )
        if not (math.isfinite(self.dt) and self.dt > 0):
            raise ConfigError(f"dt must be a finite number > 0, got {self.dt}")
        if not (isinstance(self.delay, int) and self.delay >= 0):
            raise ConfigError(f"delay must be a whole number of samples >= 0, got {self.delay}")
        if self.reference == "impedance-filter" and not self.M_i > 0:
            raise ConfigError(f"the impedance filter needs M_i > 0, got {self.M_i}")


def plant_matrices(axis: AxisPlant, person: Person):
    """Continuous plant (A, B, C): state (x_r, xdot_r, x_h, xdot_h, y, ydot) with f_m = K_m y,
    input u (N), outputs (F_c, x_r) (N, m)."""
    m_r, b_r, m_h = axis.robot_mass, axis.robot_damping, axis.human_mass
    K_c, B_c = axis.coupling_stiffness, axis.coupling_damping
    K, T, xi, B_e = person.K_m, person.T_m, person.xi_m, person.endpoint_damping
    force = np.array([-K_c, -B_c, K_c, B_c, 0.0, 0.0])  # F_c as a row over the state
    A = np.zeros((6, 6))
    A[0, 1] = 1.0
    A[1] = force / m_r
    A[1, 1] -= b_r / m_r
    A[2, 3] = 1.0
    A[3] = -force / m_h
    A[3, 3] -= B_e / m_h
    A[3, 4] += K / m_h
    A[4, 5] = 1.0
    A[5, 2], A[5, 4], A[5, 5] = -1.0 / T**2, -1.0 / T**2, -2.0 * xi / T
    B = np.zeros((6, 1))
    B[1, 0] = 1.0 / m_r
    C = np.vstack([force, np.eye(6)[0]])
    return A, B, C


def zero_order_hold(A, B, dt):
    """(Ad, Bd) of x' = A x + B u with u held over each period (the augmented exponential)."""
    n, m = B.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = A, B
    e = expm(block * dt)
    return e[:n, :n], e[:n, n:]


def controller_matrices(c: Controller):
    """Discrete controller (Ac, Bc, Cc, Dc): inputs (f, x) (the delayed samples), output u.

    Each quantity of one period is a row over [controller state, f, x]; the new state is the
    rows listed in ``nxt``. An integrator whose gain is 0 (K_i, D_a) is left out: its state would
    be a mode at z = 1 that nothing reads, and the closed loop would never count as stable.
    """
    dt, h = c.dt, 0.5 * c.dt
    names = []
    if c.reference == "pid-admittance":
        names += ["f_prev", "derivative", "v_prev", "x_d"] + (["integral"] if c.D_a else [])
    elif c.reference == "impedance-filter":
        names += ["f_prev", "offset", "velocity"]
    stages = [f"w{k}" for k in range(c.velocity_order)]
    names += ["x_prev", *stages] + (["xi"] if c.Ki else [])
    n = len(names)
    width = n + 2

    def var(name):
        row = np.zeros(width)
        row[names.index(name)] = 1.0
        return row

    f, x = np.eye(width)[n], np.eye(width)[n + 1]
    nxt = {}
    if c.reference == "pid-admittance":
        omega_dt = 2 * math.pi * c.derivative_cutoff_hz * c.dt
        pole = (2 - omega_dt) / (2 + omega_dt)
        gain = 2 * 2 * math.pi * c.derivative_cutoff_hz / (2 + omega_dt)
        derivative = pole * var("derivative") + gain * (f - var("f_prev"))
        v_d = c.B_a * f + c.M_a * derivative
        if c.D_a:
            integral = var("integral") + h * (f + var("f_prev"))
            v_d = v_d + c.D_a * integral
            nxt["integral"] = integral
        x_d = var("x_d") + h * (v_d + var("v_prev"))
        nxt.update(f_prev=f, derivative=derivative, v_prev=v_d, x_d=x_d)
    elif c.reference == "impedance-filter":
        a = np.array([[0.0, 1.0], [-c.D_i / c.M_i, -c.B_i / c.M_i]])
        left = np.linalg.inv(np.eye(2) - h * a)
        phi, gamma = left @ (np.eye(2) + h * a), left @ np.array([0.0, h / c.M_i])
        drive = f + var("f_prev")
        x_d = phi[0, 0] * var("offset") + phi[0, 1] * var("velocity") + gamma[0] * drive
        v_d = phi[1, 0] * var("offset") + phi[1, 1] * var("velocity") + gamma[1] * drive
        nxt.update(f_prev=f, offset=x_d, velocity=v_d)
    else:
        x_d = v_d = np.zeros(width)
    alpha = (
        1 - math.exp(-2 * math.pi * c.velocity_cutoff_hz * dt) if c.velocity_cutoff_hz > 0 else 1.0
    )
    stage = (x - var("x_prev")) / dt
    for name in stages:
        stage = var(name) + alpha * (stage - var(name))
        nxt[name] = stage
    nxt["x_prev"] = x
    error = x_d - x
    u = c.Kp * error + c.Kd * (v_d - stage)
    if c.Ki:
        xi = var("xi") + dt * c.Ki * error
        nxt["xi"] = xi
        u = u + xi
    rows = np.array([nxt[name] for name in names])
    return rows[:, :n], rows[:, n:], u[None, :n], u[None, n:]


def _delay_line(d: int, channels: int = 2):
    """(Ah, Bh, Ch, Dh): the measurement d samples late (the identity for d = 0)."""
    if d == 0:
        return (
            np.zeros((0, 0)),
            np.zeros((0, channels)),
            np.zeros((channels, 0)),
            np.eye(channels),
        )
    n = d * channels
    Ah = np.zeros((n, n))
    Ah[channels:, :-channels] = np.eye(n - channels)
    Bh = np.zeros((n, channels))
    Bh[:channels] = np.eye(channels)
    Ch = np.zeros((channels, n))
    Ch[:, -channels:] = np.eye(channels)
    return Ah, Bh, Ch, np.zeros((channels, channels))


def open_loop(axis: AxisPlant, person: Person, c: Controller, cut: str = "actuator"):
    """The discrete loop broken at ``cut`` ("actuator": u; "force": the reference generator's
    force input) as (A, B, C): state (plant, delay line, controller), input the cut's input,
    output the signal returned to it. No feedthrough; closing the cut (input = output) gives the
    closed loop, A + B C."""
    Ap, Bp, Cp = plant_matrices(axis, person)
    Ad, Bd = zero_order_hold(Ap, Bp, c.dt)
    Ah, Bh, Ch, Dh = _delay_line(c.delay)
    Ac, Bc, Cc, Dc = controller_matrices(c)
    ns, nh, nc = Ad.shape[0], Ah.shape[0], Ac.shape[0]
    N = ns + nh + nc
    S, H, K = slice(0, ns), slice(ns, ns + nh), slice(ns + nh, N)
    measured = np.zeros((2, N))  # the delayed (f, x) the controller reads, from the state
    measured[:, S], measured[:, H] = Dh @ Cp, Ch
    A = np.zeros((N, N))
    A[H, S] = Bh @ Cp
    A[H, H] = Ah
    A[K, K] = Ac
    A[S, S] = Ad
    if cut == "actuator":
        A[K] += Bc @ measured
        B = np.zeros((N, 1))
        B[S] = Bd
        C = Cc @ np.eye(N)[K] + Dc @ measured
    elif cut == "force":
        A[K] += Bc[:, 1:] @ measured[1:]
        u = Cc @ np.eye(N)[K] + Dc[:, 1:] @ measured[1:]
        A[S] += Bd @ u
        B = np.zeros((N, 1))
        B[K] = Bc[:, :1]
        B[S] = Bd * Dc[0, 0]
        C = measured[:1]
    else:
        raise ConfigError(f"unknown cut '{cut}'; cuts: actuator, force")
    return A, B, C


def closed_loop(axis: AxisPlant, person: Person, c: Controller) -> np.ndarray:
    """The state matrix of the discrete coupled closed loop."""
    A, B, C = open_loop(axis, person, c)
    return A + B @ C


def spectral_radius(axis: AxisPlant, person: Person, c: Controller) -> float:
    """Largest |z| of the closed-loop poles: < 1 is stable."""
    return float(np.max(np.abs(np.linalg.eigvals(closed_loop(axis, person, c)))))


def stable(axis: AxisPlant, person: Person, c: Controller) -> bool:
    return spectral_radius(axis, person, c) < 1.0


def _boundary(is_stable, lo: float, hi: float, log: bool = True) -> float:
    """The point between lo (stable) and hi (unstable) where stability is lost, by bisection
    (geometric when log)."""
    for _ in range(BISECTIONS):
        mid = math.sqrt(lo * hi) if log else 0.5 * (lo + hi)
        if is_stable(mid):
            lo = mid
        else:
            hi = mid
    return math.sqrt(lo * hi) if log else 0.5 * (lo + hi)


def stable_interval(is_stable, nominal: float, bounds: tuple, points: int = 40) -> dict:
    """The interval of a parameter around ``nominal`` where ``is_stable`` holds, within
    ``bounds``: scanned on a log grid of ``points`` outward from the nominal value, the first
    change bisected. {"low", "high"}: None where stability holds up to the bound (then the bound
    is not a limit of the loop); {"nominal_stable": False} when the nominal point is unstable."""
    if not is_stable(nominal):
        return {"nominal_stable": False, "low": None, "high": None}
    result: dict[str, bool | float | None] = {"nominal_stable": True}
    for side, end in (("low", bounds[0]), ("high", bounds[1])):
        grid = np.geomspace(nominal, end, points)[1:]
        previous, found = nominal, None
        for value in grid:
            if not is_stable(value):
                found = _boundary(is_stable, previous, value)
                break
            previous = value
        result[side] = found
    return result


def critical_stiffness(axis: AxisPlant, person: Person, c: Controller) -> dict:
    """The stable K_m interval around the person's K_m (`stable_interval`): its "high" is the
    stiffest person this gain set is stable with."""
    return stable_interval(lambda k: stable(axis, replace(person, K_m=k), c), person.K_m, K_M_RANGE)


def critical_delay(axis: AxisPlant, person: Person, c: Controller, most: int = 512):
    """The smallest whole-sample measurement delay >= c.delay at which the loop is unstable
    (doubling, then bisection: stability is assumed lost once, as delay grows); None up to
    ``most``, c.delay when already unstable."""

    def ok(d):
        return stable(axis, person, replace(c, delay=d))

    lo = c.delay
    if not ok(lo):
        return lo
    step, hi = 1, lo + 1
    while ok(hi):
        if hi >= most:
            return None
        lo, step = hi, 2 * step
        hi = min(lo + step, most)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return hi


def _ss(A, B, C, dt):
    import control

    return control.ss(A, B, C, np.zeros((C.shape[0], B.shape[1])), dt)


def _scaled_stable(A, B, C, k: float) -> bool:
    return float(np.max(np.abs(np.linalg.eigvals(A + k * B @ C)))) < 1.0


def gain_margins(A, B, C) -> dict:
    """The gains k of the cut for which the closed loop A + k B C stays stable, around k = 1:
    {"upper", "lower"} by `stable_interval` on k in [1e-3, 1e3] (None: stable to that bound)."""
    result = stable_interval(lambda k: _scaled_stable(A, B, C, k), 1.0, (1e-3, 1e3))
    return {"upper": result["high"], "lower": result["low"]}


def crossovers(A, B, C, dt: float, points: int = 4000) -> list[dict]:
    """Every gain crossover |L| = 1 of L = -C (zI - A)^-1 B up to the Nyquist frequency, with
    its phase margin 180 deg + angle L (wrapped into (-180, 180]) and that margin's delay, PM / w
    (python-control's frequency response on a log grid, crossings interpolated in log |L|)."""
    import control

    omega = np.geomspace(1e-2, math.pi / dt, points)
    L = np.squeeze(control.frequency_response(-_ss(A, B, C, dt), omega).complex)
    log_mag = np.log(np.abs(L))
    out = []
    for i in np.nonzero(np.sign(log_mag[:-1]) != np.sign(log_mag[1:]))[0]:
        t = log_mag[i] / (log_mag[i] - log_mag[i + 1])
        w = float(np.exp(np.log(omega[i]) + t * (np.log(omega[i + 1]) - np.log(omega[i]))))
        phase = float(np.angle(L[i] + t * (L[i + 1] - L[i]), deg=True))
        pm = (180.0 + phase + 180.0) % 360.0 - 180.0
        out.append({"omega_rad_s": w, "phase_margin_deg": pm, "delay_s": math.radians(pm) / w})
    return out


def margins(axis: AxisPlant, person: Person, c: Controller) -> dict:
    """Margins of the coupled loop, each from the closed loop itself where it can be:

    gain          the actuator gain (u -> k u) range that stays stable
    admittance    the same for the reference generator's force input (B_a, D_a, M_a scaled)
    delay         the whole-sample measurement delay that can be added (`critical_delay`), s
    crossovers    |L_u| = 1 crossings with their phase margins (`crossovers`)
    """
    A, B, C = open_loop(axis, person, c, "actuator")
    Af, Bf, Cf = open_loop(axis, person, c, "force")
    d = critical_delay(axis, person, c)
    return {
        "gain": gain_margins(A, B, C),
        "admittance_gain": gain_margins(Af, Bf, Cf),
        "delay_margin_s": None if d is None else (d - c.delay) * c.dt,
        "crossovers": crossovers(A, B, C, c.dt),
    }


def port_admittance(axis: AxisPlant, c: Controller):
    """Y(z) = xdot_r / F for a force F at the sensor, without the person (python-control
    discrete StateSpace, F held over each period)."""
    m_r, b_r = axis.robot_mass, axis.robot_damping
    A = np.array([[0.0, 1.0], [0.0, -b_r / m_r]])
    B = np.array([[0.0, 0.0], [1.0 / m_r, 1.0 / m_r]])  # inputs (u, F)
    Ad, Bd = zero_order_hold(A, B, c.dt)
    Ah, Bh, Ch, Dh = _delay_line(c.delay)
    Ac, Bc, Cc, Dc = controller_matrices(c)
    ns, nh, nc = 2, Ah.shape[0], Ac.shape[0]
    N = ns + nh + nc
    S, H, K = slice(0, ns), slice(ns, ns + nh), slice(ns + nh, N)
    # Measurements (F, x) = Cm [state] + Fm F: the force is read directly.
    Cm = np.zeros((2, ns))
    Cm[1, 0] = 1.0
    Fm = np.array([[1.0], [0.0]])
    measured, measured_F = np.zeros((2, N)), Dh @ Fm
    measured[:, S], measured[:, H] = Dh @ Cm, Ch
    u, u_F = Cc @ np.eye(N)[K] + Dc @ measured, Dc @ measured_F
    A_ = np.zeros((N, N))
    A_[S, S] = Ad
    A_[S] += Bd[:, :1] @ u
    A_[H, S], A_[H, H] = Bh @ Cm, Ah
    A_[K, K] = Ac
    A_[K] += Bc @ measured
    B_ = np.zeros((N, 1))
    B_[S] = Bd[:, :1] @ u_F + Bd[:, 1:]
    B_[H] = Bh @ Fm
    B_[K] = Bc @ measured_F
    C_ = np.zeros((1, N))
    C_[0, 1] = 1.0
    return _ss(A_, B_, C_, c.dt)


def non_passive_bands(Y, omega) -> list[list[float]]:
    """[[w_start, w_end], ...] rad/s of ``omega`` where Re Y(e^{j w dt}) < 0."""
    import control

    response = np.squeeze(control.frequency_response(Y, omega).complex)
    negative = np.r_[False, np.real(response) < 0, False]
    edges = np.flatnonzero(np.diff(negative.astype(int)))
    return [
        [float(omega[start]), float(omega[end - 1])]
        for start, end in zip(edges[::2], edges[1::2], strict=True)
    ]


def axis_report(axis: AxisPlant, person: Person, c: Controller) -> dict:
    """Poles, margins, port passivity and the person's stable ranges of one axis."""
    Acl = closed_loop(axis, person, c)
    z = np.linalg.eigvals(Acl)
    nonzero = z[np.abs(z) > 0]  # the delay line's and the filters' poles at z = 0 have no s
    s = np.log(nonzero.astype(complex)) / c.dt
    omega = np.geomspace(0.1, math.pi / c.dt, 600)
    Y = port_admittance(axis, c)
    return {
        "plant": {
            "robot_mass_kg": axis.robot_mass,
            "robot_damping_n_s_m": axis.robot_damping,
            "human_mass_kg": axis.human_mass,
            "coupling_stiffness_n_m": axis.coupling_stiffness,
            "coupling_damping_n_s_m": axis.coupling_damping,
        },
        "stable": bool(np.max(np.abs(z)) < 1),
        "spectral_radius": float(np.max(np.abs(z))),
        "dominant_poles_s": [
            [float(p.real), float(p.imag)] for p in sorted(s, key=lambda p: -p.real)[:6]
        ],
        "margins": margins(axis, person, c),
        "non_passive_bands_rad_s": non_passive_bands(Y, omega),
        "K_m": critical_stiffness(axis, person, c),
        "T_m": stable_interval(
            lambda t: stable(axis, replace(person, T_m=t), c), person.T_m, T_M_RANGE
        ),
        "xi_m": stable_interval(
            lambda x: stable(axis, replace(person, xi_m=x), c), person.xi_m, XI_M_RANGE
        ),
    }


# --- the whole arm: joint space, both arms, every cuff -------------------------------------


def lumped_person(plant, axis: int) -> dict:
    """The plant's arm and cuffs lumped at the hand along base axis ``axis`` (0, 1, 2), from
    MuJoCo's model at the initial posture.

    With the robot held, the cuffs (translational K J_p^T J_p and rotational K_r J_r^T J_r at each
    cuff point, on the arm's dofs) and the arm's passive joints are springs on the arm's joints;
    the hand's compliance along e is e^T J K_q^-1 J^T e (J the hand grip's Jacobian), and K_c its
    inverse; B_c likewise from the dampers. The passive joints (2 N m/rad, 0.5 N m s/rad by
    default) act against the world, not the robot: counting them in K_c and B_c, where they are
    a few percent, keeps K_q invertible when a cuff leaves a joint free. m_h is the free arm's
    apparent mass at the hand, 1 / (e^T J M^-1 J^T e).
    """
    import mujoco

    m, d = plant.model, plant.data
    mujoco.mj_forward(m, d)
    dofs = [int(m.jnt_dofadr[j]) for j in plant.human_joints]
    e = np.eye(3)[axis]
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    cuff_k, cuff_b = np.zeros((len(dofs), len(dofs))), np.zeros((len(dofs), len(dofs)))
    prefix = plant._human_prefix
    for c in plant.couplings:
        robot_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, c.robot_body)
        human_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, prefix + c.human_body)
        mujoco.mj_jac(m, d, jacp, jacr, d.xpos[robot_body], human_body)
        Jp, Jr = jacp[:, dofs], jacr[:, dofs]
        cuff_k += c.stiffness * Jp.T @ Jp + c.rotational_stiffness * Jr.T @ Jr
        cuff_b += c.damping * Jp.T @ Jp + c.rotational_damping * Jr.T @ Jr
    joint_k = np.diag(m.jnt_stiffness[plant.human_joints])
    joint_b = np.diag(m.dof_damping[dofs])
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, prefix + "hand_grip")
    mujoco.mj_jacSite(m, d, jacp, jacr, site)
    J = jacp[:, dofs]
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    M = M[np.ix_(dofs, dofs)]

    def endpoint(matrix):
        return 1.0 / float(e @ J @ np.linalg.solve(matrix, J.T @ e))

    return {
        "human_mass": endpoint(M),
        "coupling_stiffness": endpoint(cuff_k + joint_k),
        "coupling_damping": endpoint(cuff_b + joint_b),
    }


def designs(person: Person) -> dict:
    """B_a, D_a, M_a of Eq. 16 and the two process-control rules (exoctl.design.admittance) for
    the person, with the reaction-curve dead time for the latter."""
    from exoctl.design import admittance

    human = admittance.HumanImpedance(person.K_m, person.T_m, person.xi_m)
    human = admittance.HumanImpedance(
        person.K_m, person.T_m, person.xi_m, admittance.apparent_dead_time(human)
    )
    out = {}
    for rule in admittance.RULES:
        t = admittance.tune(human, rule)
        out[rule] = {"B_a": t.B_a, "D_a": t.D_a, "M_a": t.M_a}
    return out


def lowest_unstable_stiffness(axis, person, c, start: float = 1.0):
    """The smallest K_m >= start (N/m) at which the loop is unstable, whatever the person's own
    K_m (None: stable up to the bound; start itself when already unstable there)."""
    r = stable_interval(
        lambda k: stable(axis, replace(person, K_m=k), c), start, (start, K_M_RANGE[1])
    )
    return r["high"] if r["nominal_stable"] else start


def boundary_curve(axis, person, c, xi_values) -> list:
    """`lowest_unstable_stiffness` at each xi_m."""
    return [lowest_unstable_stiffness(axis, replace(person, xi_m=x), c) for x in xi_values]


def delay_curve(axis, person, c, delays) -> list:
    """`lowest_unstable_stiffness` at each whole-sample delay."""
    return [lowest_unstable_stiffness(axis, person, replace(c, delay=int(d))) for d in delays]


def multibody_parts(plant) -> dict:
    """A plant (exoctl.sim.Plant) linearised in joint space at its initial posture (continuous),
    from MuJoCo's model: the person-independent parts of `multibody_assemble`'s (A, B, C), state
    (q_r, dq_r, q_h, dq_h, y, dy) (robot and arm joints, the muscle filter per base axis,
    f_m = K_m y), input the robot's joint torques, outputs the fused cuff force (3, base frame,
    the sum of every cuff's force on the robot) and q_r.

        M_r ddq_r = tau - B_0 dq_r + sum_i G_ri^T w_i
        M_h ddq_h = J^T (K_m y - B_e J dq_h) - K_j q_h - B_j dq_h - sum_i G_hi^T w_i
        w_i = K_i (G_hi q_h - G_ri q_r) + B_i (G_hi dq_h - G_ri dq_r)       (force and moment)
        T_m^2 ddy + 2 xi_m T_m dy + y = -J q_h                             (J: the hand grip)

    G the point (translational rows) and angular Jacobians at each cuff point. Gravity is
    compensated (robot: g(q) of the same model; arm: MuJoCo's gravity compensation), Coulomb
    friction and the cuff bodies' own inertia between sensor and cuff point are left out.
    """
    import mujoco

    m, d = plant.model, plant.data
    mujoco.mj_forward(m, d)
    robot = [int(m.jnt_dofadr[plant._joint(j.name)]) for j in plant.robot.joints]
    human = [int(m.jnt_dofadr[j]) for j in plant.human_joints]
    nr, nh = len(robot), len(human)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    M_r, M_h = M[np.ix_(robot, robot)], M[np.ix_(human, human)]
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    prefix = plant._human_prefix
    K_rr, K_rh = np.zeros((nr, nr)), np.zeros((nr, nh))
    K_hh = np.zeros((nh, nh))
    B_rr, B_rh, B_hh = np.zeros((nr, nr)), np.zeros((nr, nh)), np.zeros((nh, nh))
    force_q = np.zeros((3, nr + nh))  # fused force = force_q (q_r, q_h) + force_dq (dq_r, dq_h)
    force_dq = np.zeros((3, nr + nh))
    for c in plant.couplings:
        rb = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, c.robot_body)
        hb = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, prefix + c.human_body)
        point = d.xpos[rb].copy()
        mujoco.mj_jac(m, d, jacp, jacr, point, rb)
        Gr = np.vstack([jacp[:, robot], jacr[:, robot]])
        mujoco.mj_jac(m, d, jacp, jacr, point, hb)
        Gh = np.vstack([jacp[:, human], jacr[:, human]])
        k = np.diag([c.stiffness] * 3 + [c.rotational_stiffness] * 3)
        b = np.diag([c.damping] * 3 + [c.rotational_damping] * 3)
        K_rr += Gr.T @ k @ Gr
        K_rh += Gr.T @ k @ Gh
        K_hh += Gh.T @ k @ Gh
        B_rr += Gr.T @ b @ Gr
        B_rh += Gr.T @ b @ Gh
        B_hh += Gh.T @ b @ Gh
        force_q += np.hstack([-c.stiffness * Gr[:3], c.stiffness * Gh[:3]])
        force_dq += np.hstack([-c.damping * Gr[:3], c.damping * Gh[:3]])
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, prefix + "hand_grip")
    mujoco.mj_jacSite(m, d, jacp, jacr, site)
    J = jacp[:, human].copy()
    B_0 = np.diag(m.dof_damping[robot])
    K_j = np.diag(m.jnt_stiffness[plant.human_joints])
    B_j = np.diag(m.dof_damping[human])
    return {
        "M_r": M_r,
        "M_h": M_h,
        "K_rr": K_rr,
        "K_rh": K_rh,
        "K_hh": K_hh,
        "B_rr": B_rr,
        "B_rh": B_rh,
        "B_hh": B_hh,
        "force_q": force_q,
        "force_dq": force_dq,
        "J": J,
        "B_0": B_0,
        "K_j": K_j,
        "B_j": B_j,
    }


def multibody_assemble(parts: dict, person: Person):
    """(A, B, C) of `multibody_plant` from its person-independent parts."""
    M_r, M_h, K_rr, K_rh, K_hh = (parts[k] for k in ("M_r", "M_h", "K_rr", "K_rh", "K_hh"))
    B_rr, B_rh, B_hh, J = (parts[k] for k in ("B_rr", "B_rh", "B_hh", "J"))
    B_0, K_j, B_j = parts["B_0"], parts["K_j"], parts["B_j"]
    force_q, force_dq = parts["force_q"], parts["force_dq"]
    nr, nh = M_r.shape[0], M_h.shape[0]
    K, T, xi, B_e = person.K_m, person.T_m, person.xi_m, person.endpoint_damping
    n = 2 * nr + 2 * nh + 6
    Q_r, D_r = slice(0, nr), slice(nr, 2 * nr)
    Q_h, D_h = slice(2 * nr, 2 * nr + nh), slice(2 * nr + nh, 2 * nr + 2 * nh)
    Y, DY = slice(n - 6, n - 3), slice(n - 3, n)
    A = np.zeros((n, n))
    A[Q_r, D_r] = np.eye(nr)
    A[Q_h, D_h] = np.eye(nh)
    A[Y, DY] = np.eye(3)
    Mr_inv, Mh_inv = np.linalg.inv(M_r), np.linalg.inv(M_h)
    A[D_r, Q_r] = -Mr_inv @ K_rr
    A[D_r, Q_h] = Mr_inv @ K_rh
    A[D_r, D_r] = -Mr_inv @ (B_rr + B_0)
    A[D_r, D_h] = Mr_inv @ B_rh
    A[D_h, Q_r] = Mh_inv @ K_rh.T
    A[D_h, Q_h] = -Mh_inv @ (K_hh + K_j)
    A[D_h, D_r] = Mh_inv @ B_rh.T
    A[D_h, D_h] = -Mh_inv @ (B_hh + B_j + B_e * J.T @ J)
    A[D_h, Y] = K * Mh_inv @ J.T
    A[DY, Q_h] = -J / T**2
    A[DY, Y] = -np.eye(3) / T**2
    A[DY, DY] = -2 * xi / T * np.eye(3)
    B = np.zeros((n, nr))
    B[D_r] = Mr_inv
    C = np.zeros((3 + nr, n))
    C[:3, np.r_[Q_r, Q_h]] = force_q
    C[:3, np.r_[D_r, D_h]] = force_dq
    C[3:, Q_r] = np.eye(nr)
    return A, B, C


def multibody_controller(config: dict, J_task: np.ndarray, delay: int | None = None):
    """The pipeline's controller on the whole arm (discrete; inputs the fused force (3) and q_r
    (n), output tau (n)): the scenario's PID admittance per translational axis
    (`controller_matrices`' reference rows, rotations held: the shipped rotational admittance is
    0), the velocity filter per joint, the task PID on the pose rows, tau = J^T u. The augmented
    row is left out (it vanishes at the shipped q0)."""
    g, s = config["controller"], config["plant"]["sensors"]
    if any(g[k] for k in ("B_rotation", "D_rotation", "M_rotation")):
        raise ConfigError("the whole-arm loop holds rotations: the rotational admittance must be 0")
    dt, h = config["plant"]["control_period_s"], 0.5 * config["plant"]["control_period_s"]
    n = J_task.shape[1]
    order = s["velocity_filter_order"]
    names = []
    for a in range(3):
        names += [f"f_prev{a}", f"derivative{a}", f"v_prev{a}", f"x_d{a}"]
        names += [f"integral{a}"] if g["D_translation"] else []
    for j in range(n):
        names += [f"q_prev{j}"] + [f"w{k}_{j}" for k in range(order)]
    names += [f"xi{r}" for r in range(6) if g["Ki"][r]]
    nc, width = len(names), len(names) + 3 + n
    index = {name: i for i, name in enumerate(names)}

    def var(name):
        row = np.zeros(width)
        row[index[name]] = 1.0
        return row

    inputs = np.eye(width)[nc:]
    f, q = inputs[:3], inputs[3:]
    nxt = {}
    omega_dt = 2 * math.pi * g["derivative_cutoff_hz"] * dt
    pole = (2 - omega_dt) / (2 + omega_dt)
    gain = 2 * 2 * math.pi * g["derivative_cutoff_hz"] / (2 + omega_dt)
    x_d, v_d = np.zeros((6, width)), np.zeros((6, width))
    for a in range(3):
        derivative = pole * var(f"derivative{a}") + gain * (f[a] - var(f"f_prev{a}"))
        v = g["B_translation"] * f[a] + g["M_translation"] * derivative
        if g["D_translation"]:
            integral = var(f"integral{a}") + h * (f[a] + var(f"f_prev{a}"))
            v = v + g["D_translation"] * integral
            nxt[f"integral{a}"] = integral
        x = var(f"x_d{a}") + h * (v + var(f"v_prev{a}"))
        nxt.update({f"f_prev{a}": f[a], f"derivative{a}": derivative, f"v_prev{a}": v})
        nxt[f"x_d{a}"] = x
        x_d[a], v_d[a] = x, v
    cutoff = s["velocity_cutoff_hz"]
    alpha = 1 - math.exp(-2 * math.pi * cutoff * dt) if cutoff > 0 else 1.0
    dq_hat = np.zeros((n, width))
    for j in range(n):
        stage = (q[j] - var(f"q_prev{j}")) / dt
        for k in range(order):
            stage = var(f"w{k}_{j}") + alpha * (stage - var(f"w{k}_{j}"))
            nxt[f"w{k}_{j}"] = stage
        nxt[f"q_prev{j}"] = q[j]
        dq_hat[j] = stage
    error = x_d - J_task @ q  # positions: x_d - J_v dq; rotations: -J_w dq (R_d = R(q0))
    rate = v_d - J_task @ dq_hat
    u = np.zeros((6, width))
    for r in range(6):
        u[r] = g["Kp"][r] * error[r] + g["Kd"][r] * rate[r]
        if g["Ki"][r]:
            xi = var(f"xi{r}") + dt * g["Ki"][r] * error[r]
            nxt[f"xi{r}"] = xi
            u[r] += xi
    tau = J_task.T @ u
    rows = np.array([nxt[name] for name in names])
    return rows[:, :nc], rows[:, nc:], tau[:, :nc], tau[:, nc:]


class MultibodyLoop:
    """The whole-arm coupled loop: a plant's `multibody_parts` and a `multibody_controller`, the
    measurements (fused force, q_r) ``delay`` samples late; `closed_loop` assembles what the
    person changes."""

    def __init__(self, parts: dict, controller, dt: float):
        self.parts, self.controller, self.dt = parts, controller, dt

    def closed_loop(self, person: Person, delay: int) -> np.ndarray:
        A, B, Cp = multibody_assemble(self.parts, person)
        Ad, Bd = zero_order_hold(A, B, self.dt)
        channels = Cp.shape[0]
        Ah, Bh, Ch, Dh = _delay_line(delay, channels)
        Ac, Bc, Cc, Dc = self.controller
        ns, nh, nc = Ad.shape[0], Ah.shape[0], Ac.shape[0]
        N = ns + nh + nc
        S, H, K = slice(0, ns), slice(ns, ns + nh), slice(ns + nh, N)
        measured = np.zeros((channels, N))
        measured[:, S], measured[:, H] = Dh @ Cp, Ch
        A = np.zeros((N, N))
        A[S, S] = Ad
        A[S] += Bd @ (Cc @ np.eye(N)[K] + Dc @ measured)
        A[H, S], A[H, H] = Bh @ Cp, Ah
        A[K, K] = Ac
        A[K] += Bc @ measured
        return A

    def stable(self, person: Person, delay: int = 0) -> bool:
        A = self.closed_loop(person, delay)
        return float(np.max(np.abs(np.linalg.eigvals(A)))) < 1.0

    def critical_stiffness(self, person: Person, delay: int = 0) -> dict:
        """`stable_interval` of K_m around the person's, for the whole arm."""
        return stable_interval(
            lambda k: self.stable(replace(person, K_m=k), delay), person.K_m, K_M_RANGE
        )

    def critical_delay(self, person: Person, most: int = 200):
        """The smallest whole-sample delay at which the whole-arm loop is unstable (None up to
        ``most``): the orientation rows' inner loop is in it."""
        for d in range(most + 1):
            if not self.stable(person, d):
                return d
        return None
