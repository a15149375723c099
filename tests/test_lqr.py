"""LQR sweep: the closed form equals python-control's lqr; N1 is constant; eq 9 holds."""

from __future__ import annotations

import decimal

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nsea_control import ActuatorParams, Config, ConfigError, LQRParams, lqr_gains, lqr_sweep
from nsea_control.plant import linear_coefficients, linear_plant


def log_uniform(lo, hi):
    return st.floats(np.log10(lo), np.log10(hi)).map(lambda e: 10.0**e)


def test_closed_form_and_python_control_agree_on_every_paper_grid_point(paper_config):
    exact = lqr_sweep(paper_config, engine="closed-form")
    general = lqr_sweep(paper_config, engine="python-control")
    np.testing.assert_allclose(exact.N1, general.N1, rtol=1e-9)
    np.testing.assert_allclose(exact.N2, general.N2, rtol=1e-9)
    assert exact.N_FF == pytest.approx(general.N_FF, rel=1e-9)


# The design space of geared SEAs, about 1-2 decades around the paper's actuator. Here the
# general Riccati solver is well conditioned; far outside it python-control loses digits
# (e.g. 3e-9 relative at I_m = R_m = g_m = 1e-3, n = 1) while the closed form stays exact, which
# test_closed_form_is_exact_to_rounding_against_50_digit_arithmetic shows over a wider space.
@settings(max_examples=80, deadline=None)
@given(
    I_m=log_uniform(1e-5, 1e-3),
    R_m=log_uniform(1e-5, 1e-2),
    g_m=log_uniform(1e-2, 0.5),
    n=log_uniform(10.0, 200.0),
    k=log_uniform(3.0, 3e3),
    q1=log_uniform(1e-1, 1e1),
    q2=log_uniform(1e-6, 1e-3),
    R=log_uniform(1e-3, 1.0),
    q12_frac=st.floats(-0.9, 0.9),
    input=st.sampled_from(["current", "torque"]),
)
def test_closed_form_equals_python_control_lqr_for_random_positive_parameters(
    I_m, R_m, g_m, n, k, q1, q2, R, q12_frac, input
):
    act = ActuatorParams(I_m=I_m, R_m=R_m, g_m=g_m, n=n, input=input)
    q12 = q12_frac * np.sqrt(q1 * q2)
    Q = np.array([[q1, q12], [q12, q2]])
    a, c, b = linear_coefficients(act, np.array([k]))
    N1, N2 = lqr_gains(a, c, b, Q, R)
    K, _, _ = ct.lqr(linear_plant(act, k), Q, R)
    np.testing.assert_allclose([N1[0], N2[0]], K[0], rtol=1e-9)


def _riccati_residual_50_digits(a, c, b, q1, q2, R, N1, N2):
    """Relative residual of A'P + PA - PBB'P/R + Q = 0 for the P behind (N1, N2), in 50 digits."""
    D = decimal.Decimal
    with decimal.localcontext() as ctx:
        ctx.prec = 50
        a, c, b, q1, q2, R, N1, N2 = (D(float(v)) for v in (a, c, b, q1, q2, R, N1, N2))
        p2, p3 = N1 * R / b, N2 * R / b  # K = B'P/R
        s = b * b / R
        r11 = -2 * a * p2 - s * p2 * p2 + q1
        r22 = 2 * p2 - 2 * c * p3 - s * p3 * p3 + q2
        scale = max(abs(q1), abs(q2), abs(2 * a * p2), abs(2 * p2), abs(2 * c * p3))
        return float(max(abs(r11), abs(r22)) / scale)


@settings(max_examples=200, deadline=None)
@given(
    I_m=log_uniform(1e-6, 1e-2),
    R_m=log_uniform(1e-6, 1e-1),
    g_m=log_uniform(1e-3, 1.0),
    n=log_uniform(1.0, 300.0),
    k=log_uniform(1.0, 1e4),
    q1=log_uniform(1e-2, 1e2),
    q2=log_uniform(1e-7, 1e-1),
    R=log_uniform(1e-3, 1e1),
)
def test_closed_form_is_exact_to_rounding_against_50_digit_arithmetic(
    I_m, R_m, g_m, n, k, q1, q2, R
):
    act = ActuatorParams(I_m=I_m, R_m=R_m, g_m=g_m, n=n)
    a, c, b = linear_coefficients(act, np.array([k]))
    N1, N2 = lqr_gains(a, c, b, np.diag([q1, q2]), R)
    assert _riccati_residual_50_digits(a[0], c, b[0], q1, q2, R, N1[0], N2[0]) < 1e-13
    # stabilising: s^2 + (c + b N2) s + (a + b N1) is Hurwitz
    assert c + b[0] * N2[0] > 0
    assert a[0] + b[0] * N1[0] > 0


