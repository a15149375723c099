"""Sampled-data LQR (design.discrete): every result against an independent reference.

ZOH against python-control's c2d, the discrete cost against quadrature of the continuous one,
the gains and Riccati solutions against python-control's dlqr, the delay design against dlqr
on the 3-state model, the feed-forward against a simulation of the discrete loop, the limit
Ts -> 0 against the continuous design, and the schedule fits against a dense evaluation.
"""

from __future__ import annotations

import json
import math

import control as ct
import numpy as np
import pytest
import scipy.linalg
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.integrate import quad_vec

from nsea_control import ActuatorParams, ConfigError, DesignError, LQRParams, lqr_sweep
from nsea_control.design import (
    GAIN_FORMS,
    DiscreteLQRSweep,
    discrete_lqr_sweep,
    discrete_lqr_sweep_from,
    exact_N2,
    fit_discrete_gain,
    fit_gain,
    fit_schedule,
    pathological_period,
)
from nsea_control.design import discrete as discrete_module
from nsea_control.design._dare import dare_closed_form, dare_sda, schur_stable
from nsea_control.plant import linear_plant

RATES_HZ = (200.0, 1000.0)


@pytest.fixture(scope="module")
def sweeps(paper_config):
    """Every (rate, method, delay, engine) design on the paper grid, computed once."""
    out = {}
    for rate in RATES_HZ:
        for method in ("lqrd", "dlqr"):
            for delay in (False, True):
                for engine in ("closed-form", "sda"):
                    out[rate, method, delay, engine] = discrete_lqr_sweep_from(
                        paper_config, Ts=1.0 / rate, method=method, delay=delay, engine=engine
                    )
    return out


@pytest.fixture(scope="module")
def zoh(paper_config):
    """python-control's ZOH discretisation of eq 8 at every paper grid point, per rate."""
    k = paper_config.schedule.grid()
    return {
        rate: [
            ct.c2d(linear_plant(paper_config.actuator, float(kj)), 1.0 / rate, "zoh") for kj in k
        ]
        for rate in RATES_HZ
    }


def _points(engine: str) -> range:
    """Grid points to check against python-control: all for the default engine, every 9th for
    the doubling one (which must equal the default to 1e-12 everywhere, tested below)."""
    return range(100) if engine == "closed-form" else range(0, 100, 9)


def _augmented(Ad, Bd):
    """``[[Ad, Bd], [0, 0]]`` and ``[0, 0, 1]'``: the plant with one sample of delay."""
    A = np.block([[Ad, Bd], [np.zeros((1, 3))]])
    return A, np.array([[0.0], [0.0], [1.0]])


def _van_loan_integrand(A, B, Q, R):
    """``t -> E(t)' [[Q, 0], [0, R]] E(t)`` with ``E(t) = expm([[A, B], [0, 0]] t)``."""
    F = np.zeros((3, 3))
    F[:2, :2], F[:2, 2:] = A, B
    W = scipy.linalg.block_diag(Q, R)

    def integrand(t):
        E = scipy.linalg.expm(F * t)
        return E.T @ W @ E

    return integrand


# --- ZOH plant and discrete cost -------------------------------------------------------------


@pytest.mark.parametrize("rate", RATES_HZ)
def test_zoh_matrices_equal_python_control_c2d_at_every_grid_point(sweeps, zoh, rate):
    s = sweeps[rate, "lqrd", False, "closed-form"]
    for j, ref in enumerate(zoh[rate]):
        np.testing.assert_allclose(s.Ad[j], ref.A, rtol=1e-12, atol=0)
        np.testing.assert_allclose(s.Bd[j], ref.B, rtol=1e-12, atol=0)


@pytest.mark.parametrize("rate", [20.0, 200.0, 1000.0])
@pytest.mark.parametrize("k", [30.0, 120.0, 300.0])
def test_discrete_cost_equals_quadrature_of_the_continuous_cost(paper_config, rate, k):
    act, weights = paper_config.actuator, paper_config.lqr
    s = discrete_lqr_sweep(act, weights, [k], Ts=1.0 / rate)
    plant = linear_plant(act, k)
    f = _van_loan_integrand(plant.A, plant.B, weights.Q_matrix, np.array([[weights.R]]))
    W, _ = quad_vec(f, 0.0, 1.0 / rate, epsabs=0.0, epsrel=1e-13)
    np.testing.assert_allclose(s.Qd[0], W[:2, :2], rtol=1e-10, atol=0)
    np.testing.assert_allclose(s.Nd[0], W[:2, 2:], rtol=1e-10, atol=0)
    np.testing.assert_allclose(s.Rd[0], W[2:, 2:], rtol=1e-10, atol=0)


