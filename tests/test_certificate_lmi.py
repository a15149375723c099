"""Rate certificate of issue 12, honest both ways: certified loops do not diverge under the
fastest admissible stiffness variations (V = x'P(k)x decreases along them), a deliberately bad
schedule is not certified and does diverge, the LMIs are re-checked independently, and every
failure is a verdict."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import numpy as np
import pytest
import scipy.linalg

from nsea_control.analysis import (
    UNIFORM,
    LPVFamily,
    _lmi,
    certify_at,
    frozen_verdict,
    rate_certificate,
)
from nsea_control.build import scheduled_controller
from nsea_control.studies import families_from_config

LQR = ("gs-exact", "gs-fit", "gs-lut", "low", "high")
"""The paper's LQR laws."""


@pytest.fixture(scope="module")
def families(paper_config):
    return {f.name: f for f in families_from_config(paper_config, LQR)}


@pytest.fixture(scope="module")
def physical(paper_config):
    from nsea_control.analysis import default_speed_bounds, physical_rate
    from nsea_control.build import profile_from_config

    motor, output, _ = default_speed_bounds(paper_config)
    return physical_rate(profile_from_config(paper_config), 30.0, 300.0,
                         max_motor_speed_rad_s=motor, gear_ratio=paper_config.actuator.n,
                         max_output_speed_rad_s=output)  # fmt: skip


@pytest.fixture(scope="module")
def high_cert(families, physical):
    """Affine P does not reach the actuator's 8e4 Nm/(rad s): quadratic P is tried."""
    return rate_certificate(families["high/continuous"], UNIFORM, target=physical.nu_max)


def _lam_max(M):
    return np.linalg.eigvalsh(0.5 * (M + np.swapaxes(M, -1, -2)))[..., -1]


def _dP(cert, k, h=1e-3):
    return (cert.P(k + h) - cert.P(k - h)) / (2 * h)


def test_gs_loop_has_a_common_lyapunov_matrix_checked_independently(families):
    fam = families["gs-exact/continuous"]
    cert = rate_certificate(fam)
    assert cert.common_p
    assert cert.certified
    assert cert.degree == 0
    assert cert.verdict == "certified for any rate of change of k (common P)"
    assert cert.gap_bound < 0 < cert.P_min_eig_bound
    assert cert.n_fine >= 10 * (cert.n_grid - 1)
    # independent check in the family's own coordinates at random stiffnesses
    k = np.random.default_rng(1).uniform(fam.k_min, fam.k_max, 5000)
    A, P = fam.A(k), cert.P(k)
    assert np.all(_lam_max(np.swapaxes(A, 1, 2) @ P + P @ A) < 0)
    assert np.all(np.linalg.eigvalsh(P)[:, 0] > 0)
    # the re-check sees what the solver promised: margin t on the grid, about -t at its points
    assert cert.recheck_max_eig == pytest.approx(-cert.lmi_margin, rel=0.05)


def test_rate_certificate_checked_independently(families, high_cert):
    fam, cert = families["high/continuous"], high_cert
    nu = cert.rate
    assert 1e4 < nu < 1e5
    assert cert.degree == 2
    assert not cert.common_p
    k = np.random.default_rng(2).uniform(fam.k_min + 1e-3, fam.k_max - 1e-3, 5000)
    A, P, dP = fam.A(k), cert.P(k), _dP(cert, k)
    H = np.swapaxes(A, 1, 2) @ P + P @ A
    assert np.all(_lam_max(H + nu * dP) < 0)
    assert np.all(_lam_max(H - nu * dP) < 0)


def test_bisection_stops_at_the_boundary_not_a_factor_two_short(families, high_cert):
    fam = families["high/continuous"]
    affine = rate_certificate(fam, UNIFORM, degrees=(1,))
    assert affine.degree == 1
    assert affine.rate < high_cert.rate  # quadratic P certifies more than affine
    for cert in (affine, high_cert):
        assert certify_at(fam, cert.rate, degree=cert.degree)["verified"]
        assert not certify_at(fam, 2 * cert.rate, degree=cert.degree)["verified"]
        assert not certify_at(fam, 1.1 * cert.rate, degree=cert.degree)["verified"]
    common = certify_at(fam, 0.0, degree=0)
    assert not common["verified"]
    assert common["reason"].startswith("LMI infeasible")


