"""The L-Exos scenario's measure of Theorem 3.1's second-order sliding regime, on a signal whose
values are known in closed form: S_qF held outside the band for 1 s, then a sine inside it."""

import math

import numpy as np
import pytest

from exoctl.scenarios.kinds import common, lexos

DT, A, F_HZ, PHASE = 1e-3, 0.01, 2.0, 0.3
OMEGA = 2 * math.pi * F_HZ
SURFACE_BAND, RATE_BAND = 0.1, 0.2  # A < 0.1 and A OMEGA = 0.126 < 0.2


def signal(end_s=3.0):
    t = np.arange(int(round(end_s / DT)) + 1) * DT
    return t, np.where(t < 1.0, 0.5, A * np.sin(OMEGA * (t - 1.0) + PHASE))


def test_regime_time_and_chattering_from_the_closed_form():
    t, s = signal()
    r = lexos._sliding_regime(t, s, DT, SURFACE_BAND, RATE_BAND, window_s=0.1)
    half = 50
    # The central difference over +-50 samples sees the 0.5 step until sample 1000 + 50: the
    # regime starts at 1.05 s.
    assert r["rate_window_s"] == pytest.approx(0.1, rel=1e-12)
    assert r["time_s"] == pytest.approx(1.05, abs=1e-12)
    first = 1050
    tau = t[first:] - 1.0
    exact = A * np.sin(OMEGA * tau + PHASE)
    # (sin(w (x + h)) - sin(w (x - h))) / (2 h) = cos(w x) sin(w h) / h, h = 50 dt; the last 50
    # samples repeat the last central difference.
    h = half * DT
    rate = A * np.cos(OMEGA * tau + PHASE) * math.sin(OMEGA * h) / h
    rate[-half:] = rate[-half - 1]
    assert r["surface_max_n_s"] == pytest.approx(np.abs(exact).max(), rel=1e-12)
    assert r["surface_peak_to_peak_n_s"] == pytest.approx(exact.max() - exact.min(), rel=1e-12)
    assert r["surface_mean_n_s"] == pytest.approx(exact.mean(), rel=1e-9, abs=1e-15)
    assert r["rate_max_n"] == pytest.approx(np.abs(rate).max(), rel=1e-9)
    # Zeros of sin(w tau + 0.3) at tau = k / 4 - 0.3 / w, k = 1..8, inside [0.05, 2]: 8 in 1.95 s.
    assert r["sign_changes_per_s"] == pytest.approx(8 / 1.95, rel=1e-12)


def test_regime_never_reached_or_from_the_start():
    t, s = signal()
    # A last sample outside the surface band: never in the regime.
    s_out = s.copy()
    s_out[-1] = 0.2
    r = lexos._sliding_regime(t, s_out, DT, SURFACE_BAND, RATE_BAND, window_s=0.1)
    assert r["time_s"] is None and "surface_max_n_s" not in r
    # A surface band below the last sample's |S_qF| = A sin(0.3) = 0.296 A: never either.
    assert lexos._sliding_regime(t, s, DT, 0.29 * A, RATE_BAND)["time_s"] is None
    assert lexos._sliding_regime(t, s, DT, 0.3 * A, RATE_BAND)["time_s"] is not None
    # Inside from the first sample.
    inside = lexos._sliding_regime(t[1000:], s[1000:], DT, SURFACE_BAND, RATE_BAND)
    assert inside["time_s"] == pytest.approx(1.0, abs=1e-12)


def test_peak_time_is_the_time_of_the_largest_magnitude():
    t = np.array([-1.0, 0.0, 0.5, 2.0])
    assert common.peak_time_of(t, np.array([1.0, -3.0, 2.0, 0.5])) == 0.0
    assert common.peak_time_of(t[:0], t[:0]) is None
