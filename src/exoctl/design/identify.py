"""Identification of the human impedance K_m, T_m, xi_m from a logged record (seed 000, Fig. 4).

Model (seed 000, after Eq. 15), with e = r - x the error between the human's target r and the
hand position x, and f the force the human applies:

    T_m^2 fddot + 2 xi_m T_m fdot + f = K_m e,   f(s) = K_m / (T_m^2 s^2 + 2 xi_m T_m s + 1) e(s)

Method: output-error nonlinear least squares (scipy.optimize.least_squares) of the simulated
force (e linear between samples, as scipy.signal.lsim; run with lfilter) against the measured
one, over (K_m, T_m, xi_m) and the two initial states f(0), fdot(0); initial guess from a
discrete ARX(2, 2) fit mapped to continuous time. Uncertainty: parameter covariance
s^2 (J^T J)^-1 from the Jacobian at the optimum, s^2 = RSS / (N - 5) the residual variance;
standard errors and 95 % intervals (+-1.96 sigma) are reported.

Inputs: a CSV with header ``time,target,position,force`` (one axis, SI units), or an exoctl
HDF5 log with ``/time`` (N,), ``/human/target`` (N, 3) m, ``/task/position`` (N, 3) m and
``/sensors/<sensor>/wrench_base`` (N, 6) N and N m, all in the base frame; the force is the
sensor's force along the chosen axis (the wrench the human exerts through the sensor).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from exoctl.errors import ConfigError

AXES = ("x", "y", "z")


@dataclass(frozen=True)
class Record:
    """One axis of a record: time (N,) s, target r, position x (m), force f (N)."""

    time: np.ndarray
    target: np.ndarray
    position: np.ndarray
    force: np.ndarray
    source: str
    axis: str | None = None
    sensor: str | None = None


def read_csv(path: Path) -> Record:
    with path.open(newline="") as f:
        reader = csv.reader(f)
        try:
            header = [h.strip() for h in next(reader)]
        except StopIteration:
            raise ConfigError(f"'{path}' is empty") from None
        expected = ["time", "target", "position", "force"]
        if header != expected:
            raise ConfigError(
                f"'{path}': header must be {','.join(expected)}, got {','.join(header)}"
            )
        rows = []
        for line, row in enumerate(reader, start=2):
            if not row:
                continue
            if len(row) != 4:
                raise ConfigError(f"'{path}' line {line}: expected 4 values, got {len(row)}")
            try:
                rows.append([float(v) for v in row])
            except ValueError:
                raise ConfigError(f"'{path}' line {line}: not a number in {row}") from None
    data = np.array(rows).reshape(-1, 4)
    time, target, position, force = data.T
    return Record(time, target, position, force, source=str(path))


def read_hdf5(path: Path, sensor: str | None, axis: str | None) -> Record:
    import h5py

    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise ConfigError(f"cannot read HDF5 log '{path}': {e}") from None
    with f:
        for name in ("time", "human/target", "task/position", "sensors"):
            if name not in f:
                raise ConfigError(f"HDF5 log '{path}' has no /{name}")
        sensors = list(f["sensors"].keys())
        if not sensors:
            raise ConfigError(f"HDF5 log '{path}' has no sensor under /sensors")
        sensor = sensor or sensors[0]
        if sensor not in sensors:
            raise ConfigError(
                f"HDF5 log '{path}' has no sensor '{sensor}'; sensors: {', '.join(sensors)}"
            )
        if "wrench_base" not in f["sensors"][sensor]:
            raise ConfigError(f"HDF5 log '{path}' has no /sensors/{sensor}/wrench_base")
        time = np.asarray(f["time"], dtype=float)
        target = np.asarray(f["human/target"], dtype=float)
        position = np.asarray(f["task/position"], dtype=float)
        wrench = np.asarray(f[f"sensors/{sensor}/wrench_base"], dtype=float)
    n = time.shape[0]
    for name, array, cols in (
        ("human/target", target, 3),
        ("task/position", position, 3),
        (f"sensors/{sensor}/wrench_base", wrench, 6),
    ):
        if array.shape != (n, cols):
            raise ConfigError(
                f"HDF5 log '{path}': /{name} must have shape ({n}, {cols}), got {array.shape}"
            )
    if axis is None:
        axis = AXES[int(np.argmax(np.std(target, axis=0)))]
    if axis not in AXES:
        raise ConfigError(f"axis must be one of x, y, z, got '{axis}'")
    i = AXES.index(axis)
    return Record(time, target[:, i], position[:, i], wrench[:, i], str(path), axis, sensor)


def read(path: str | Path, sensor: str | None = None, axis: str | None = None) -> Record:
    """Read a CSV or an exoctl HDF5 log (see the module docstring)."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"log '{path}' does not exist")
    if axis is not None and axis not in AXES:
        raise ConfigError(f"axis must be one of x, y, z, got '{axis}'")
    with path.open("rb") as f:
        magic = f.read(8)
    if magic == b"\x89HDF\r\n\x1a\n":
        record = read_hdf5(path, sensor, axis)
    else:
        if sensor is not None:
            raise ConfigError("--sensor applies to HDF5 logs only; a CSV holds one force column")
        record = read_csv(path)
    _check(record)
    return record


