"""Figures computed while integrating equal the offline figures of the recorded samples."""

from __future__ import annotations

import numpy as np
import pytest

from nsea_control import fundamental, step_metrics
from nsea_control.build import actuator_model, controllers_from_config
from nsea_control.sim import FundamentalSpec, SineSignal, StepSignal, StepSpec, simulate


@pytest.fixture(scope="module")
def ctrls(paper_config):
    return controllers_from_config(paper_config, ["gs", "low", "high"])


def test_online_step_figures_equal_step_metrics_of_the_record(paper_config, ctrls):
    model = actuator_model(paper_config)
    bad = ctrls["low"].with_options(N2_fixed=-1.0, name="bad")  # diverges: NaN samples
    batch = [ctrls["gs"], ctrls["low"], ctrls["high"], bad, ctrls["high"]]
    tau_from = np.array([0.0, 4.0, 9.0, 0.0, 10.0])
    tau_to = np.array([1.0, 5.0, 10.0, 1.0, -10.0])
    n_steps = 2000  # 0.2 s: "low" at 5 Nm has not settled yet
    res = simulate(model, batch, StepSignal(tau_from, tau_to, 0.05), n_steps=n_steps, dt=1e-4,
                   step=StepSpec(0.05, tau_from, tau_to))  # fmt: skip
    off = step_metrics(res.t, res.tau, t_step=0.05, y_from=tau_from, y_to=tau_to)
    for key in ("rise_time_s", "settling_time_s", "overshoot_pct", "steady_state_error"):
        np.testing.assert_allclose(res.step[key], getattr(off, key), rtol=1e-12, atol=1e-15,
                                   err_msg=key)  # fmt: skip
    assert np.isnan(res.step["settling_time_s"][3])  # the diverged one
    assert np.isfinite(res.step["rise_time_s"]).sum() >= 4
    tail = res.t >= 0.9 * res.t[:, -1:]
    with np.errstate(invalid="ignore"):
        err = np.max(np.where(tail, np.abs(res.tau - tau_to[:, None]), 0.0), axis=1)
    np.testing.assert_allclose(res.step["tail_error"], err, rtol=1e-12)


def test_online_fundamentals_equal_the_least_squares_fit_of_the_record(paper_config, ctrls):
    model = actuator_model(paper_config)
    f = np.array([0.7, 7.0, 45.0])
    dt = 1.0 / f / 200
    n_steps = 1200
    t_start = n_steps * dt - 2.0 / f
    res = simulate(model, ctrls["gs"], SineSignal(np.array([0.0, 5.0, 9.0]), 1.0, f),
                   n_steps=n_steps, dt=dt, record=("tau", "current"),
                   fundamentals=FundamentalSpec(("tau", "current"), f, t_start))  # fmt: skip
    for name in ("tau", "current"):
        mean, phasor = res.fundamentals[name]
        m_off, p_off = fundamental(res.t, res.records[name], f, t_start=t_start)
        np.testing.assert_allclose(mean, m_off, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(phasor, p_off, rtol=1e-9)
    assert np.all(np.abs(res.fundamentals["tau"][1][:2]) > 0.9)  # tracked below the bandwidth
