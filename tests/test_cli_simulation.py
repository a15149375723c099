"""`nsea step`, `nsea bode`, `nsea transparency`: files, summary records, rows, exit status."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from nsea_control.cli import main


def run(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def _summary(path):
    return json.loads((path / "summary.json").read_text())


def test_nsea_step_writes_records_csv_and_figure(tmp_path, capsys):
    out_dir = tmp_path / "step"
    status, out, _ = run(capsys, "step", "paper_sim", "--out", str(out_dir))
    assert status == 0
    files = {p.name for p in out_dir.iterdir()}
    assert files == {"summary.json", "step.csv", "step.png", "manifest.json"}
    summary = _summary(out_dir)
    assert summary["command"] == "step"
    results = summary["results"]
    assert len(results) == 9
    keys = {
        "controller", "tau_from_Nm", "tau_to_Nm", "rise_time_s", "settling_time_s",
        "overshoot_pct", "steady_state_error_Nm", "hit_range_limit",
    }  # fmt: skip
    for r in results:
        assert keys <= set(r)
        assert r["controller"] in ("gs", "low", "high")
        assert isinstance(r["hit_range_limit"], bool)
    with open(out_dir / "step.csv", newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0][0] == "t_s"
    assert len(rows[0]) == 10
    assert "tau_gs_9_10_Nm" in rows[0]
    last = dict(zip(rows[0], rows[-1], strict=True))
    assert float(last["tau_gs_9_10_Nm"]) == pytest.approx(10.0, abs=1e-4)
    assert "gs" in out
    assert "ok" in out


def test_nsea_step_reports_an_unstable_loop_in_its_row(tmp_path, capsys):
    status, out, _ = run(
        capsys,
        "step",
        "--out",
        str(tmp_path / "s"),
        "--set",
        "controller.sampled=true",
        "--set",
        "experiments.step.controllers=['low']",
        "--set",
        "experiments.step.levels_Nm=[[9, 10]]",
    )
    assert status == 0
    assert "unstable" in out.splitlines()[2]
    r = _summary(tmp_path / "s")["results"][0]
    assert r["stable"] is False
    assert r["hit_range_limit"] is True
    assert r["status"] == "unstable"


def test_overshoot_into_the_end_stop_is_a_range_limit_not_instability(tmp_path, capsys):
    status, _, _ = run(
        capsys, "step", "prototype_box", "--out", str(tmp_path / "s"),
        "--set", "experiments.step.levels_Nm=[[0, 11.2]]",
        "--set", "experiments.step.controllers=['gs']",
    )  # fmt: skip
    assert status == 0
    r = _summary(tmp_path / "s")["results"][0]
    assert r["hit_range_limit"] is True
    assert r["status"] == "range limit"


def test_saturated_current_is_reported_as_current_limit(tmp_path, capsys):
    # holding 5 Nm needs 5 / (g_m n) = 2.2 A: a 1 A limit cannot reach it
    status, _, _ = run(
        capsys, "step", "--out", str(tmp_path / "s"), "--set", "controller.current_limit_A=1",
        "--set", "experiments.step.levels_Nm=[[0, 5]]",
        "--set", "experiments.step.controllers=['gs']",
    )  # fmt: skip
    assert status == 0
    assert _summary(tmp_path / "s")["results"][0]["status"] == "current limit"


def test_step_too_large_for_the_integrator_is_a_one_line_error(tmp_path, capsys):
    status, _, err = run(capsys, "step", "--out", str(tmp_path / "s"), "--set", "lqr.R=1e-9")
    assert status == 2
    assert err.startswith("error: simulation.dt_s: ")
    assert "fastest closed-loop pole" in err
    assert "(allowed: dt_s <= " in err
    assert not (tmp_path / "s").exists()


def test_nsea_step_level_outside_the_range_is_one_line_exit_2(tmp_path, capsys):
    out_dir = tmp_path / "bad"
    status, _, err = run(
        capsys, "step", "--out", str(out_dir), "--set", "experiments.step.levels_Nm=[[0, 50]]"
    )
    assert status == 2
    assert err.count("\n") == 1
    assert err.startswith("error: ")
    assert "experiments.step.levels_Nm" in err
    assert "50 Nm" in err
    assert "allowed: -42.39" in err
    assert not out_dir.exists()


def test_nsea_bode_writes_bandwidth_records(tmp_path, capsys):
    out_dir = tmp_path / "bode"
    status, out, _ = run(capsys, "bode", "--out", str(out_dir))
    assert status == 0
    files = {p.name for p in out_dir.iterdir()}
    assert files == {"summary.json", "bode.csv", "bode.png", "manifest.json"}
    results = _summary(out_dir)["results"]
    assert [(r["plant"], r["offset_Nm"]) for r in results] == [
        (p, o) for p in ("nonlinear", "linear_k30", "linear_k300") for o in (0.0, 9.0)
    ]
    for r in results:
        assert {"plant", "offset_Nm", "bandwidth_hz", "linearised_bandwidth_hz"} <= set(r)
        assert 1.0 < r["bandwidth_hz"] < 60.0
        assert abs(r["bandwidth_hz"] / r["linearised_bandwidth_hz"] - 1) < 0.05
    with open(out_dir / "bode.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 3 * 2 * 30
    assert float(rows[0]["gain_db"]) == pytest.approx(0.0, abs=0.1)
    assert "linear_k300" in out


def test_nsea_transparency_writes_error_lists(tmp_path, capsys):
    out_dir = tmp_path / "tr"
    status, out, _ = run(capsys, "transparency", "--out", str(out_dir))
    assert status == 0
    assert {p.name for p in out_dir.iterdir()} == {
        "summary.json",
        "transparency.csv",
        "transparency.png",
        "manifest.json",
    }
    results = _summary(out_dir)["results"]
    assert len(results) == 6
    for r in results:
        assert {"plant", "tau_ref_Nm", "freq_hz", "error_amp_Nm"} <= set(r)
        assert len(r["freq_hz"]) == len(r["error_amp_Nm"]) == 25
        assert np.all(np.asarray(r["error_amp_Nm"]) > 0)
    assert "peak error" in out