def test_discrete_cost_also_equals_matlab_lqrd_van_loan_with_scipy_expm(paper_config):
    act, weights = paper_config.actuator, paper_config.lqr
    Ts, k = 1.0 / 200.0, 200.0
    s = discrete_lqr_sweep(act, weights, [k], Ts=Ts)
    plant = linear_plant(act, k)
    F = np.zeros((3, 3))
    F[:2, :2], F[:2, 2:] = plant.A, plant.B
    M = np.block([[-F.T, scipy.linalg.block_diag(weights.Q_matrix, weights.R)], [0 * F, F]])
    phi = scipy.linalg.expm(M * Ts)
    W = phi[3:, 3:].T @ phi[:3, 3:]  # lqrd: phi22' phi12
    np.testing.assert_allclose(s.Qd[0], W[:2, :2], rtol=1e-11)
    np.testing.assert_allclose(s.Nd[0], W[:2, 2:], rtol=1e-11)
    np.testing.assert_allclose(s.Rd[0], W[2:, 2:], rtol=1e-11)


def test_discrete_cost_tends_to_the_continuous_weights_times_Ts(paper_config):
    act, weights = paper_config.actuator, paper_config.lqr
    W = scipy.linalg.block_diag(weights.Q_matrix, weights.R)
    scale = np.sqrt(np.outer(np.diag(W), np.diag(W)))  # entries compared to sqrt(W_ii W_jj)
    deviation = []
    for Ts in (1e-4, 1e-5):
        s = discrete_lqr_sweep(act, weights, [30.0, 300.0], Ts=Ts)
        Wd = np.block([[s.Qd, s.Nd], [np.swapaxes(s.Nd, 1, 2), s.Rd]])
        deviation.append(np.max(np.abs(Wd / Ts - W) / scale))
    assert deviation[1] < 1e-3
    # first order: Qd = Q Ts + (A'Q + QA) Ts^2/2 + ..., e.g. Qd22 = Q22 Ts (1 - c Ts) + ...
    assert 0.05 < deviation[1] / deviation[0] < 0.2


def test_dlqr_method_uses_the_continuous_weights_unchanged(sweeps, paper_config):
    s = sweeps[200.0, "dlqr", False, "closed-form"]
    np.testing.assert_allclose(
        s.Qd, np.broadcast_to(paper_config.lqr.Q_matrix, s.Qd.shape), rtol=1e-15
    )
    np.testing.assert_allclose(s.Rd, paper_config.lqr.R, rtol=1e-15)
    assert np.all(s.Nd == 0)


# --- gains against python-control dlqr ------------------------------------------------------


@pytest.mark.parametrize("engine", ["closed-form", "sda"])
@pytest.mark.parametrize("delay", [False, True])
@pytest.mark.parametrize("rate", RATES_HZ)
def test_lqrd_gains_equal_python_control_dlqr_on_the_same_weights(sweeps, zoh, rate, delay, engine):
    s = sweeps[rate, "lqrd", delay, engine]
    for j in _points(engine):
        Ad, Bd = zoh[rate][j].A, zoh[rate][j].B
        if delay:  # cost of a sample: [x; u_prev]' W [x; u_prev], none on the new command
            A, B = _augmented(Ad, Bd)
            W = np.block([[s.Qd[j], s.Nd[j]], [s.Nd[j].T, s.Rd[j]]])
            K, P, E = ct.dlqr(A, B, W, np.zeros((1, 1)))
        else:
            K, P, E = ct.dlqr(Ad, Bd, s.Qd[j], s.Rd[j], s.Nd[j])
        np.testing.assert_allclose(s.K[j], K, rtol=1e-9, atol=0)
        np.testing.assert_allclose(s.P[j], P, rtol=1e-9, atol=1e-9 * np.abs(P).max())
        np.testing.assert_allclose(np.sort_complex(s.poles[j]), np.sort_complex(E), atol=1e-9)


