"""Schedule laws N2(k): accuracy over the range, exact law, lookup table."""

from __future__ import annotations

import numpy as np
import pytest

from nsea_control import ConfigError, DesignError, fit_schedule, lqr_sweep
from nsea_control.design.schedule import FORMS, exact_N2


@pytest.mark.parametrize("form", ["power", "rational"])
def test_fractional_fits_stay_within_one_percent_over_30_to_300(paper_sweep, form):
    fit = fit_schedule(paper_sweep, form)
    assert fit.max_rel_error < 0.01
    k = np.linspace(30, 300, 997)
    assert np.max(np.abs(fit(k) / exact_N2(paper_sweep, k) - 1)) <= fit.max_rel_error * 1.001


def test_default_fit_of_the_paper_config_is_within_one_percent(paper_config, paper_sweep):
    fit = fit_schedule(paper_sweep, paper_config.schedule.fit)
    assert fit.max_rel_error < 0.01


def test_reported_error_is_the_true_worst_error_not_an_underestimate(paper_sweep):
    fit = fit_schedule(paper_sweep, "rational")
    k = np.geomspace(30, 300, 20001)
    true_worst = np.max(np.abs(fit(k) / exact_N2(paper_sweep, k) - 1))
    assert fit.max_rel_error == pytest.approx(true_worst, rel=0.02)
    assert fit.max_rel_error > 1e-4  # a 3-parameter law cannot be exact: the check can fail


def test_exact_law_reproduces_the_sweep_to_rounding(paper_sweep):
    fit = fit_schedule(paper_sweep, "exact")
    np.testing.assert_allclose(fit(paper_sweep.k), paper_sweep.N2, rtol=1e-13)
    assert fit.max_rel_error < 1e-13


def test_exact_law_matches_python_control_engine(paper_config):
    sweep = lqr_sweep(paper_config, engine="python-control")
    np.testing.assert_allclose(fit_schedule(sweep, "exact")(sweep.k), sweep.N2, rtol=1e-9)


def test_lookup_table_interpolates_linearly_and_clamps_at_the_ends(paper_sweep):
    fit = fit_schedule(paper_sweep, "lut", lut_points=10)
    assert fit(10.0) == pytest.approx(fit.lut_N2[0])
    assert fit(1000.0) == pytest.approx(fit.lut_N2[-1])
    mid = 0.5 * (fit.lut_k[3] + fit.lut_k[4])
    assert fit(mid) == pytest.approx(0.5 * (fit.lut_N2[3] + fit.lut_N2[4]), rel=1e-14)
    np.testing.assert_allclose(fit.lut_N2, exact_N2(paper_sweep, fit.lut_k), rtol=1e-14)


def test_lookup_table_error_falls_with_more_entries(paper_sweep):
    coarse = fit_schedule(paper_sweep, "lut", lut_points=8).max_rel_error
    fine = fit_schedule(paper_sweep, "lut", lut_points=64).max_rel_error
    assert fine < coarse / 10  # linear interpolation: error ~ 1/n^2


def test_every_form_reports_its_worst_error_and_where(paper_sweep):
    for form in FORMS:
        fit = fit_schedule(paper_sweep, form)
        assert 0 <= fit.max_rel_error < 0.01
        assert 30 <= fit.k_worst <= 300
        assert set(fit.to_dict()) >= {"form", "params", "max_rel_error"}


def test_fit_works_for_a_log_grid_and_another_range(paper_config):
    sweep = lqr_sweep(paper_config, k=np.geomspace(10, 3000, 50))
    fit = fit_schedule(sweep, "rational2")
    assert fit.max_rel_error < 0.01


def test_unknown_form_and_single_point_sweep_are_rejected(paper_sweep, paper_config):
    with pytest.raises(ConfigError, match=r"form: unknown schedule form 'spline'"):
        fit_schedule(paper_sweep, "spline")
    with pytest.raises(DesignError, match=r"needs a stiffness range"):
        fit_schedule(lqr_sweep(paper_config, k=[50.0]), "power")
    with pytest.raises(ConfigError, match=r"lut_points"):
        fit_schedule(paper_sweep, "lut", lut_points=1)
