"""The design model of the LQR (eq 8) as a python-control StateSpace."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from nsea_control import ActuatorParams, ConfigError, linear_plant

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


@pytest.mark.parametrize("k", [0.0, -30.0, float("nan"), float("inf")])
def test_linear_plant_refuses_a_stiffness_that_is_not_positive(k):
    with pytest.raises(ConfigError, match=r"argument: k: .* \(allowed: 0 < k < inf"):
        linear_plant(ActuatorParams(), k)
