"""`nsea gains` and the CLI conventions: outputs, summary keys, one-line errors, exit 2."""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys

import numpy as np
import pytest
import scipy.io

from nsea_control.cli import main


def run(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_gains_writes_every_promised_file_with_its_keys(tmp_path, capsys):
    status, out, _ = run(capsys, "gains", "paper_sim", "--out", str(tmp_path / "g"))
    assert status == 0
    files = {p.name for p in (tmp_path / "g").iterdir()}
    assert files == {
        "gains.csv",
        "summary.json",
        "schedule.h",
        "schedule.json",
        "gains.png",
        "gains.mat",
        "manifest.json",
    }
    summary = json.loads((tmp_path / "g" / "summary.json").read_text())
    assert {"N1", "N_FF", "k_min", "k_max", "n_points", "engine", "fit"} <= set(summary)
    assert set(summary["fit"]) >= {"form", "params", "max_rel_error"}
    assert summary["k_min"] == 30
    assert summary["k_max"] == 300
    assert summary["n_points"] == 100
    assert summary["fit"]["max_rel_error"] < 0.01
    assert summary["N_FF"] == pytest.approx(summary["N1"] + 1 / (5.25e-2 * 43))
    with open(tmp_path / "g" / "gains.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["k_Nm_per_rad", "N1", "N2", "N2_fit"]
    table = np.array(rows[1:], dtype=float)
    assert table.shape == (100, 4)
    np.testing.assert_allclose(table[:, 3], table[:, 2], rtol=0.01)
    assert (tmp_path / "g" / "gains.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    mat = scipy.io.loadmat(tmp_path / "g" / "gains.mat")
    np.testing.assert_allclose(mat["N2"].ravel(), table[:, 2], rtol=1e-15)
    assert float(mat["N_FF"].squeeze()) == pytest.approx(summary["N_FF"], rel=1e-15)
    coverage = summary["profile_coverage"]
    assert coverage["tau_at_k_max_Nm"] == pytest.approx(12.34, abs=0.01)  # sinh: k = 300 at 12.3 Nm
    assert "N_FF" in out
    assert "results in" in out


def test_gains_with_python_control_engine_gives_the_same_table(tmp_path, capsys):
    assert run(capsys, "gains", "--out", str(tmp_path / "a"))[0] == 0
    assert run(capsys, "gains", "--engine", "python-control", "--out", str(tmp_path / "b"))[0] == 0
    a = np.loadtxt(tmp_path / "a" / "gains.csv", delimiter=",", skiprows=1)
    b = np.loadtxt(tmp_path / "b" / "gains.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(a[:, :3], b[:, :3], rtol=1e-9)
    assert json.loads((tmp_path / "b" / "summary.json").read_text())["engine"] == "python-control"


def test_set_overrides_reach_the_design(tmp_path, capsys):
    status, _, _ = run(
        capsys,
        "gains",
        "--set",
        "schedule.n_points=7",
        "--set",
        "lqr.R=0.1",
        "--out",
        str(tmp_path / "g"),
    )
    assert status == 0
    summary = json.loads((tmp_path / "g" / "summary.json").read_text())
    assert summary["n_points"] == 7
    assert summary["N1"] == pytest.approx(
        np.sqrt(1 / (5.25e-2 * 43) ** 2 + 10) - 1 / (5.25e-2 * 43)
    )


BAD_CONFIGS = {
    "Q not PSD": ("[lqr]\nQ = [[1, 0], [0, -1]]\n", "lqr.Q"),
    "R zero": ("[lqr]\nR = 0\n", "lqr.R"),
    "negative inertia": ("[actuator]\nI_m = -8e-5\n", "actuator.I_m"),
    "zero gear ratio": ("[actuator]\nn = 0\n", "actuator.n"),
    "empty grid": ("[schedule]\nk_values = []\n", "schedule.k_values"),
    "decreasing grid": ("[schedule]\nk_values = [300, 30]\n", "schedule.k_values"),
    "typo key": ("[lqr]\nQq = 1\n", "lqr.Qq"),
}


@pytest.mark.parametrize("case", list(BAD_CONFIGS))
def test_bad_config_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys, case):
    text, key = BAD_CONFIGS[case]
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text)
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    (out_dir / "summary.json").write_text("earlier")
    status, _out, err = run(capsys, "gains", str(cfg), "--out", str(out_dir))
    assert status == 2
    assert err.count("\n") == 1
    assert err.startswith(f"error: {cfg}: {key}: ")
    assert "(allowed: " in err
    assert [p.name for p in out_dir.iterdir()] == ["summary.json"]
    assert (out_dir / "summary.json").read_text() == "earlier"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml", "out"]


def test_malformed_profile_csv_names_the_line_and_exits_2(tmp_path, capsys):
    (tmp_path / "p.csv").write_text("alpha_rad,tau_Nm\n0,0\n0.1;3\n")
    cfg = tmp_path / "c.toml"
    cfg.write_text('[profile]\nkind = "table"\ncsv = "p.csv"\n')
    from nsea_control import load_config, profile_from_config
    from nsea_control.exceptions import ConfigError

    with pytest.raises(ConfigError, match=r"p\.csv: line 3: expected 2 fields"):
        profile_from_config(load_config(cfg))
    status, _, err = run(capsys, "gains", str(cfg), "--out", str(tmp_path / "o"))
    assert status == 2
    assert "p.csv: line 3:" in err
    assert err.count("\n") == 1
    assert not (tmp_path / "o").exists()


def test_bad_set_value_exits_2(tmp_path, capsys):
    status, _, err = run(
        capsys, "gains", "--set", "schedule.k_min=-3", "--out", str(tmp_path / "o")
    )
    assert status == 2
    assert err.startswith("error: --set: schedule.k_min: -3 is out of range")


def test_every_subcommand_has_complete_help(capsys):
    import argparse

    from nsea_control.cli import COMMANDS, build_parser

    parser = build_parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    assert len(sub.choices) == len(COMMANDS)
    with pytest.raises(SystemExit) as exc:
        parser.parse_args(["--help"])
    assert exc.value.code == 0
    top = capsys.readouterr().out
    for name, subparser in sub.choices.items():
        assert name in top
        assert subparser.description, f"nsea {name} has no description"
        for action in subparser._actions:
            assert action.help, f"nsea {name}: option {action.dest} has no help text"
        with pytest.raises(SystemExit):
            parser.parse_args([name, "--help"])
        assert "usage: nsea " + name in capsys.readouterr().out


def test_config_command_prints_a_config_that_reads_back(tmp_path, capsys):
    status, out, _ = run(capsys, "config", "paper_sim", "--set", "lqr.R=0.3")
    assert status == 0
    (tmp_path / "c.toml").write_text(out)
    from nsea_control import load_config

    assert load_config(tmp_path / "c.toml").lqr.R == 0.3


@pytest.mark.skipif(
    shutil.which("nsea") is None
    and not (sys.prefix and shutil.which("nsea", path=f"{sys.prefix}/bin")),
    reason="console script not installed",
)
def test_console_script_runs_and_exits_2_on_user_error(tmp_path):
    exe = shutil.which("nsea", path=f"{sys.prefix}/bin") or shutil.which("nsea")
    ok = subprocess.run(
        [exe, "gains", "--out", str(tmp_path / "g")], capture_output=True, text=True
    )
    assert ok.returncode == 0, ok.stderr
    bad = subprocess.run([exe, "gains", "--set", "lqr.R=0"], capture_output=True, text=True)
    assert bad.returncode == 2
    assert bad.stderr.strip().splitlines() == [bad.stderr.strip()]
    assert "Traceback" not in bad.stderr


# --- nsea gains --discrete -------------------------------------------------------------------

DISCRETE_FILES = {
    "discrete_gains.csv",
    "discrete_schedule.h",
    "discrete_schedule.json",
    "discrete_gains.mat",
    "discrete_gains.png",
    "summary.json",
    "manifest.json",
}


def test_gains_discrete_writes_every_promised_file_with_its_keys(tmp_path, capsys):
    from nsea_control import Config
    from nsea_control.design import discrete_lqr_sweep_from

    status, out, _ = run(capsys, "gains", "--discrete", "--out", str(tmp_path / "d"))
    assert status == 0
    d = tmp_path / "d"
    assert {p.name for p in d.iterdir()} == DISCRETE_FILES
    summary = json.loads((d / "summary.json").read_text())
    assert (summary["design"], summary["rate_hz"], summary["Ts_s"]) == ("discrete", 200.0, 0.005)
    assert (summary["method"], summary["delay"], summary["delay_samples"]) == ("lqrd", False, 0)
    assert summary["gains"] == ["N1d", "N2d"]
    assert set(summary["fit"]) == {"N1d", "N2d"}
    assert summary["fit"]["N1d"]["form"] == "power"  # [schedule] fit of paper_sim
    assert set(summary["fit_errors"]["N2d"]) == {"power", "rational", "rational2", "lut"}
    assert summary["continuous"]["N1"] == pytest.approx(4.05105, rel=1e-5)
    assert summary["files"] == sorted(DISCRETE_FILES - {"manifest.json"}, key=[
        "discrete_gains.csv", "discrete_schedule.h", "discrete_schedule.json",
        "discrete_gains.mat", "discrete_gains.png", "summary.json"].index)  # fmt: skip
    with open(d / "discrete_gains.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["k_Nm_per_rad", "N1d", "N2d", "N_FFd", "N1d_fit", "N2d_fit", "N_FFd_fit"]
    table = np.array(rows[1:], dtype=float)
    s = discrete_lqr_sweep_from(Config(), Ts=0.005)
    np.testing.assert_array_equal(table[:, 1], s.N1d)  # full precision
    np.testing.assert_array_equal(table[:, 3], s.N_FFd)
    np.testing.assert_allclose(
        table[:, 4], table[:, 1], rtol=1.001 * summary["fit"]["N1d"]["max_rel_error"]
    )
    mat = scipy.io.loadmat(d / "discrete_gains.mat")
    np.testing.assert_array_equal(mat["N2d"].ravel(), s.N2d)
    assert float(mat["rate_hz"].squeeze()) == 200.0
    assert str(mat["method"].squeeze()) == "lqrd"
    assert mat["lut_N1d"].size == 64
    sched = json.loads((d / "discrete_schedule.json").read_text())
    assert (sched["rate_hz"], sched["method"], sched["delay_samples"]) == (200.0, "lqrd", 0)
    assert sched["fits"]["N1d"]["max_rel_error"] == summary["fit"]["N1d"]["max_rel_error"]
    header = (d / "discrete_schedule.h").read_text()
    assert "static inline double nsea_N1d(double k)" in header
    assert "nsea_N_ud" not in header
    assert (d / "discrete_gains.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "N1d: power law worst relative error 3.5 %" in out  # the worst-error report
    assert "discrete design 'lqrd' at 200 Hz" in out
    assert "N1d_fit" in out  # the table


@pytest.mark.parametrize("how", ["flag", "config"])
def test_gains_discrete_with_delay_from_the_flag_or_the_config(tmp_path, capsys, how):
    extra = ["--delay"] if how == "flag" else ["--set", "controller.delay_samples=1"]
    status, out, _ = run(capsys, "gains", "--discrete", *extra, "--set", "schedule.fit=rational2",
                         "--out", str(tmp_path / "d"))  # fmt: skip
    assert status == 0
    summary = json.loads((tmp_path / "d" / "summary.json").read_text())
    assert (summary["delay"], summary["delay_samples"], summary["gains"]) == (
        True, 1, ["N1d", "N2d", "N_ud"])  # fmt: skip
    header = (tmp_path / "d" / "discrete_schedule.h").read_text()
    assert "#define NSEA_D_DELAY_SAMPLES 1" in header
    assert "nsea_N_ud(double k)" in header
    cols = (tmp_path / "d" / "discrete_gains.csv").read_text().splitlines()[0].split(",")
    assert cols == ["k_Nm_per_rad", "N1d", "N2d", "N_ud", "N_FFd", "N1d_fit", "N2d_fit",
                    "N_ud_fit", "N_FFd_fit"]  # fmt: skip
    assert "N_ud: rational2 law" in out


def test_gains_discrete_takes_method_and_rate_from_the_config(tmp_path, capsys):
    status, _, _ = run(capsys, "gains", "--discrete", "--set", "controller.design=dlqr", "--set",
                       "controller.rate_hz=1000", "--out", str(tmp_path / "d"))  # fmt: skip
    assert status == 0
    summary = json.loads((tmp_path / "d" / "summary.json").read_text())
    assert (summary["method"], summary["rate_hz"], summary["Ts_s"]) == ("dlqr", 1000.0, 0.001)
    assert '#define NSEA_D_METHOD "dlqr"' in (tmp_path / "d" / "discrete_schedule.h").read_text()


def test_gains_without_discrete_is_unchanged_by_the_discrete_fields(tmp_path, capsys):
    assert run(capsys, "gains", "--out", str(tmp_path / "a"))[0] == 0
    assert run(capsys, "gains", "--set", "controller.design=lqrd", "--set",
               "controller.delay_samples=1", "--out", str(tmp_path / "b"))[0] == 0  # fmt: skip
    for name in ("gains.csv", "schedule.h"):
        assert (tmp_path / "a" / name).read_text() == (tmp_path / "b" / name).read_text()


def test_gains_discrete_default_folder_is_its_own(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert run(capsys, "gains", "--discrete")[0] == 0
    assert (tmp_path / "results" / "gains_discrete" / "discrete_schedule.h").is_file()
    assert not (tmp_path / "results" / "gains").exists()


def test_gains_help_documents_the_discrete_flags(capsys):
    with pytest.raises(SystemExit):
        main(["gains", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--discrete" in text
    assert "--delay" in text
    assert "[controller] rate_hz" in text
    assert "discrete_schedule.h" in text
    assert "'lqrd' when" in text
