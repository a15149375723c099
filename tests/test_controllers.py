"""Controllers behind one protocol: the scheduled loop against python-control's gain-scheduled
state feedback, the fixed-gain loop against python-control's linear state feedback, gains
against control.lqr, every law evaluated at a moving deflection, the sampled front-end against a
re-implementation, linearisation, and names or objects in the studies."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest

from nsea_control import ConfigError, load_config, step_study
from nsea_control.analysis import loop_stable
from nsea_control.build import (
    actuator_model,
    controllers_from_config,
    fixed_gain_controller,
    linear_profile,
    pid_controller,
    scheduled_controller,
)
from nsea_control.controllers import CONTROLLER_INPUTS, GainScheduledLQR, Sampled
from nsea_control.design.schedule import exact_N2
from nsea_control.plant import linear_plant
from nsea_control.sim import TableSignal, simulate

T = np.arange(6001) * 1e-4


def _y(alpha, alpha_dot=0.0):
    return [alpha, alpha_dot, 0.0, 0.0, 0.0, 0.0]


def _tau_coordinates_plant(actuator, profile):
    """Eq 7 rewritten in the state [tau, tau_dot] (q = 0), an independent formulation:
    tau_ddot = k'(alpha) alpha_dot^2 + k(alpha) omega_dot / n, with k' = tau / lam^2 (sinh)."""
    n, I_m, R_m, g_m = actuator.n, actuator.I_m, actuator.R_m, actuator.g_m

    def updfcn(t, x, u, params):
        tau, tau_dot = x
        alpha = float(profile.alpha_of_tau(tau, extrapolate=True))
        k = float(profile.k(alpha, extrapolate=True))
        alpha_dot = tau_dot / k
        omega_dot = (g_m * u[0] - tau / n - R_m * n * alpha_dot) / I_m
        return [tau_dot, tau / profile.lam**2 * alpha_dot**2 + k * omega_dot / n]

    return ct.nlsys(
        updfcn, None, inputs=["i"], states=["tau", "tau_dot"], outputs=["tau", "tau_dot"]
    )


@pytest.mark.parametrize(("lo", "hi"), [(0.0, 1.0), (9.0, 10.0)])
def test_scheduled_loop_matches_python_control_gainsched_statefbk(paper_config, lo, hi):
    act = paper_config.actuator
    gs = scheduled_controller(paper_config, law="exact")
    p = gs.profile
    # schedule on the measured torque: k_hat = k_of_tau(tau) on a dense grid of points
    points = np.linspace(-1.0, 12.0, 261)
    gains = [np.array([[gs.N1, float(gs.N2(k))]]) for k in p.k_of_tau(points)]
    _, clsys = ct.create_statefbk_iosystem(
        _tau_coordinates_plant(act, p), (gains, points), gainsched_indices=["tau"]
    )
    r = np.where(T >= 0.05, hi, lo)
    # u = ud - K (x - xd) with xd = [r, 0], ud = r / (g_m n) gives N_FF r - N1 tau - N2 tau_dot
    U = np.vstack([r, 0 * T, r / (act.g_m * act.n)])
    ref_resp = ct.input_output_response(
        clsys, T, U, X0=[lo, 0.0], solve_ivp_kwargs={"rtol": 1e-8, "atol": 1e-10, "max_step": 1e-3}
    )
    # python-control interpolates the inputs linearly between samples: use the same reference
    res = simulate(actuator_model(paper_config), gs, TableSignal(T, r), n_steps=6000, dt=1e-4)
    err = np.abs(ref_resp.outputs[0] - res.tau[0]).max()
    assert err < 1e-4  # a factor 2 on N2 gives ~0.3 Nm
    assert res.success


def test_fixed_gain_loop_matches_python_control_linear_statefbk(paper_config):
    act = paper_config.actuator
    lin = linear_profile(30.0, 1.5)
    ctrl = fixed_gain_controller(paper_config, 30.0, profile=lin)
    _, clsys = ct.create_statefbk_iosystem(linear_plant(act, 30.0),
                                           np.array([[ctrl.N1, ctrl.N2_fixed]]))  # fmt: skip
    r = np.where(T >= 0.05, 1.0, 0.0)
    U = np.vstack([r, 0 * T, r / (act.g_m * act.n)])
    # the closed loop is linear: forced_response is exact for piecewise-linear inputs
    assert isinstance(clsys, ct.StateSpace)
    ref_resp = ct.forced_response(clsys, T, U, X0=[0.0, 0.0])
    res = simulate(actuator_model(paper_config, spring=lin), ctrl, TableSignal(T, r),
                   n_steps=6000, dt=1e-4)  # fmt: skip
    assert np.abs(ref_resp.outputs[0] - res.tau[0]).max() < 1e-6


def test_low_and_high_gains_equal_control_lqr_at_their_stiffness(paper_config):
    ctrls = controllers_from_config(paper_config, ["low", "high"])
    for name, k in (("low", 30.0), ("high", 300.0)):
        K, _, _ = ct.lqr(linear_plant(paper_config.actuator, k), paper_config.lqr.Q_matrix,
                         paper_config.lqr.R)  # fmt: skip
        assert ctrls[name].N1 == pytest.approx(K[0, 0], rel=1e-9)
        assert ctrls[name].N2_fixed == pytest.approx(K[0, 1], rel=1e-9)
        assert ctrls[name].k_design == k
    act = paper_config.actuator
    assert ctrls["low"].N_FF == pytest.approx(ctrls["low"].N1 + 1 / (act.g_m * act.n), rel=1e-12)


@pytest.mark.parametrize("law", ["exact", "fit", "lut"])
def test_every_law_commands_N_FF_r_minus_N1_tau_minus_N2_k_alpha_dot(paper_config, paper_sweep,
                                                                    law):  # fmt: skip
    """At a moving deflection, so that the N2 term is not multiplied by zero."""
    ctrl = scheduled_controller(paper_config, law=law)
    p = ctrl.profile
    N2 = {"exact": lambda k: exact_N2(paper_sweep, k), "fit": ctrl.schedule,
          "lut": ctrl.schedule.lut}[law]  # fmt: skip
    for alpha, alpha_dot, r in ((0.02, 0.5, 1.0), (0.1, -2.0, 6.0), (-0.12, 1.0, -9.0)):
        tau, k = float(p.tau(alpha)), float(p.k(alpha))
        want = ctrl.N_FF * r - ctrl.N1 * tau - float(N2(k)) * k * alpha_dot
        u, _ = ctrl.output(_y(alpha, alpha_dot), r)
        assert u == pytest.approx(want, rel=1e-12)
        assert abs(float(N2(k)) * k * alpha_dot) > 0.1  # the rate term matters here


def test_at_rest_every_law_holds_tau_with_tau_over_g_m_n_amperes(paper_config):
    act = paper_config.actuator
    for law in ("exact", "fit", "lut"):
        ctrl = scheduled_controller(paper_config, law=law)
        for tau in (-5.0, 0.0, 3.0, 9.0):
            u, _ = ctrl.output(_y(float(ctrl.profile.alpha_of_tau(tau))), tau)
            assert u * act.g_m * act.n == pytest.approx(tau, abs=1e-12)


def test_scheduled_laws_follow_exact_N2_within_their_reported_error(paper_config, paper_sweep):
    exact = scheduled_controller(paper_config, law="exact")
    k = np.linspace(30.0, 300.0, 301)
    np.testing.assert_allclose(exact.N2(k), np.interp(k, paper_sweep.k, paper_sweep.N2), rtol=1e-3)
    for law in ("fit", "lut"):
        ctrl = scheduled_controller(paper_config, law=law)
        rel = np.abs(ctrl.N2(k) / exact.N2(k) - 1)
        assert rel.max() <= ctrl.schedule.max_rel_error * 1.01 + 1e-12
        assert rel.max() > 0  # a real approximation, not the exact law again


def test_the_current_limit_clips_the_command(paper_config):
    cfg = load_config("paper_sim", overrides=["controller.current_limit_A=2.0"])
    ctrl = scheduled_controller(cfg)
    assert ctrl.current_limit_A == 2.0
    got = [ctrl.output(_y(0.0), r)[0] for r in (-10.0, 0.2, 10.0)]
    np.testing.assert_allclose(got, [-2.0, 0.2 * ctrl.N_FF, 2.0], rtol=1e-14)


def test_the_sampled_front_end_is_a_filtered_difference_held_between_samples(paper_config):
    gs = scheduled_controller(paper_config)
    s = gs.sampled_at(200.0, derivative_filter_hz=50.0)
    Ts, f = 1 / 200.0, math.exp(-2 * math.pi * 50.0 / 200.0)
    p = gs.profile
    alphas = np.array([0.05, 0.052, 0.055, 0.051, 0.049])
    y0 = _y(alphas[0], 0.3)
    z = s.initial_state(y0, 2.0)
    k0 = float(p.k(alphas[0]))
    d, tau_prev = k0 * 0.3, float(p.tau(alphas[0])) - k0 * 0.3 * Ts
    for a in alphas:
        u, z = s.sample(_y(a, 99.0), 2.0, z)  # the sampled law ignores the rate signal
        tau_hat, k_hat = float(p.tau(a)), float(p.k(a))
        d = f * d + (1 - f) * (tau_hat - tau_prev) / Ts
        tau_prev = tau_hat
        want = gs.N_FF * 2.0 - gs.N1 * tau_hat - float(gs.N2(k_hat)) * d
        assert u == pytest.approx(want, rel=1e-12)


def test_linearised_law_at_rest_is_n_ff_and_the_gains_times_the_stiffness(paper_config):
    gs = scheduled_controller(paper_config)
    alpha = float(gs.profile.alpha_of_tau(6.0))
    k = float(gs.profile.k(alpha))
    sys = gs.linearize(_y(alpha), 6.0)
    assert sys.input_labels == list(CONTROLLER_INPUTS)
    assert sys.nstates == 0
    want = [gs.N_FF, -gs.N1 * k, -float(gs.N2(k)) * k, 0, 0, 0, 0]
    np.testing.assert_allclose(sys.D[0], want, rtol=1e-7, atol=1e-9)
    disc = gs.sampled_at(200.0).linearize(_y(alpha), 6.0)
    assert disc.dt == pytest.approx(0.005)
    assert disc.nstates == 2


def test_the_sampled_loop_analysis_predicts_which_steps_blow_up():
    cfg = load_config("paper_sim", overrides=["controller.sampled=true"])
    study = step_study(cfg, levels=[(0.0, 1.0), (9.0, 10.0)], controllers=["low", "high"],
                       progress=False)  # fmt: skip
    ctrls = controllers_from_config(cfg, ["low", "high"])
    model = actuator_model(cfg)
    for name, tau_to, stable in zip(study.controller, study.tau_to, study.stable, strict=True):
        assert loop_stable(model, ctrls[name], float(tau_to)) == bool(stable)
    assert not all(study.stable)  # the 200 Hz "low" loop at 10 Nm is unstable: the check can fail


def test_names_and_objects_both_name_the_compared_controllers(paper_config):
    pid = pid_controller(paper_config)
    got = controllers_from_config(paper_config, ["gs", pid])
    assert list(got) == ["gs", "pid"]
    assert got["pid"] is pid
    assert list(controllers_from_config(paper_config, "high")) == ["high"]  # one item, not 4
    study = step_study(paper_config, levels=[(0.0, 1.0)], controllers=[pid, "low"],
                       progress=False)  # fmt: skip
    assert study.controller == ("pid", "low")
    assert study.success


def test_unknown_or_duplicate_controllers_are_config_errors(paper_config):
    with pytest.raises(ConfigError, match=r"unknown controller 'mid'.*allowed: gs, low, high"):
        controllers_from_config(paper_config, ["gs", "mid"])
    with pytest.raises(ConfigError, match="two controllers are named 'gs'"):
        controllers_from_config(paper_config, ["gs", scheduled_controller(paper_config)])


def test_sampled_wraps_a_law_and_delegates_to_it(paper_config):
    gs = scheduled_controller(paper_config)
    s = gs.sampled_at(500.0)
    assert isinstance(s, Sampled)
    assert isinstance(s.law, GainScheduledLQR)
    assert (s.name, s.rate_hz, s.n_states, s.continuous) == ("gs", 500.0, 2, gs)
    assert s.N2(100.0) == gs.N2(100.0)
    assert s.sampled_at(200.0).law is gs  # sampling a sampled law resamples its law
    limited = s.with_options(current_limit_A=1.5, rate_hz=1000.0)
    assert (limited.current_limit_A, limited.rate_hz) == (1.5, 1000.0)
    assert s.describe()["sampled"] is True
    with pytest.raises(TypeError, match="use sample"):
        s.output(_y(0.0), 0.0)
    with pytest.raises(ConfigError, match="rate_hz"):
        gs.sampled_at(0.0)
