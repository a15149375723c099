"""Measured static characterisation: odd, monotonic polynomial fit with residual."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure

from nsea_control import ConfigError, ElementParams, fit_measured_profile
from nsea_control.element import element_profile


@pytest.fixture(autouse=True)
def _tmp_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("NSEA_CACHE_DIR", str(tmp_path / "cache"))


def test_fit_recovers_an_odd_polynomial_exactly():
    a = np.radians(np.arange(-10, 11))
    fit = fit_measured_profile(a, 30 * a + 4000 * a**3 + 2e5 * a**5, degree=5)
    assert fit.coeffs == pytest.approx((30.0, 4000.0, 2e5), rel=1e-8)
    assert fit.residual_max < 1e-9
    assert not fit.constrained


def test_fit_of_noisy_element_data_is_monotonic_with_the_noise_as_residual():
    model = element_profile(ElementParams(a_mm=12, b_mm=30, h_mm=12, quoted_max_force_N=90))
    a = np.radians(np.arange(-9, 10, 1.0))  # 1 deg steps, as in the paper
    rng = np.random.default_rng(3)
    noise = 0.05
    tau = model.tau(a) + rng.normal(0, noise, a.size)
    fit = fit_measured_profile(a, tau, degree=7)
    assert 0.3 * noise < fit.residual_rms < 1.5 * noise
    p = fit.profile
    grid = np.linspace(-fit.alpha_max, fit.alpha_max, 501)
    assert np.all(p.k(grid) > 0)
    assert np.allclose(p.tau(-grid), -p.tau(grid))
    assert float(p.k(0.0)) == pytest.approx(float(model.k(0.0)), rel=0.15)
    fig = fit.plot(model=model)
    assert isinstance(fig, Figure)


def test_non_monotonic_data_fall_back_to_non_negative_coefficients():
    a = np.radians(np.arange(0, 11))
    tau = 30 * a - 1000 * a**3  # falls beyond ~5.7 deg (still with the deflection's sign)
    fit = fit_measured_profile(a, tau, degree=3)
    assert fit.constrained
    assert all(c >= 0 for c in fit.coeffs)
    assert np.all(fit.profile.k(np.linspace(0, fit.alpha_max, 50)) > 0)
    assert fit.residual_max > 0.01  # the misfit is reported, not hidden


def test_bad_measured_data_are_rejected():
    with pytest.raises(ConfigError, match="lengths differ"):
        fit_measured_profile([0.1, 0.2], [1.0])
    a = np.radians(np.arange(0, 11))
    with pytest.raises(ConfigError, match="falls as the deflection grows"):
        fit_measured_profile(a, 30 * a - 9000 * a**3)  # mostly against the deflection
    with pytest.raises(ConfigError, match="falls as the deflection grows"):
        fit_measured_profile(a, np.zeros_like(a))
    with pytest.raises(ConfigError, match="odd"):
        fit_measured_profile([0.1, 0.2], [1.0, 2.0], degree=4)
