"""`nsea analyze`: measured logs through the studies' protocol.

The logs are made by this package's simulator (paper_sim, gain-scheduled controller) and then
degraded as a measurement is: torque-sensor noise (sigma 5 mNm), quantisation (2 mNm), a delay
of 2 samples (2 ms at 1 kHz), an encoder on the output (16 bits per turn). The analysis must
recover the studies' own figures of the noise-free simulation within the bounds stated in each
test (tight enough to catch a wrong factor of 2), handle irregular sample times and missing
rows, refuse every bad log with one line naming its line or column, and its spectral estimate
must give a first-order lag's pole as its bandwidth.
"""

from __future__ import annotations

import itertools
import json
import math
import re

import numpy as np
import pytest

import nsea_control as nc
from nsea_control.build import actuator_model, scheduled_controller
from nsea_control.cli import main
from nsea_control.logs import (
    ChirpTest,
    MotionTest,
    SineTest,
    StepTest,
    analyze_log,
    detect_tests,
    h1_estimate,
    read_log,
    resample_log,
)
from nsea_control.logs.measures import step_records
from nsea_control.model import ImposedMotion
from nsea_control.sim import (
    PiecewiseConstant,
    SineVelocityMotion,
    StepSignal,
    TableSignal,
    simulate,
)

DT = 1e-4
"""Integration step of the simulated logs [s]."""
EVERY = 10
"""Integration steps per logged sample: a 1 kHz log."""
LOG_DT = DT * EVERY
SIGMA = 0.005
"""Torque-sensor noise of the degraded logs [Nm]."""
QUANTUM = 0.002
"""Torque quantisation [Nm]."""
DELAY = 2
"""Delay of the logged torque [samples] (2 ms)."""
Q_QUANTUM = 2 * np.pi / 2**16
"""Output encoder step [rad]."""
LEVELS = [0.0, 1.0, 5.0, 9.0, 4.0]
"""Step sequence: overshoots 5.5, 6.4, 1.8, 1.3 %, each clear of the 2 % settling band (a step
whose overshoot touches the band, 5 -> 4 Nm at 2.3 %, has a settling time that a 1 mNm change
moves by 20 ms: no estimator recovers it from a noisy record)."""
HOLD_S = 0.4
SINE_FREQS = [1.0, 2.0, 4.0, 6.0, 8.0, 10.0, 15.0, 20.0]
MOTION_FREQS = [2.0, 5.0, 10.0, 20.0]


@pytest.fixture(scope="module")
def cfg():
    return nc.load_config("paper_sim")


def degrade(tau, *, seed=0, sigma=SIGMA, quantum=QUANTUM, delay=DELAY):
    """What a torque sensor and its logger make of the spring torque."""
    rng = np.random.default_rng(seed)
    y = np.concatenate([np.full(delay, tau[0]), tau[: tau.size - delay]]) if delay else tau
    return np.round((y + rng.normal(0.0, sigma, y.size)) / quantum) * quantum


def write_log(path, **columns):
    names = list(columns)
    data = np.column_stack([columns[n] for n in names])
    np.savetxt(path, data, delimiter=",", header=",".join(names), comments="", fmt="%.9g")
    return path


def run_table(cfg, times, values):
    """The closed loop under a tabulated reference, logged at 1 kHz."""
    n = round(times[-1] / DT)
    res = simulate(actuator_model(cfg), scheduled_controller(cfg), TableSignal(times, values),
                   n_steps=n - n % EVERY, dt=DT, record=("tau", "tau_ref"),
                   record_every=EVERY)  # fmt: skip
    return res.t[0], res.tau_ref[0], res.tau[0]


def stepped_sine_reference(freqs, *, periods=6, offset=0.0, amp=1.0, pause=0.2):
    """Holds of ``pause`` around back-to-back sines of ``periods`` periods each, from phase 0."""
    parts_t, parts_v, t0 = [], [], 0.0
    hold = np.arange(0.0, pause, DT)
    parts_t.append(hold)
    parts_v.append(np.full(hold.size, offset))
    t0 = pause
    for f in freqs:
        tt = np.arange(0.0, periods / f, DT)
        parts_t.append(t0 + tt)
        parts_v.append(offset + amp * np.sin(2 * np.pi * f * tt))
        t0 += periods / f
    parts_t.append(t0 + hold)
    parts_v.append(np.full(hold.size, offset))
    return np.concatenate(parts_t), np.concatenate(parts_v)


def chirp_reference(f0, f1, duration, *, offset=0.0, amp=1.0, pause=0.2):
    """A logarithmic sweep ``f0 -> f1`` between holds."""
    tt = np.arange(0.0, duration, DT)
    k = np.log(f1 / f0) / duration
    sweep = offset + amp * np.sin(2 * np.pi * f0 * (np.exp(k * tt) - 1) / k)
    hold = np.arange(0.0, pause, DT)
    t = np.concatenate([hold, pause + tt, pause + duration + hold])
    return t, np.concatenate([np.full(hold.size, offset), sweep, np.full(hold.size, offset)])


