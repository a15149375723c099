"""Linearised loops of any order through python-control, against the closed forms of eq 8."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest
import scipy.linalg

from nsea_control.analysis import closed_loop, loop_poles, operating_point, sampled_closed_loop
from nsea_control.build import actuator_model, fixed_gain_controller, scheduled_controller
from nsea_control.model import ImposedMotion
from nsea_control.plant import linear_coefficients
from nsea_control.sim.guard import loop_jacobians


def _eq8_loop(act, k, N1, N2):
    a, c, b = (float(v) for v in linear_coefficients(act, k))
    return a, c, b, np.array([[0.0, 1.0], [-(a + b * N1), -(c + b * N2)]])


@pytest.mark.parametrize("tau_op", [0.5, 5.0, 9.5])
def test_the_tracking_loop_is_eq_8_closed_by_the_gains_at_the_operating_stiffness(
    paper_config, tau_op
):
    model, gs = actuator_model(paper_config), scheduled_controller(paper_config)
    k = float(gs.profile.k_of_tau(tau_op))
    _a, _c, b, A = _eq8_loop(paper_config.actuator, k, gs.N1, float(gs.N2(k)))
    ref = ct.ss(A, [[0.0], [b * gs.N_FF]], [[1.0, 0.0]], 0.0)
    got = closed_loop(model, gs, tau_op)
    np.testing.assert_allclose(np.sort_complex(got.poles()), np.sort_complex(ref.poles()),
                               rtol=1e-7)  # fmt: skip
    w = 2 * np.pi * np.geomspace(0.3, 300.0, 11)
    np.testing.assert_allclose(
        np.ravel(ct.frequency_response(got, w).complex),
        np.ravel(ct.frequency_response(ref, w).complex),
        rtol=1e-7,
    )


def test_the_transparency_loop_is_minus_k_s_plus_c_over_the_loop_polynomial(paper_config):
    model = actuator_model(paper_config).replace(output=ImposedMotion())
    high = fixed_gain_controller(paper_config, 300.0)
    tau_op = 9.0
    k = float(high.profile.k_of_tau(tau_op))
    _a, c, _b, A = _eq8_loop(paper_config.actuator, k, high.N1, high.N2_fixed)
    ref = ct.tf([-k, -k * c], [1.0, -A[1, 1], -A[1, 0]])
    got = closed_loop(model, high, tau_op, inputs=("q_dot",))
    w = 2 * np.pi * np.geomspace(0.3, 300.0, 11)
    np.testing.assert_allclose(
        np.ravel(ct.frequency_response(got, w).complex),
        np.ravel(ct.frequency_response(ref, w).complex),
        rtol=1e-7,
    )


def test_the_step_guard_sees_the_poles_of_the_python_control_loop(paper_config):
    model, gs = actuator_model(paper_config), scheduled_controller(paper_config)
    for tau in (1.0, 8.0):
        op = operating_point(model, gs, tau)
        alpha = op.x[0] / paper_config.actuator.n
        guard = np.linalg.eigvals(loop_jacobians(model, gs, [alpha], held=False)[0])
        np.testing.assert_allclose(np.sort_complex(guard),
                                   np.sort_complex(closed_loop(model, gs, tau).poles()),
                                   rtol=1e-7)  # fmt: skip


def _sampled_reference_poles(act, k, N1, N2, Ts, f_c):
    """The 200 Hz loop written by hand: ZOH of eq 8, z = [tau, tau_dot, tau_prev, d_prev]."""
    a, c, b = (float(v) for v in linear_coefficients(act, k))
    A = np.array([[0.0, 1.0], [-a, -c]])
    B = np.array([[0.0], [b]])
    Ad = scipy.linalg.expm(A * Ts)
    Bd = np.linalg.solve(A, (Ad - np.eye(2)) @ B)
    f = math.exp(-2 * math.pi * f_c * Ts)
    d_row = np.array([(1 - f) / Ts, 0.0, -(1 - f) / Ts, f])
    i_row = -N1 * np.array([1.0, 0.0, 0.0, 0.0]) - N2 * d_row
    M = np.zeros((4, 4))
    M[:2, :2] = Ad
    M[:2, :] += Bd @ i_row[None, :]
    M[2, 0] = 1.0
    M[3, :] = d_row
    return np.linalg.eigvals(M)


@pytest.mark.parametrize(("name", "tau_op"), [("low", 1.0), ("low", 10.0), ("high", 1.0)])
def test_the_sampled_loop_matches_the_hand_written_zoh_map(paper_config, name, tau_op):
    model = actuator_model(paper_config)
    k_design = 30.0 if name == "low" else 300.0
    ctrl = fixed_gain_controller(paper_config, k_design).sampled_at(200.0, 50.0)
    k = float(ctrl.profile.k_of_tau(tau_op))
    ref = _sampled_reference_poles(paper_config.actuator, k, ctrl.N1, ctrl.N2_fixed, 1 / 200.0,
                                   50.0)  # fmt: skip
    got = loop_poles(model, ctrl, tau_op)
    # the states differ (python-control's loop carries the plant in (delta, omega)); the
    # spectra agree
    np.testing.assert_allclose(np.sort(np.abs(got)), np.sort(np.abs(ref)), rtol=1e-6, atol=1e-9)


def test_a_sample_of_computation_delay_adds_a_state_and_costs_margin(paper_config):
    model = actuator_model(paper_config)
    gs = scheduled_controller(paper_config).sampled_at(200.0)
    plain = sampled_closed_loop(model, gs, 5.0)
    late = sampled_closed_loop(model, gs, 5.0, delay_samples=1)
    assert late.nstates == plain.nstates + 1
    assert np.max(np.abs(late.poles())) > np.max(np.abs(plain.poles()))
    assert float(ct.dcgain(late)) == pytest.approx(1.0, rel=1e-6)
