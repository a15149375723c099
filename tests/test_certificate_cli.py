"""The physical stiffness rate, the certificate study of a config and ``nsea certify``."""

from __future__ import annotations

import json

import numpy as np
import pytest

from nsea_control import ConfigError, SinhProfile
from nsea_control.analysis import default_speed_bounds, physical_rate
from nsea_control.cli import build_parser, main
from nsea_control.studies import certify_study


def test_physical_rate_of_the_sinh_profile_in_closed_form():
    """tau = k0 lam sinh(alpha/lam): k = k0 cosh, |dk/dalpha| = sqrt(k^2 - k0^2)/lam."""
    k0, lam = 30.0, 0.0413
    p = SinhProfile(k0, lam, np.radians(10))
    r = physical_rate(p, 30.0, 300.0, max_motor_speed_rad_s=450.0, gear_ratio=43.0,
                      max_output_speed_rad_s=0.5)  # fmt: skip
    assert r.max_deflection_rate == pytest.approx(450.0 / 43.0 + 0.5, rel=1e-12)
    assert r.max_dk_dalpha == pytest.approx(np.sqrt(300**2 - k0**2) / lam, rel=1e-3)
    assert r.nu_max == pytest.approx(r.max_dk_dalpha * r.max_deflection_rate, rel=1e-12)
    assert abs(r.alpha_at_max) == pytest.approx(lam * np.arccosh(300 / k0), rel=1e-3)
    assert r.tau_leaving_range == pytest.approx(lam * np.sqrt(300**2 - k0**2), rel=1e-3)
    assert r.profile_k_max == pytest.approx(k0 * np.cosh(np.radians(10) / lam), rel=1e-9)
    lo = np.array([30.0, 60.0, 150.0, 299.0])
    slope = r.stiffness_slope(lo, lo + 1.0)
    exact = np.sqrt((lo + 1.0) ** 2 - k0**2) / lam  # the largest slope on the cell, at its top
    assert np.all(slope >= exact * (1 - 1e-6))  # an upper bound ...
    assert np.all(slope <= np.sqrt((lo + 1.15) ** 2 - k0**2) / lam)  # ... to two bins
    assert slope[0] < 0.05 * slope[-1]  # the rate shape really depends on k


def test_physical_rate_validates_its_bounds():
    p = SinhProfile(30.0, 0.0413, np.radians(10))
    with pytest.raises(ConfigError, match="max_motor_speed_rad_s"):
        physical_rate(p, 30.0, 300.0, max_motor_speed_rad_s=-1.0, gear_ratio=43.0,
                      max_output_speed_rad_s=0.0)  # fmt: skip


def test_default_speed_bounds_are_marked_as_examples(paper_config):
    motor, output, sources = default_speed_bounds(paper_config)
    assert motor == pytest.approx(24.0 / 5.25e-2)
    assert output == pytest.approx(0.5)
    assert all(text.startswith("example value") for text in sources.values())


@pytest.fixture(scope="module")
def study(paper_config):
    return certify_study(paper_config, ["gs-exact", "high"])


def test_study_of_the_paper_config(study):
    by = {(r.controller, r.mode): r for r in study.records}
    gs, high = by["gs-exact", "continuous"], by["high", "continuous"]
    assert gs.every_motion
    assert gs.verdict == ("certified for every motion of this actuator (any rate of change of k: "
                          "common P)")  # fmt: skip
    # "high": the uniform rate misses the actuator's worst case, its own rate shape does not
    assert high.stiffness_rate.rate < study.physical.nu_max
    assert high.deflection_rate.rate > study.physical.max_deflection_rate
    assert high.verdict.startswith("certified for every motion of this actuator (up to")
    # the shaped certificate dominates the uniform one: nu(k) <= nu* where w(k) <= max w
    assert (
        high.deflection_rate.rate >= 0.95 * high.stiffness_rate.rate / study.physical.max_dk_dalpha
    )
    sampled = by["gs-exact", "200 Hz"]
    assert not sampled.every_motion
    assert sampled.deflection_rate is None
    assert sampled.verdict.startswith("not certified: frozen-time unstable at frozen k in [275")
    d = study.to_dict()
    assert d["all_certified_every_motion"] is False
    assert any("example value" in a for a in d["assumptions"])
    assert {"physical", "assumptions", "results"} <= set(d)


def test_study_verdict_below_the_actuator_rate(paper_config):
    """With a fast output the 'high' loop is certified only up to a deflection rate."""
    st = certify_study(paper_config, ["high"], sampled=False, max_output_speed_rad_s=60.0)
    (r,) = st.records
    x, y = r.deflection_rate.rate, st.physical.max_deflection_rate
    assert x < y
    assert r.verdict == (f"certified up to {x:.4g} rad/s of deflection rate (the actuator can "
                         f"reach {y:.4g})")  # fmt: skip


@pytest.mark.slow
def test_sub_interval_where_the_sampled_loop_is_stable(paper_config):
    st = certify_study(paper_config, ["gs-exact"], continuous=False, k_range=(30.0, 250.0))
    (r,) = st.records
    assert r.frozen.stable
    assert r.deflection_rate.rate > 0
    assert st.physical.k_max == 250.0


