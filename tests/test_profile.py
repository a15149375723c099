"""Element profiles: torque, stiffness, inverse, range checks, CSV tables."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nsea_control import (
    ConfigError,
    DesignError,
    PolynomialProfile,
    ProfileRangeError,
    SinhProfile,
    TableProfile,
    load_config,
    profile_from_config,
)

ALPHA_MAX = math.radians(10)


@pytest.fixture
def sinh():
    return SinhProfile(k0=30.0, lam=0.0413, alpha_max=ALPHA_MAX)


def numeric_k(profile, alpha, h=1e-6):
    return (profile.tau(alpha + h, extrapolate=True) - profile.tau(alpha - h, extrapolate=True)) / (
        2 * h
    )


def test_sinh_profile_spans_30_to_300_Nm_per_rad_over_about_12_Nm(sinh):
    assert float(sinh.k(0.0)) == pytest.approx(30.0)
    assert float(sinh.k_of_tau(12.0)) == pytest.approx(292.1, rel=1e-3)
    assert float(sinh.k_of_tau(-12.0)) == pytest.approx(292.1, rel=1e-3)


@pytest.mark.parametrize(
    "profile",
    [
        SinhProfile(30.0, 0.0413, ALPHA_MAX),
        PolynomialProfile([30.0, 2000.0, 4e5], ALPHA_MAX),
        TableProfile(
            np.linspace(0, ALPHA_MAX, 41),
            30 * 0.0413 * np.sinh(np.linspace(0, ALPHA_MAX, 41) / 0.0413),
        ),
    ],
    ids=["sinh", "polynomial", "table"],
)
class TestEveryProfile:
    def test_stiffness_is_the_derivative_of_torque(self, profile):
        alpha = np.linspace(profile.alpha_min, profile.alpha_max, 57)[1:-1]
        np.testing.assert_allclose(profile.k(alpha), numeric_k(profile, alpha), rtol=2e-3)

    def test_inverse_recovers_the_deflection(self, profile):
        alpha = np.linspace(profile.alpha_min, profile.alpha_max, 101)
        np.testing.assert_allclose(profile.alpha_of_tau(profile.tau(alpha)), alpha, atol=1e-10)

    def test_stiffness_at_a_torque_is_stiffness_at_its_deflection(self, profile):
        alpha = np.linspace(profile.alpha_min, profile.alpha_max, 11)
        np.testing.assert_allclose(
            profile.k_of_tau(profile.tau(alpha)), profile.k(alpha), rtol=1e-9
        )

    def test_profile_is_odd_and_zero_at_rest(self, profile):
        alpha = np.linspace(0, profile.alpha_max, 21)
        np.testing.assert_allclose(profile.tau(-alpha), -profile.tau(alpha), atol=1e-12)
        assert float(profile.tau(0.0)) == pytest.approx(0.0, abs=1e-12)

    def test_leaving_the_range_raises_unless_extrapolation_is_asked(self, profile):
        beyond = profile.alpha_max * 1.01
        with pytest.raises(ProfileRangeError, match=r"outside the profile's range \(allowed:"):
            profile.tau(beyond)
        with pytest.raises(ProfileRangeError):
            profile.k(np.array([0.0, -beyond]))
        with pytest.raises(ProfileRangeError, match=r"torque .* Nm is outside"):
            profile.alpha_of_tau(profile.tau_max * 1.01)
        assert np.isfinite(profile.tau(beyond, extrapolate=True))
        assert not profile.in_range(beyond)
        assert profile.in_range(0.0)

    def test_arrays_keep_their_shape(self, profile):
        alpha = np.zeros((3, 4))
        assert profile.tau(alpha).shape == (3, 4)
        assert profile.k(alpha).shape == (3, 4)


def test_sinh_inverse_matches_the_closed_form(sinh):
    tau = np.linspace(-40, 40, 9)
    np.testing.assert_allclose(sinh.alpha_of_tau(tau), 0.0413 * np.arcsinh(tau / (30 * 0.0413)))


def test_generic_inverse_agrees_with_sinh_closed_form(sinh):
    tau = np.linspace(sinh.tau_min, sinh.tau_max, 33)
    generic = super(SinhProfile, sinh)._alpha_of_tau(tau)
    np.testing.assert_allclose(generic, sinh.alpha_of_tau(tau), atol=1e-12)


def test_polynomial_profile_evaluates_odd_powers():
    p = PolynomialProfile([30.0, 5000.0], alpha_max=0.2)
    assert float(p.tau(0.1)) == pytest.approx(30 * 0.1 + 5000 * 0.1**3)
    assert float(p.k(0.1)) == pytest.approx(30 + 3 * 5000 * 0.1**2)


def test_non_monotonic_polynomial_is_rejected():
    with pytest.raises(DesignError, match=r"not monotonic"):
        PolynomialProfile([30.0, -5000.0], alpha_max=0.2)


def test_table_profile_reads_degrees_and_mirrors_half_tables(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("# measured\nalpha_deg,tau_Nm\n0,0\n5,2\n10,6\n")
    p = TableProfile.from_csv(path)
    assert p.alpha_max == pytest.approx(math.radians(10))
    assert float(p.tau(-math.radians(5))) == pytest.approx(-2.0)


@pytest.mark.parametrize(
    ("text", "pattern"),
    [
        ("alpha_rad,tau_Nm\n0,0\n0.1,abc\n", r"line 3: not a number in '0.1,abc'"),
        ("alpha_rad,tau_Nm\n0,0\n0.1\n", r"line 3: expected 2 fields, got 1"),
        ("alpha_rad,tau_Nm\n0,0\n0.1,nan\n", r"line 3: non-finite value"),
        ("angle,torque\n0,0\n0.1,1\n", r"line 1: header 'angle,torque' not recognised"),
        ("alpha_rad,tau_Nm\n0,0\n", r"has 1 data rows"),
        (
            "alpha_rad,tau_Nm\n0,0\n0.1,2\n0.05,3\n",
            r"line 4: alpha not strictly increasing \(0.1 rad then 0.05 rad\)",
        ),
    ],
)
def test_malformed_profile_csv_names_the_line(tmp_path, text, pattern):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ConfigError, match=pattern) as err:
        TableProfile.from_csv(path)
    assert str(err.value).startswith(str(path))


def test_profile_from_config_builds_each_kind(tmp_path):
    assert isinstance(profile_from_config(load_config("paper_sim")), SinhProfile)
    cfg = load_config(
        "paper_sim", overrides=["profile.kind=polynomial", "profile.coeffs=[30, 2000]"]
    )
    assert isinstance(profile_from_config(cfg), PolynomialProfile)
    (tmp_path / "t.csv").write_text("alpha_rad,tau_Nm\n0,0\n0.1,3\n0.2,9\n")
    cfg = load_config(
        "paper_sim", overrides=["profile.kind=table", f"profile.csv='{tmp_path / 't.csv'}'"]
    )
    assert isinstance(profile_from_config(cfg), TableProfile)


def test_invalid_profile_arguments_are_rejected():
    with pytest.raises(ConfigError, match=r"lam: -1.0 is not a positive"):
        SinhProfile(30.0, -1.0, 0.1)
