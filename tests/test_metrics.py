"""Metrics against python-control (step_info, bandwidth) and closed forms."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from nsea_control.metrics import bandwidth, fundamental, step_metrics


@pytest.mark.parametrize("zeta", [0.3, 0.7, 1.5])
def test_step_metrics_match_python_control_step_info(zeta):
    wn = 60.0
    sys = ct.tf([wn**2], [1, 2 * zeta * wn, wn**2])
    t = np.arange(0, 1.0, 1e-4)
    resp = ct.step_response(sys, t)
    info = ct.step_info(sys, T=t, SettlingTimeThreshold=0.02, RiseTimeLimits=(0.1, 0.9))
    y = 3.0 + 2.0 * resp.outputs  # a step 3 -> 5 starting at t = 0
    m = step_metrics(t, y[None], t_step=0.0, y_from=3.0, y_to=5.0)
    assert m.rise_time_s[0] == pytest.approx(info["RiseTime"], abs=2e-4)
    assert m.settling_time_s[0] == pytest.approx(info["SettlingTime"], abs=2e-4)
    assert m.overshoot_pct[0] == pytest.approx(info["Overshoot"], abs=0.01)
    assert m.steady_state_error[0] == pytest.approx(0.0, abs=1e-6)
    if zeta < 1:  # closed form of the overshoot
        expected = 100 * np.exp(-np.pi * zeta / np.sqrt(1 - zeta**2))
        assert m.overshoot_pct[0] == pytest.approx(expected, rel=1e-4)


def test_step_metrics_measure_from_the_step_instant_and_interpolate():
    t = np.linspace(0.0, 1.0, 101)  # coarse grid: 10 ms
    tau = 0.05
    y = np.where(t >= 0.1, 1.0 - np.exp(-(t - 0.1) / tau), 0.0)
    m = step_metrics(t, y[None], t_step=0.1, y_from=0.0, y_to=1.0)
    assert m.rise_time_s[0] == pytest.approx(tau * np.log(9.0), rel=0.02)
    assert m.settling_time_s[0] == pytest.approx(tau * np.log(50.0), rel=0.02)


def test_step_metrics_downward_step_and_unsettled_response():
    t = np.linspace(0, 1, 1001)
    down = 10.0 - (1 - np.exp(-t / 0.05))  # 10 -> 9
    ringing = 1.0 + 0.5 * np.sin(40 * t)  # never enters a 2 % band
    m = step_metrics(t, np.stack([down, ringing]), t_step=0.0, y_from=[10.0, 0.0], y_to=[9.0, 1.0])
    assert m.rise_time_s[0] == pytest.approx(0.05 * np.log(9.0), rel=1e-3)
    assert m.overshoot_pct[0] == 0.0
    assert np.isnan(m.settling_time_s[1])
    assert m.overshoot_pct[1] == pytest.approx(50.0, rel=1e-3)


def test_fundamental_recovers_amplitude_and_phase_despite_harmonics_and_partial_window():
    t = np.arange(0, 3.3, 1e-3)  # not an integer number of periods
    f = np.array([2.0, 7.0])
    y = (
        1.5
        + np.array([[0.8], [0.2]]) * np.sin(2 * np.pi * f[:, None] * t + np.array([[0.4], [-1.0]]))
        + 0.1 * np.sin(4 * np.pi * f[:, None] * t)
    )
    mean, ph = fundamental(t, y, f, t_start=1.0)
    np.testing.assert_allclose(mean, 1.5, atol=1e-9)
    np.testing.assert_allclose(np.abs(ph), [0.8, 0.2], rtol=1e-9)
    # sin(wt + phi) = Re(-1j e^{j phi} e^{jwt})
    np.testing.assert_allclose(np.angle(ph * 1j), [0.4, -1.0], atol=1e-9)


def test_bandwidth_is_refined_between_grid_points_like_control_bandwidth():
    sys = ct.tf([900.0], [1, 42.0, 900.0])  # damped second order, wn = 30 rad/s
    f = np.geomspace(0.1, 60.0, 30)  # grid ratio 1.25: reading the grid would be up to 25 % off
    gain = np.abs(ct.frequency_response(sys, 2 * np.pi * f).complex)
    expected = float(ct.bandwidth(sys)) / (2 * np.pi)
    assert not np.any(np.isclose(f, expected, rtol=0.01))
    assert bandwidth(f, gain) == pytest.approx(expected, rel=2e-3)


def test_bandwidth_is_nan_when_the_gain_never_drops_3_db():
    f = np.geomspace(1, 10, 10)
    out = bandwidth(f, np.stack([np.ones(10), np.linspace(1.0, 0.1, 10)]))
    assert np.isnan(out[0])
    assert np.isfinite(out[1])


def _scipy_bandwidth(f, gain, level_db=-3.0):
    """The bandwidth as it was computed with scipy: PCHIP over log f, brentq on the bracket."""
    from scipy.interpolate import PchipInterpolator
    from scipy.optimize import brentq

    db = 20.0 * np.log10(gain / gain[0]) - level_db
    i = int(np.flatnonzero(db < 0)[0])
    spline = PchipInterpolator(np.log(f), np.maximum(db, -1e3))
    return float(np.exp(brentq(spline, np.log(f[i - 1]), np.log(f[i]), xtol=1e-14)))


@pytest.mark.parametrize("seed", range(40))
def test_bandwidth_pchip_crossing_in_numpy_equals_scipy_pchip_and_brentq(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 25))
    f = np.sort(rng.uniform(0.5, 80.0, n))
    f = f[np.concatenate([[True], np.diff(f) > 1e-3])]
    # a noisy low pass (non-monotone gains, resonances, flat stretches): every PCHIP case
    corner = rng.uniform(2.0, 40.0)
    zeta = rng.uniform(0.05, 1.5)
    s = 1j * f / corner
    gain = np.abs(1.0 / (s**2 + 2 * zeta * s + 1)) * (1 + 0.2 * rng.normal(size=f.size))
    gain = np.abs(gain)
    if seed % 5 == 0:
        gain[1:3] = gain[0]  # equal neighbours: zero slopes
    assert np.any(20 * np.log10(gain / gain[0]) < -3.0)  # every case has a crossing
    assert bandwidth(f, gain) == pytest.approx(_scipy_bandwidth(f, gain), rel=1e-12)


@pytest.mark.parametrize("n", [2, 3])
def test_bandwidth_on_two_or_three_points_equals_scipy(n):
    f = np.array([1.0, 10.0, 30.0])[:n]
    gain = np.array([1.0, 0.5, 0.2])[:n]
    assert bandwidth(f, gain) == pytest.approx(_scipy_bandwidth(f, gain), rel=1e-12)
