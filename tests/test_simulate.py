"""Batch simulator: accuracy against scipy solve_ivp, convergence order, flags, sampling."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from nsea_control.controllers import (
    TorqueController,
    controllers_from_config,
    scheduled_controller,
)
from nsea_control.plant import nonlinear_rhs
from nsea_control.simulate import (
    SineSignal,
    SineVelocityMotion,
    StepSignal,
    equilibrium_state,
    simulate,
)


@pytest.fixture(scope="module")
def ctrls(paper_config):
    return controllers_from_config(paper_config, ["gs", "low", "high"])


def _step_batch(ctrls):
    names = [n for n in ("gs", "low", "high") for _ in range(3)]
    lv = np.array([[0.0, 1.0], [4.0, 5.0], [9.0, 10.0]] * 3)
    return [ctrls[n] for n in names], StepSignal(lv[:, 0], lv[:, 1], 0.05)


def test_fixed_step_matches_solve_ivp_within_1e_4_of_range(paper_config, ctrls):
    batch, ref = _step_batch(ctrls)
    kw = {"n_steps": 6000, "dt": 1e-4, "n_scenarios": 9}
    act, prof = paper_config.actuator, batch[0].profile
    rk4 = simulate(act, prof, batch, ref, **kw)
    ivp = simulate(act, prof, batch, ref, method="solve_ivp", record_every=20, **kw)
    err = np.abs(rk4.tau[:, ::20] - ivp.tau).max()
    assert err < 1e-4 * 1.0  # signal range: the 1 Nm step
    assert err < 1e-8  # in fact far below
    assert rk4.success
    assert ivp.success


def test_sine_tracking_and_imposed_motion_match_solve_ivp_at_per_scenario_steps(
    paper_config, ctrls
):
    """Per-scenario steps (as the sine studies use, up to 4 ms) with imposed output motion."""
    act, gs = paper_config.actuator, ctrls["gs"]
    f = np.array([0.5, 5.0, 40.0])
    dt = np.minimum(4e-3, 1 / f / 200)
    n_steps = 600
    cases = [
        (SineSignal(np.array([9.0, 0.0, 5.0]), 1.0, f), None),
        (StepSignal(np.full(3, 4.0), np.full(3, 4.0), 0.0), SineVelocityMotion(0.5, f)),
    ]
    for ref, motion in cases:
        kw = {"n_steps": n_steps, "dt": dt, "n_scenarios": 3, "motion": motion}
        rk4 = simulate(act, gs.profile, gs, ref, **kw)
        ivp = simulate(act, gs.profile, gs, ref, method="solve_ivp", record_every=10, **kw)
        span = np.ptp(ivp.tau, axis=1)
        err = np.abs(rk4.tau[:, ::10] - ivp.tau).max(axis=1)
        assert np.all(err < 1e-4 * span), err / span


def test_rk4_error_falls_with_the_fourth_power_of_the_step(paper_config, ctrls):
    act, high = paper_config.actuator, ctrls["high"]
    ref = SineSignal(np.array([5.0]), 1.0, np.array([20.0]))
    exact = simulate(act, high.profile, high, ref, n_steps=40, dt=2.5e-3, method="solve_ivp")
    errs = []
    for m in (1, 2):
        res = simulate(act, high.profile, high, ref, n_steps=40 * m, dt=2.5e-3 / m)
        errs.append(np.abs(res.tau[0, ::m] - exact.tau[0]).max())
    assert 10.0 < errs[0] / errs[1] < 24.0  # 16 for a fourth-order method


def test_initial_state_is_equilibrium_and_rhs_agrees_with_plant(paper_config, ctrls):
    act, gs = paper_config.actuator, ctrls["gs"]
    ref = StepSignal(np.array([7.0]), np.array([7.0]), 1.0)
    res = simulate(act, gs.profile, gs, ref, n_steps=500, dt=1e-4)
    np.testing.assert_allclose(res.tau[0], 7.0, atol=1e-9)
    np.testing.assert_allclose(res.current[0] * act.g_m * act.n, 7.0, atol=1e-9)
    theta, omega = equilibrium_state(act, gs.profile, 7.0)
    x = np.array([float(theta), float(omega)])
    i = float(res.current[0, 0])
    np.testing.assert_allclose(
        nonlinear_rhs(x, i, 0.0, actuator=act, profile=gs.profile), [0.0, 0.0], atol=1e-6
    )


def test_single_scenario_fast_path_equals_batch_path(paper_config, ctrls):
    act = paper_config.actuator
    batch, ref = _step_batch(ctrls)
    full = simulate(act, batch[0].profile, batch, ref, n_steps=2000, dt=1e-4, n_scenarios=9)
    for j in (0, 4, 8):
        one = simulate(
            act,
            batch[j].profile,
            batch[j],
            StepSignal(ref.before[j : j + 1], ref.after[j : j + 1], 0.05),
            n_steps=2000,
            dt=1e-4,
        )
        np.testing.assert_allclose(one.tau[0], full.tau[j], rtol=0, atol=1e-12)
        np.testing.assert_allclose(one.current[0], full.current[j], rtol=0, atol=1e-10)


def test_step_takes_effect_at_its_grid_time(paper_config, ctrls):
    gs = ctrls["gs"]
    res = simulate(
        paper_config.actuator,
        gs.profile,
        gs,
        StepSignal(np.array([0.0]), np.array([1.0]), 0.05),
        n_steps=1000,
        dt=1e-4,
    )
    j = 500
    assert res.tau_ref[0, j - 1] == 0.0
    assert res.tau_ref[0, j] == 1.0
    assert res.tau[0, j] == pytest.approx(0.0, abs=1e-12)  # nothing moved before the step
    assert res.tau[0, j + 1] > 1e-6


def test_leaving_the_spring_range_is_flagged_per_scenario(paper_config, ctrls):
    gs = ctrls["gs"]
    tau_max = gs.profile.tau_max  # ~42 Nm at 10 deg
    ref = StepSignal(np.array([0.0, 0.0]), np.array([tau_max + 5.0, 5.0]), 0.01)
    res = simulate(paper_config.actuator, gs.profile, gs, ref, n_steps=2000, dt=1e-4, n_scenarios=2)
    assert res.hit_range_limit.tolist() == [True, False]
    assert 0.01 < res.t_range_limit[0] < 0.2
    assert np.isnan(res.t_range_limit[1])
    assert np.nanmax(res.alpha[0]) > gs.profile.alpha_max
    assert not res.success
    assert "left the spring's range" in res.message


def test_nonfinite_state_stops_that_scenario_with_a_flag(paper_config, ctrls):
    gs = ctrls["gs"]
    # negative damping gain: an exponentially unstable loop that overflows the sinh profile
    bad = TorqueController(
        name="bad", N1=gs.N1, N_FF=gs.N_FF, law="fixed", profile=gs.profile, N2_fixed=-1.0
    )
    ref = StepSignal(np.array([0.0, 0.0]), np.array([1.0, 1.0]), 0.01)
    res = simulate(paper_config.actuator, gs.profile, [bad, gs], ref, n_steps=1500, dt=1e-4)
    assert res.nonfinite.tolist() == [True, False]
    t_bad = res.t_nonfinite[0]
    assert 0.01 < t_bad < 0.15
    assert np.all(np.isnan(res.tau[0, res.t[0] >= t_bad]))
    assert np.all(np.isfinite(res.tau[0, res.t[0] < t_bad]))
    assert res.hit_range_limit[0]
    np.testing.assert_allclose(res.tau[1, -1], 1.0, atol=0.02)  # the other runs on, settling


def test_sampled_controller_holds_current_and_respects_limit(paper_config):
    cfg = dataclasses.replace(
        paper_config,
        controller=dataclasses.replace(paper_config.controller, sampled=True, current_limit_A=3.0),
    )
    gs = scheduled_controller(cfg)
    ref = StepSignal(np.array([0.0]), np.array([5.0]), 0.05)
    res = simulate(cfg.actuator, gs.profile, gs, ref, n_steps=3000, dt=1e-4)
    i = res.current[0, :-1].reshape(-1, 50)  # 200 Hz with dt = 0.1 ms: 50 steps per sample
    assert np.all(i == i[:, :1])  # zero-order hold
    assert np.abs(res.current).max() == pytest.approx(3.0)  # the limit is reached and kept
    assert res.tau[0, -1] == pytest.approx(5.0, abs=1e-3)


def test_fast_sampling_approaches_the_continuous_loop(paper_config, ctrls):
    gs = ctrls["gs"]
    ref = StepSignal(np.array([4.0]), np.array([5.0]), 0.01)
    kw = {"n_steps": 1000, "dt": 1e-4}
    cont = simulate(paper_config.actuator, gs.profile, gs, ref, **kw)
    fast = gs.with_options(sampled=True, rate_hz=10_000.0, derivative_filter_hz=5_000.0)
    slow = gs.with_options(sampled=True, rate_hz=200.0)
    d_fast = np.abs(simulate(paper_config.actuator, gs.profile, fast, ref, **kw).tau - cont.tau)
    d_slow = np.abs(simulate(paper_config.actuator, gs.profile, slow, ref, **kw).tau - cont.tau)
    assert d_fast.max() < 0.02
    assert d_slow.max() > 5 * d_fast.max()


def test_sampled_controller_needs_a_step_dividing_its_period(paper_config, ctrls):
    from nsea_control import SimulationError

    gs = ctrls["gs"].with_options(sampled=True, rate_hz=200.0)
    ref = StepSignal(np.array([0.0]), np.array([1.0]), 0.01)
    with pytest.raises(SimulationError, match="divides its period"):
        simulate(paper_config.actuator, gs.profile, gs, ref, n_steps=10, dt=3e-4)


def test_result_converts_to_python_control_time_response(paper_config, ctrls):
    import control as ct

    batch, ref = _step_batch(ctrls)
    res = simulate(
        paper_config.actuator, batch[0].profile, batch, ref, n_steps=100, dt=1e-4, n_scenarios=9
    )
    tr = res.to_timeresponse()
    assert isinstance(tr, ct.TimeResponseData)
    assert tr.outputs.shape == (3, 9, 101)
    np.testing.assert_array_equal(tr.outputs[0], res.tau)
    one = res.to_timeresponse(4)
    np.testing.assert_array_equal(one.outputs[0], res.tau[4])
    assert one.success


def test_actuator_parameters_batch_like_separate_runs(paper_config, ctrls):
    """A parameter study in one batch: every scenario its own motor inertia and friction."""
    act = paper_config.actuator
    acts = [act, dataclasses.replace(act, I_m=2 * act.I_m, R_m=10 * act.R_m)]
    gs = ctrls["gs"]
    ref = StepSignal(np.array([4.0, 4.0]), np.array([5.0, 5.0]), 0.01)
    kw = {"n_steps": 1500, "dt": 1e-4}
    both = simulate(acts, gs.profile, gs, ref, **kw)
    for j, c in enumerate((gs, gs)):
        one = simulate(
            acts[j], gs.profile, c, StepSignal(ref.before[:1], ref.after[:1], 0.01), **kw
        )
        np.testing.assert_allclose(both.tau[j], one.tau[0], rtol=0, atol=1e-12)
    ivp = simulate(acts, gs.profile, gs, ref, method="solve_ivp", record_every=10, **kw)
    np.testing.assert_allclose(both.tau[:, ::10], ivp.tau, atol=1e-8)
    # the heavier motor responds differently: the parameter really reached the dynamics
    assert np.abs(both.tau[0] - both.tau[1]).max() > 0.05
