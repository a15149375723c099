"""Studies: records the issue names, SPEC's expected trends, linearised checks, bad input."""

from __future__ import annotations

import dataclasses

import control as ct
import numpy as np
import pytest

from nsea_control import (
    ConfigError,
    step_study,
    tracking_study,
    transparency_study,
)

STEP_KEYS = {
    "controller",
    "tau_from_Nm",
    "tau_to_Nm",
    "rise_time_s",
    "settling_time_s",
    "overshoot_pct",
    "steady_state_error_Nm",
    "hit_range_limit",
}


@pytest.fixture(scope="module")
def steps(paper_config):
    return step_study(paper_config, progress=False)


@pytest.fixture(scope="module")
def bode(paper_config):
    return tracking_study(paper_config, progress=False)


def _rec(study, controller, tau_to):
    return next(
        r
        for r in study.to_dict()["results"]
        if r["controller"] == controller and r["tau_to_Nm"] == tau_to
    )


def test_step_study_records_hold_the_issue_fields_for_every_level_and_controller(steps):
    results = steps.to_dict()["results"]
    assert len(results) == 9
    assert all(STEP_KEYS <= set(r) for r in results)
    assert {(r["controller"], r["tau_from_Nm"], r["tau_to_Nm"]) for r in results} == {
        (c, a, b) for c in ("gs", "low", "high") for a, b in ((0, 1), (4, 5), (9, 10))
    }
    assert steps.success
    assert all(abs(r["steady_state_error_Nm"]) < 1e-3 for r in results)


def test_step_study_shows_the_trends_spec_expects(steps):
    gs = [_rec(steps, "gs", b) for b in (1.0, 5.0, 10.0)]
    assert all(r["overshoot_pct"] < 8.0 for r in gs)  # GS consistent at every level
    assert gs[2]["rise_time_s"] < gs[0]["rise_time_s"]  # faster at high stiffness
    assert _rec(steps, "high", 1.0)["overshoot_pct"] > 25.0  # high: underdamped at low torque
    low_hi = _rec(steps, "low", 10.0)
    assert low_hi["overshoot_pct"] < 0.5  # low: overdamped at high torque
    assert low_hi["rise_time_s"] > 2 * gs[2]["rise_time_s"]


def test_step_metrics_agree_with_python_control_step_info_on_the_simulated_response(steps):
    j = steps.controller.index("high")  # the underdamped 0 -> 1 response
    sim = steps.simulation
    after = sim.t[j] >= steps.t_step
    info = ct.step_info(sim.tau[j, after], T=sim.t[j, after] - steps.t_step, yfinal=1.0)
    r = steps.records()[j]
    assert r["rise_time_s"] == pytest.approx(info["RiseTime"], abs=2e-4)
    assert r["settling_time_s"] == pytest.approx(info["SettlingTime"], abs=2e-4)
    assert r["overshoot_pct"] == pytest.approx(info["Overshoot"], abs=0.05)


def test_step_level_beyond_the_torque_range_fails_before_running(paper_config):
    with pytest.raises(ConfigError) as err:
        step_study(paper_config, levels=[(0.0, 1.0), (9.0, 60.0)])
    msg = str(err.value)
    assert "60 Nm" in msg
    assert "allowed: -42.39" in msg
    assert "to 42.39" in msg
    assert msg.startswith("argument: levels:")


def test_the_first_step_with_a_level_beyond_the_range_is_the_one_named(paper_config):
    with pytest.raises(ConfigError, match=r"step -50 -> 1 Nm: level -50 Nm") as err:
        step_study(paper_config, levels=[(0.0, 1.0), (-50.0, 1.0), (2.0, np.nan), (0.0, 60.0)])
    assert "60" not in str(err.value)
    with pytest.raises(ConfigError, match=r"step 2 -> nan Nm: level nan Nm"):
        step_study(paper_config, levels=[(0.0, 1.0), (2.0, np.nan)])


def test_sampled_controller_is_one_switch_and_an_unstable_loop_is_reported(paper_config):
    cfg = dataclasses.replace(
        paper_config, controller=dataclasses.replace(paper_config.controller, sampled=True)
    )
    study = step_study(cfg, levels=[(9.0, 10.0)], controllers=["gs", "low"], progress=False)
    gs, low = study.records()
    assert gs["stable"]
    assert gs["overshoot_pct"] > 5.0  # sampling at 200 Hz costs damping (0.7 % continuous)
    # the low-k controller's large damping gain with the stiff spring is unstable at 200 Hz
    assert not low["stable"]
    assert not study.success


def test_step_study_converts_to_time_response_data(steps):
    tr = steps.to_timeresponse()
    assert isinstance(tr, ct.TimeResponseData)
    assert tr.outputs.shape[:2] == (3, 9)
    np.testing.assert_array_equal(tr.outputs[0], steps.simulation.tau)


