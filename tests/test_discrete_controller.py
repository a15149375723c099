"""The controller of the sampled-data design: simulated against python-control's discrete loop,
compared with the continuous design run sampled, and what the simulator cannot run (delay).

The discrete LQR feeds back the sampled state ``[tau, tau_dot]``: its controller reads the torque
rate at each sample (``rate_estimate="sensed"``). Its N1d varies with k, so the feed-forward is
scheduled with it by eq 9 (``N_FF_offset``): zero steady-state error whatever the law error.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest

from nsea_control import ConfigError, load_config
from nsea_control.build import (
    EXACT_TABLE_POINTS,
    actuator_model,
    discrete_schedule_design,
    discrete_scheduled_controller,
    linear_profile,
    scheduled_controller,
)
from nsea_control.controllers import GainScheduledLQR, Sampled
from nsea_control.design import discrete_lqr_sweep_from, fit_gain
from nsea_control.plant import linear_plant
from nsea_control.sim import StepSignal, simulate

RATE = 200.0
TS = 1.0 / RATE
DT = 1e-4
EVERY = round(TS / DT)  # integration steps per sample
T_STEP = 0.05  # a sample instant
N_STEPS = 6000  # 0.6 s: every loop below has settled


def _y(alpha, alpha_dot=0.0):
    return [alpha, alpha_dot, 0.0, 0.0, 0.0, 0.0]


def _config(method: str = "lqrd"):
    return load_config("paper_sim", overrides=[f"controller.design={method}"])


def _step(model, ctrl, before=0.0, after=1.0, n_steps=N_STEPS):
    res = simulate(model, ctrl, StepSignal(before, after, T_STEP), n_steps=n_steps, dt=DT)
    assert res.success
    return res.tau[0]


@pytest.fixture(scope="module")
def designs():
    """The 200 Hz discrete designs of the paper's config, by method (law: [schedule] fit)."""
    return {m: discrete_schedule_design(_config(m)) for m in ("lqrd", "dlqr")}


# --- the discrete-design controller against python-control's discrete loop ----------------


