"""PID with feed-forward: one module behind the controller protocol (issue 8, item 2)."""

from __future__ import annotations

import numpy as np
import pytest

from nsea_control.build import actuator_model, fixed_gain_controller, pid_controller
from nsea_control.profile import SinhProfile
from nsea_control.sim import PiecewiseConstant, SineSignal, StepSignal, simulate


def _y(alpha, alpha_dot=0.0):
    return [alpha, alpha_dot, 0.0, 0.0, 0.0, 0.0]


def test_without_integral_action_the_pid_is_the_lqr_it_was_tuned_from(paper_config):
    model = actuator_model(paper_config)
    pid = pid_controller(paper_config, k_design=30.0).with_options(Ki=0.0)
    low = fixed_gain_controller(paper_config, 30.0)
    ref = StepSignal(4.0, 5.0, 0.01)
    a = simulate(model, pid, ref, n_steps=2000, dt=1e-4)
    b = simulate(model, low, ref, n_steps=2000, dt=1e-4)
    np.testing.assert_allclose(a.tau, b.tau, rtol=0, atol=1e-12)


def test_the_integrator_removes_the_error_a_softer_spring_leaves(paper_config):
    """The plant's spring is 20 % softer than believed: the LQR's feed-forward misses by
    (1 - rho)/(c + rho) of the step (c = n g_m N1, rho = 0.8); the PID's integrator does not."""
    believed = SinhProfile(30.0, 0.0413, np.radians(10))
    plant = actuator_model(paper_config, spring=SinhProfile(24.0, 0.0413, np.radians(10)))
    pid = pid_controller(paper_config, profile=believed, integral_time_s=0.02)
    low = fixed_gain_controller(paper_config, 30.0, profile=believed)
    ref = StepSignal(2.0, 3.0, 0.01)
    res = {c.name: simulate(plant, c, ref, n_steps=10_000, dt=1e-4) for c in (pid, low)}
    act = paper_config.actuator
    c, rho = act.n * act.g_m * low.N1, 0.8
    tau_hat_end = float(believed.tau(res["k30"].alpha[0, -1]))
    assert tau_hat_end == pytest.approx(3.0 * (1 + 1 / c) / (1 + rho / c), rel=1e-6)
    pid_hat_end = float(believed.tau(res["pid"].alpha[0, -1]))
    assert pid_hat_end == pytest.approx(3.0, abs=1e-5)  # its estimate reaches the reference
    assert abs(tau_hat_end - 3.0) > 0.05


def test_the_pid_matches_the_scipy_reference_continuous_and_sampled(paper_config):
    model = actuator_model(paper_config)
    pid = pid_controller(paper_config, integral_time_s=0.02)
    for ctrl, every in ((pid, 10), (pid.sampled_at(1000.0), 10)):
        kw = {"n_steps": 2000, "dt": 1e-4}
        rk4 = simulate(model, ctrl, SineSignal(3.0, 1.0, 5.0), **kw)
        ivp = simulate(model, ctrl, SineSignal(3.0, 1.0, 5.0), method="solve_ivp",
                       record_every=every, **kw)  # fmt: skip
        assert np.abs(rk4.tau[:, ::every] - ivp.tau).max() < 1e-7 * np.ptp(ivp.tau)


def test_the_integrator_holds_while_the_command_is_saturated_in_the_errors_direction(
    paper_config,
):
    pid = pid_controller(paper_config).with_options(current_limit_A=1.0)
    z = np.array([0.0])
    u, dz = pid.output(_y(0.0), 8.0, z)  # needs about 3.5 A: saturated, error positive
    assert (u, dz[0]) == (1.0, 0.0)
    u, dz = pid.output(_y(0.0), 0.1, z)  # within the limit: integrates the error
    assert dz[0] == pytest.approx(0.1, rel=1e-14)
    assert abs(u) < 1.0


def test_after_a_long_saturation_the_pid_recovers_at_once(paper_config):
    """5 Nm needs 2.2 A, the limit is 1.5 A: 0.3 s saturated with a 1.6 Nm error would wind an
    unguarded integrator up by 0.5 Nm s (100 A of command, saturated long after the reference
    comes back to 2 Nm); guarded, 0.1 s after the return the error is no larger than 0.1 s
    after a step to 2 Nm from rest."""
    model = actuator_model(paper_config)
    pid = pid_controller(paper_config, integral_time_s=0.02).with_options(current_limit_A=1.5)
    back = simulate(model, pid, PiecewiseConstant([0.01, 0.31], [0.0, 5.0, 2.0]), n_steps=5000,
                    dt=1e-4)  # fmt: skip
    fresh = simulate(model, pid, StepSignal(0.0, 2.0, 0.01), n_steps=5000, dt=1e-4)
    assert back.saturated[0]
    e_back = np.abs(back.tau[0, back.t[0] >= 0.41] - 2.0).max()
    e_fresh = np.abs(fresh.tau[0, fresh.t[0] >= 0.11] - 2.0).max()
    assert e_back < e_fresh


def test_the_linearised_pid_is_an_integrator_on_the_torque_error(paper_config):
    pid = pid_controller(paper_config)
    alpha = float(pid.profile.alpha_of_tau(4.0))
    k = float(pid.profile.k(alpha))
    sys = pid.linearize(_y(alpha), 4.0, [0.0])
    np.testing.assert_allclose(sys.A, [[0.0]], atol=1e-9)
    np.testing.assert_allclose(sys.B, [[1.0, -k, 0, 0, 0, 0, 0]], rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(sys.C, [[pid.Ki]], rtol=1e-7)
    np.testing.assert_allclose(sys.D, [[pid.K_FF + pid.Kp, -pid.Kp * k, -pid.Kd * k, 0, 0, 0,
                                        0]], rtol=1e-7, atol=1e-9)  # fmt: skip