@pytest.mark.parametrize("engine", ["closed-form", "sda"])
@pytest.mark.parametrize("delay", [False, True])
@pytest.mark.parametrize("rate", RATES_HZ)
def test_dlqr_method_equals_python_control_dlqr_on_Q_and_R(
    sweeps, paper_config, rate, delay, engine
):
    s = sweeps[rate, "dlqr", delay, engine]
    Q, R = paper_config.lqr.Q_matrix, paper_config.lqr.R
    for j, k in enumerate(s.k):
        zoh = ct.c2d(linear_plant(paper_config.actuator, float(k)), 1.0 / rate, "zoh")
        if delay:
            A, B = _augmented(zoh.A, zoh.B)
            K, _, _ = ct.dlqr(A, B, scipy.linalg.block_diag(Q, 0.0), R)
        else:
            K, _, _ = ct.dlqr(zoh.A, zoh.B, Q, R)
        np.testing.assert_allclose(s.K[j], K, rtol=1e-9, atol=0)


def test_the_two_riccati_engines_agree_and_certify_their_solutions(sweeps):
    for (rate, method, delay, engine), s in sweeps.items():
        if engine == "sda":
            ref = sweeps[rate, method, delay, "closed-form"]
            np.testing.assert_allclose(s.K, ref.K, rtol=1e-12)
            assert 5 <= s.iterations <= 20
        else:
            assert s.iterations == 0  # the closed form needed no fallback
        assert s.riccati_residual.max() < 1e-13


# --- the design as Ts -> 0, and what sampling changes ---------------------------------------


@pytest.mark.parametrize("method", ["lqrd", "dlqr"])
def test_gains_tend_to_the_continuous_lqr_at_first_order_in_Ts(paper_config, method):
    cont = lqr_sweep(paper_config)
    errors = []
    for rate in (10_000.0, 20_000.0, 40_000.0):
        s = discrete_lqr_sweep_from(paper_config, Ts=1.0 / rate, method=method)
        errors.append(max(np.max(np.abs(s.N1d / cont.N1 - 1)), np.max(np.abs(s.N2d / cont.N2 - 1))))
    assert errors[1] < 0.01  # 0.69 % at 20 kHz
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    # observed order 0.99-1.00: the hold acts like a delay of Ts/2
    np.testing.assert_allclose(orders, 1.0, atol=0.05)


def test_N1d_varies_with_stiffness_at_200_Hz_while_the_continuous_N1_does_not(sweeps, paper_sweep):
    s = sweeps[200.0, "lqrd", False, "closed-form"]
    assert np.ptp(paper_sweep.N1) < 1e-12 * paper_sweep.N1[0]
    assert np.all(np.diff(s.N1d) < 0)  # falls with k: 3.43 -> 2.09 A/Nm
    assert np.ptp(s.N1d) > 0.3 * s.N1d.mean()
    g_m, n = s.actuator.g_m, s.actuator.n
    np.testing.assert_allclose(s.N_FFd, s.N1d + 1 / (g_m * n), rtol=1e-14)  # eq 9 with N1d


# --- the closed loop -------------------------------------------------------------------------


def _simulate_step(s: DiscreteLQRSweep, j: int, n_steps: int) -> np.ndarray:
    """tau_j of the discrete loop ``z+ = A_z z + B_z u``, ``u = N_FFd tau_ref - K z``, tau_ref = 1,
    built from python-control's c2d (independent of the sweep's own matrices)."""
    zoh = ct.c2d(linear_plant(s.actuator, float(s.k[j])), s.Ts, "zoh")
    A, B = _augmented(zoh.A, zoh.B) if s.delay else (zoh.A, zoh.B)
    z, K = np.zeros(A.shape[0]), s.K[j, 0]
    tau = np.empty(n_steps)
    for i in range(n_steps):
        tau[i] = z[0]
        z = A @ z + B[:, 0] * (s.N_FFd[j] - K @ z)
    return tau


@pytest.mark.parametrize("delay", [False, True])
@pytest.mark.parametrize("method", ["lqrd", "dlqr"])
def test_feedforward_gives_unit_dc_gain_in_a_simulation_of_the_discrete_loop(sweeps, method, delay):
    s = sweeps[200.0, method, delay, "closed-form"]
    for j in (0, 49, 99):
        tau = _simulate_step(s, j, 400)
        assert tau[0] == 0.0
        assert tau[1] < 0.9  # a real transient ...
        assert tau[-1] == pytest.approx(1.0, abs=1e-9)  # ... that settles at the reference
    # and the textbook DC formula N_FF = 1 / (C (I - A_cl)^-1 B_z) agrees
    Acl, Bz = s.A_cl, s.B_z
    dc = np.linalg.solve(np.eye(Acl.shape[1])[None] - Acl, Bz)[:, 0, 0]
    np.testing.assert_allclose(s.N_FFd, 1.0 / dc, rtol=1e-10)


