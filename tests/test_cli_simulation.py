"""`nsea step`, `nsea bode`, `nsea transparency`: files, summary records, rows, exit status."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from nsea_control.cli import main

# The paper's actuator (SPEC section 3) and LQR weights, typed here so that the expectations
# below do not come from the code under test.
I_M, R_M, G_M, N_GEAR = 8.32e-5, 1.5e-4, 5.25e-2, 43.0
Q, R = np.diag([1.0, 7e-5]), 5e-2
K0, LAM = 30.0, 0.0413  # sinh profile of paper_sim


def lqr_loop(k_plant: float, k_design: float):
    """Eq 8 at stiffness ``k_plant`` under python-control's LQR designed at ``k_design``:
    ``(A_cl, b, N_FF)`` of ``x' = A_cl x + b N_FF tau_ref``, ``x = [tau, tau']``."""
    import control as ct

    def plant(k):
        A = np.array([[0.0, 1.0], [-k / (I_M * N_GEAR**2), -R_M / I_M]])
        return A, np.array([[0.0], [k * G_M / (I_M * N_GEAR)]])

    K, _, _ = ct.lqr(*plant(k_design), Q, R)
    A, B = plant(k_plant)
    N_FF = K[0, 0] + 1 / (G_M * N_GEAR)  # eq 9
    return A - B @ K, B, N_FF


def tracking_bandwidth_hz(k_plant: float, k_design: float) -> float:
    """-3 dB frequency of tau_ref -> tau (its DC gain is 1), by bisection on |H(j w)|."""
    A, B, N_FF = lqr_loop(k_plant, k_design)
    a0, a1, b0 = -A[1, 0], -A[1, 1], B[1, 0] * N_FF

    def gain(w):
        return abs(b0 / complex(a0 - w * w, a1 * w))

    lo, hi = 1e-3, 1e5
    for _ in range(200):
        mid = np.sqrt(lo * hi)
        lo, hi = (mid, hi) if gain(mid) > 1 / np.sqrt(2) else (lo, mid)
    return lo / (2 * np.pi)


def transparency_error_amp(k: float, freqs_hz, v_amp: float) -> np.ndarray:
    """|tau| [Nm] for an imposed output velocity of amplitude ``v_amp``: alpha = theta/n - q,
    so the loop gives tau = -k (s + c) / (s^2 + (c + b N2) s + a + b N1) q'."""
    A, _, _ = lqr_loop(k, k)
    c = R_M / I_M
    s = 2j * np.pi * np.asarray(freqs_hz)
    return np.abs(-k * (s + c) / (s * s - A[1, 1] * s - A[1, 0])) * v_amp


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
    assert err.startswith("error: ")
    assert "paper_sim.toml (with --set lqr.R=1e-9): simulation.dt_s: 0.0001 s is too large" in err
    assert err.count("\n") == 1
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
    # what the model predicts: the linear SEAs their own loop's -3 dB frequency (7.2 and 16.9
    # Hz), the scheduled loop that of the linearisation at its offset (k(0) = 30, k(9 Nm) = 220)
    k9 = K0 * np.sqrt(1 + (9.0 / (K0 * LAM)) ** 2)
    expected = {
        ("linear_k30", 0.0): (tracking_bandwidth_hz(30, 30), 0.02),
        ("linear_k30", 9.0): (tracking_bandwidth_hz(30, 30), 0.02),
        ("linear_k300", 0.0): (tracking_bandwidth_hz(300, 300), 0.02),
        ("linear_k300", 9.0): (tracking_bandwidth_hz(300, 300), 0.02),
        ("nonlinear", 0.0): (tracking_bandwidth_hz(K0, K0), 0.05),
        ("nonlinear", 9.0): (tracking_bandwidth_hz(k9, k9), 0.05),
    }
    assert expected["linear_k30", 0.0][0] == pytest.approx(7.18, abs=0.02)
    for r in results:
        assert {"plant", "offset_Nm", "bandwidth_hz", "linearised_bandwidth_hz"} <= set(r)
        want, tol = expected[r["plant"], r["offset_Nm"]]
        assert r["bandwidth_hz"] == pytest.approx(want, rel=tol), r
        assert r["linearised_bandwidth_hz"] == pytest.approx(want, rel=0.01), r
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
        # what the model predicts: the error of the loop linearised at the reference (0.5
        # rad/s velocity amplitude); the linear SEAs are linear, the scheduled loop nearly so
        k = {"linear_k30": 30.0, "linear_k300": 300.0}.get(r["plant"])
        if k is None:
            k = K0 * np.sqrt(1 + (r["tau_ref_Nm"] / (K0 * LAM)) ** 2)
        want = transparency_error_amp(k, r["freq_hz"], 0.5)
        tol = 1e-3 if r["plant"] != "nonlinear" else 0.02
        np.testing.assert_allclose(r["error_amp_Nm"], want, rtol=tol, err_msg=str(r["plant"]))
    assert "peak error" in out
