"""Controllers: the scheduled loop against python-control's gain-scheduled state feedback, the
fixed-gain loop against python-control's linear state feedback, gains against control.lqr."""

from __future__ import annotations

import dataclasses

import control as ct
import numpy as np
import pytest

from nsea_control import ConfigError
from nsea_control.controllers import (
    controllers_from_config,
    fixed_gain_controller,
    linear_profile,
    scheduled_controller,
)
from nsea_control.plant import linear_plant
from nsea_control.simulate import simulate

T = np.arange(6001) * 1e-4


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
    res = simulate(act, p, gs, lambda t: np.interp(t, T, r), n_steps=6000, dt=1e-4)
    err = np.abs(ref_resp.outputs[0] - res.tau[0]).max()
    assert err < 1e-4  # a factor 2 on N2 gives ~0.3 Nm
    assert res.success


def test_fixed_gain_loop_matches_python_control_linear_statefbk(paper_config):
    act = paper_config.actuator
    lin = linear_profile(30.0, 1.5)
    ctrl = fixed_gain_controller(paper_config, 30.0, profile=lin)
    sys = linear_plant(act, 30.0)
    _, clsys = ct.create_statefbk_iosystem(sys, np.array([[ctrl.N1, ctrl.N2_fixed]]))
    r = np.where(T >= 0.05, 1.0, 0.0)
    U = np.vstack([r, 0 * T, r / (act.g_m * act.n)])
    # the closed loop is linear: forced_response is exact for piecewise-linear inputs
    assert isinstance(clsys, ct.StateSpace)
    ref_resp = ct.forced_response(clsys, T, U, X0=[0.0, 0.0])
    res = simulate(act, lin, ctrl, lambda t: np.interp(t, T, r), n_steps=6000, dt=1e-4)
    assert np.abs(ref_resp.outputs[0] - res.tau[0]).max() < 1e-6


def test_low_and_high_gains_equal_control_lqr_at_their_stiffness(paper_config):
    ctrls = controllers_from_config(paper_config, ["low", "high"])
    for name, k in (("low", 30.0), ("high", 300.0)):
        K, _, _ = ct.lqr(
            linear_plant(paper_config.actuator, k),
            paper_config.lqr.Q_matrix,
            paper_config.lqr.R,
        )
        assert ctrls[name].N1 == pytest.approx(K[0, 0], rel=1e-9)
        assert ctrls[name].N2_fixed == pytest.approx(K[0, 1], rel=1e-9)
        assert ctrls[name].k_design == k
    # eq 9
    act = paper_config.actuator
    assert ctrls["low"].N_FF == pytest.approx(ctrls["low"].N1 + 1 / (act.g_m * act.n), rel=1e-12)


def test_equilibrium_current_is_tau_over_gm_n_for_every_law(paper_config):
    act = paper_config.actuator
    for law in ("exact", "fit", "lut"):
        ctrl = scheduled_controller(paper_config, law=law)
        tau = np.array([-5.0, 0.0, 3.0, 9.0])
        i = ctrl.current(tau, ctrl.profile.alpha_of_tau(tau), 0.0)
        np.testing.assert_allclose(i * act.g_m * act.n, tau, atol=1e-12)


def test_scheduled_laws_follow_exact_N2_within_their_reported_error(paper_config, paper_sweep):
    exact = scheduled_controller(paper_config, law="exact")
    k = np.linspace(30.0, 300.0, 301)
    np.testing.assert_allclose(exact.N2(k), np.interp(k, paper_sweep.k, paper_sweep.N2), rtol=1e-3)
    for law in ("fit", "lut"):
        ctrl = scheduled_controller(paper_config, law=law)
        rel = np.abs(ctrl.N2(k) / exact.N2(k) - 1)
        assert rel.max() <= ctrl.schedule.max_rel_error * 1.01 + 1e-12
        assert rel.max() > 0  # a real approximation, not the exact law again


def test_current_limit_clips_the_law(paper_config):
    cfg = dataclasses.replace(
        paper_config, controller=dataclasses.replace(paper_config.controller, current_limit_A=2.0)
    )
    ctrl = scheduled_controller(cfg)
    assert ctrl.current_limit_A == 2.0
    i = ctrl.current(np.array([-10.0, 0.2, 10.0]), 0.0, 0.0)
    np.testing.assert_allclose(i, [-2.0, 0.2 * ctrl.N_FF, 2.0])


def test_unknown_controller_name_is_a_config_error(paper_config):
    with pytest.raises(ConfigError, match=r"unknown controller 'mid'.*allowed: gs, low, high"):
        controllers_from_config(paper_config, ["gs", "mid"])


def test_linearised_sampled_loop_stability_agrees_with_the_simulation():
    """The discrete analysis predicts exactly which sampled step scenarios blow up."""
    from nsea_control import load_config, step_study
    from nsea_control.controllers import controllers_from_config, linearised_loop_stable

    cfg = load_config("paper_sim", overrides=["controller.sampled=true"])
    study = step_study(cfg, levels=[(0.0, 1.0), (9.0, 10.0)], controllers=["low", "high"],
                       progress=False)  # fmt: skip
    ctrls = controllers_from_config(cfg, ["low", "high"])
    for name, tau_to, stable in zip(study.controller, study.tau_to, study.stable, strict=True):
        c = ctrls[name]
        assert linearised_loop_stable(cfg.actuator, c.profile, c, float(tau_to)) == bool(stable)
    assert not all(study.stable)  # the 200 Hz "low" loop at 10 Nm is unstable: the check can fail