def _simulate(fam, kdot_law, x0, T, dt):
    """Batch of x' = A(k) x, k' = kdot_law(t, x, k) (k held in the interval), classical RK4
    at step ``dt``; returns times (m,), states (m, B, n) and stiffnesses (m, B)."""

    def rhs(t, x, k):
        kd = np.asarray(kdot_law(t, x, k), dtype=float)
        kd = np.where((k <= fam.k_min) & (kd < 0) | (k >= fam.k_max) & (kd > 0), 0.0, kd)
        return np.einsum("bij,bj->bi", fam.A(k), x), kd

    x = np.array(x0, dtype=float)
    k = np.full(x.shape[0], float(fam.k_min))
    steps = round(T / dt)
    xs, ks = [x], [k]
    for j in range(steps):
        t = j * dt
        a1, b1 = rhs(t, x, k)
        a2, b2 = rhs(t + dt / 2, x + dt / 2 * a1, np.clip(k + dt / 2 * b1, fam.k_min, fam.k_max))
        a3, b3 = rhs(t + dt / 2, x + dt / 2 * a2, np.clip(k + dt / 2 * b2, fam.k_min, fam.k_max))
        a4, b4 = rhs(t + dt, x + dt * a3, np.clip(k + dt * b3, fam.k_min, fam.k_max))
        x = x + dt / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
        k = np.clip(k + dt / 6 * (b1 + 2 * b2 + 2 * b3 + b4), fam.k_min, fam.k_max)
        xs.append(x)
        ks.append(k)
    return np.arange(steps + 1) * dt, np.array(xs), np.array(ks)


def _adversaries(fam, nu):
    """|k_dot| <= nu: fastest triangle sweeps, full-range sinusoids at the fastest admissible
    frequency, at twice the loop's natural frequency and at half speed, and a greedy state
    feedback that drives k towards the stiffness of largest instantaneous growth of |x|^2.
    Returns the batch law ``(t, x (B, n), k (B,)) -> k_dot (B,)`` for 5 laws x 2 states."""
    half = 0.5 * (fam.k_max - fam.k_min)
    wn = np.sqrt(np.abs(np.linalg.det(fam.A(np.array([fam.k_min + half]))[0])))
    omegas = np.array([nu / half, min(2 * wn, nu / half), 0.5 * nu / half])

    def law(t, x, k):
        tri = nu * np.sign(np.sin(np.pi * nu * t / (2 * half)) + 1e-12)
        sines = half * omegas * np.cos(omegas * t)
        dA = fam.dA(k[8:])
        greedy = nu * np.sign(np.einsum("bi,bij,bj->b", x[8:], dA + np.swapaxes(dA, 1, 2),
                                        x[8:]) + 1e-300)  # fmt: skip
        per_law = np.concatenate([[tri], sines])  # 4 time laws, then greedy
        return np.concatenate([np.repeat(per_law, 2), greedy])

    x0 = np.tile([[1.0, 0.0], [0.0, 0.05]], (5, 1))
    return law, x0


def test_certified_loop_does_not_diverge_under_adversarial_rates(families, high_cert):
    fam, cert, nu = families["high/continuous"], high_cert, high_cert.rate
    law, x0 = _adversaries(fam, nu)
    t, x, k = _simulate(fam, law, x0, 0.15, 2e-5)
    kdot = np.diff(k, axis=0) / np.diff(t)[:, None]
    assert np.abs(kdot).max() <= nu * (1 + 1e-9)
    sweep = np.ptp(k, axis=0) / (fam.k_max - fam.k_min)
    assert np.all(sweep[:8] > 0.99)  # the time laws sweep the whole range
    assert np.all(sweep[8:] > 0.5)  # the greedy one goes where |x| grows fastest
    V = np.einsum("tbi,tbij,tbj->tb", x, cert.P(k.ravel()).reshape(*k.shape, 2, 2), x)
    assert np.all(np.diff(V, axis=0) <= 1e-9 * V[:-1])  # V decreases all along, every law
    assert np.all(V[-1] < 0.1 * V[0])


