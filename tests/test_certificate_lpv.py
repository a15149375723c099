"""The closed-loop families of issue 12: the paper's loop as an exact quasi-LPV system in
(tau, v), continuous and sampled, against independent constructions (python-control's eq 8,
its ZOH, the non-linear eq 7 integrated by scipy)."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

from nsea_control import ConfigError
from nsea_control.analysis import (
    LPVFamily,
    loop_stable,
    n2_law,
    paper_family,
)
from nsea_control.analysis._numerics import spectral_norm
from nsea_control.analysis.lpv import _expm_batch
from nsea_control.build import actuator_model, controllers_from_config, scheduled_controller
from nsea_control.plant import linear_plant
from nsea_control.studies import families_from_config

K_TEST = np.array([30.0, 47.3, 101.0, 188.8, 250.0, 300.0])
LQR = ("gs-exact", "gs-fit", "gs-lut", "low", "high")
"""The paper's LQR laws (PID+FF, DOB and gs_d have their own tests, test_certificate_laws)."""


@pytest.fixture(scope="module")
def families(paper_config):
    return {f.name: f for f in families_from_config(paper_config, LQR)}


@pytest.fixture(scope="module")
def controllers(paper_config):
    from nsea_control.studies.certify import _controllers

    return _controllers(paper_config, list(LQR))


def _eq8_closed_loop(actuator, k, N1, N2) -> np.ndarray:
    sys = linear_plant(actuator, float(k))
    return ct.ss(sys.A - sys.B @ np.array([[N1, N2]]), sys.B, sys.C, sys.D).poles()


@pytest.mark.parametrize("name", LQR)
def test_continuous_family_has_the_poles_of_eq8_closed_loop(paper_config, families, controllers,
                                                            name):  # fmt: skip
    fam, ctrl = families[f"{name}/continuous"], controllers[name]
    A = fam.A(K_TEST)
    for k, Ak in zip(K_TEST, A, strict=True):
        ours = np.sort_complex(np.linalg.eigvals(Ak))
        ref = np.sort_complex(_eq8_closed_loop(paper_config.actuator, k, ctrl.N1, ctrl.N2(k)))
        np.testing.assert_allclose(ours, ref, rtol=1e-10, atol=1e-9)


def test_n2_laws_match_the_controllers(controllers):
    k = np.linspace(30.0, 300.0, 997)
    for name, ctrl in controllers.items():
        law = n2_law(ctrl)
        np.testing.assert_allclose(law.value(k), ctrl.N2(k), rtol=1e-12, err_msg=name)
        h = 1e-4
        fd = (law.value(k + h) - law.value(k - h)) / (2 * h)
        smooth = np.ones_like(k, dtype=bool)
        if law.knots is not None:  # the table's slope jumps at its knots
            smooth = np.min(np.abs(k[:, None] - ctrl.schedule.lut_k[None, :]), axis=1) > 2 * h
        np.testing.assert_allclose(law.slope(k)[smooth], fd[smooth], rtol=1e-6, atol=1e-12)


@pytest.mark.parametrize("mode", ["continuous", "200 Hz"])
def test_analytic_derivative_matches_finite_differences(families, mode):
    k = np.array([31.0, 77.7, 150.2, 299.0])
    for name in ("gs-exact", "gs-fit", "low"):
        fam = families[f"{name}/{mode}"]
        h = 1e-5 * k
        fd = (fam.A(k + h) - fam.A(k - h)) / (2 * h[:, None, None])
        np.testing.assert_allclose(fam.dA(k), fd, rtol=1e-6, atol=1e-9 * np.abs(fd).max())


@pytest.mark.parametrize("name", ["gs-exact/continuous", "gs-lut/continuous", "gs-lut/200 Hz",
                                  "high/200 Hz", "gs-fit/continuous"])  # fmt: skip
def test_derivative_bound_holds_inside_every_cell(families, name):
    fam = families[name]
    edges = np.linspace(fam.k_min, fam.k_max, 28)
    bound = fam.dA_bound(edges[:-1], edges[1:])
    t = np.linspace(0.0, 1.0, 41)
    inside = edges[:-1, None] + t[None, :] * np.diff(edges)[:, None]
    d = np.abs(fam.dA(inside.ravel())).reshape(*inside.shape, fam.n, fam.n)
    assert np.all(d <= bound[:, None] * (1 + 1e-12) + 1e-15)