# --- the simulated logs ----------------------------------------------------------------------
@pytest.fixture(scope="module")
def step_log(cfg, tmp_path_factory):
    times = HOLD_S * np.arange(1, len(LEVELS)) + 0.1
    n = round((times[-1] + HOLD_S) / DT)
    res = simulate(actuator_model(cfg), scheduled_controller(cfg),
                   PiecewiseConstant(times, np.array(LEVELS)), n_steps=n, dt=DT,
                   record=("tau", "tau_ref"), record_every=EVERY)  # fmt: skip
    t, ref, tau = res.t[0], res.tau_ref[0], res.tau[0]
    path = tmp_path_factory.mktemp("logs") / "steps.csv"
    write_log(path, t_s=t, tau_ref_Nm=ref, tau_Nm=degrade(tau))
    study = nc.step_study(cfg, levels=list(itertools.pairwise(LEVELS)),
                          controllers=["gs"], progress=False)  # fmt: skip
    return {"path": path, "t": t, "ref": ref, "tau": tau, "times": times,
            "truth": study.to_dict()["results"]}  # fmt: skip


@pytest.fixture(scope="module")
def sine_log(cfg, tmp_path_factory):
    t, ref, tau = run_table(cfg, *stepped_sine_reference(SINE_FREQS))
    path = tmp_path_factory.mktemp("logs") / "sines.csv"
    write_log(path, t_s=t, tau_ref_Nm=ref, tau_Nm=degrade(tau, seed=1))
    study = nc.tracking_study(cfg, offsets=[0.0], freqs_hz=SINE_FREQS, progress=False,
                              controllers=[scheduled_controller(cfg)])  # fmt: skip
    return {"path": path, "study": study}


@pytest.fixture(scope="module")
def chirp_log(cfg, tmp_path_factory):
    t, ref, tau = run_table(cfg, *chirp_reference(1.0, 40.0, 8.0))
    path = tmp_path_factory.mktemp("logs") / "chirp.csv"
    write_log(path, t_s=t, tau_ref_Nm=ref, tau_Nm=degrade(tau, seed=2))
    return path