def test_delay_keeps_the_undelayed_poles_and_adds_one_at_zero(sweeps):
    for rate in RATES_HZ:
        plain = sweeps[rate, "lqrd", False, "closed-form"]
        delayed = sweeps[rate, "lqrd", True, "sda"]  # solved on the 3-state model directly
        assert delayed.poles.shape == (plain.k.size, 3)
        order = np.argsort(np.abs(delayed.poles), axis=1)
        assert np.all(np.abs(np.take_along_axis(delayed.poles, order[:, :1], 1)) < 1e-7)
        rest = np.sort_complex(np.take_along_axis(delayed.poles, order[:, 1:], 1))
        np.testing.assert_allclose(rest, np.sort_complex(plain.poles), atol=1e-9)
        np.testing.assert_allclose(delayed.N_FFd, plain.N_FFd, rtol=1e-10)


def test_closed_loop_is_stable_on_the_grid_at_every_rate(sweeps):
    for s in sweeps.values():
        assert np.all(np.abs(s.poles) < 1.0)
        assert s.poles.shape == (s.k.size, 3 if s.delay else 2)


def test_jury_test_matches_eigenvalues_for_random_matrices():
    rng = np.random.default_rng(7)
    for n in (2, 3):
        X = rng.normal(scale=0.7, size=(n, n, 4000))
        radius = np.abs(np.linalg.eigvals(np.moveaxis(X, -1, 0))).max(axis=1)
        clear = np.abs(radius - 1.0) > 1e-6
        np.testing.assert_array_equal(schur_stable(X, 0.0)[clear], (radius < 1.0)[clear])


# --- schedule fits of the discrete gains -------------------------------------------------------


@pytest.mark.parametrize("form", GAIN_FORMS)
@pytest.mark.parametrize("gain", ["N1d", "N2d"])
def test_schedule_fits_of_discrete_gains_report_their_worst_error_honestly(
    sweeps, paper_config, gain, form
):
    s = sweeps[200.0, "lqrd", False, "closed-form"]
    fit = fit_discrete_gain(s, gain, form, lut_points=paper_config.schedule.lut_points)
    assert fit.checked == "dense"
    k_dense = np.linspace(s.k[0], s.k[-1], 7919)  # not the fit's own check grid
    exact = getattr(discrete_lqr_sweep(s.actuator, s.lqr, k_dense, Ts=s.Ts), gain)
    true_worst = np.max(np.abs(fit(k_dense) / exact - 1.0))
    assert true_worst == pytest.approx(fit.max_rel_error, rel=0.05)
    # 200 Hz: N1d power 3.5 %, rational 0.40 %, rational2 0.006 %, lut 0.011 %;
    # N2d power 0.19 %, rational 1.5 %, rational2 0.043 %, lut 0.17 %
    assert fit.max_rel_error < 0.05
    assert fit.to_dict()["max_rel_error"] == fit.max_rel_error


def test_fit_gain_reproduces_the_continuous_N2_fits(paper_sweep):
    for form in ("power", "rational", "rational2", "lut"):
        old = fit_schedule(paper_sweep, form)
        new = fit_gain(
            paper_sweep.k,
            paper_sweep.N2,
            form,
            reference=lambda k: exact_N2(paper_sweep, k),
            name="N2",
        )
        assert new.params == pytest.approx(old.params, rel=1e-9)
        assert new.max_rel_error == pytest.approx(old.max_rel_error, rel=1e-9)
        np.testing.assert_allclose(new.lut_values, old.lut_N2, rtol=1e-15)


def test_fit_gain_without_reference_says_it_checked_the_given_points_only(sweeps):
    s = sweeps[200.0, "lqrd", False, "closed-form"]
    coarse = slice(None, None, 11)  # 10 points
    fit = fit_gain(s.k[coarse], s.N2d[coarse], "lut", lut_points=10, name="N2d")
    assert (fit.checked, fit.n_checked) == ("points", 10)
    assert fit.max_rel_error < 1e-12  # the table sits on the points ...
    assert np.max(np.abs(fit(s.k) / s.N2d - 1)) > 1e-3  # ... and is off between them