def test_tracking_linear_plants_match_their_linearised_loop(bode):
    for name in ("linear_k30", "linear_k300"):
        i = bode.plants.index(name)
        np.testing.assert_allclose(
            bode.response[i], bode.linearised_response[i], rtol=1e-4, atol=1e-5
        )
        # simulated bandwidth (vs the 0.5 Hz gain) and control.bandwidth (vs DC) agree
        np.testing.assert_allclose(bode.bandwidth_hz[i], bode.linearised_bandwidth_hz[i], rtol=2e-3)


def test_tracking_records_and_progressive_bandwidth(bode):
    recs = bode.to_dict()["results"]
    assert [(r["plant"], r["offset_Nm"]) for r in recs] == [
        (p, o) for p in ("nonlinear", "linear_k30", "linear_k300") for o in (0.0, 9.0)
    ]
    bw = {(r["plant"], r["offset_Nm"]): r["bandwidth_hz"] for r in recs}
    lin = {(r["plant"], r["offset_Nm"]): r["linearised_bandwidth_hz"] for r in recs}
    # the progressive spring: near k = 30 at 0 Nm, near the stiff SEA at 9 Nm
    assert bw[("nonlinear", 0.0)] == pytest.approx(bw[("linear_k30", 0.0)], rel=0.05)
    assert bw[("nonlinear", 9.0)] > 2 * bw[("nonlinear", 0.0)]
    assert bw[("nonlinear", 9.0)] == pytest.approx(lin[("nonlinear", 9.0)], rel=0.01)
    assert not any(r["hit_range_limit"] for r in recs)


def test_tracking_converts_to_frequency_response_data(bode):
    frd = bode.to_frequency_response("nonlinear", 9.0)
    assert isinstance(frd, ct.FrequencyResponseData)
    w = 2 * np.pi * bode.freqs_hz
    np.testing.assert_allclose(frd.omega, w)
    np.testing.assert_allclose(frd.complex.ravel(), bode.response[0, 1])


def test_transparency_linear_plants_match_linearised_error_and_records(paper_config):
    study = transparency_study(paper_config, freqs_hz=[0.5, 3.0, 10.0, 30.0], progress=False)
    for name in ("linear_k30", "linear_k300"):
        i = study.plants.index(name)
        np.testing.assert_allclose(study.error[i], study.linearised_error[i], rtol=1e-4, atol=1e-7)
    recs = study.to_dict()["results"]
    assert {"plant", "tau_ref_Nm", "freq_hz", "error_amp_Nm"} <= set(recs[0])
    assert recs[0]["freq_hz"] == [0.5, 3.0, 10.0, 30.0]
    assert len(recs[0]["error_amp_Nm"]) == 4
    # at low frequency the error is the friction torque -k c q_dot / (a + b N1) scaled: all equal
    lowf = study.error_amp[:, :, 0]
    np.testing.assert_allclose(lowf, lowf[0, 0], rtol=0.01)
    frd = study.to_frequency_response("nonlinear", 9.0)
    assert isinstance(frd, ct.FrequencyResponseData)


def test_frequency_study_inputs_are_validated(paper_config):
    with pytest.raises(ConfigError, match="offset 42 Nm"):
        tracking_study(paper_config, offsets=[42.0])
    with pytest.raises(ConfigError, match="increasing positive frequencies"):
        transparency_study(paper_config, freqs_hz=[3.0, 1.0])


def test_a_loop_that_diverges_in_a_sine_test_is_flagged_without_bandwidth(paper_config):
    cfg = dataclasses.replace(
        paper_config, controller=dataclasses.replace(paper_config.controller, sampled=True)
    )
    study = tracking_study(cfg, offsets=[0.0], freqs_hz=[1.0, 10.0, 40.0], progress=False)
    recs = {r["plant"]: r for r in study.to_dict()["results"]}
    # the stiff linear SEA with its own LQR does not survive 200 Hz sampling
    assert recs["linear_k300"]["stable"] is False
    assert np.isnan(recs["linear_k300"]["bandwidth_hz"])
    assert recs["nonlinear"]["stable"] is True
    assert recs["linear_k30"]["stable"] is True
    assert np.isfinite(recs["linear_k30"]["bandwidth_hz"])
    assert not study.success


def test_a_linear_sea_at_a_fractional_stiffness_runs_its_frequency_studies():
    """python-control refuses system names with a dot: k_low = 30.5 crashed with a traceback."""
    from nsea_control.config import load_config
    from nsea_control.experiments import tracking_study, transparency_study

    cfg = load_config("paper_sim", overrides=["controller.k_low=30.5"])
    t = transparency_study(cfg, tau_refs=[0.0], freqs_hz=[1.0, 5.0], progress=False)
    b = tracking_study(cfg, offsets=[0.0], freqs_hz=[1.0, 30.0], progress=False)
    assert "linear_k30.5" in t.plants
    assert "linear_k30.5" in b.plants