@pytest.mark.parametrize("law", ["exact", "fit", "lut"])
@pytest.mark.parametrize("method", ["lqrd", "dlqr"])
@pytest.mark.parametrize("k", [30.0, 123.4, 300.0])
def test_sampled_simulation_equals_python_control_zoh_loop_with_the_discrete_gains(
    designs, method, law, k
):
    """Linear spring (fixed k): the simulator's sampled loop at the sample instants equals
    ``ct.feedback`` of eq 8 discretised by ``ct.c2d(..., "zoh")`` with the controller's gains."""
    config = _config(method)
    lin = linear_profile(k, 1.5)
    ctrl = discrete_scheduled_controller(config, law=law, design=designs[method], profile=lin)
    assert isinstance(ctrl, Sampled)
    assert ctrl.rate_estimate == "sensed"
    N1, N2, N_FF = (float(f(k)) for f in (ctrl.N1_at, ctrl.N2, ctrl.N_FF_at))
    # the gains the law evaluates are the design's, to the law's reported error
    s = discrete_lqr_sweep_from(config, Ts=TS, method=method, k=[k, 2 * k])
    law_fits = (ctrl.law.N1, ctrl.law.schedule)
    for got, want, fit in zip((N1, N2), (s.N1d[0], s.N2d[0]), law_fits, strict=True):
        assert abs(got / want - 1) <= fit.max_rel_error * 1.01 + 1e-12
    assert N_FF == pytest.approx(N1 + 1 / (config.actuator.g_m * config.actuator.n), rel=1e-14)

    zoh = ct.c2d(linear_plant(config.actuator, k), TS, "zoh")
    plant = ct.ss(zoh.A, zoh.B, np.eye(2), np.zeros((2, 1)), TS)  # outputs the state
    loop = ct.feedback(plant, ct.ss([], [], [], [[N1, N2]], TS)) * N_FF
    j = np.arange(N_STEPS // EVERY + 1)
    r = (j * TS >= T_STEP - 1e-12).astype(float)
    ref = ct.forced_response(loop, j * TS, r, X0=[0.0, 0.0]).outputs[0]

    tau = _step(actuator_model(config, spring=lin), ctrl)[::EVERY]
    assert np.abs(tau - ref).max() <= 1e-6 * np.abs(ref).max()
    assert ref[-1] == pytest.approx(1.0, abs=1e-6)  # a real step response, settled
    assert ref.max() > 1.0 or k > 250  # overshoot below the stiffest points


def test_the_loop_is_not_matched_by_the_continuous_gains(designs):
    """The check above can fail: the continuous gains in the same python-control loop differ."""
    config, k = _config(), 123.4
    lin = linear_profile(k, 1.5)
    ctrl = discrete_scheduled_controller(config, law="exact", design=designs["lqrd"], profile=lin)
    cont = scheduled_controller(config, law="exact", profile=lin)
    zoh = ct.c2d(linear_plant(config.actuator, k), TS, "zoh")
    plant = ct.ss(zoh.A, zoh.B, np.eye(2), np.zeros((2, 1)), TS)
    loop = ct.feedback(plant, ct.ss([], [], [], [[cont.N1, float(cont.N2(k))]], TS)) * cont.N_FF
    j = np.arange(N_STEPS // EVERY + 1)
    ref = ct.forced_response(loop, j * TS, (j * TS >= T_STEP - 1e-12) * 1.0).outputs[0]
    tau = _step(actuator_model(config, spring=lin), ctrl)[::EVERY]
    assert np.abs(tau - ref).max() > 1e-3


# --- the honest comparison: discrete design vs the continuous design run sampled -------------


def _intended(config, k):
    """The continuous design's response on the continuous plant (eq 8 at k): what it intends."""
    cont = scheduled_controller(config, law="exact", profile=linear_profile(k, 1.5))
    P = linear_plant(config.actuator, k)
    N1, N2 = cont.N1, float(cont.N2(k))
    loop = ct.ss(P.A - P.B @ [[N1, N2]], P.B * cont.N_FF, [[1.0, 0.0]], 0.0)
    t = np.arange(N_STEPS + 1) * DT
    resp = ct.forced_response(loop, t, (t >= T_STEP - 1e-12) * 1.0, X0=[0.0, 0.0])
    return np.atleast_2d(resp.outputs)[0]


# measured (max |tau - intended| over a 1 Nm step, 0.6 s) at k = 30 / 100 / 300 Nm/rad:
# sensed rate: continuous gains sampled 0.053 / 0.097 / 0.173 Nm, discrete lqrd 0.0034 / 0.0098 /
# 0.028 Nm; 50 Hz filtered difference: 0.111 / 0.239 / 5.2 Nm (oscillating) against 0.051 /
# 0.107 / 0.207 Nm. The discrete design is the closer one in every case.
@pytest.mark.parametrize(("rate_estimate", "margin"), [("sensed", 0.25), ("difference", 0.7)])
@pytest.mark.parametrize("k", [30.0, 100.0, 300.0])
def test_discrete_design_at_200_hz_is_closer_to_the_intended_response(designs, k, rate_estimate,
                                                                       margin):  # fmt: skip
    config = _config()
    lin = linear_profile(k, 1.5)
    model = actuator_model(config, spring=lin)
    intended = _intended(config, k)
    cont = scheduled_controller(config, law="exact", profile=lin).sampled_at(
        RATE, config.controller.derivative_filter_hz, rate_estimate=rate_estimate
    )
    disc = discrete_scheduled_controller(
        config, law="exact", design=designs["lqrd"], profile=lin, rate_estimate=rate_estimate
    )
    err_cont = np.abs(_step(model, cont) - intended).max()
    err_disc = np.abs(_step(model, disc) - intended).max()
    assert err_disc < margin * err_cont, (err_disc, err_cont)
    assert err_cont > 0.04  # sampling the continuous design costs a visible error


def test_on_the_progressive_spring_the_discrete_design_tracks_the_continuous_loop_closer(
    designs,
):
    """Steps 0->1, 4->5, 9->10 Nm on the sinh spring: the 200 Hz discrete design (power laws)
    stays closer to the continuous scheduled loop than the continuous design sampled at 200 Hz
    (both with the sensed rate), and settles at the reference. Measured: 0.020 / 0.017 /
    0.019 Nm against 0.060 / 0.110 / 0.153 Nm (with the filtered difference 0.081 / 0.119 /
    0.195 against 0.128 / 0.285 / 0.438 Nm)."""
    config = _config()
    model = actuator_model(config)
    cont_ct = scheduled_controller(config, law="exact")
    cont_s = cont_ct.sampled_at(RATE, rate_estimate="sensed")
    disc = discrete_scheduled_controller(config, law="fit", design=designs["lqrd"])
    for lo, hi in ((0.0, 1.0), (4.0, 5.0), (9.0, 10.0)):
        want = _step(model, cont_ct, lo, hi)
        e_cont = np.abs(_step(model, cont_s, lo, hi) - want).max()
        got = _step(model, disc, lo, hi, n_steps=6000)
        e_disc = np.abs(got[: N_STEPS + 1] - want).max()
        assert e_disc < 0.5 * e_cont, (lo, hi, e_disc, e_cont)
        assert got[-1] == pytest.approx(hi, abs=1e-6)  # eq 9 feed-forward: no offset


# --- the law itself -----------------------------------------------------------------------


@pytest.mark.parametrize("law", ["exact", "fit", "lut"])
def test_the_compiled_law_evaluates_the_discrete_gain_laws(designs, law):
    ctrl = discrete_scheduled_controller(_config(), law=law, design=designs["lqrd"])
    p = ctrl.profile
    off = ctrl.law.N_FF_offset
    z = ctrl.initial_state(_y(0.0), 0.0)
    for alpha, alpha_dot, r in ((0.02, 0.5, 1.0), (0.1, -2.0, 6.0), (-0.12, 1.0, -9.0)):
        tau, k = float(p.tau(alpha)), float(p.k(alpha))
        u, z = ctrl.sample(_y(alpha, alpha_dot), r, z)
        N1, N2 = float(ctrl.N1_at(k)), float(ctrl.N2(k))
        assert u == pytest.approx(off * r + N1 * (r - tau) - N2 * k * alpha_dot, rel=1e-12)
        assert u == pytest.approx(float(ctrl.N_FF_at(k)) * r - N1 * tau - N2 * k * alpha_dot,
                                  rel=1e-9)  # fmt: skip
    form = {"exact": "lut", "fit": "power", "lut": "lut"}[law]
    assert (ctrl.law.N1.form, ctrl.law.schedule.form) == (form, form)
    if law == "exact":  # the dense table that stands for the gains with no closed form
        assert ctrl.law.N1.lut_k.size == EXACT_TABLE_POINTS
        assert ctrl.law.N1.max_rel_error < 1e-6
        assert ctrl.law.schedule.max_rel_error < 1e-6


def test_a_constant_feed_forward_would_leave_an_offset_the_scheduled_one_does_not(designs):
    """Why N_FF is scheduled: with N1d(k) and the constant N_FFd(k_min) the 9->10 Nm step
    settles far from 10 Nm."""
    config = _config()
    disc = discrete_scheduled_controller(config, law="fit", design=designs["lqrd"])
    constant = Sampled(law=disc.law.with_options(N_FF_offset=None), rate_hz=RATE,
                       rate_estimate="sensed")  # fmt: skip
    model = actuator_model(config)
    assert _step(model, disc, 9.0, 10.0, 6000)[-1] == pytest.approx(10.0, abs=1e-6)
    assert abs(_step(model, constant, 9.0, 10.0, 6000)[-1] - 10.0) > 0.5


def test_the_sensed_rate_reads_k_alpha_dot_at_the_sample_and_the_default_is_unchanged(
    paper_config,
):
    gs = scheduled_controller(paper_config)
    sensed = gs.sampled_at(200.0, rate_estimate="sensed")
    default = gs.sampled_at(200.0)
    assert default.rate_estimate == "difference"
    p = gs.profile
    z = sensed.initial_state(_y(0.05, 0.3), 2.0)
    for alpha, alpha_dot in ((0.05, 0.3), (0.055, -1.2), (0.04, 2.0)):
        u, z = sensed.sample(_y(alpha, alpha_dot), 2.0, z)
        tau, k = float(p.tau(alpha)), float(p.k(alpha))
        want = gs.N_FF * 2.0 - gs.N1 * tau - float(gs.N2(k)) * k * alpha_dot
        assert u == pytest.approx(want, rel=1e-12)
    assert sensed.describe()["rate_estimate"] == "sensed"
    assert sensed.with_options(rate_hz=500.0).rate_estimate == "sensed"
    with pytest.raises(ConfigError, match=r"argument: rate_estimate: .*\(allowed: difference, "):
        gs.sampled_at(200.0, rate_estimate="exact")


def test_fit_gain_laws_pack_like_schedule_fits(designs):
    """A GainFit of the continuous N2 law runs exactly like that law's ScheduleFit."""
    config = load_config("paper_sim")
    gs = scheduled_controller(config, law="fit")
    k = np.linspace(30.0, 300.0, 100)
    fit = fit_gain(k, gs.schedule(k), "power", name="N2")
    again = GainScheduledLQR(profile=gs.profile, N1=gs.N1, N_FF=gs.N_FF, schedule=fit, law="fit")
    for alpha, alpha_dot in ((0.05, 0.3), (-0.1, 1.0)):
        a, _ = again.output(_y(alpha, alpha_dot), 3.0)
        b = (
            gs.N_FF * 3.0
            - gs.N1 * float(gs.profile.tau(alpha))
            - float(fit(float(gs.profile.k(alpha)))) * float(gs.profile.k(alpha)) * alpha_dot
        )
        assert a == pytest.approx(b, rel=1e-12)


# --- what the simulator cannot run ---------------------------------------------------------


def test_the_delayed_design_is_refused_not_faked(tmp_path):
    config = load_config("paper_sim", overrides=["controller.delay_samples=1"])
    with pytest.raises(ConfigError) as info:
        discrete_scheduled_controller(config)
    msg = str(info.value)
    assert msg.startswith("--set: controller.delay_samples: 1: the delayed discrete design is ")
    assert "held command as a state" in msg
    assert "(allowed: 0 " in msg
    assert "\n" not in msg
    delayed = discrete_schedule_design(config)  # the design itself exists (and is exported)
    assert delayed.sweep.delay
    assert "N_ud" in delayed.fits
    with pytest.raises(ConfigError, match=r"argument: design: has one sample of delay"):
        discrete_scheduled_controller("paper_sim", design=delayed)


def test_the_discrete_controller_follows_the_config(designs):
    config = load_config("paper_sim", overrides=["controller.design=dlqr",
                                                 "controller.rate_hz=500",
                                                 "controller.current_limit_A=4",
                                                 "controller.schedule=lut"])  # fmt: skip
    ctrl = discrete_scheduled_controller(config)
    assert (ctrl.rate_hz, ctrl.current_limit_A, ctrl.law.law) == (500.0, 4.0, "lut")
    s = discrete_lqr_sweep_from(config, Ts=1 / 500.0, method="dlqr")
    assert float(ctrl.N1_at(30.0)) == pytest.approx(s.N1d[0], rel=1e-12)  # a table node
    assert math.isclose(ctrl.law.N_FF, s.N_FFd[0], rel_tol=1e-12)


@pytest.mark.parametrize("law", ["fit", "lut"])
def test_a_controller_fits_only_its_own_law_and_gets_the_same_gains(designs, law):
    config = _config()
    lean = discrete_schedule_design(config, form=None if law == "fit" else "lut",
                                    every_law=False)  # fmt: skip
    assert {g: tuple(laws) for g, laws in lean.laws.items()} == {
        g: (lean.fits[g].form,) for g in ("N1d", "N2d")}  # fmt: skip
    full = designs["lqrd"]
    assert set(full.laws["N1d"]) == {"power", "rational", "rational2", "lut"}
    k = np.linspace(30.0, 300.0, 11)
    built = discrete_scheduled_controller(config, law=law).law
    from_full = discrete_scheduled_controller(config, law=law, design=full).law
    for gain in ("N1_at", "N2"):
        np.testing.assert_array_equal(getattr(built, gain)(k), getattr(from_full, gain)(k))


def test_the_controller_builds_the_lean_design(monkeypatch):
    import nsea_control.design.discrete as discrete

    fitted = []
    real = discrete.fit_discrete_gain

    def counted(sweep, gain, form, **kw):
        fitted.append((gain, form))
        return real(sweep, gain, form, **kw)

    monkeypatch.setattr(discrete, "fit_discrete_gain", counted)
    discrete_scheduled_controller(_config(), law="fit")
    form = _config().schedule.fit
    assert fitted == [("N1d", form), ("N2d", form)]


def test_a_design_without_the_table_still_gives_the_lut_law(designs):
    config = _config()
    lean = discrete_schedule_design(config, every_law=False)
    assert "lut" not in lean.laws["N1d"]
    k = np.linspace(30.0, 300.0, 11)
    table = discrete_scheduled_controller(config, law="lut", design=lean).law
    full = discrete_scheduled_controller(config, law="lut", design=designs["lqrd"]).law
    np.testing.assert_array_equal(table.N1_at(k), full.N1_at(k))
    np.testing.assert_array_equal(table.N2(k), full.N2(k))