def _check(record: Record) -> None:
    n = record.time.size
    if n < 50:
        raise ConfigError(f"'{record.source}': need at least 50 samples, got {n}")
    for name in ("time", "target", "position", "force"):
        if not np.all(np.isfinite(getattr(record, name))):
            raise ConfigError(f"'{record.source}': {name} has non-finite values")
    dt = np.diff(record.time)
    if np.any(dt <= 0):
        raise ConfigError(f"'{record.source}': time must increase strictly")
    if np.ptp(record.target - record.position) == 0:
        raise ConfigError(f"'{record.source}': target - position is constant; nothing to identify")


@dataclass(frozen=True)
class Identification:
    """Estimates, standard errors and fit quality."""

    K_m: float
    T_m: float
    xi_m: float
    std: dict
    covariance: np.ndarray
    rms_residual: float
    r_squared: float
    samples: int

    def as_dict(self) -> dict:
        interval = {
            k: [getattr(self, k) - 1.96 * s, getattr(self, k) + 1.96 * s]
            for k, s in self.std.items()
        }
        return {
            "K_m": self.K_m,
            "T_m": self.T_m,
            "xi_m": self.xi_m,
            "std": dict(self.std),
            "interval_95": interval,
            "covariance": self.covariance.tolist(),
            "rms_residual_n": self.rms_residual,
            "r_squared": self.r_squared,
            "samples": self.samples,
        }


def _uniform(record: Record) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = record.time - record.time[0]
    error = record.target - record.position
    dt = np.diff(t)
    if np.ptp(dt) <= 1e-6 * np.mean(dt):
        return t, error, record.force
    grid = np.linspace(0, t[-1], t.size)
    return grid, np.interp(grid, t, error), np.interp(grid, t, record.force)


def _arx_guess(t, e, f) -> tuple[float, float, float]:
    dt = t[1] - t[0]
    A = np.column_stack([f[1:-1], f[:-2], e[1:-1], e[:-2]])
    a1, a2, b1, b2 = np.linalg.lstsq(A, f[2:], rcond=None)[0]
    roots = np.roots([1, -a1, -a2]).astype(complex)
    s = np.log(roots) / dt
    wn = float(np.sqrt(np.abs(np.prod(s))))
    xi = float(-np.sum(s).real / (2 * wn)) if wn > 0 else 1.0
    gain = (b1 + b2) / (1 - a1 - a2)
    T = 1 / wn if wn > 0 and math.isfinite(wn) else 0.1
    return (float(gain) if gain > 0 else 1.0, T, min(max(xi, 0.05), 5.0))


def identify(record: Record) -> Identification:
    """Fit K_m, T_m, xi_m to a record (output-error least squares, see the module docstring)."""
    from scipy import linalg, optimize, signal

    t, e, f = _uniform(record)

    dt = t[1] - t[0]
    impulse = np.zeros(t.size + 1)
    impulse[0] = 1.0

    def simulate(p):
        # Forced response: the exact discretisation for e linear between samples (first-order
        # hold, as lsim), run by lfilter; free response from (f(0), fdot(0)): C Ad^k x0 with
        # Ad = expm(A dt), the impulse response of (Ad, x0, C) shifted by one sample.
        K, T, xi, f0, fd0 = p
        A = np.array([[0.0, 1.0], [-1 / T**2, -2 * xi / T]])
        B = np.array([[0.0], [K / T**2]])
        C = np.array([[1.0, 0.0]])
        Ad, Bd, Cd, Dd, _ = signal.cont2discrete((A, B, C, np.zeros((1, 1))), dt, method="foh")
        b, a = signal.ss2tf(Ad, Bd, Cd, Dd)
        forced = signal.lfilter(b[0], a, e)
        Az = linalg.expm(A * dt)
        bf, af = signal.ss2tf(Az, np.array([[f0], [fd0]]), C, np.zeros((1, 1)))
        free = signal.lfilter(bf[0], af, impulse)[1:]
        return forced + free

    K0, T0, xi0 = _arx_guess(t, e, f)
    best = None
    for T_start in (T0, 0.5 * T0, 2 * T0):  # further starts only when the first fit is poor
        start = [K0, T_start, xi0, f[0], 0.0]
        try:
            fit = optimize.least_squares(
                lambda p: simulate(p) - f,
                start,
                x_scale="jac",
                bounds=(
                    [1e-9, 1e-6, 1e-4, -np.inf, -np.inf],
                    [np.inf, np.inf, 100, np.inf, np.inf],
                ),
            )
        except ValueError:
            continue
        if best is None or fit.cost < best.cost:
            best = fit
        if 1 - 2 * best.cost / max(float(np.sum((f - f.mean()) ** 2)), 1e-300) > 0.9:
            break
    if best is None:
        raise ConfigError(f"'{record.source}': the second-order fit failed")
    residual = best.fun
    dof = max(1, residual.size - best.x.size)
    s2 = float(residual @ residual) / dof
    try:
        covariance = s2 * np.linalg.inv(best.jac.T @ best.jac)
    except np.linalg.LinAlgError:
        covariance = np.full((5, 5), np.inf)
    std = {
        name: float(math.sqrt(max(covariance[i, i], 0.0)))
        for i, name in enumerate(("K_m", "T_m", "xi_m"))
    }
    total = float(np.sum((f - f.mean()) ** 2))
    K, T, xi = (float(v) for v in best.x[:3])
    return Identification(
        K_m=K,
        T_m=T,
        xi_m=xi,
        std=std,
        covariance=covariance[:3, :3],
        rms_residual=float(np.sqrt(np.mean(residual**2))),
        r_squared=1 - float(residual @ residual) / total if total > 0 else float("nan"),
        samples=int(residual.size),
    )
