"""The datasheet: torque-bandwidth map, feasible amplitude, output impedance, limits.

Each study is checked against an independent reference (python-control's bandwidth of the
linearised loop, closed forms of the small-signal loop and of the motor, a simulation where the
CJT-style feasibility line is wrong); cells and entries the config cannot support are marked
with their reason, never filled; ``nsea datasheet`` writes a page that renders in a browser and
a PDF.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess

import control as ct
import numpy as np
import pytest
from _tools import missing_tool

from nsea_control.build import actuator_model, linear_profile, scheduled_controller
from nsea_control.cli import main
from nsea_control.config import load_config
from nsea_control.controllers import FixedGainLQR
from nsea_control.experiments import comparison_plants, linearised_closed_loop
from nsea_control.sim import simulate
from nsea_control.sim.signals import SineSignal
from nsea_control.studies.feasible import cjt_line, current_per_torque, feasible_amplitude
from nsea_control.studies.impedance import active_bands, output_impedance
from nsea_control.studies.limits import actuator_limits, torque_speed_envelope
from nsea_control.studies.registry import registry
from nsea_control.studies.torque_bandwidth import UNREACHABLE, torque_bandwidth_map

PAPER = load_config("paper_sim")


def test_every_registered_study_gives_headline_tables_figures_and_a_json_summary():
    assert list(registry("datasheet")) == ["torque_bandwidth", "feasible", "impedance", "limits"]
    assert list(registry("report")) == [
        "element",
        "gains",
        "step",
        "bode",
        "transparency",
        "certify",
    ]
    for name in ("feasible", "impedance", "limits"):
        r = registry()[name].run(PAPER)
        assert r.headline()
        assert all(t.rows for t in r.tables())
        json.dumps(r.summary())


def test_small_amplitude_map_bandwidth_is_the_linearised_loops_as_python_control_gives_it():
    m = torque_bandwidth_map(PAPER, preloads_Nm=[0.0, 9.0], amplitudes_Nm=[0.2, 15.0],
                             freqs_hz=np.geomspace(2.0, 60.0, 16), progress=False)  # fmt: skip
    plant = comparison_plants(PAPER)[0]
    for i, t0 in enumerate(m.preloads_Nm):
        ref = ct.bandwidth(linearised_closed_loop(PAPER, plant, float(t0))) / (2 * np.pi)
        assert m.linearised_hz[i] == pytest.approx(ref, rel=1e-6)
        assert m.bandwidth_hz[i, 0] == pytest.approx(ref, rel=0.03)  # 0.2 Nm: small signal
    assert np.all(np.isfinite(m.bandwidth_hz))  # +-15 Nm fits the +-42 Nm spring at both


def test_cells_the_spring_cannot_carry_are_marked_with_their_reason_never_filled():
    m = torque_bandwidth_map(PAPER, preloads_Nm=[40.0], amplitudes_Nm=[0.5, 5.0],
                             freqs_hz=np.geomspace(2.0, 60.0, 6), progress=False)  # fmt: skip
    assert m.reason[0, 1] == UNREACHABLE
    assert np.isnan(m.bandwidth_hz[0, 1])
    assert m.tables()[0].rows[0][-1] == UNREACHABLE
    assert m.summary()["bandwidth_hz"][0][1] is None


def test_the_feasible_current_bound_is_the_static_limit_at_dc_and_rises_towards_resonance():
    cfg = load_config("prototype_200hz")
    s = feasible_amplitude(cfg, preloads_Nm=[2.0], freqs_hz=[1e-3, 1.0])
    a = cfg.actuator
    assert s.current_bound[0, 0] == pytest.approx(a.g_m * a.n * 10.0, rel=1e-6)
    k = s.stiffness_Nm_per_rad[0]
    w_r = np.sqrt(k / (a.I_m * a.n**2))
    below = 0.8 * w_r
    ratio = abs(current_per_torque(below, k, cfg)) * a.g_m * a.n
    damping = below * a.R_m * a.n**2 / k
    assert ratio == pytest.approx(abs(1 - 0.64 + 1j * damping), rel=1e-9)
    assert ratio < 0.5  # the current per torque falls below resonance: the bound rises


def test_below_resonance_the_cjt_line_is_wrong_and_ours_holds_in_simulation():
    """A linear SEA driven open loop by the current a torque sine needs, at 0.8 of the
    locked-output resonance: an amplitude 2.3x the CJT-style line's is reached with the current
    within its limit, as our bound says."""
    cfg = PAPER
    a = cfg.actuator
    k, i_max = 30.0, 2.0
    w = 0.8 * np.sqrt(k / (a.I_m * a.n**2))
    c = complex(current_per_torque(w, k, cfg))
    ours = i_max / abs(c)
    cjt = float(cjt_line(w, k, i_max, cfg))
    assert ours > 2.5 * cjt
    A = 0.9 * ours
    lin = linear_profile(k, 3 * A / k)
    model = actuator_model(cfg, spring=lin)
    ff = FixedGainLQR(name="ff", profile=lin, N1=0.0, N2_fixed=0.0, N_FF=c.real, k_design=k,
                      current_limit_A=i_max)  # fmt: skip
    f = w / (2 * np.pi)
    G = c.real / c  # tau / tau_ref of the open-loop drive
    x0 = np.array([[a.n * A * G.imag / k, a.n * A * w * G.real / k]])
    dt = 1e-4
    n = round(12 / f / dt)
    sim = simulate(model, ff, SineSignal(0.0, A, f), n_steps=n, dt=dt, x0=x0,
                   record=("tau", "current"))  # fmt: skip
    tail = sim.t[0] > sim.t[0, -1] - 2 / f
    tau, t = sim.tau[0][tail], sim.t[0][tail]
    basis = np.stack([np.sin(w * t), np.cos(w * t)], axis=1)
    amp = np.hypot(*np.linalg.lstsq(basis, tau, rcond=None)[0])
    assert amp == pytest.approx(A * abs(G), rel=0.01)  # the in-phase current: |G| = 0.96
    assert amp > 2.2 * cjt  # the CJT-style line says 4.5 Nm is the most this current gives
    assert np.max(np.abs(sim.current[0])) <= i_max * (1 + 1e-9)


def test_the_output_impedance_is_the_closed_form_of_the_linearised_loop():
    t0 = 5.0
    z = output_impedance(PAPER, preloads_Nm=[t0], freqs_hz=np.geomspace(0.5, 90.0, 40))
    gs = scheduled_controller(PAPER)
    prof = gs.profile
    k = float(prof.k_of_tau(t0))
    a = PAPER.actuator
    N1, N2 = gs.N1, float(gs.N2(k))
    s = 2j * np.pi * z.freqs_hz
    D = (a.I_m * s**2 + a.R_m * s) * a.n / k + a.g_m * (N1 + N2 * s) + 1 / a.n
    Z = a.n * (a.I_m * s + a.R_m) / D
    np.testing.assert_allclose(z.Z_continuous[0], Z, rtol=1e-6)
    assert z.bands("continuous") == [[]]  # this LQR loop is passive
    assert z.bands("sampled")[0]  # sampled at 200 Hz it is not, near Nyquist


def test_active_bands_are_the_contiguous_runs_of_negative_real_part():
    f = np.arange(1.0, 9.0)
    assert active_bands(f, np.array([1, -1, -1, 1, 1, -1, 1, -1])) == [(2.0, 3.0), (6.0, 6.0),
                                                                       (8.0, 8.0)]  # fmt: skip


def test_the_torque_speed_envelope_meets_the_stall_torque_and_the_no_load_speed():
    cfg = load_config("prototype_200hz")
    a, m = cfg.actuator, cfg.motor
    eta = cfg.gearbox.efficiency
    stall = torque_speed_envelope(cfg, 10.0, [0.0])[0]
    assert stall == pytest.approx(a.n * eta * a.g_m * 10.0)
    w0 = m.V_bus / (a.g_m * a.n)
    assert torque_speed_envelope(cfg, 10.0, [w0])[0] == 0.0
    lim = actuator_limits(cfg)
    assert lim.ratings is not None
    assert lim.no_load_speed_rad_s == pytest.approx(w0)


def test_the_spring_energy_of_the_sinh_profile_is_its_closed_form():
    lim = actuator_limits(PAPER)
    p = PAPER.profile
    lam, k0 = p.lam, p.k0
    alpha_max = np.radians(p.alpha_max_deg)
    assert lim.energy_J.max() == pytest.approx(k0 * lam**2 * (np.cosh(alpha_max / lam) - 1),
                                               rel=1e-5)  # fmt: skip


def test_a_config_without_motor_data_says_what_it_left_out_and_why():
    lim = actuator_limits(PAPER)
    assert set(lim.left_out()) == {"torque ratings", "torque-speed envelope"}
    assert "[motor]" in lim.left_out()["torque ratings"]
    f = feasible_amplitude(PAPER)
    assert "voltage bound" in f.left_out()
    assert f.voltage_bound is None


def _browser_check(page, tmp_path):
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        missing_tool("no chromium on PATH: install it with `make browser`")
    cmd = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
           f"--user-data-dir={tmp_path / 'profile'}", "--virtual-time-budget=5000",
           "--dump-dom", page.resolve().as_uri()]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=90, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    body = re.search(r"<body([^>]*)>", proc.stdout)
    return dict(re.findall(r'(data-[a-z-]+)="([^"]*)"', body.group(1)))


def test_nsea_datasheet_writes_html_pdf_and_summary_and_the_page_renders(tmp_path, capsys):
    out = tmp_path / "ds"
    assert main(["datasheet", "prototype_200hz", "--out", str(out), "--no-progress",
                 "--only", "feasible,impedance,limits"]) == 0  # fmt: skip
    s = json.loads((out / "summary.json").read_text())
    assert set(s["headlines"]) == {"feasible", "impedance", "limits"}
    assert s["limits"]["rated_torque_Nm"] > 0
    pdf = (out / "datasheet.pdf").read_bytes()
    assert pdf.startswith(b"%PDF")
    assert pdf.count(b"/Type /Page") >= 7
    page = out / "datasheet.html"
    attrs = _browser_check(page, tmp_path)
    assert attrs["data-check"] == "done"
    assert attrs["data-images-loaded"] == attrs["data-images-total"] != "0"
    assert attrs["data-tables-empty"] == "0"
    assert "Feasible torque amplitude" in capsys.readouterr().out


def test_nsea_datasheet_refuses_an_unknown_topic_in_one_line(capsys):
    assert main(["datasheet", "paper_sim", "--only", "bandwidth"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--only" in err
    assert "torque_bandwidth, feasible" in err
    assert "\n" not in err


def test_nsea_compare_puts_a_linear_sea_beside_the_progressive_one(tmp_path, capsys):
    lin = tmp_path / "linear_k30.toml"
    lin.write_text('[profile]\nkind = "polynomial"\ncoeffs = [30.0]\nalpha_max_deg = 20.0\n')
    out = tmp_path / "cmp"
    assert main(["compare", "paper_sim", str(lin), "--out", str(out), "--no-progress"]) == 0
    s = json.loads((out / "summary.json").read_text())
    m = s["metrics"]
    assert s["designs"] == ["paper_sim", "linear_k30"]
    assert m["peak stiffness"]["linear_k30"] == pytest.approx(30.0)
    assert m["peak stiffness"]["paper_sim"] > 30 * m["peak stiffness"]["linear_k30"]
    lo, hi = (m[f"small-signal bandwidth{x}"]["linear_k30"]
              for x in (" at the preload nearest 0", ", highest"))  # fmt: skip
    assert lo == pytest.approx(hi, rel=1e-9)  # a linear spring: one bandwidth at every preload
    assert m["rated output torque"]["paper_sim"] is None  # no motor data: left out, not faked
    assert {p.name for p in out.glob("compare_*.png")} == {f"compare_{i}.png" for i in (1, 2, 3)}


def test_nsea_compare_needs_two_configs(capsys):
    assert main(["compare", "paper_sim", "--out", "/tmp/never-written-nsea-compare"]) == 2
    assert "two or more configs" in capsys.readouterr().err
