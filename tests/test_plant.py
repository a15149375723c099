"""Plant: eq 8 as a StateSpace, eq 7 batch right-hand side, and their consistency."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from nsea_control import (
    ActuatorParams,
    SinhProfile,
    linear_plant,
    nonlinear_iosystem,
    nonlinear_rhs,
)

ACT = ActuatorParams()


def test_linear_plant_matches_eq_8_with_current_input():
    k = 120.0
    sys = linear_plant(ACT, k)
    I_m, R_m, g_m, n = ACT.I_m, ACT.R_m, ACT.g_m, ACT.n
    np.testing.assert_allclose(sys.A, [[0, 1], [-k / (I_m * n**2), -R_m / I_m]])
    np.testing.assert_allclose(sys.B, [[0], [k * g_m / (I_m * n)]])
    assert sys.input_labels == ["i"]
    assert sys.state_labels == ["tau", "tau_dot"]


def test_torque_input_drops_the_torque_constant():
    cur, tor = linear_plant(ACT, 50.0), linear_plant(ACT, 50.0, input="torque")
    assert tor.B[1, 0] == pytest.approx(cur.B[1, 0] / ACT.g_m)
    assert tor.input_labels == ["tau_m"]


def test_linear_plant_dc_gain_is_g_m_n_torque_per_amp():
    # static balance of eq 7: tau/n = g_m i  =>  tau/i = g_m n
    sys = linear_plant(ACT, 80.0)
    assert ct.dcgain(sys)[0] == pytest.approx(ACT.g_m * ACT.n, rel=1e-12)


def test_nonlinear_rhs_is_batched_and_matches_eq_7():
    profile = SinhProfile(30.0, 0.0413, np.radians(10))
    rng = np.random.default_rng(1)
    x = rng.normal(size=(5, 3, 2)) * [0.5, 10.0]
    i = rng.normal(size=(5, 3))
    q = rng.normal(size=(5, 3)) * 0.01
    dx = nonlinear_rhs(x, i, q, actuator=ACT, profile=profile)
    assert dx.shape == (5, 3, 2)
    j = (2, 1)
    alpha = x[j][0] / ACT.n - q[j]
    expected = (
        ACT.g_m * i[j] - profile.tau(alpha, extrapolate=True) / ACT.n - ACT.R_m * x[j][1]
    ) / ACT.I_m
    assert dx[j][0] == x[j][1]
    assert dx[j][1] == pytest.approx(expected, rel=1e-12)


def test_linearised_nonlinear_model_equals_eq_8_at_the_operating_stiffness():
    """Eq 7 linearised about a deflection, in torque coordinates, is eq 8 with k = k(alpha0)."""
    profile = SinhProfile(30.0, 0.0413, np.radians(10))
    alpha0 = 0.08
    theta0 = alpha0 * ACT.n
    i0 = float(profile.tau(alpha0)) / (ACT.n * ACT.g_m)
    sys = nonlinear_iosystem(ACT, profile)
    lin = sys.linearize([theta0, 0.0], [i0, 0.0])
    # transform x = [theta, omega] -> [tau, tau_dot] = (k/n) x
    k = float(profile.k(alpha0))
    T = np.eye(2) * k / ACT.n
    A_tau = T @ lin.A @ np.linalg.inv(T)
    B_tau = T @ lin.B[:, :1]
    ref = linear_plant(ACT, k)
    np.testing.assert_allclose(A_tau, ref.A, rtol=1e-5)
    np.testing.assert_allclose(B_tau, ref.B, rtol=1e-5)