def test_the_loop_is_an_exact_quasi_lpv_system_of_eq7(paper_config, families):
    """Integrate eq 7 (theta, omega) under the continuous GS law and the LPV model
    x' = A(k(alpha)) x on (tau - r, v) from the same state: identical trajectories, while k
    sweeps most of the range within milliseconds (k changes fast, nothing is linearised)."""
    act = paper_config.actuator
    ctrl = controllers_from_config(paper_config, ["gs"], sampled=False)["gs"]
    prof, fam, r = ctrl.profile, families["gs-exact/continuous"], 10.0

    def eq7(t, x):  # written out here, independent of the model core
        alpha, v = x[0] / act.n, x[1] / act.n
        k = float(prof.k(alpha, extrapolate=True))
        tau = float(prof.tau(alpha, extrapolate=True))
        i = ctrl.N_FF * r - ctrl.N1 * tau - float(ctrl.N2(k)) * k * v
        return [x[1], (act.g_m * i - act.R_m * x[1] - tau / act.n) / act.I_m]

    def lpv(t, x):
        k = prof.k(prof.alpha_of_tau(x[0] + r, extrapolate=True), extrapolate=True)
        return fam.A(np.atleast_1d(k))[0] @ x

    alpha0, v0 = float(prof.alpha_of_tau(1.0)), 0.3
    t = np.linspace(0.0, 0.08, 161)
    a = solve_ivp(eq7, (0, t[-1]), [act.n * alpha0, act.n * v0], t_eval=t, rtol=1e-11,
                  atol=1e-12, method="DOP853")  # fmt: skip
    b = solve_ivp(lpv, (0, t[-1]), [1.0 - r, v0], t_eval=t, rtol=1e-11, atol=1e-12,
                  method="DOP853")  # fmt: skip
    tau_a = prof.tau(a.y[0] / act.n) - r
    np.testing.assert_allclose(b.y[0], tau_a, atol=1e-7 * r)
    np.testing.assert_allclose(b.y[1], a.y[1] / act.n, atol=1e-7 * np.abs(b.y[1]).max())
    k_seen = prof.k(a.y[0] / act.n)
    assert k_seen.min() < 40
    assert k_seen.max() > 200


def _sampled_reference(actuator, k, N1, N2, Ts, f_c, delay):
    """The 4-state (5 with delay) sampled loop from python-control's ZOH of
    eq 8 in (tau, tau_dot), built independently of the family."""
    sysd = ct.c2d(linear_plant(actuator, float(k)), Ts, "zoh")
    f = math.exp(-2 * math.pi * f_c * Ts)
    n = 4 + delay
    d_row = np.zeros(n)
    d_row[[0, 2, 3]] = (1 - f) / Ts, -(1 - f) / Ts, f
    i_row = -N1 * np.eye(n)[0] - N2 * d_row
    M = np.zeros((n, n))
    M[:2, :2] = sysd.A
    if delay:
        M[:2, 4:5] = sysd.B
        M[4] = i_row
    else:
        M[:2] += sysd.B @ i_row[None, :]
    M[2, 0] = 1.0
    M[3] = d_row
    return M


@pytest.mark.parametrize("delay", [0, 1])
def test_sampled_family_matches_python_control_zoh(paper_config, controllers, delay):
    fams = families_from_config(
        paper_config, ["gs-exact", "high"], continuous=False, delay_samples=delay
    )
    for fam in fams:
        ctrl = controllers[fam.info["controller"]]
        for k, Ad in zip(K_TEST, fam.A(K_TEST), strict=True):
            ref = _sampled_reference(paper_config.actuator, k, ctrl.N1, float(ctrl.N2(k)),
                                     fam.Ts, paper_config.controller.derivative_filter_hz,
                                     delay)  # fmt: skip
            np.testing.assert_allclose(
                np.sort(np.abs(np.linalg.eigvals(Ad))),
                np.sort(np.abs(np.linalg.eigvals(ref))),
                rtol=1e-9,
                atol=1e-12,
            )