def test_the_50_digit_check_detects_a_wrong_gain():
    act = ActuatorParams()
    a, c, b = linear_coefficients(act, np.array([100.0]))
    N1, N2 = lqr_gains(a, c, b, np.diag([1.0, 7e-5]), 5e-2)
    assert _riccati_residual_50_digits(a[0], c, b[0], 1.0, 7e-5, 5e-2, N1[0], 2 * N2[0]) > 1e-3


def test_N1_is_independent_of_stiffness_and_N2_falls_with_it(paper_sweep):
    np.testing.assert_allclose(paper_sweep.N1, paper_sweep.N1[0], rtol=1e-13)
    assert np.all(np.diff(paper_sweep.N2) < 0)


def test_paper_gains_have_the_closed_form_values(paper_sweep):
    g_m, n, q1, R = 5.25e-2, 43.0, 1.0, 5e-2
    N1 = np.sqrt(1 / (g_m * n) ** 2 + q1 / R) - 1 / (g_m * n)
    assert paper_sweep.N1[0] == pytest.approx(N1, rel=1e-12)
    assert paper_sweep.N1[0] == pytest.approx(4.0511, abs=1e-4)
    assert paper_sweep.N2[0] == pytest.approx(0.13669, abs=1e-5)
    assert paper_sweep.N2[-1] == pytest.approx(0.056516, abs=1e-6)


def test_feedforward_is_eq_9(paper_sweep):
    assert paper_sweep.N_FF == pytest.approx(paper_sweep.N1[0] + 1 / (5.25e-2 * 43), rel=1e-14)


def test_feedforward_gives_zero_steady_state_error_on_the_linear_loop(paper_sweep, paper_config):
    for j in (0, 50, 99):
        sys = linear_plant(paper_config.actuator, float(paper_sweep.k[j]))
        K = paper_sweep.K[j]
        closed = ct.ss(sys.A - sys.B @ K, sys.B * paper_sweep.N_FF, [[1, 0]], 0)
        assert ct.dcgain(closed) == pytest.approx(1.0, rel=1e-12)


def test_closed_loop_poles_are_the_eigenvalues_of_A_minus_BK(paper_sweep, paper_config):
    for j in (0, 37, 99):
        sys = linear_plant(paper_config.actuator, float(paper_sweep.k[j]))
        eig = np.linalg.eigvals(sys.A - sys.B @ paper_sweep.K[j])
        np.testing.assert_allclose(
            np.sort_complex(eig), np.sort_complex(paper_sweep.poles[j]), rtol=1e-10
        )
        assert np.all(paper_sweep.poles[j].real < 0)


def test_torque_input_feedforward_uses_the_gear_ratio_only():
    cfg = Config(actuator=ActuatorParams(input="torque"))
    sweep = lqr_sweep(cfg, k=[30.0, 300.0])
    assert sweep.N_FF == pytest.approx(sweep.N1[0] + 1 / 43.0, rel=1e-14)


def test_k_argument_overrides_the_config_grid(paper_config):
    sweep = lqr_sweep(paper_config, k=np.array([40.0, 50.0]))
    np.testing.assert_array_equal(sweep.k, [40.0, 50.0])


@pytest.mark.parametrize("k", [[], [30.0, 20.0], [0.0, 10.0], [np.nan, 1.0], [[1.0, 2.0]]])
def test_bad_stiffness_grid_is_rejected(paper_config, k):
    with pytest.raises(ConfigError, match=r"^argument: k: .*\(allowed: strictly increasing"):
        lqr_sweep(paper_config, k=k)


def test_unknown_engine_is_rejected(paper_config):
    with pytest.raises(ConfigError, match=r"engine: unknown engine 'slycot'"):
        lqr_sweep(paper_config, engine="slycot")


def test_q12_does_not_change_the_gains_of_this_plant():
    base = lqr_sweep(Config(), k=[30.0, 300.0])
    coupled = lqr_sweep(Config(lqr=LQRParams(Q=[[1.0, 0.005], [0.005, 7e-5]])), k=[30.0, 300.0])
    np.testing.assert_allclose(coupled.N2, base.N2, rtol=1e-14)
    K, _, _ = ct.lqr(linear_plant(ActuatorParams(), 300.0), [[1.0, 0.005], [0.005, 7e-5]], 5e-2)
    assert K[0, 1] == pytest.approx(coupled.N2[1], rel=1e-9)


def test_sweep_to_dict_is_json_ready(paper_sweep):
    import json

    data = json.loads(json.dumps(paper_sweep.to_dict()))
    assert data["engine"] == "closed-form"
    assert len(data["N2"]) == 100