def test_fit_gain_handles_a_negative_gain_and_rejects_a_sign_change(sweeps):
    s = sweeps[200.0, "lqrd", False, "closed-form"]
    pos = fit_gain(s.k, s.N2d, "rational")
    neg = fit_gain(s.k, -s.N2d, "rational")
    np.testing.assert_allclose(neg(s.k), -pos(s.k), rtol=1e-9)
    assert neg.max_rel_error == pytest.approx(pos.max_rel_error, rel=1e-6)
    with pytest.raises(ConfigError, match=r"values.*one sign"):
        fit_gain(s.k, s.N2d - s.N2d.mean(), "power")
    with pytest.raises(ConfigError, match=r"values.*differ from reference"):
        fit_gain(s.k, s.N2d, "power", reference=lambda k: 2.0 * np.interp(k, s.k, s.N2d))
    with pytest.raises(ConfigError, match="form"):
        fit_gain(s.k, s.N2d, "exact")


# --- provenance and output ---------------------------------------------------------------


def test_result_carries_its_provenance_and_serialises(sweeps, paper_config):
    s = sweeps[200.0, "lqrd", True, "closed-form"]
    assert (s.Ts, s.rate_hz, s.method, s.delay, s.engine) == (
        0.005,
        200.0,
        "lqrd",
        True,
        "closed-form",
    )
    assert s.actuator == paper_config.actuator
    assert s.lqr == paper_config.lqr
    assert s.K.shape == (100, 1, 3)
    assert s.P.shape == (100, 3, 3)
    d = json.loads(json.dumps(s.to_dict()))
    assert d["N1d"] == pytest.approx(s.N1d.tolist())
    assert len(d["poles_real"]) == 100
    fig = s.plot(continuous=lqr_sweep(paper_config))
    assert len(fig.axes) == 3
    assert all(ax.get_ylabel() for ax in fig.axes)


# --- bad input -----------------------------------------------------------------------------


@pytest.mark.parametrize("Ts", [0.0, -1e-3, math.nan, math.inf, "5 ms", True, None])
def test_bad_period_is_a_config_error_naming_Ts_and_its_range(paper_config, Ts):
    with pytest.raises(ConfigError, match=r"^argument: Ts: .*\(allowed: 0 < Ts < 0\.07116 s\)$"):
        discrete_lqr_sweep_from(paper_config, Ts=Ts)


def test_period_at_or_beyond_the_first_pathological_one_is_rejected(paper_config):
    T_path = pathological_period(paper_config.actuator, 300.0)
    assert T_path == pytest.approx(
        math.pi / math.sqrt(300 / (8.32e-5 * 43**2) - (1.5e-4 / 8.32e-5) ** 2 / 4)
    )
    discrete_lqr_sweep_from(paper_config, Ts=0.99 * T_path)  # just below: fine
    with pytest.raises(ConfigError, match=r"Ts: .*pathological sampling period") as info:
        discrete_lqr_sweep_from(paper_config, Ts=T_path)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"method": "c2d"}, "method"),
        ({"delay": "yes"}, "delay"),
        ({"engine": "qz"}, "engine"),
        ({"max_iter": 0}, "max_iter"),
        ({"k": [30.0, 20.0]}, "k"),
    ],
)
def test_bad_options_are_config_errors_naming_the_argument(paper_config, kwargs, field):
    with pytest.raises(ConfigError, match=rf"argument: {field}: .*\(allowed: "):
        discrete_lqr_sweep_from(paper_config, Ts=0.005, **kwargs)


def test_a_riccati_iteration_that_does_not_converge_is_a_design_error(paper_config):
    with pytest.raises(
        DesignError, match=r"Ts = 0\.005 s .* k = 30 Nm/rad: .*max_iter = 2"
    ) as info:
        discrete_lqr_sweep_from(paper_config, Ts=0.005, engine="sda", max_iter=2)
    assert "allowed: 0 < Ts < 0.07116 s" in str(info.value)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("engine", ["closed-form", "sda"])
def test_no_stabilising_solution_is_detected_even_past_the_period_guard(monkeypatch, engine):
    # an undamped motor sampled at pi/omega of one grid point: ZOH leaves its oscillation at
    # z = -1 unreachable, and no feedback can move it off the unit circle
    act = ActuatorParams(R_m=0.0)
    k = np.linspace(30.0, 300.0, 100)
    Ts = math.pi / math.sqrt(k[50] / (act.I_m * act.n**2))
    monkeypatch.setattr(discrete_module, "pathological_period", lambda *a, **kw: math.inf)
    with pytest.raises(DesignError, match=r"k = 166\.36.* no stabilising solution"):
        discrete_lqr_sweep(act, LQRParams(), k, Ts=Ts, engine=engine)


