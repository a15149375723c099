"""``nsea element`` and ``nsea design-space``: outputs, summary keys, bad input."""

from __future__ import annotations

import csv
import json
import math

import pytest

from nsea_control.cli import main

SUMMARY_KEYS = {
    "peak_torque_Nm",
    "k0_Nm_per_rad",
    "k_max_Nm_per_rad",
    "stiffness_ratio",
    "alpha_max_deg",
    "n_magnets",
    "magnet_volume_mm3",
    "element_volume_mm3",
    "torque_density_Nm_per_mm3",
    "stiffness_density_Nm_per_rad_mm3",
}
KEYS_3D = {"peak_torque_3d_Nm", "k0_3d_Nm_per_rad", "slice_vs_3d_max_rel_diff"}


@pytest.fixture(autouse=True)
def _tmp_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("NSEA_CACHE_DIR", str(tmp_path / "cache"))


def test_nsea_element_writes_summary_profile_and_figure(tmp_path, capsys):
    out = tmp_path / "el"
    assert main(["element", "prototype_box", "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert SUMMARY_KEYS <= set(s)
    assert not KEYS_3D & set(s)
    assert s["n_magnets"] == 12
    assert s["magnet_volume_mm3"] == pytest.approx(30 * 12 * 12)
    assert s["element_volume_mm3"] == pytest.approx(math.pi * 60**2 * 12)
    assert s["stiffness_ratio"] == pytest.approx(s["k_max_Nm_per_rad"] / s["k0_Nm_per_rad"])
    # at contact every slice of the closing pairs carries the quoted 90 N at its radius: the
    # closing side gives N F0 (R1 + R2)/2 = 12.15 Nm; the opening side (gaps >= 10 mm) takes a
    # little back. A factor 2 anywhere in eqs 4-6 or the scaling fails both lines.
    closing = 3 * 90.0 * (0.030 + 0.060) / 2
    assert 0.9 * closing < s["peak_torque_Nm"] < closing
    assert s["peak_torque_Nm"] == pytest.approx(11.30, rel=0.005)  # regression value
    assert s["k0_Nm_per_rad"] == pytest.approx(32.09, rel=0.01)
    assert s["torque_density_Nm_per_mm3"] == pytest.approx(
        s["peak_torque_Nm"] / s["element_volume_mm3"]
    )
    rows = list(csv.reader((out / "profile.csv").read_text().splitlines()))
    assert rows[0] == ["alpha_rad", "tau_Nm", "k_Nm_per_rad"]
    assert len(rows) == 402
    assert (out / "element.png").stat().st_size > 1000
    assert "peak torque" in capsys.readouterr().out


def test_nsea_element_3d_adds_the_comparison(tmp_path):
    out = tmp_path / "el3"
    assert main(["element", "arc_r40", "--method", "3d", "--n-alpha", "11", "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert SUMMARY_KEYS | KEYS_3D <= set(s)
    assert s["slice_vs_3d_max_rel_diff"] < 0.10
    assert (out / "slice_vs_3d.png").is_file()


@pytest.mark.slow
def test_nsea_design_space_writes_the_tables(tmp_path):
    out = tmp_path / "ds"
    assert main(["design-space", "--out", str(out)]) == 0
    for shape in ("box", "arc"):
        rows = list(csv.reader((out / f"table_{shape}.csv").read_text().splitlines()))
        assert rows[0] == [
            "R2_mm",
            "magnet_volume_mm3",
            "tau_max_Nm",
            "k0_Nm_per_rad",
            "tau_density_Nm_per_mm3",
            "k_density_Nm_per_rad_mm3",
        ]
        assert float(rows[1][0]) == 50.0
        assert float(rows[-1][0]) == 250.0
        assert (out / f"table_{shape}.png").is_file()
    for name in ("beta_max.png", "n_study.png", "n_study.csv", "summary.json"):
        assert (out / name).is_file()


def test_nsea_gains_accepts_an_element_config(tmp_path):
    assert main(["gains", "prototype_box", "--out", str(tmp_path / "g")]) == 0


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--set", "element.grade=N99"], "element.grade"),
        (["--set", "element.h_mm=-2"], "element.h_mm"),
        (["--set", "element.alpha_max_deg=60"], "pi/N"),
        (["--set", "element.quoted_max_force_N=0"], "quoted_max_force_N"),
        (["--set", "element.a_mm=20"], "overlap"),
        (
            [
                "--set",
                "element.force_source=vendor",
                "--set",
                "element.vendor_csv=/nonexistent.csv",
            ],
            "error: --set: element.vendor_csv: no such file: /nonexistent.csv",
        ),
    ],
)
def test_bad_element_input_exits_2_with_one_line(tmp_path, capsys, argv, needle):
    out = tmp_path / "bad"
    assert main(["element", "prototype_box", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert needle in err
    assert err.count("\n") == 1
    assert not out.exists()


def test_non_monotonic_vendor_csv_exits_2_naming_the_line(tmp_path, capsys):
    p = tmp_path / "v.csv"
    p.write_text("gap_mm,force_N\n0,100\n1,120\n30,1\n")
    argv = ["element", "--set", "element.force_source=vendor", "--set", f"element.vendor_csv={p}"]
    assert main([*argv, "--out", str(tmp_path / "o")]) == 2
    assert "line 3" in capsys.readouterr().err


def test_config_without_element_exits_2(tmp_path, capsys):
    assert main(["element", "paper_sim", "--out", str(tmp_path / "o")]) == 2
    assert "no [element] section" in capsys.readouterr().err


def test_nsea_element_fits_measured_data_against_the_model(tmp_path):
    import numpy as np

    from nsea_control import ElementParams
    from nsea_control.element import element_profile

    model = element_profile(ElementParams(a_mm=12, b_mm=30, h_mm=12, quoted_max_force_N=90))
    deg = np.arange(-9.0, 10.0)
    tau = model.tau(np.radians(deg)) * 0.9  # a "measured" element 10 % softer
    p = tmp_path / "static.csv"
    rows = "".join(f"{a:g},{t:.5f}\n" for a, t in zip(deg, tau, strict=True))
    p.write_text("alpha_deg,tau_Nm\n" + rows)
    out = tmp_path / "m"
    assert main(["element", "--measured", str(p), "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["measured_fit_residual_rms_Nm"] < 0.05
    assert s["measured_fit_coeffs"][0] == pytest.approx(0.9 * s["k0_Nm_per_rad"], rel=0.1)
    assert (out / "measured_fit.png").is_file()


@pytest.mark.parametrize(
    ("rows", "needle"),
    [
        ("0,0\n5,1e301\n10,2e301\n", "tau_Nm: reaches 2e+301 Nm (allowed: |tau| <= 1e+06 Nm)"),
        ("0,0\n5,-1\n10,-3\n", "tau_Nm: falls as the deflection grows"),
        ("0,0\n500,1\n1000,3\n", "alpha_deg: reaches 1000 deg (allowed: |deflection| < 180 deg)"),
    ],
)
def test_measured_data_no_spring_could_give_exit_2_naming_the_column(tmp_path, capsys, rows,
                                                                     needle):  # fmt: skip
    """Torques that overflow the fit (it said inf), a torque against the deflection (a sign
    convention flipped: the non-negative fit said nothing) and a deflection past half a turn."""
    p = tmp_path / "static.csv"
    p.write_text("alpha_deg,tau_Nm\n" + rows)
    out = tmp_path / "o"
    assert main(["element", "--measured", str(p), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err == f"error: {p}: {needle}" + err.split(needle, 1)[1]
    assert err.count("\n") == 1
    assert not out.exists()
