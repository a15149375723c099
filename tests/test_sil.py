"""Software in the loop: the simulator runs the compiled C controller in place of the Python law.

On the step, Bode and transparency studies the C controller in double gives the Python
controller's torques within 1e-9 Nm, in float within 1e-3 of the smallest step, with the worst
case reported; ``nsea sil`` writes the comparison and says when a compiler is missing.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from nsea_control.cli import main
from nsea_control.codegen import compiled_controller, compilers, deployable_controller
from nsea_control.config import load_config
from nsea_control.experiments import step_study
from nsea_control.studies.sil import DOUBLE_TOLERANCE_NM, sil_study

pytestmark = pytest.mark.skipif(not compilers(), reason="no C compiler (gcc or clang) found")


def test_the_c_controller_in_the_loop_equals_python_on_every_default_study_in_double():
    study = sil_study("paper_sim", progress=False)
    assert study.passed, [r for r in study.records if not r.passed]
    assert {r.study for r in study.records} == {"step", "bode", "transparency"}
    assert study.worst.worst_Nm <= DOUBLE_TOLERANCE_NM
    d = study.to_dict()
    assert d["worst_where"]
    assert set(d["controllers"]) >= {"gs", "low", "high"}
    assert 0 < d["table_error_Nm"] < 1e-6


def test_in_float_the_c_controller_differs_but_within_a_thousandth_of_the_step():
    study = sil_study("paper_sim", real="float", studies=["step"], progress=False)
    assert study.passed
    worst = study.worst.worst_Nm
    assert 1e-9 < worst <= 1e-3 * 1.0  # single precision shows, far inside 1e-3 of a 1 Nm step


def test_the_comparison_catches_a_c_controller_that_is_not_its_twin():
    """A C controller generated from other gains (N1 +5 %) differs from the Python law."""
    config = load_config("paper_sim")
    twin = deployable_controller(step_study.__globals__["controllers_from_config"](
        config, ["gs"], sampled=True)["gs"])  # fmt: skip
    wrong = compiled_controller(twin.with_options(N1=twin.law.N1 * 1.05))
    py = step_study(config, controllers=[twin], levels=[(0.0, 1.0)], progress=False)
    c = step_study(config, controllers=[wrong], levels=[(0.0, 1.0)], progress=False)
    assert np.max(np.abs(py.simulation.tau - c.simulation.tau)) > 1e-4


def test_sil_with_encoders_current_loop_and_limits_matches_on_the_prototype():
    study = sil_study("prototype_200hz", studies=["step"], progress=False)
    assert study.passed
    assert study.worst.worst_Nm <= DOUBLE_TOLERANCE_NM
    assert study.table_error_Nm == 0.0  # the element's own table: the twin is the controller


def test_nsea_sil_writes_the_table_figure_and_summary(tmp_path, capsys):
    out = tmp_path / "sil"
    assert main(["sil", "paper_sim", "--out", str(out), "--only", "step", "--no-progress"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["passed"]
    assert s["worst_Nm"] <= 1e-9
    assert s["real"] == "double"
    assert (out / "sil.png").stat().st_size > 10_000
    assert (out / "sil.csv").is_file()
    assert "C (double) vs Python: passed" in capsys.readouterr().out


def test_nsea_sil_without_a_compiler_is_a_clear_skip(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.setenv("CC", "")
    assert main(["sil", "paper_sim", "--out", str(tmp_path / "sil")]) == 0
    assert "skipped: no C compiler found" in capsys.readouterr().err
    assert not (tmp_path / "sil").exists()


def test_nsea_sil_refuses_an_unknown_study_in_one_line(capsys):
    assert main(["sil", "paper_sim", "--only", "step,chirp"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--only" in err
    assert "chirp" in err
    assert err.count("\n") == 0


def test_sil_sees_the_same_torque_sensor_noise_and_delay_as_the_python_controller():
    """The harness hands the simulated sensor noise to the C code's torque reading: without it
    C and Python would differ by the noise (mNm), far above 1e-9 Nm."""
    config = load_config("paper_sim", overrides=[
        "controller.sampled=true", "sensors.torque_noise_Nm=0.01", "sensors.noise_seed=5",
        "sensors.delay_samples=1"])  # fmt: skip
    study = sil_study(config, studies=["step"], progress=False)
    assert study.passed
    assert study.worst.worst_Nm <= DOUBLE_TOLERANCE_NM