def test_cli_certify_writes_its_outputs(tmp_path, capsys):
    out = tmp_path / "cert"
    code = main(["certify", "--out", str(out), "--controllers", "gs-exact,high",
                 "--max-motor-speed-rad-s", "400", "--max-output-speed-rad-s", "1"])  # fmt: skip
    assert code == 0
    text = capsys.readouterr().out
    assert "certified for every motion of this actuator" in text
    assert "nu* [Nm/(rad s)]" in text
    summary = json.loads((out / "summary.json").read_text())
    assert summary["command"] == "certify"
    assert summary["physical"]["max_motor_speed_rad_s"] == 400.0
    assert summary["physical"]["sources"]["max_motor_speed_rad_s"] == "argument"
    rec = {(r["controller"], r["mode"]): r for r in summary["results"]}
    assert rec["gs-exact", "continuous"]["nu_star_Nm_per_rad_s"] == "inf"
    assert rec["gs-exact", "continuous"]["stiffness_rate_certificate"]["solver"] == "CLARABEL"
    assert set(summary["files"]) == {"certify.csv", "frozen.csv", "spectral_abscissa.png",
                                     "certified_rate.png", "summary.json"}  # fmt: skip
    header = (out / "certify.csv").read_text().splitlines()[0]
    assert header.startswith("controller,mode,frozen_stable,spectral_bound")
    from PIL import Image

    for png in ("spectral_abscissa.png", "certified_rate.png"):  # one drawn in a child
        with Image.open(out / png) as image:
            assert image.format == "PNG"
            assert image.width > 1000


def test_cli_certify_rejects_bad_input(tmp_path, capsys):
    assert main(["certify", "--out", str(tmp_path / "x"), "--controllers", "gs,pid"]) == 2
    assert "unknown controller 'gs'" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_cli_certify_help_documents_flags_and_example_defaults():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    text = sub.choices["certify"].format_help()
    for flag in ("--max-motor-speed-rad-s", "--max-output-speed-rad-s", "--k-range",
                 "--delay-samples", "--mode", "--solver", "--engine", "--grid"):  # fmt: skip
        assert flag in text
    assert "EXAMPLE" in text
    assert "summary.json" in text


def test_cli_certify_pid_and_the_sampled_data_design(tmp_path, capsys):
    """PID+FF in both modes and gs_d (sampled only) under the same summary keys as the LQRs."""
    out = tmp_path / "cert"
    assert main(["certify", "--out", str(out), "--controllers", "pid,gs_d"]) == 0
    text = capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    rec = {(r["controller"], r["mode"]): r for r in summary["results"]}
    assert set(rec) == {("pid", "continuous"), ("pid", "200 Hz"), ("gs_d", "200 Hz")}
    keys = {"frozen_stable", "spectral_bound", "worst_damping", "k_worst_damping",
            "worst_decay_rate_per_s", "k_worst_decay", "nu_star_Nm_per_rad_s", "common_p",
            "deflection_rate_star_rad_s", "certified_every_motion", "verdict"}  # fmt: skip
    assert all(keys <= set(r) for r in rec.values())
    gs_d = rec["gs_d", "200 Hz"]
    assert gs_d["family"]["N1"] == "scheduled (lut)"
    assert gs_d["family"]["feed_forward"] == "N1(k) + N_FF_offset (eq 9)"
    assert gs_d["family"]["rate_estimate"] == "sensed"
    assert gs_d["family"]["states"] == ["tau", "v"]
    assert rec["pid", "continuous"]["family"]["states"] == ["tau", "v", "z"]
    assert rec["pid", "continuous"]["nu_star_Nm_per_rad_s"] == "inf"
    assert rec["pid", "200 Hz"]["frozen_stable"] is False  # tuned at k_low: unstable above ~160
    assert "gs_d (200 Hz): certified for every motion of this actuator" in text
    assert any(a.startswith("pid: PID+FF") for a in summary["assumptions"])
    assert any(a.startswith("gs_d: the sampled-data") for a in summary["assumptions"])
    code = main(["certify", "--out", str(tmp_path / "c"), "--controllers", "gs_d", "--mode",
                 "continuous"])  # fmt: skip
    assert code == 2
    assert "sampled only" in capsys.readouterr().err


def test_what_of_the_config_the_certificate_leaves_out_is_an_assumption():
    """The families are eq 7's plant: a config's current loop and encoders are named."""
    study = certify_study("prototype_200hz", ["gs-exact"], sampled=False)
    first = study.assumptions[0]
    assert first.startswith("the plant is eq 7's")
    assert "[drive], [sensors]" in first
    assert "not in the certificate" in first
    paper = certify_study("paper_sim", ["low"], sampled=False)
    assert not any("not in the certificate" in a for a in paper.assumptions)


def test_a_rate_the_sampled_data_design_refuses_is_refused_before_any_loop_is_certified(
    monkeypatch,
):
    from nsea_control import load_config
    from nsea_control.studies import certify

    def certified(*args, **kwargs):
        raise AssertionError("a loop was certified before the refusal")

    monkeypatch.setattr(certify, "_record", certified)
    config = load_config("paper_sim", overrides=["controller.rate_hz=10"])
    with pytest.raises(
        ConfigError,
        match=r"controller\.rate_hz: 10 Hz samples the stiffest.*"
        r"for the sampled-data design gs_d.*; or controllers without gs_d\)",
    ):
        certify.certify_study(config, workers=1)