@pytest.fixture(scope="module")
def motion_log(cfg, tmp_path_factory):
    """Output velocity 0.5 sin(2 pi f t) at a constant 0 Nm, 6 periods per frequency (whole
    periods from rest: q and q_dot are continuous where the segments meet)."""
    model = actuator_model(cfg).replace(output=ImposedMotion())
    f = np.array(MOTION_FREQS)
    n = np.round(6 / f / DT).astype(int)
    res = simulate(model, scheduled_controller(cfg), StepSignal(0.0, 0.0, 0.0),
                   motion=SineVelocityMotion(0.5, f), n_steps=int(n.max()), dt=DT,
                   n_scenarios=f.size, record=("tau", "tau_ref", "q"),
                   record_every=EVERY)  # fmt: skip
    parts = [(res.t[j][: n[j] // EVERY], res.tau[j][: n[j] // EVERY],
              res.records["q"][j][: n[j] // EVERY]) for j in range(f.size)]  # fmt: skip
    starts = np.concatenate([[0.0], np.cumsum([p[0].size * LOG_DT for p in parts])])
    t = np.concatenate([s + p[0] for s, p in zip(starts, parts, strict=False)])
    tau = np.concatenate([p[1] for p in parts])
    q = np.round(np.concatenate([p[2] for p in parts]) / Q_QUANTUM) * Q_QUANTUM
    path = tmp_path_factory.mktemp("logs") / "motion.csv"
    write_log(path, t_s=t, tau_ref_Nm=np.zeros(t.size), tau_Nm=degrade(tau, seed=3), q_rad=q)
    study = nc.transparency_study(cfg, tau_refs=[0.0], freqs_hz=MOTION_FREQS, progress=False)
    return {"path": path, "study": study}


def by_source(records, source="measured"):
    return [r for r in records if r["source"] == source]


# --- recovering the studies' figures ---------------------------------------------------------
def check_steps(measured, truth, *, rise_ms=1.0, noise=True):
    assert len(measured) == len(truth)
    for m, s in zip(measured, truth, strict=True):
        assert (m["tau_from_Nm"], m["tau_to_Nm"]) == (s["tau_from_Nm"], s["tau_to_Nm"])
        # rise time within 1 ms or 5 % (the delay shifts both crossings alike)
        assert abs(m["rise_time_s"] - s["rise_time_s"]) <= max(rise_ms * 1e-3,
                                                               0.05 * s["rise_time_s"])  # fmt: skip
        # settling from the step: the study's plus the 2 ms delay, within 3 ms or 5 %
        settle = s["settling_time_s"] + DELAY * LOG_DT
        assert abs(m["settling_time_s"] - settle) <= max(3e-3, 0.05 * settle), (m, s)
        # overshoot within 0.5 percentage points (the raw maximum would be ~1.5 pp high)
        assert abs(m["overshoot_pct"] - s["overshoot_pct"]) <= 0.5, (m, s)
        # steady-state error: the mean of the hold's tail, within 4 standard errors
        se = SIGMA / math.sqrt(0.2 * HOLD_S / LOG_DT)
        assert abs(m["steady_state_error_Nm"] - s["steady_state_error_Nm"]) <= 4 * se
        if noise:  # (interpolation onto a grid averages neighbours: less noise)
            assert m["steady_state_error_se_Nm"] == pytest.approx(se, rel=0.25)
            assert m["noise_Nm"] == pytest.approx(math.hypot(SIGMA, QUANTUM / math.sqrt(12)),
                                                  rel=0.2)  # fmt: skip
        assert m["status"] == "ok"


def test_steps_of_a_noisy_delayed_quantised_simulated_log_give_the_step_study_figures(step_log):
    result = analyze_log(step_log["path"])
    assert result.detection.kinds == ("step",)
    steps = result.measured.records()["step"]
    assert [s["t_step_s"] for s in steps] == pytest.approx(HOLD_S * np.arange(1, 5) + 0.1)
    check_steps(steps, step_log["truth"])


def test_a_noise_free_log_gives_the_step_study_figures_to_the_sample(step_log, tmp_path):
    path = write_log(tmp_path / "clean.csv", t_s=step_log["t"], tau_ref_Nm=step_log["ref"],
                     tau_Nm=step_log["tau"])  # fmt: skip
    steps = analyze_log(path).measured.records()["step"]
    for m, s in zip(steps, step_log["truth"], strict=True):
        assert not m["smoothed"]
        # the study integrates at 0.1 ms, the log holds every 1 ms: within a sample's
        # interpolation error of the 1 kHz record
        assert m["rise_time_s"] == pytest.approx(s["rise_time_s"], abs=1e-4)
        assert m["settling_time_s"] == pytest.approx(s["settling_time_s"], abs=5e-4)
        assert m["overshoot_pct"] == pytest.approx(s["overshoot_pct"], abs=0.02)
        assert abs(m["steady_state_error_Nm"]) < 1e-5  # still converging: 2e-6 at 0.4 s


def test_stepped_sines_of_a_simulated_log_give_the_tracking_study_response_and_bandwidth(
    sine_log,
):
    result = analyze_log(sine_log["path"])
    sines = result.detection.of_kind("sine")
    assert [round(x.freq_hz, 3) for x in sines] == SINE_FREQS
    (curve,) = result.measured.bode
    study = sine_log["study"]
    assert curve.method == "stepped_sine"
    assert curve.offset_Nm == pytest.approx(0.0, abs=1e-3)
    np.testing.assert_allclose(curve.freqs_hz, SINE_FREQS, rtol=1e-3)
    # gain within 0.25 dB: 4 sigma of the noise's share of the fundamental over the 2 analysed
    # periods at 20 Hz (-18 dB: 0.125 Nm against 5 mNm on 100 samples; a noise-free log gives
    # the study's gains to 1e-3 dB); phase within 1.5 deg once the 2 ms delay is added to the
    # study's (-360 f d: 14 deg at 20 Hz, a delay the analysis must not hide)
    gain_db = 20 * np.log10(study.gain[0, 0])
    np.testing.assert_allclose(curve.gain_db, gain_db, atol=0.25)
    delay_deg = -360.0 * np.array(SINE_FREQS) * DELAY * LOG_DT
    np.testing.assert_allclose(curve.phase_deg, study.phase_deg[0, 0] + delay_deg, atol=1.5)
    assert curve.bandwidth_hz == pytest.approx(study.bandwidth_hz[0, 0], rel=0.02)


def test_a_chirp_log_gives_the_bandwidth_of_the_stepped_sine_study_with_its_coherence(
    chirp_log, sine_log
):
    result = analyze_log(chirp_log)
    (chirp,) = result.detection.tests
    assert isinstance(chirp, ChirpTest)
    assert chirp.f_lo_hz == pytest.approx(1.0, rel=0.4)
    assert chirp.f_hi_hz == pytest.approx(40.0, rel=0.1)
    (curve,) = result.measured.bode
    assert curve.method == "chirp"
    assert curve.freqs_hz.size >= 20
    assert curve.dropped == 0
    assert np.all(curve.coherence >= 0.9)
    record = curve.record("measured")
    assert record["coherence"] == pytest.approx(list(curve.coherence))
    assert curve.bandwidth_hz == pytest.approx(sine_log["study"].bandwidth_hz[0, 0], rel=0.03)


def test_imposed_output_motion_gives_the_transparency_study_error(motion_log):
    result = analyze_log(motion_log["path"])
    motions = result.detection.of_kind("transparency")
    assert [x.freq_hz for x in motions] == pytest.approx(MOTION_FREQS, rel=2e-3)
    assert all(isinstance(x, MotionTest) and x.tau_ref_Nm == 0.0 for x in motions)
    (curve,) = result.measured.transparency
    study = motion_log["study"]
    i = study.plants.index("nonlinear")
    np.testing.assert_allclose(curve.error_amp, study.error_amp[i, 0], rtol=0.03)
    np.testing.assert_allclose(curve.velocity_amp_rad_s, 0.5, rtol=0.03)


def test_irregular_sample_times_and_missing_rows_are_resampled_and_said(step_log, tmp_path):
    rng = np.random.default_rng(7)
    t, tau = step_log["t"], degrade(step_log["tau"])
    jitter = t + rng.uniform(-0.2, 0.2, t.size) * LOG_DT  # a logger's own timestamps
    jitter[0] = t[0]
    keep = np.ones(t.size, dtype=bool)
    keep[[300, 750, 1200, 1500, 1850]] = False  # five missing rows, one near each step
    # what the logger saw at its instants: the reference as it was, the torque interpolated
    ref_j = PiecewiseConstant(step_log["times"], np.array(LEVELS))(jitter)
    tau_j = np.interp(jitter, t, tau)
    path = write_log(tmp_path / "irregular.csv", t_s=jitter[keep], tau_ref_Nm=ref_j[keep],
                     tau_Nm=tau_j[keep])  # fmt: skip
    result = analyze_log(path)
    grid = result.log.resampling
    assert grid.resampled
    assert grid.n_gaps == 5
    assert grid.n_missing == 5
    assert grid.dt_s == pytest.approx(LOG_DT, rel=0.01)
    assert "resampled by linear interpolation" in grid.text
    assert "5 gaps" in grid.text
    assert result.to_dict()["resampling"] == grid.text
    check_steps(result.measured.records()["step"], step_log["truth"], rise_ms=1.5, noise=False)


# --- detectors on synthetic signals ----------------------------------------------------------
def test_each_detector_finds_its_test_in_one_synthetic_log(tmp_path):
    dt = 1e-3
    parts, q = [], []

    def add(values, motion=None):
        parts.append(values)
        q.append(np.zeros(values.size) if motion is None else motion)

    add(np.zeros(300))
    add(np.full(300, 2.0))  # step 0 -> 2 Nm at 0.3 s
    tt = np.arange(round(6 / 5.0 / dt)) * dt
    add(2.0 + 0.5 * np.sin(2 * np.pi * 5.0 * tt))  # 6 periods at 5 Hz
    tt = np.arange(round(6 / 12.5 / dt)) * dt
    add(2.0 + 0.5 * np.sin(2 * np.pi * 12.5 * tt))  # 6 periods at 12.5 Hz
    add(np.full(300, 2.0))
    tt = np.arange(round(3.0 / dt)) * dt
    add(4.0 + np.sin(2 * np.pi * (2.0 * tt + 0.5 * 8.0 * tt**2 / 3.0)))  # linear 2 -> 10 Hz
    add(np.full(300, 4.0))
    tt = np.arange(round(6 / 7.0 / dt)) * dt
    add(np.full(tt.size, 4.0), 0.01 * (1 - np.cos(2 * np.pi * 7.0 * tt)))  # motion at 7 Hz
    ref, qq = np.concatenate(parts), np.concatenate(q)
    t = np.arange(ref.size) * dt
    path = write_log(tmp_path / "all.csv", t_s=t, tau_ref_Nm=ref, tau_Nm=ref, q_rad=qq)
    d = detect_tests(resample_log(read_log(path)))
    kinds = [x.kind for x in d.tests]
    assert kinds == ["step", "sine", "sine", "chirp", "transparency"], d.tests
    step = d.tests[0]
    assert isinstance(step, StepTest)
    assert (step.t_step_s, step.tau_from_Nm, step.tau_to_Nm) == (0.3, 0.0, 2.0)
    sines = d.of_kind("sine")
    assert all(isinstance(x, SineTest) for x in sines)
    assert [x.freq_hz for x in sines] == pytest.approx([5.0, 12.5], rel=1e-3)
    assert [x.amplitude_Nm for x in sines] == pytest.approx([0.5, 0.5], rel=1e-3)
    assert [x.offset_Nm for x in sines] == pytest.approx([2.0, 2.0], abs=1e-6)
    (chirp,) = d.of_kind("chirp")
    assert chirp.f_lo_hz == pytest.approx(2.0, rel=0.15)
    assert chirp.f_hi_hz == pytest.approx(10.0, rel=0.1)
    assert chirp.offset_Nm == pytest.approx(4.0, abs=1e-3)
    (motion,) = d.of_kind("transparency")
    assert motion.freq_hz == pytest.approx(7.0, rel=1e-3)
    assert motion.tau_ref_Nm == 4.0


def test_step_records_of_many_steps_equal_those_of_each_step_alone(step_log):
    log = resample_log(read_log(step_log["path"]))
    steps = detect_tests(log).of_kind("step")
    from nsea_control.logs import Window

    windows = [Window(log.t[x.i_start : x.i_end], log.tau_ref[x.i_start : x.i_end],
                      log.tau[x.i_start : x.i_end]) for x in steps]  # fmt: skip
    together = step_records(windows, steps)
    alone = [step_records([w], [x])[0] for w, x in zip(windows, steps, strict=True)]
    assert together == alone


# --- the spectral estimate against a closed form ---------------------------------------------
def first_order_lag(x, dt, fc):
    """Exact samples of ``y' = 2 pi fc (x - y)`` driven by ``x`` held between samples (ZOH),
    from rest at ``x[0]``: ``y[k + 1] = a y[k] + (1 - a) x[k]``."""
    from scipy.signal import lfilter

    a = math.exp(-2 * math.pi * fc * dt)
    return lfilter([0.0, 1 - a], [1.0, -a], x, zi=[a * x[0]])[0]


@pytest.mark.parametrize("fc", [5.0, 12.0])
def test_a_first_order_lag_read_from_a_chirp_and_from_stepped_sines_has_its_pole_as_bandwidth(
    fc, tmp_path
):
    dt = 1e-4  # fine, then logged at 1 kHz: the zero-order hold is negligible below 50 Hz
    t, ref = chirp_reference(0.5, 60.0, 8.0, offset=1.0)
    lag = first_order_lag(ref, dt, fc)
    chirp = write_log(tmp_path / "lag_chirp.csv", t_s=t[::10], tau_ref_Nm=ref[::10],
                      tau_Nm=lag[::10])  # fmt: skip
    t2, ref2 = stepped_sine_reference([1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 11.0, 16.0, 24.0])
    lag2 = first_order_lag(ref2, dt, fc)
    sines = write_log(tmp_path / "lag_sines.csv", t_s=t2[::10], tau_ref_Nm=ref2[::10],
                      tau_Nm=lag2[::10])  # fmt: skip
    for path in (chirp, sines):
        (curve,) = analyze_log(path).measured.bode
        # the studies' bandwidth: 3.0 dB below the gain at the lowest frequency f0, which for
        # 1 / |1 + j f / fc| is at fc sqrt((1 + (f0 / fc)^2) 10^0.3 - 1) (0.9977 fc for f0 << fc)
        f0 = curve.freqs_hz[0]
        expected = fc * math.sqrt((1 + (f0 / fc) ** 2) * 10 ** (3.0 / 10) - 1)
        assert curve.bandwidth_hz == pytest.approx(expected, rel=0.01), curve.method
        assert expected == pytest.approx(fc, rel=0.05)
        lag_h = 1 / (1 + 1j * curve.freqs_hz / fc)
        np.testing.assert_allclose(np.abs(curve.response), np.abs(lag_h), rtol=0.01)
        # the phase of a ZOH'd lag sampled at 0.1 ms: -atan(f / fc) - 360 f dt / 2
        phase = np.degrees(np.angle(lag_h)) - 180 * curve.freqs_hz * dt
        np.testing.assert_allclose(curve.phase_deg, phase, atol=0.5)


def test_the_whole_record_h1_equals_scipy_csd_over_one_rectangular_segment():
    from scipy.signal import csd, welch

    rng = np.random.default_rng(3)
    x = rng.normal(size=4096)
    y = np.convolve(x, [0.5, 0.3, 0.2], mode="same") + 0.1 * rng.normal(size=x.size)
    est = h1_estimate(x, y, 1000.0)
    kw = {"fs": 1000.0, "nperseg": x.size, "window": "boxcar", "detrend": "constant"}
    f, pxy = csd(x, y, **kw)
    _, pxx = welch(x, **kw)
    np.testing.assert_allclose(est.freqs_hz, f[1:])
    np.testing.assert_allclose(est.response, (pxy / pxx)[1:], rtol=1e-9)
    np.testing.assert_allclose(est.pxx, pxx[1:], rtol=1e-9)


# --- the command ------------------------------------------------------------------------------
def test_nsea_analyze_writes_summary_tables_and_figures(step_log, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["analyze", str(step_log["path"]), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "rise [ms]" in printed
    assert "found 4 tests: step" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert summary["command"] == "analyze"
    assert summary["config"] is None
    assert summary["success"] is True
    assert summary["message"] == "ok"
    assert summary["detected"] == ["step"]
    assert summary["n_samples"] == step_log["t"].size
    assert set(summary["files"]) >= {"tests.csv", "steps.csv", "log.png", "summary.json"}
    rec = summary["step"]["results"][0]
    for key in ("tau_from_Nm", "tau_to_Nm", "rise_time_s", "settling_time_s", "overshoot_pct",
                "steady_state_error_Nm", "status"):  # fmt: skip
        assert key in rec  # the step study's keys
    assert summary["bode"] == {"results": []}
    assert summary["comparison"] == []
    assert (out / "steps.csv").read_text().splitlines()[0].startswith("source,t_step_s,")
    assert (out / "log.png").stat().st_size > 10_000


def test_with_a_config_the_model_of_the_same_reference_agrees_with_its_own_log(
    step_log, motion_log, tmp_path, capsys
):
    out = tmp_path / "out"
    argv = ["analyze", str(step_log["path"]), "--config", "paper_sim", "--out", str(out)]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "model - measured" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert summary["config_name"] == "paper_sim"
    assert summary["controller"] == "gs"
    model = by_source(summary["step"]["results"], "model")
    measured = by_source(summary["step"]["results"])
    assert len(model) == len(measured) == 4
    # the model simulates the log's reference noise-free: the step study's figures exactly
    for m, s in zip(model, step_log["truth"], strict=True):
        assert m["rise_time_s"] == pytest.approx(s["rise_time_s"], abs=1e-4)
        assert m["overshoot_pct"] == pytest.approx(s["overshoot_pct"], abs=0.02)
    rows = summary["comparison"]
    assert len(rows) == 4 * 4
    for r in rows:
        assert r["difference"] == pytest.approx(r["model"] - r["measured"])
        if r["key"] == "rise_time_s":
            assert abs(r["difference"]) < 1e-3
    assert (out / "overlay.png").is_file()
    assert (out / "comparison.csv").is_file()
    # imposed motion: simulated as a sine velocity of the log's, and said so
    result = analyze_log(motion_log["path"], config=nc.load_config("paper_sim"))
    assert any("no table motion" in note for note in result.notes)
    (mc,), (mm,) = result.model.transparency, result.measured.transparency
    np.testing.assert_allclose(mc.error_amp, mm.error_amp, rtol=0.05)


def _figure_hashes(out):
    files = json.loads((out / "manifest.json").read_text())["files"]
    return {name: f["sha256"] for name, f in files.items() if name.endswith(".png")}


def _recording_draw(monkeypatch):
    """Record the figures this process draws (a forked figure process records in its copy)."""
    from nsea_control.commands import _figures

    drawn = []
    original = _figures.draw_figures

    def draw(target, jobs):
        drawn.extend(name for name, _ in jobs)
        original(target, jobs)

    monkeypatch.setattr(_figures, "draw_figures", draw)
    return drawn


@pytest.mark.skipif(not hasattr(__import__("os"), "fork"), reason="no fork: figures drawn here")
def test_the_figures_drawn_by_the_figure_processes_equal_those_drawn_here(
    sine_log, tmp_path, monkeypatch, capsys
):
    import functools

    from nsea_control.commands import _figures

    drawn = _recording_draw(monkeypatch)
    assert main(["analyze", str(sine_log["path"]), "--out", str(tmp_path / "forked")]) == 0
    assert drawn == []  # all drawn by the figure processes
    monkeypatch.setattr(_figures, "FigureProcess",
                        functools.partial(_figures.FigureProcess, enabled=False))  # fmt: skip
    assert main(["analyze", str(sine_log["path"]), "--out", str(tmp_path / "here")]) == 0
    assert drawn == ["plot_log_response", "plot_log_bode"]
    forked, here = _figure_hashes(tmp_path / "forked"), _figure_hashes(tmp_path / "here")
    assert set(forked) == {"log.png", "bode.png"}
    assert forked == here  # the same bytes


@pytest.mark.skipif(not hasattr(__import__("os"), "fork"), reason="no fork: figures drawn here")
@pytest.mark.parametrize("failure", ["dies", "hangs"])
def test_figures_a_failed_figure_process_could_not_draw_are_drawn_here(
    failure, step_log, tmp_path, monkeypatch, capsys
):
    import os
    import time

    from nsea_control.commands import _figures

    drawn = _recording_draw(monkeypatch)

    def fail(target, jobs, fork):  # runs in the figure process
        if failure == "hangs":
            time.sleep(60)
        os._exit(3)

    monkeypatch.setattr(_figures, "_start_drawing", fail)
    monkeypatch.setattr(_figures, "TIMEOUT_S", 2.0)
    out = tmp_path / "out"
    started = time.perf_counter()
    assert main(["analyze", str(step_log["path"]), "--out", str(out)]) == 0
    assert time.perf_counter() - started < 30  # a hung figure process is stopped
    assert drawn == ["plot_log_response"]
    assert (out / "log.png").stat().st_size > 10_000
    assert "log.png" in _figure_hashes(out)


def test_the_analysis_is_handed_over_once_its_tests_are_found_before_they_are_measured(sine_log):
    from nsea_control.logs import analysis as analysis_module

    seen = []
    measured_already = []
    original = analysis_module.measure_tests

    def measure(*args, **kwargs):
        measured_already.append(len(seen))
        return original(*args, **kwargs)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(analysis_module, "measure_tests", measure)
        result = analyze_log(sine_log["path"], detected=seen.append)
    assert len(seen) == 1
    assert measured_already == [1]  # handed over first, then measured
    early = seen[0]
    assert early.measured.bode == ()
    assert early.model is None
    assert early.detection.tests == result.detection.tests
    assert early.log is result.log


@pytest.mark.skipif(not hasattr(__import__("os"), "fork"), reason="no fork: figures drawn here")
def test_a_figure_submitted_early_is_drawn_before_the_rest_is_submitted(
    sine_log, step_log, tmp_path
):
    import time

    from nsea_control.commands._figures import FigureProcess, draw_figures

    first, second = analyze_log(step_log["path"]), analyze_log(sine_log["path"])
    early, late = tmp_path / "log.png", tmp_path / "bode.png"
    with FigureProcess() as figures:
        figures.submit(first, [("plot_log_response", early)])
        deadline = time.monotonic() + 60
        while not early.exists() and time.monotonic() < deadline:  # nothing else submitted
            time.sleep(0.02)
        assert early.exists()
        figures.submit(second, [("plot_log_bode", late)])  # another object: read at its place
        figures.wait()
    draw_figures(first, [("plot_log_response", tmp_path / "here_log.png")])
    draw_figures(second, [("plot_log_bode", tmp_path / "here_bode.png")])
    assert early.read_bytes() == (tmp_path / "here_log.png").read_bytes()
    assert late.read_bytes() == (tmp_path / "here_bode.png").read_bytes()


def test_leaving_the_figure_block_without_waiting_still_writes_every_figure(step_log, tmp_path):
    from nsea_control.commands._figures import FigureProcess

    result = analyze_log(step_log["path"])
    with FigureProcess() as figures:
        figures.submit(result, [("plot_log_response", tmp_path / "log.png")])
    assert (tmp_path / "log.png").stat().st_size > 10_000  # written when the block is left


def test_the_command_imports_neither_matplotlib_nor_scipy_in_its_own_process(tmp_path):
    """The speed of issue 10 (a 10-minute log in under 2 s): matplotlib is imported by the
    figure processes while this one reads the log, and the analysis needs no scipy (1 s)."""
    import subprocess
    import sys

    path = tmp_path / "log.csv"
    path.write_text(GOOD)
    code = ("import sys; from nsea_control.cli import main; "
            f"status = main(['analyze', {str(path)!r}, '--out', {str(tmp_path / 'o')!r}]); "
            "print(status, sorted({m.split('.')[0] for m in sys.modules} & "
            "{'matplotlib', 'scipy'}))")  # fmt: skip
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)  # fmt: skip
    status, imported = proc.stdout.splitlines()[-1].split(" ", 1)
    assert status == "0", proc.stderr
    expected = "['matplotlib']" if not hasattr(__import__("os"), "fork") else "[]"
    assert imported == expected
    assert (tmp_path / "o" / "log.png").stat().st_size > 10_000


@pytest.mark.parametrize("n", [1, 2, 3, 4, 7, 8, 500, 501])
def test_median_is_numpys_median_to_the_bit(n):
    from nsea_control.logs.filters import median

    rng = np.random.default_rng(n)
    for x in (rng.normal(size=n) * 1e3, np.round(rng.normal(size=n), 1), rng.integers(0, 5, n)):
        assert median(x) == np.median(x)
    assert math.isnan(median(np.empty(0)))


# --- bad input --------------------------------------------------------------------------------
GOOD = "t_s,tau_ref_Nm,tau_Nm\n" + "".join(
    f"{k * 1e-3:.3f},{0.0 if k < 50 else 1.0},{0.0 if k < 52 else 1.0}\n" for k in range(200)
)


def _lines(text: str, *, replace: dict[int, str]) -> str:
    lines = text.splitlines()
    for k, v in replace.items():
        lines[k - 1] = v
    return "\n".join(lines) + "\n"


BAD = {
    # id: (file text, extra argv, regex of the one line after "error: <file>: ")
    "time-not-monotonic": (
        _lines(GOOD, replace={7: "0.003,0,0"}),
        [],
        r"line 7: t_s = 0\.003 s is before the previous sample's 0\.004 s \(line 6\): time is "
        r"not monotonic \(allowed: strictly increasing t_s\)",
    ),
    "time-repeated": (
        _lines(GOOD, replace={7: "0.004,0,0"}),
        [],
        r"line 7: t_s = 0\.004 s repeats the previous sample's",
    ),
    "missing-column": (
        GOOD.replace("t_s,tau_ref_Nm,tau_Nm", "t_s,tau_ref_Nm,torque"),
        [],
        r"tau_Nm: required column missing \(the header has t_s, tau_ref_Nm, torque\) "
        r"\(allowed: columns t_s, tau_ref_Nm, tau_Nm",
    ),
    "missing-columns-with-hint": (
        GOOD.replace("t_s,tau_ref_Nm,tau_Nm", "t_s,tau_ref_nm,tau_nm"),
        [],
        r"tau_ref_Nm, tau_Nm: required columns missing .*did you mean 'tau_ref_nm' for "
        r"tau_ref_Nm\?",
    ),
    "nan-row": (
        _lines(GOOD, replace={9: "0.007,0,nan"}),
        [],
        r"line 9: non-finite value \(tau_Nm = nan\) \(allowed: finite numbers",
    ),
    "not-a-number": (
        _lines(GOOD, replace={12: "0.010,zero,0"}),
        [],
        r"line 12: tau_ref_Nm: 'zero' is not a number",
    ),
    "empty-field": (
        _lines(GOOD, replace={12: "0.010,,0"}),
        [],
        r"line 12: tau_ref_Nm: an empty field",
    ),
    "time-header-ms": (
        GOOD.replace("t_s,", "t_ms,"),
        [],
        r"t_ms: time in milliseconds: looks like milliseconds, convert to seconds "
        r"\(t_s = t_ms / 1000\)",
    ),
    "time-values-ms": (
        "t_s,tau_ref_Nm,tau_Nm\n"
        + "".join(f"{k},{0 if k < 50 else 1},{0 if k < 52 else 1}\n" for k in range(200)),
        [],
        r"t_s: median sample interval 1 s: looks like milliseconds, convert to seconds",
    ),
    "torque-nmm": (
        GOOD.replace(",1.0\n", ",1000.0\n").replace(",1.0,", ",1000.0,"),
        [],
        r"tau_ref_Nm \(line 52\): 1000 Nm: looks like Nmm, convert to Nm \(divide by 1000\) "
        r"\(allowed: \|torque\| <= 500 Nm",
    ),
    "torque-nmm-with-config": (
        GOOD.replace(",1.0\n", ",500.0\n").replace(",1.0,", ",500.0,"),
        ["--config", "paper_sim"],
        r"tau_ref_Nm \(line 52\): 500 Nm: looks like Nmm, convert to Nm \(divide by 1000\) "
        r"\(allowed: \|torque\| <= 2 x the config's profile range 4\d\.\d+ Nm\)",
    ),
    "torque-beyond-nmm": (  # no unit makes 1e+08 Nm a torque: no "looks like Nmm" hint
        GOOD.replace(",1.0\n", ",1e8\n").replace(",1.0,", ",1e8,"),
        [],
        r"tau_ref_Nm \(line 52\): 1e\+08 Nm is beyond any actuator's torque, in Nm or Nmm",
    ),
    "time-beyond-ms": (
        "t_s,tau_ref_Nm,tau_Nm\n"
        + "".join(f"{k * 1e4},{0 if k < 50 else 1},{0 if k < 52 else 1}\n" for k in range(200)),
        [],
        r"t_s: median sample interval 10000 s is too long in any unit of time",
    ),
    "alpha-degrees": (
        "t_s,tau_ref_Nm,tau_Nm,alpha_rad\n"
        + "".join(
            f"{k * 1e-3:.3f},{0 if k < 50 else 1},{0 if k < 52 else 1},{0 if k < 52 else 30}\n"
            for k in range(200)
        ),
        [],
        r"alpha_rad \(line 54\): deflection 30 rad is beyond \+-pi: looks like degrees",
    ),
    "alpha-beyond-degrees": (
        "t_s,tau_ref_Nm,tau_Nm,alpha_rad\n"
        + "".join(
            f"{k * 1e-3:.3f},{0 if k < 50 else 1},{0 if k < 52 else 1},{0 if k < 52 else 900}\n"
            for k in range(200)
        ),
        [],
        r"alpha_rad \(line 54\): deflection 900 rad is beyond \+-pi: a deflection in neither",
    ),
    "torque-header-nmm": (
        GOOD.replace("tau_Nm", "tau_Nmm"),
        [],
        r"tau_Nmm: torque in Nmm: convert to Nm \(divide by 1000\)",
    ),
    "torque-nmm-against-reference": (
        GOOD.replace(",1.0\n", ",500.0\n"),
        [],
        r"tau_Nm: spans 500 times tau_ref_Nm .*: looks like Nmm",
    ),
    "no-test": (
        "t_s,tau_ref_Nm,tau_Nm\n" + "".join(f"{k * 1e-3:.3f},1,1\n" for k in range(500)),
        [],
        r"tau_ref_Nm: no test found in the log: no step between holds of 20 ms, no sine of "
        r"two periods at one frequency, no chirp \(allowed: steps, stepped sines or a chirp",
    ),
    "gap-too-long": (
        "t_s,tau_ref_Nm,tau_Nm\n"
        + "".join(
            f"{k * 1e-3 + 0.8 * (k >= 120):.3f},{0 if k < 50 else 1},1\n" for k in range(200)
        ),
        [],
        r"line 122: 0\.801 s without a sample \(t_s 0\.119 to 0\.92 s, 801 intervals of "
        r"0\.001 s\): too long a gap to interpolate over \(allowed: gaps "
        r"up to 100 intervals\)",
    ),
    "set-without-config": (
        GOOD,
        ["--set", "lqr.R=0.1"],
        None,  # the flag is named, not the file
    ),
}


@pytest.mark.parametrize("case", list(BAD))
def test_a_bad_log_gets_one_line_naming_its_line_or_column_and_exit_2(case, tmp_path, capsys):
    text, extra, pattern = BAD[case]
    path = tmp_path / "log.csv"
    path.write_text(text)
    out = tmp_path / "out"
    status = main(["analyze", str(path), *extra, "--out", str(out)])
    err = capsys.readouterr().err
    assert status == 2, err
    assert err.count("\n") == 1, err
    assert "Traceback" not in err
    assert "(allowed: " in err, err
    if pattern is None:
        assert err.startswith("error: --set: lqr.R=0.1: needs --config"), err
    else:
        assert re.match("error: " + re.escape(str(path)) + ": " + pattern, err), err
    assert not out.exists()


def test_a_bad_min_coherence_is_refused_naming_the_flag(tmp_path, capsys):
    path = tmp_path / "log.csv"
    path.write_text(GOOD)
    assert main(["analyze", str(path), "--min-coherence", "0", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err == "error: --min-coherence: 0: is out of range (allowed: 0 < C <= 1)\n"


def test_a_reference_beyond_the_configs_torque_range_is_refused(tmp_path, capsys):
    path = tmp_path / "log.csv"
    path.write_text(GOOD.replace(",1.0\n", ",60.0\n").replace(",1.0,", ",60.0,"))
    status = main(["analyze", str(path), "--config", "paper_sim", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert status == 2
    assert re.match(r"error: .*log\.csv: tau_ref_Nm: 60 Nm at t = 0\.05 s is outside the "
                    r"torque range of the config's profile \(allowed: -4\d\.\d+ to 4\d\.\d+ Nm",
                    err), err  # fmt: skip
