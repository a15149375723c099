"""The step and Bode studies compare, at the controller rate, the continuous design run sampled
(``gs``) against the discrete design (``gs_d``) (issue 9, item 2): each controller of the
comparison equals its own single-controller run, and the physics is the expected one: at
200 Hz the sampled continuous design departs from its continuous-time response (less phase
margin: faster rise, large overshoot and peaking at high stiffness), the discrete design stays
close to it."""

from __future__ import annotations

import json

import numpy as np
import pytest

from nsea_control import cli, load_config
from nsea_control.build import discrete_scheduled_controller, scheduled_controller
from nsea_control.experiments import discrete_comparison, step_study, tracking_study

LEVELS = [(0.0, 1.0), (9.0, 10.0)]
FREQS = np.geomspace(2.0, 60.0, 14)


@pytest.fixture(scope="module")
def config():
    return load_config("paper_sim")


@pytest.fixture(scope="module")
def compared_step(config):
    return step_study(config, levels=LEVELS, controllers=discrete_comparison(config),
                      progress=False)  # fmt: skip


def _records(study, name):
    return [r for r in study.to_dict()["results"] if r["controller"] == name]


def test_the_comparison_is_the_continuous_design_sampled_and_the_discrete_design(config):
    gs, gs_d = discrete_comparison(config)
    assert (gs.name, gs_d.name) == ("gs", "gs_d")
    assert gs.sampled
    assert gs_d.sampled
    assert gs.rate_hz == gs_d.rate_hz == config.controller.rate_hz
    assert float(gs.N1_at(100.0)) == pytest.approx(4.051, rel=1e-3)  # N1 of the continuous LQR
    assert float(gs_d.N1_at(100.0)) < 0.95 * float(gs.N1_at(100.0))  # N1d(k) differs


def test_each_step_controller_equals_its_single_controller_run(config, compared_step):
    alone = {
        "gs": step_study(config, levels=LEVELS, controllers=[scheduled_controller(
            config, sampled=True)], progress=False),
        "gs_d": step_study(config, levels=LEVELS, controllers=[discrete_scheduled_controller(
            config)], progress=False),
    }  # fmt: skip
    for name, study in alone.items():
        assert _records(compared_step, name) == _records(study, name)
    # the sampled continuous design is what `--set controller.sampled=true` runs as "gs"
    default = step_study(load_config("paper_sim", ["controller.sampled=true"]), levels=LEVELS,
                         controllers=["gs"], progress=False)  # fmt: skip
    assert _records(compared_step, "gs") == _records(default, "gs")


def test_the_discrete_step_stays_close_to_the_continuous_time_design(config, compared_step):
    continuous = step_study(config, levels=LEVELS, controllers=["gs"], progress=False)
    (c0, c9), (s0, s9), (d0, d9) = (
        _records(continuous, "gs"),
        _records(compared_step, "gs"),
        _records(compared_step, "gs_d"),
    )
    # 9 -> 10 Nm (stiff): the sampled continuous design overshoots ~24 %, the discrete ~0.8 %
    assert s9["overshoot_pct"] > 15.0 > 2.0 > d9["overshoot_pct"]
    for c, s, d in ((c0, s0, d0), (c9, s9, d9)):
        assert abs(d["rise_time_s"] - c["rise_time_s"]) < 0.1 * c["rise_time_s"]
        assert abs(d["rise_time_s"] - c["rise_time_s"]) < abs(s["rise_time_s"] - c["rise_time_s"])
        assert abs(d["overshoot_pct"] - c["overshoot_pct"]) < 1.0


def test_bode_comparison_bandwidths_and_single_controller_runs(config):
    kw = {"offsets": [0.0, 9.0], "freqs_hz": FREQS, "progress": False}
    both = tracking_study(config, controllers=discrete_comparison(config), **kw)
    assert both.plants == ("nonlinear_gs", "nonlinear_gs_d")
    gs_d = tracking_study(config, controllers=[discrete_scheduled_controller(config)], **kw)
    np.testing.assert_array_equal(both.bandwidth_hz[1], gs_d.bandwidth_hz[0])
    np.testing.assert_array_equal(both.response[1], gs_d.response[0])
    sampled = tracking_study(load_config("paper_sim", ["controller.sampled=true"]), **kw)
    np.testing.assert_array_equal(both.response[0], sampled.response[0])  # "nonlinear" there
    continuous = tracking_study(config, **kw).bandwidth_hz[0]
    # at 9 Nm the sampled continuous design peaks (bandwidth ~2.6x); the discrete one stays
    assert both.bandwidth_hz[0, 1] > 2.0 * continuous[1]
    np.testing.assert_allclose(both.bandwidth_hz[1], continuous, rtol=0.03)


def test_cli_compare_discrete_and_the_default_output_unchanged(tmp_path, capsys):
    short = ["--set", "experiments.step.levels_Nm=[[0, 1]]"]
    assert cli.main(["step", "--compare-discrete", "--out", str(tmp_path / "c"), *short]) == 0
    assert cli.main(["step", "--out", str(tmp_path / "d"), *short]) == 0
    out = capsys.readouterr().out
    assert " gs_d " in out
    c = json.loads((tmp_path / "c" / "summary.json").read_text())
    d = json.loads((tmp_path / "d" / "summary.json").read_text())
    assert [r["controller"] for r in c["results"]] == ["gs", "gs_d"]
    assert c["compare_discrete"]["rate_hz"] == 200.0
    assert "gs_d" in c["compare_discrete"]
    assert "compare_discrete" not in d
    assert [r["controller"] for r in d["results"]] == ["gs", "low", "high"]
    header = (tmp_path / "c" / "step.csv").read_text().splitlines()[0]
    assert "tau_gs_d_0_1_Nm" in header
    assert "tau_gs_0_1_Nm" in header
