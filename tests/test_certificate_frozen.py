"""Frozen-time verdict of issue 12: it covers the interval (not just its grid), agrees with
independent eigenvalue computations, and finds an instability hidden between grid points."""

from __future__ import annotations

import numpy as np
import pytest

from nsea_control import lqr_sweep
from nsea_control.analysis import LPVFamily, frozen_verdict
from nsea_control.studies import families_from_config

LQR = ("gs-exact", "gs-fit", "gs-lut", "low", "high")
"""The paper's LQR laws."""


@pytest.fixture(scope="module")
def families(paper_config):
    return {f.name: f for f in families_from_config(paper_config, LQR)}


def _abscissa(fam, k):
    lam = np.linalg.eigvals(fam.A(k))
    return np.abs(lam).max(axis=1) if fam.sampled else lam.real.max(axis=1)


@pytest.mark.parametrize("name", ["gs-exact/continuous", "high/continuous", "gs-lut/continuous",
                                  "low/200 Hz", "gs-fit/200 Hz"])  # fmt: skip
def test_bound_covers_the_interval_and_is_tight(families, name):
    fam = families[name]
    v = frozen_verdict(fam)
    k = np.random.default_rng(7).uniform(fam.k_min, fam.k_max, 20_000)
    dense = _abscissa(fam, k)
    assert dense.max() <= v.bound
    # the checked worst is the true worst (to the spacing of the random sample) ...
    assert v.worst >= dense.max() - 1e-3 * abs(dense.max())
    # ... and the bound is not loose: within 15 % of the distance to the stability boundary
    # (a bound off by a factor of 2 in its perturbation term would fail this)
    boundary = 1.0 if fam.sampled else 0.0
    if v.stable:
        assert v.bound - v.worst <= 0.15 * abs(boundary - v.worst)


def test_checked_values_are_the_closed_loop_poles_of_eq8(paper_config, families):
    v = frozen_verdict(families["gs-exact/continuous"])
    sweep = lqr_sweep(paper_config, k=v.k)
    np.testing.assert_allclose(v.value, sweep.poles.real.max(axis=1), rtol=1e-10)
    assert v.stable
    assert v.message.startswith("stable at every frozen k")


def test_worst_damping_and_decay_match_brute_force(families):
    for name in ("high/continuous", "low/continuous", "gs-exact/200 Hz"):
        fam = families[name]
        v = frozen_verdict(fam)
        k = np.linspace(fam.k_min, fam.k_max, 40_001)
        lam = np.linalg.eigvals(fam.A(k))
        if fam.sampled:  # poles at z = 0 (the filter's memory) are infinitely fast: zeta = 1
            lam = np.where(np.abs(lam) > 1e-300, lam, 1e-300)
            s = np.log(lam) / fam.Ts
        else:
            s = lam
        zeta = (-s.real / np.abs(s)).min(axis=1)
        decay = -s.real.max(axis=1)
        assert v.worst_damping == pytest.approx(zeta.min(), abs=1e-3)
        assert v.k_worst_damping == pytest.approx(k[np.argmin(zeta)], abs=0.5)
        assert v.worst_decay_rate == pytest.approx(decay.min(), rel=1e-3, abs=1e-3)


def test_a_negative_real_sample_pole_has_the_damping_and_decay_of_its_complex_logarithm():
    """z = -0.5 is s = (ln 0.5 + i pi)/Ts: damping 0.215, decay ln 2/Ts, not 1 and NaN."""
    Ts = 0.01
    A = np.array([[[-0.5, 0.0], [0.0, 0.2]]])
    fam = LPVFamily("negative pole", lambda k: np.tile(A, (k.size, 1, 1)), 1.0, 2.0, Ts=Ts)
    v = frozen_verdict(fam)
    assert v.stable
    assert v.worst_damping == pytest.approx(np.log(2) / np.hypot(np.log(0.5), np.pi), rel=1e-12)
    assert v.worst_decay_rate == pytest.approx(np.log(2) / Ts, rel=1e-12)


def test_sampled_200hz_loop_is_unstable_at_high_stiffness(families):
    """At 200 Hz the GS loop loses stability at about 275 Nm/rad (a 2 % torque band below the
    top of the range; the model core's ZOH loop agrees, see test_certificate_lpv)."""
    v = frozen_verdict(families["gs-exact/200 Hz"])
    assert not v.stable
    assert v.message.startswith("unstable at frozen k in")
    (lo, hi), *_ = v.unproven
    assert 274.0 < lo < 276.0
    assert hi == pytest.approx(300.0)
    k = np.array([lo - 0.5, lo + 0.5])
    assert _abscissa(families["gs-exact/200 Hz"], k).tolist() == pytest.approx([0.9994, 1.0006],
                                                                              abs=3e-4)  # fmt: skip


def _bump_family(k0, width, *, exact_bound):
    """Stable except on a narrow bump of the spectral abscissa around k0: a(k) = -0.1 +
    0.3 exp(-((k - k0)/w)^2), peak +0.2."""

    def a(k):
        return -0.1 + 0.3 * np.exp(-(((k - k0) / width) ** 2))

    def A(k):
        out = np.zeros((k.size, 2, 2))
        out[:, 0, 0], out[:, 0, 1], out[:, 1, 1] = a(k), 1.0, -2.0
        return out

    def dA(k):
        out = np.zeros((k.size, 2, 2))
        out[:, 0, 0] = -2 * (k - k0) / width**2 * 0.3 * np.exp(-(((k - k0) / width) ** 2))
        return out

    def bound(lo, hi):  # sup |da/dk| = 0.3 sqrt(2/e)/w, everywhere
        out = np.zeros((lo.size, 2, 2))
        out[:, 0, 0] = 0.3 * np.sqrt(2 / np.e) / width
        return out

    return LPVFamily("bump", A, 0.0, 256.0, derivative=dA,
                     derivative_bound=bound if exact_bound else None)  # fmt: skip


@pytest.mark.parametrize("exact_bound", [True, False])
def test_instability_hidden_between_grid_points_is_found(exact_bound):
    # initial grid: 257 points 1 Nm/rad apart; the bump sits at 0.37 of a cell, its width 0.15
    fam = _bump_family(100.37, 0.15, exact_bound=exact_bound)
    grid = np.linspace(0.0, 256.0, 257)
    assert _abscissa(fam, grid).max() < 0  # the initial grid alone would say "stable"
    v = frozen_verdict(fam)
    assert not v.stable
    assert v.message.startswith("unstable")
    assert v.worst > 0
    assert v.k_worst == pytest.approx(100.37, abs=0.2)
    assert v.bound >= 0.2  # the bump's true peak lies under the interval bound
    assert any(lo <= 100.37 <= hi for lo, hi in v.unproven)


def test_verdict_serialises_and_plots(families):
    v = frozen_verdict(families["high/continuous"])
    d = v.to_dict()
    assert d["stable"]
    assert d["n_points"] == v.k.size
    assert "value" not in d
    assert d["worst_damping"] == pytest.approx(0.30, abs=0.01)
    fig = v.plot()
    assert fig.axes[0].get_ylabel() == "spectral abscissa [1/s]"