@pytest.mark.parametrize("rate_hz", [200.0, 20.0])
def test_sampled_family_agrees_with_the_model_cores_sampled_loop(paper_config, rate_hz):
    """Frozen-k stability of the family equals that of the model core's ZOH loop (the loop
    python-control builds from the model's linearisation and the sampled controller)."""
    cfg = paper_config
    gs = scheduled_controller(cfg, sampled=True).with_options(rate_hz=rate_hz)
    fam = paper_family(cfg.actuator, gs, k_min=30.0, k_max=300.0, sampled=True)
    model = actuator_model(cfg, spring=gs.profile)
    verdicts = []
    for tau in (0.5, 4.0, 8.0, 11.0, 11.6, 11.9, 12.3):
        k = float(gs.profile.k_of_tau(tau))
        rho = np.abs(np.linalg.eigvals(fam.A(np.array([k]))[0])).max()
        verdicts.append(rho < 1.0)
        assert (rho < 1.0) == loop_stable(model, gs, tau), tau
    if rate_hz == 20.0:
        assert not all(verdicts)  # the slow rate loses stability somewhere: the test can fail


def test_a_sampled_family_of_a_continuous_controller_needs_a_rate(paper_config):
    gs = scheduled_controller(paper_config, sampled=False)
    with pytest.raises(ConfigError, match="rate_hz"):
        paper_family(paper_config.actuator, gs, k_min=30.0, k_max=300.0, sampled=True)


def test_batched_expm_matches_scipy():
    rng = np.random.default_rng(3)
    X = rng.normal(size=(60, 6, 6)) * rng.choice([0.01, 0.3, 1.0, 3.0], size=60)[:, None, None]
    ref = scipy.linalg.expm(X)
    err = np.abs(_expm_batch(X) - ref).max(axis=(1, 2)) / np.abs(ref).max(axis=(1, 2))
    assert err.max() < 1e-12


@pytest.mark.parametrize("shape", [(40, 5, 5), (40, 2, 6), (40, 6, 3)])
def test_spectral_norm_is_the_largest_singular_value_at_any_scale(shape):
    rng = np.random.default_rng(4)
    M = rng.normal(size=shape) * 10.0 ** rng.uniform(-250, 250, size=(shape[0], 1, 1))
    M[0] = 0.0
    M[1] = 1e300 * rng.uniform(0.5, 1.0, size=shape[1:])  # its Gram matrix overflows unscaled
    ref = np.linalg.norm(M, ord=2, axis=(-2, -1))
    np.testing.assert_allclose(spectral_norm(M), ref, rtol=1e-13, atol=0.0)
    assert np.all(spectral_norm(M, exact=False) >= ref * (1 - 1e-13))


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_the_spectral_norm_of_a_matrix_with_a_nonfinite_entry_is_infinite(bad):
    M = np.tile(np.eye(3), (3, 1, 1))
    M[1, 0, 2] = bad
    for exact in (True, False):
        np.testing.assert_array_equal(spectral_norm(M, exact=exact), [1.0, np.inf, 1.0])


def test_a_family_with_nonfinite_matrices_or_bounds_is_refused_naming_them():
    from nsea_control.analysis import frozen_verdict
    from nsea_control.analysis.certificate import certify_at

    def A(k):  # stable on [1, 3], undefined beyond: the finite difference at k_max steps out
        out = np.zeros((k.size, 2, 2))
        out[:, 0, 0], out[:, 0, 1], out[:, 1, 1] = np.where(k > 3.0, np.nan, -1.0), 0.1, -1.0
        return out

    with pytest.raises(ConfigError, match=r"matrices: not finite at k = 3\.0000"):
        frozen_verdict(LPVFamily("edge", A, 1.0, 3.0))
    bounded = LPVFamily(
        "nan bound",
        lambda k: A(np.minimum(k, 3.0)),
        1.0,
        3.0,
        derivative_bound=lambda lo, hi: np.full((lo.size, 2, 2), np.nan),
    )
    with pytest.raises(ConfigError, match="derivative_bound: not finite"):
        certify_at(bounded, 0.01)


def test_family_validates_its_input():
    with pytest.raises(ConfigError, match="k_min"):
        LPVFamily("bad", lambda k: np.zeros((k.size, 2, 2)), 10.0, 5.0)
    with pytest.raises(ConfigError, match="Ts"):
        LPVFamily("bad", lambda k: np.zeros((k.size, 2, 2)), 1.0, 5.0, Ts=-1.0)
    fam = LPVFamily("bad", lambda k: np.zeros((2, 2)), 1.0, 5.0)
    with pytest.raises(ConfigError, match="shape"):
        fam.A(np.array([1.0, 2.0]))
