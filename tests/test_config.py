"""Configs: shipped names, strict validation, --set overrides, round trip."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nsea_control import Config, ConfigError, load_config, shipped_configs
from nsea_control.config import dump_config, parse_override


def write(tmp_path, text, name="c.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_shipped_paper_sim_holds_the_papers_values():
    cfg = load_config("paper_sim")
    assert cfg.actuator.I_m == 8.32e-5
    assert cfg.actuator.R_m == 1.5e-4
    assert cfg.actuator.g_m == 5.25e-2
    assert cfg.actuator.n == 43
    np.testing.assert_array_equal(cfg.lqr.Q_matrix, np.diag([1.0, 7e-5]))
    assert cfg.lqr.R == 5e-2
    assert (cfg.schedule.k_min, cfg.schedule.k_max) == (30.0, 300.0)
    assert (cfg.profile.kind, cfg.profile.k0, cfg.profile.lam) == ("sinh", 30.0, 0.0413)
    assert math.isclose(cfg.profile.alpha_max, math.radians(10))
    assert cfg.step.levels_Nm == ((0, 1), (4, 5), (9, 10))
    assert cfg.tracking.offsets_Nm == (0, 9)
    assert cfg.tracking.n_freqs == 30
    assert cfg.transparency.n_freqs == 25


def test_defaults_equal_the_shipped_paper_config():
    shipped = load_config("paper_sim")
    assert shipped.to_dict() == Config().to_dict()


def test_config_loads_by_path_and_by_name_to_the_same_values():
    by_path = load_config(shipped_configs()["paper_sim"])
    assert by_path.to_dict() == load_config("paper_sim").to_dict()


def test_missing_sections_take_the_defaults(tmp_path):
    cfg = load_config(write(tmp_path, "[lqr]\nR = 0.1\n"))
    assert cfg.lqr.R == 0.1
    assert cfg.actuator == Config().actuator


def test_unknown_key_is_rejected_with_a_suggestion(tmp_path):
    path = write(tmp_path, "[lqr]\nRR = 0.1\n")
    with pytest.raises(ConfigError) as err:
        load_config(path)
    msg = str(err.value)
    assert msg.startswith(f"{path}: lqr.RR: unknown key")
    assert "did you mean 'R'" in msg
    assert "allowed:" in msg


def test_unknown_section_is_rejected(tmp_path):
    with pytest.raises(ConfigError, match=r"actuatr: unknown section.*did you mean 'actuator'"):
        load_config(write(tmp_path, "[actuatr]\nn = 3\n"))


def test_unknown_experiment_subsection_is_rejected(tmp_path):
    with pytest.raises(ConfigError, match=r"experiments\.stepp: unknown section"):
        load_config(write(tmp_path, "[experiments.stepp]\nt_step_s = 0.1\n"))


@pytest.mark.parametrize(
    ("text", "key", "allowed"),
    [
        ("[actuator]\nI_m = -1e-5\n", "actuator.I_m", "1e-09 <= value <= 1 kg m^2"),
        ("[actuator]\nI_m = 0\n", "actuator.I_m", "1e-09 <= value"),
        ("[actuator]\nI_m = 1e-300\n", "actuator.I_m", "1e-09 <= value"),  # overflowed the LQR
        ("[actuator]\nn = 0\n", "actuator.n", "0 < value"),
        ("[actuator]\nn = -43\n", "actuator.n", "0 < value"),
        ("[lqr]\nR = 0\n", "lqr.R", "0 < value"),
        ("[lqr]\nR = -0.05\n", "lqr.R", "0 < value"),
        ("[lqr]\nQ = [[1, 0], [0, -1]]\n", "lqr.Q", "eigenvalues >= 0"),
        ("[lqr]\nQ = [[1, 2], [2, 1]]\n", "lqr.Q", "eigenvalues >= 0"),
        ("[lqr]\nQ = [[1, 0.1], [0, 1]]\n", "lqr.Q", "symmetric"),
        ("[lqr]\nQ = [[1, 0, 0], [0, 1, 0]]\n", "lqr.Q", "[[a, b], ...]"),
        ("[schedule]\nk_min = 300\nk_max = 30\n", "schedule.k_max", "k_max > k_min"),
        ("[schedule]\nk_values = []\n", "schedule.k_values", "strictly increasing"),
        ("[schedule]\nk_values = [30, 100, 90]\n", "schedule.k_values", "strictly increasing"),
        ("[schedule]\nn_points = 1\n", "schedule.n_points", "2 <= value"),
        ("[schedule]\nn_points = 10.5\n", "schedule.n_points", "2 <= value"),
        ('[schedule]\nspacing = "cubic"\n', "schedule.spacing", "'linear', 'log'"),
        ('[actuator]\ninput = "voltage"\n', "actuator.input", "'current', 'torque'"),
        ('[profile]\nk0 = "thirty"\n', "profile.k0", "0 < value"),
        ("[profile]\nalpha_max_deg = 200\n", "profile.alpha_max_deg", "< 180 deg"),
        ('[profile]\nkind = "polynomial"\n', "profile.coeffs", "odd coefficients"),
        ("[controller]\nsampled = 1\n", "controller.sampled", "true, false"),
        (
            "[experiments.step]\nt_step_s = 1.0\nduration_s = 0.6\n",
            "experiments.step.t_step_s",
            "0 <= t_step_s < 0.6 s",
        ),
        (
            "[experiments.tracking]\nf_min_hz = 10\nf_max_hz = 5\n",
            "experiments.tracking.f_max_hz",
            "f_max_hz > 10 Hz",
        ),
        (  # a -3 dB crossing two grid points bracket 200,000x apart is interpolated, not found
            "[experiments.tracking]\nf_max_hz = 100000\nn_freqs = 2\n",
            "experiments.tracking.n_freqs",
            "n_freqs >= 7: at most a decade between test frequencies",
        ),
        (
            "[experiments.transparency]\nf_min_hz = 0.5\nf_max_hz = 5000.1\nn_freqs = 5\n",
            "experiments.transparency.n_freqs",
            "n_freqs >= 6",
        ),
    ],
)
def test_out_of_range_value_names_file_field_and_allowed_range(tmp_path, text, key, allowed):
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as err:
        load_config(path)
    msg = str(err.value)
    assert msg.startswith(f"{path}: {key}"), msg
    assert "(allowed: " in msg, msg
    assert allowed in msg, msg
    assert "\n" not in msg


def test_nan_is_rejected(tmp_path):
    with pytest.raises(ConfigError, match=r"actuator\.g_m: must be finite"):
        load_config(write(tmp_path, "[actuator]\ng_m = nan\n"))


def test_invalid_toml_names_the_file_and_line(tmp_path):
    path = write(tmp_path, "[lqr]\nR = = 3\n")
    with pytest.raises(ConfigError, match=r"invalid TOML.*line 2"):
        load_config(path)


def test_unknown_config_name_lists_the_shipped_ones():
    with pytest.raises(ConfigError, match=r"no such config.*paper_sim"):
        load_config("paper_simm")


def test_set_override_changes_a_field_and_is_validated():
    cfg = load_config(
        "paper_sim",
        overrides=["lqr.R=0.1", "schedule.spacing=log", "experiments.step.levels_Nm=[[1, 2]]"],
    )
    assert cfg.lqr.R == 0.1
    assert cfg.schedule.spacing == "log"
    assert cfg.step.levels_Nm == ((1.0, 2.0),)
    with pytest.raises(
        ConfigError, match=r"^--set: lqr\.R: -1 is out of range \(allowed: 0 < value"
    ):
        load_config("paper_sim", overrides=["lqr.R=-1"])


def test_a_cross_field_error_a_set_caused_names_the_set_and_one_the_file_caused_the_file(
    tmp_path,
):
    """A check between two fields names one of them: it is the --set's doing when the file
    alone passes, whichever of the two the --set changed."""
    with pytest.raises(ConfigError, match=r"^--set: schedule\.k_max: 300 is not above k_min"):
        load_config("paper_sim", overrides=["schedule.k_min=500"])
    path = write(tmp_path, "[schedule]\nk_min = 300\nk_max = 30\n")
    with pytest.raises(ConfigError) as err:
        load_config(path, overrides=["lqr.R=0.1"])
    assert str(err.value).startswith(f"{path}: schedule.k_max")


def test_a_config_with_overrides_names_them_in_its_source():
    cfg = load_config("paper_sim", overrides=["lqr.R=0.1"])
    assert cfg.source.endswith("paper_sim.toml (with --set lqr.R=0.1)")
    assert load_config("paper_sim").source.endswith("paper_sim.toml")


def test_study_error_caused_by_an_override_names_the_override():
    from nsea_control import step_study

    cfg = load_config("paper_sim", overrides=["profile.lam=10"])  # torque range +-5.2 Nm
    with pytest.raises(ConfigError, match=r"with --set profile\.lam=10\): experiments\.step"):
        step_study(cfg)


def test_set_override_of_a_matrix_is_parsed_as_toml():
    cfg = load_config("paper_sim", overrides=["lqr.Q=[[2, 0], [0, 1e-4]]"])
    np.testing.assert_array_equal(cfg.lqr.Q_matrix, np.diag([2.0, 1e-4]))


@pytest.mark.parametrize(
    ("item", "pattern"),
    [
        ("lqr.RR=1", r"lqr\.RR: unknown key.*did you mean 'R'"),
        ("lqrr.R=1", r"lqrr\.R: unknown section"),
        ("lqr.R", r"expected section\.key=value"),
        ("experiments.step=1", r"experiments\.step: is a section, not a key.*KEY one of levels_Nm"),
    ],
)
def test_bad_set_override_is_rejected(item, pattern):
    with pytest.raises(ConfigError, match=pattern):
        parse_override(item)


def test_relative_csv_path_resolves_against_the_config_folder(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "t.csv").write_text("alpha_rad,tau_Nm\n0,0\n0.1,3\n")
    cfg = load_config(write(tmp_path / "sub", '[profile]\nkind = "table"\ncsv = "t.csv"\n'))
    assert cfg.profile.csv == str((tmp_path / "sub" / "t.csv").resolve())


def test_relative_csv_path_given_with_set_resolves_against_the_working_folder(
    tmp_path, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    cfg = load_config("paper_sim", overrides=["profile.csv=data/t.csv"])
    assert cfg.profile.csv == str((tmp_path / "data" / "t.csv").resolve())


def test_dump_config_reads_back_to_an_equal_config(tmp_path):
    cfg = load_config("paper_sim", overrides=["lqr.R=0.2", "controller.current_limit_A=5"])
    again = load_config(write(tmp_path, dump_config(cfg)))
    assert again.to_dict() == cfg.to_dict()


def test_params_validate_when_built_directly_from_python():
    from nsea_control import ActuatorParams

    with pytest.raises(ConfigError, match=r"actuator\.I_m: -1 is out of range"):
        ActuatorParams(I_m=-1)