def test_riccati_solvers_flag_an_unstabilisable_pair_instead_of_returning_numbers():
    # mode z = -1 neither reachable nor weighted, batch of one, batch-last layout
    A = np.array([[-1.0, 0.0], [0.0, 0.5]])[:, :, None]
    B = np.array([[0.0], [1.0]])[:, :, None]
    Q = np.diag([0.0, 1.0])[:, :, None]
    R, N = np.array([1.0]), np.zeros((2, 1, 1))
    sda = dare_sda(A, B, Q, R, N, max_iter=64)
    K = sda["K"]
    assert not schur_stable(A - np.einsum("ijn,jkn->ikn", B, K))[0]
    cf = dare_closed_form(A - np.eye(2)[:, :, None], B[:, 0], Q, R, N[:, 0])
    assert not (cf["stable"][0] and cf["newton"][0] < 1e-11)


# --- beyond the paper's actuator -------------------------------------------------------------


def log_uniform(lo, hi):
    return st.floats(np.log10(lo), np.log10(hi)).map(lambda e: 10.0**e)


def _lqrd_weights(A, B, Q, R, Ts):
    """The cost of one sample by quadrature (the reference, not the engine). MATLAB's own
    ``expm([[-F', W], [0, F]] Ts)`` is no reference here: for a stiff plant ``expm(-F' Ts)``
    overflows the digits (1e136 at ``|lambda| Ts = 313``)."""
    W, _ = quad_vec(_van_loan_integrand(A, B, Q, np.array([[R]])), 0.0, Ts, epsrel=1e-13, epsabs=0)
    return 0.5 * (W + W.T)


# The design space of geared SEAs (as in test_lqr), a cross weight q12, both inputs and methods,
# with and without delay, at periods from 1e-3 to 0.9 of the first pathological one.
@pytest.mark.slow
@settings(max_examples=40, deadline=None)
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
    Ts_frac=log_uniform(1e-3, 0.9),
    input=st.sampled_from(["current", "torque"]),
    method=st.sampled_from(["lqrd", "dlqr"]),
    delay=st.booleans(),
)
# corners random runs found: a plant decayed to 1e-16 within one sample (its gains are rounding),
# and a sample period 1e-3 of the pathological one (lqrd: engine and reference 2e-9 apart)
@example(I_m=1e-5, R_m=0.01, g_m=0.1, n=10.0, k=100.0, q1=1.0, q2=1e-3, R=1.0, q12_frac=0.0,
         Ts_frac=10.0**-0.5, input="current", method="dlqr", delay=False)  # fmt: skip
@example(I_m=1e-4, R_m=1e-4, g_m=0.01, n=10.0, k=1000.0, q1=1.0, q2=1e-3, R=1.0, q12_frac=0.0,
         Ts_frac=1e-3, input="current", method="lqrd", delay=False)  # fmt: skip