def test_common_p_loop_survives_arbitrary_switching(families):
    """Certified for any rate: switching k between the interval's ends at twice the natural
    frequency (infinitely fast changes) still decreases V at every instant."""
    fam = families["gs-exact/continuous"]
    cert = rate_certificate(fam)
    P = cert.P(np.array([fam.k_min]))[0]
    expm = {k: scipy.linalg.expm(fam.A(np.array([k]))[0] * 1e-4) for k in (fam.k_min, fam.k_max)}
    x = np.array([1.0, 0.0])
    V = [x @ P @ x]
    for j in range(4000):  # 0.4 s, switching every 1.6 ms ~ half a period at 2 w_n
        x = expm[fam.k_min if (j // 16) % 2 else fam.k_max] @ x
        V.append(x @ P @ x)
    assert np.all(np.diff(V) <= 0)
    assert V[-1] < 1e-6 * V[0]


def _bad_family(paper_config, factor):
    """The paper's loop with N2 scaled by ``factor``: every frozen pole stays stable (damping
    ratio a few percent), but the loop is nearly undamped against parametric pumping."""
    act, ctrl = paper_config.actuator, scheduled_controller(paper_config)
    a21, c = 1 / (act.I_m * act.n**2), act.R_m / act.I_m
    beta = act.g_m / (act.I_m * act.n)

    def A(k):
        out = np.zeros((k.size, 2, 2))
        out[:, 0, 1] = k
        out[:, 1, 0] = -(a21 + beta * ctrl.N1)
        out[:, 1, 1] = -(c + factor * beta * k * ctrl.N2(k))
        return out

    return LPVFamily(f"N2 x {factor:g}", A, 30.0, 300.0)


def test_bad_schedule_is_not_certified_and_diverges(paper_config, physical):
    fam = _bad_family(paper_config, 0.1)
    assert frozen_verdict(fam).stable  # every frozen pole is stable ...
    phys = physical
    cert = rate_certificate(fam, UNIFORM, target=phys.nu_max, rel_tol=0.25)
    defl = rate_certificate(fam, phys.shape(), target=phys.max_deflection_rate, rel_tol=0.25)
    assert not cert.certified
    assert not defl.certified
    assert cert.verdict.startswith("not certified at the")
    # ... but k pumped at twice the natural frequency, at a rate the actuator can reach
    wn = np.sqrt(np.linalg.det(fam.A(np.array([165.0]))[0]))
    nu_sim = 135.0 * 2 * wn
    assert cert.rate < nu_sim < phys.nu_max
    _t, x, k = _simulate(fam, lambda t, x, k: np.full(k.shape, nu_sim * np.cos(2 * wn * t)),
                        [[1.0, 0.0]], 0.5, 5e-5)  # fmt: skip
    assert np.ptp(k) > 0.9 * 270.0  # k runs over the whole range ...
    growth = np.linalg.norm(x[-1, 0]) / np.linalg.norm(x[0, 0])
    assert growth > 100.0  # ... and the loop diverges
    # the certificate's own V grows along it: the LMI was right to refuse this rate
    V = np.einsum("ti,tij,tj->t", x[:, 0], cert.P(k[:, 0]), x[:, 0])
    assert V[-1] > V[0]


@pytest.mark.slow
def test_sampled_certificate_and_discrete_adversaries(families):
    """The 200 Hz loop on [30, 250] Nm/rad (frozen-stable there): certified up to nu*, and
    V_j = z_j' P(k_j) z_j decreases along the fastest admissible stiffness sequences."""
    fam = dataclasses.replace(families["gs-exact/200 Hz"], k_max=250.0)
    cert = rate_certificate(fam, UNIFORM, degrees=(1,))
    assert cert.certified
    assert 500 < cert.rate < 2e4
    step = cert.rate * fam.Ts
    rng = np.random.default_rng(5)
    for kind in ("triangle", "random", "greedy"):
        k, z = fam.k_min, np.array([1.0, 0.0, 0.0, 0.0])
        V = [z @ cert.P(np.array([k]))[0] @ z]
        for j in range(600):
            z = fam.A(np.array([k]))[0] @ z
            if kind == "triangle":
                dk = step if (j // int(np.ceil(220 / step))) % 2 == 0 else -step
            elif kind == "random":
                dk = rng.uniform(-step, step)
            else:  # the step of largest V growth among the extremes
                cand = np.clip(k + np.array([-step, 0.0, step]), fam.k_min, fam.k_max)
                dk = cand[np.argmax([z @ P @ z for P in cert.P(cand)])] - k
            k = float(np.clip(k + dk, fam.k_min, fam.k_max))
            V.append(z @ cert.P(np.array([k]))[0] @ z)
        assert np.all(np.diff(V) < 0), kind


def test_frozen_unstable_family_is_a_verdict(families):
    cert = rate_certificate(families["gs-exact/200 Hz"])
    assert not cert.certified
    assert cert.rate == 0.0
    assert cert.verdict == "not certified: LMI infeasible at nu = 0 Nm/(rad s)"


def test_solver_failure_is_a_verdict(families, monkeypatch):
    def boom(*args):
        raise RuntimeError("boom")

    monkeypatch.setattr(_lmi, "_clarabel", boom)
    monkeypatch.setattr(_lmi, "_scs", boom)
    cert = rate_certificate(families["low/continuous"])
    assert not cert.certified
    assert cert.status == "solver_error"
    assert cert.verdict.startswith("not certified: solver status solver_error at nu = 0")
    assert "RuntimeError: boom" in cert.verdict


@pytest.mark.parametrize("engine", ["direct", "cvxpy"])
def test_missing_solver_is_named_with_its_install_command(families, monkeypatch, engine):
    import importlib.util

    import cvxpy

    from nsea_control.analysis import certificate

    monkeypatch.setattr(cvxpy, "installed_solvers", lambda: ["OSQP"])
    find_spec = importlib.util.find_spec
    monkeypatch.setattr(
        certificate.importlib.util,
        "find_spec",
        lambda name, *a: None if name in ("clarabel", "scs") else find_spec(name, *a),
    )
    cert = rate_certificate(families["low/continuous"], engine=engine)
    assert cert.status == "solver missing"
    assert not cert.certified
    assert "pip install 'cvxpy>=1.5' clarabel scs" in cert.verdict


def test_the_direct_engine_finds_its_solvers_without_importing_cvxpy():
    code = (
        "import sys; from nsea_control.analysis.certificate import installed_solvers; "
        "print(installed_solvers(), 'cvxpy' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["('CLARABEL',", "'SCS')", "False"]


def test_a_lying_solver_is_caught_by_the_numpy_recheck(families, monkeypatch):
    rng = np.random.default_rng(0)

    def liar(prog, G, c):
        y = rng.normal(size=prog.n_y)
        y[-1] = 0.5
        return "Solved", True, y

    monkeypatch.setattr(_lmi, "_clarabel", liar)
    cert = rate_certificate(families["low/continuous"], degrees=(1,))
    assert not cert.certified
    assert "re-check bound between points is not negative" in cert.verdict


def test_engines_agree(families):
    fam = families["high/continuous"]
    direct = certify_at(fam, 1e4, degree=1, engine="direct")
    via_cvxpy = certify_at(fam, 1e4, degree=1, engine="cvxpy")
    assert direct["verified"]
    assert via_cvxpy["verified"]
    assert via_cvxpy["margin"] == pytest.approx(direct["margin"], rel=1e-5)


def test_certificate_serialises(high_cert):
    d = high_cert.to_dict()
    assert d["unit"] == "Nm/(rad s)"
    assert d["kind"] == "stiffness rate"
    assert len(d["P_coefficients"]) == 3
    assert d["attempts"][0]["scale"] == 0.0
    assert all("_P" not in a and "recheck" not in a for a in d["attempts"])
    assert high_cert.plot().axes[0].get_xscale() == "log"


@pytest.mark.parametrize("m", [0, 1, 3, 7])
def test_sliding_max_of_the_sampled_steps_equals_scipys_maximum_filter(m):
    from scipy.ndimage import maximum_filter1d

    from nsea_control.analysis.certificate import sliding_max

    w = np.random.default_rng(m).standard_normal(40) ** 2
    w[[0, 17, 39]] = [9.0, 11.0, 10.0]  # maxima at the ends and inside: the edges extend them
    assert np.array_equal(sliding_max(w, m), maximum_filter1d(w, 2 * m + 1, mode="nearest"))
    below = -w  # all negative: padding with zeros instead of the edge values would show
    assert np.array_equal(sliding_max(below, m),
                          maximum_filter1d(below, 2 * m + 1, mode="nearest"))  # fmt: skip


def test_the_sampled_lmis_slope_is_its_derivative_in_k_by_finite_differences(families):
    """_sampled_slope: the largest ||dL/dk||_F at a cell's ends and midpoint, both vertices, for
    L(k) = Ad(k)' P(k') Ad(k) - P(k) with k' = k -+ h: against central differences of L from
    the family's matrices alone (a dropped or doubled term of dL/dk fails it)."""
    from nsea_control.analysis.certificate import _LazyGrids, _poly, _sampled_slope

    fam = families["low/200 Hz"]
    grids = _LazyGrids.of(fam, 31, 10)[0]
    assert grids.estimate is not None  # the sampled path without a derivative bound
    c, k = grids.coords, grids.k_fine
    n = grids.A_fine.shape[-1]
    rng = np.random.default_rng(7)
    Pj = [(M + M.T) / 2 for M in rng.normal(size=(3, n, n))]
    cells = np.array([40, 120, 200])  # far from the ends: k' is not clipped
    step = np.array([0.3, 1.0, 2.5])  # [Nm/rad]

    def L(kk, sign, h):
        A = c.matrices(fam.A(np.atleast_1d(kk)))[0]
        Q = _poly(Pj, np.atleast_1d((kk + sign * h - c.k_c) / c.k_h))[0]
        return A.T @ Q @ A - _poly(Pj, np.atleast_1d((kk - c.k_c) / c.k_h))[0]

    eps = 1e-4
    expected = [
        max(np.linalg.norm((L(kk + eps, sign, h) - L(kk - eps, sign, h)) / (2 * eps))
            for kk in (k[j], 0.5 * (k[j] + k[j + 1]), k[j + 1]) for sign in (-1.0, 1.0))
        for j, h in zip(cells, step, strict=True)
    ]  # fmt: skip
    np.testing.assert_allclose(_sampled_slope(grids, Pj, cells, step), expected, rtol=1e-5)
