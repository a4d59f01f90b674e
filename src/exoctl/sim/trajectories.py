"""Reference trajectories sampled at the control period: minimum jerk, back-and-forth, forces."""

from __future__ import annotations

import numpy as np


def minimum_jerk(start, end, duration: float, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Flash-Hogan minimum jerk x = x0 + (x1 - x0)(10 s^3 - 15 s^4 + 6 s^5), s = t / T, held
    after T.

    Returns positions and velocities, shape (len(t), dim).
    """
    start, end = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    s = np.clip(np.asarray(t, dtype=float) / duration, 0.0, 1.0)[:, None]
    shape = 10 * s**3 - 15 * s**4 + 6 * s**5
    rate = (30 * s**2 - 60 * s**3 + 30 * s**4) / duration
    return start + (end - start) * shape, (end - start) * rate


def back_and_forth(
    start, end, duration: float, repetitions: int, dt: float, hold: float = 0.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`repetitions` minimum-jerk moves start -> end -> start ..., each lasting `duration` s.

    The seed 003 reaching task uses T = 5 s and m = 10. `hold` s of rest come first.
    Returns (t, positions, velocities).
    """
    steps_per_move = int(round(duration / dt))
    t_move = np.arange(steps_per_move) * dt
    positions, velocities = [], []
    if hold > 0:
        rest = int(round(hold / dt))
        positions.append(np.repeat(np.asarray(start, float)[None], rest, axis=0))
        velocities.append(np.zeros_like(positions[-1]))
    a, b = np.asarray(start, float), np.asarray(end, float)
    for _ in range(repetitions):
        x, v = minimum_jerk(a, b, duration, t_move)
        positions.append(x)
        velocities.append(v)
        a, b = b, a
    x, v = np.vstack(positions), np.vstack(velocities)
    return np.arange(len(x)) * dt, x, v


def sinusoidal_force(constant: float, amplitude: float, period: float, t: np.ndarray) -> np.ndarray:
    """lambda_d(t) = constant + amplitude sin(2 pi t / period).

    Seed 003 Sec. VI-B: constant 2.5 N, amplitude 0.23 N, period 6 s.
    """
    return constant + amplitude * np.sin(2 * np.pi * np.asarray(t, dtype=float) / period)