def test_gains_equal_python_control_dlqr_for_random_actuators_and_weights(
    I_m, R_m, g_m, n, k, q1, q2, R, q12_frac, Ts_frac, input, method, delay
):
    act = ActuatorParams(I_m=I_m, R_m=R_m, g_m=g_m, n=n, input=input)
    q12 = q12_frac * math.sqrt(q1 * q2)
    weights = LQRParams(Q=[[q1, q12], [q12, q2]], R=R)
    Ts = Ts_frac * min(pathological_period(act, k), 1.0)
    s = discrete_lqr_sweep(act, weights, [k], Ts=Ts, method=method, delay=delay)
    plant = linear_plant(act, k)
    zoh = ct.c2d(plant, Ts, "zoh")
    # expm's error is absolute on the scale of one sample's decay (an entry that has decayed to
    # 1e-14 is known to ~1e-16 absolute only), so the floor is absolute, not the result's size
    np.testing.assert_allclose(s.Ad[0], zoh.A, rtol=1e-10,
                               atol=1e-13 * max(1.0, np.abs(zoh.A).max()))  # fmt: skip
    if method == "lqrd":
        W_ref = _lqrd_weights(plant.A, plant.B, weights.Q_matrix, R, Ts)
    else:
        W_ref = scipy.linalg.block_diag(weights.Q_matrix, R)
    if delay:
        A, B = _augmented(zoh.A, zoh.B)
        if method == "lqrd":
            K, _, _ = ct.dlqr(A, B, W_ref, np.zeros((1, 1)))
        else:
            K, _, _ = ct.dlqr(A, B, scipy.linalg.block_diag(weights.Q_matrix, 0.0), R)
    else:
        K, _, _ = ct.dlqr(zoh.A, zoh.B, W_ref[:2, :2], W_ref[2:, 2:], W_ref[:2, 2:])
    # K acts on the loop as Ad - Bd K: Ad's floor above, carried through Bd, is K's. (A plant
    # that decays to 1e-16 within a sample has K at rounding level, 2.2e-16 against 1.9e-16.)
    floor = 1e-13 * max(1.0, np.abs(zoh.A).max()) / np.abs(zoh.B).max()
    # rtol 1e-8: at Ts 1e-3 of the pathological period python-control's dlqr itself moves by
    # 3e-9 when its weights change by 3e-16 (quadrature against Van Loan's expm), the engine
    # lying between the two; the reference holds a few 1e-9, not 1e-9
    np.testing.assert_allclose(s.K[0], K, rtol=1e-8, atol=max(1e-10 * np.abs(K).max(), floor))
    assert s.riccati_residual[0] < 1e-12


# --- the exported schedule (DiscreteScheduleDesign) ------------------------------------------


@pytest.mark.parametrize("delay", [False, True])
def test_schedule_design_fits_every_gain_with_every_law_and_reports_them(paper_config, delay):
    from nsea_control.design import GAIN_FORMS, discrete_schedule_design

    d = discrete_schedule_design(paper_config, Ts=1 / 200, delay=delay, form="rational2")
    gains = ("N1d", "N2d", "N_ud") if delay else ("N1d", "N2d")
    assert d.gains == gains
    assert d.form == "rational2"
    assert set(d.laws) == set(gains)
    for g in gains:
        assert set(d.laws[g]) == set(GAIN_FORMS)
        assert d.fits[g] is d.laws[g]["rational2"]
        assert d.fits[g].checked == "dense"
        assert d.fits[g].max_rel_error < 1e-3
    # eq 9 with the discrete gains, formed from the laws
    s = d.sweep
    np.testing.assert_allclose(s.N_FFd, s.N1d + (1 + (s.N_ud if delay else 0)) * d.N_FF_offset,
                               rtol=1e-13)  # fmt: skip
    assert d.N_FF_offset == pytest.approx(1 / (5.25e-2 * 43), rel=1e-15)
    np.testing.assert_allclose(d.N_FFd_fit(s.k), s.N_FFd, rtol=2e-3)
    summary = json.loads(json.dumps(d.to_dict()))
    assert summary["rate_hz"] == 200.0
    assert summary["Ts_s"] == 0.005
    assert (summary["method"], summary["delay"]) == ("lqrd", delay)
    assert summary["delay_samples"] == int(delay)
    assert summary["gains"] == list(gains)
    assert set(summary["fit"]) == set(gains)
    assert set(summary["fit_errors"]["N1d"]) == set(GAIN_FORMS)
    assert summary["fit"]["N2d"]["max_rel_error"] == d.fits["N2d"].max_rel_error
    assert 0 < summary["max_pole_radius"] < 1
    assert summary["profile_coverage"] is None
    fig = d.plot(continuous=lqr_sweep(paper_config))
    assert len(fig.axes) == len(gains) + 1  # one panel per gain and the laws' errors
    assert all(ax.get_ylabel() for ax in fig.axes)


def test_schedule_design_refuses_the_exact_form_and_takes_the_config_form(paper_config):
    from nsea_control import Config
    from nsea_control.design import discrete_schedule_design

    with pytest.raises(ConfigError, match=r"argument: form: 'exact' has no discrete counterpart"):
        discrete_schedule_design(paper_config, Ts=1 / 200, form="exact")
    assert discrete_schedule_design(Config(), Ts=1 / 200).form == "power"  # [schedule] fit


def test_a_riccati_failure_names_Ts_as_a_field_error(paper_config):
    from nsea_control.exceptions import DesignFieldError

    with pytest.raises(DesignFieldError) as info:
        discrete_lqr_sweep_from(paper_config, Ts=0.005, engine="sda", max_iter=2)
    assert (info.value.key, info.value.source) == ("Ts", "argument")
