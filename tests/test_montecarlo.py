"""Monte Carlo of the step study (issue 13): nominal samples are the step study, a spread moves
the metrics the physics says it moves, the same seed gives the same numbers bit for bit on any
chunking and on a real two-worker Dask LocalCluster, an interrupted run resumes, bad spreads and
schedulers are refused with one line."""

from __future__ import annotations

import contextlib
import csv
import json
import socket

import numpy as np
import pytest

from nsea_control import ConfigError, load_config, step_study, tracking_study
from nsea_control.build import actuator_model, controllers_from_config, profile_from_config
from nsea_control.cli import main
from nsea_control.model import CurrentLoopDrive, StribeckFriction
from nsea_control.studies.executor import parse_scheduler
from nsea_control.studies.montecarlo import (
    BODE_METRICS,
    METRICS,
    PARAMETERS,
    draw_factors,
    montecarlo_study,
    sample_models,
)

SHORT = ["experiments.step.duration_s=0.3", "experiments.step.levels_Nm=[[0, 1], [9, 10]]"]
BODE = ["experiments.tracking.n_freqs=8", "experiments.tracking.f_min_hz=2",
        "experiments.step.controllers=['gs', 'high']"]  # fmt: skip


def _config(*overrides):
    return load_config("paper_sim", overrides=[*SHORT, *overrides])


def test_without_spread_every_sample_is_the_nominal_step_study():
    cfg = _config()
    st = montecarlo_study(cfg, 3, seed=1)
    ref = step_study(cfg, record=False)
    assert [(c, a, b) for c, a, b in st.labels] == list(
        zip(ref.controller, ref.tau_from, ref.tau_to, strict=True)
    )
    m = ref.metrics
    nominal = np.stack([m.rise_time_s, m.settling_time_s, m.overshoot_pct,
                        m.steady_state_error], axis=-1)  # fmt: skip
    for sample in st.metrics:
        np.testing.assert_allclose(sample[:, :4], nominal, rtol=1e-12, atol=1e-12)
        assert np.all(sample[:, METRICS.index("ok")] == 1.0)


def test_factors_stay_inside_the_stated_support():
    cfg = _config("uncertainty.I_m_rel=0.3", 'uncertainty.distribution="normal"',
                  "uncertainty.g_m_rel=0.1")  # fmt: skip
    f = draw_factors(cfg, 20_000, seed=4)
    assert f[:, 0].min() >= 1 - 3 * 0.3 - 1e-12
    assert f[:, 0].max() <= 1 + 3 * 0.3 + 1e-12
    assert abs(np.std(f[:, 0]) - 0.3) < 0.01  # normal, sd 0.3 (truncation at 3 sd barely shows)
    assert np.all(f[:, [1, 3]] == 1.0)
    u = draw_factors(_config("uncertainty.R_m_rel=0.2"), 20_000, seed=4)[:, 1]
    assert np.all(np.abs(u - 1.0) <= 0.2)
    assert abs(np.std(u) - 0.2 / np.sqrt(3)) < 0.005


def test_more_inertia_means_less_damping_more_overshoot_and_the_ranking_names_it():
    """Fixed gains, damping from R_m and the N2 term: the damping ratio falls as 1/sqrt(I_m), so
    the overshoot of an underdamped step rises monotonically with the inertia factor."""
    cfg = _config("uncertainty.I_m_rel=0.3", "experiments.step.controllers=['low']")
    st = montecarlo_study(cfg, 24, seed=2)
    order = np.argsort(st.factors[:, 0])
    overshoot = st.metrics[order, :, METRICS.index("overshoot_pct")]
    assert st.labels[0] == ("low", 0.0, 1.0)  # at its design stiffness: underdamped
    assert np.all(np.diff(overshoot[:, 0]) > 0)
    assert np.all(np.diff(overshoot, axis=0) >= 0)  # stiffer (9 -> 10 Nm): overdamped, 0 %
    sens = st.summary()["sensitivity"]
    assert sens["overshoot_pct"]["I_m"] == pytest.approx(1.0)
    assert st.summary()["most_sensitive"]["overshoot_pct"] == "I_m"


def test_a_torque_constant_below_nominal_leaves_a_proportional_steady_state_error():
    """N_FF is eq 9 for the nominal g_m: at rest a plant with f g_m gives
    tau = f g_m n (N_FF r - N1 tau), i.e. tau = r f g_m n N_FF / (1 + f g_m n N1), above r for
    f > 1 and below it for f < 1 (no integral action)."""
    cfg = _config("uncertainty.g_m_rel=0.1", "experiments.step.controllers=['gs']")
    st = montecarlo_study(cfg, 16, seed=5)
    f = st.factors[:, 2]
    sse = st.metrics[:, 1, METRICS.index("steady_state_error_Nm")]  # the 9 -> 10 Nm step
    assert np.all(np.sign(sse[np.abs(f - 1) > 0.01]) == np.sign(f[np.abs(f - 1) > 0.01] - 1))


def _kill_a_busy_worker(store, calls, killed):
    """A progress callback that, once all but the last chunk are stored, kills (SIGKILL) a
    worker process of the run's Dask cluster that is running a chunk (any worker when none
    is). (Killing later than the first chunk keeps the test fast: the lost chunk goes to the
    surviving worker, not to the replacement, which would import the package again.)"""
    import os
    import signal

    from distributed import default_client

    def progress(done, total):
        calls.append(done)
        if killed or done < total - 1:
            return
        assert len(list(store.glob("chunk_*.npy"))) == done  # stored as soon as it finished
        client = default_client()
        busy = [w for w, keys in client.processing().items() if keys]
        victim = (busy or list(client.scheduler_info()["workers"]))[0]
        os.kill(client.run(os.getpid, workers=[victim])[victim], signal.SIGKILL)
        killed.append(victim)

    return progress


@contextlib.contextmanager
def _port_taken(port):
    """Hold ``port`` with a listening socket (when it is free; else somebody holds it)."""
    with socket.socket() as sock:
        with contextlib.suppress(OSError):
            sock.bind(("", port))
            sock.listen()
        yield


def test_same_seed_same_numbers_on_any_chunking_and_on_two_workers_one_killed_mid_run(tmp_path):
    """Local in chunks of 5 against a real two-worker LocalCluster in chunks of 3, one of whose
    workers is killed mid-run: Dask runs the lost chunk again elsewhere, the chunks stored
    before stay, every chunk is stored once, and the step and bode numbers are the same bit for
    bit. Dask's default dashboard port is taken meanwhile: the cluster takes a free one
    (no "already in use" warning)."""
    base = [
        "uncertainty.I_m_rel=0.2",
        "uncertainty.R_m_rel=0.3",
        "uncertainty.profile_scale_rel=0.05",
        *BODE,
    ]
    a = montecarlo_study(_config(*base, "uncertainty.chunk_samples=5"), 12, seed=9,
                         studies="step,bode")  # fmt: skip
    store, calls, killed = tmp_path / "chunks", [], []
    with _port_taken(8787):  # Dask's default dashboard port, as when another run is going on
        b = montecarlo_study(_config(*base, "uncertainty.chunk_samples=3"), 12, seed=9,
                             scheduler="local:2", store=store, studies="step,bode",
                             progress=_kill_a_busy_worker(store, calls, killed))  # fmt: skip
    assert b.scheduler.startswith("dask LocalCluster of 2")
    assert len(killed) == 1
    assert calls == [1, 2, 3, 4]  # each chunk stored once, none lost
    np.testing.assert_array_equal(a.factors, b.factors)
    np.testing.assert_array_equal(a.metrics, b.metrics)  # bit for bit, NaN where not settled
    np.testing.assert_array_equal(a.bode_metrics, b.bode_metrics)
    c = montecarlo_study(_config(*base, "uncertainty.chunk_samples=5"), 12, seed=10)
    assert not np.array_equal(a.factors, c.factors)


def test_an_interrupted_run_resumes_without_redoing_finished_chunks(tmp_path):
    cfg = _config("uncertainty.I_m_rel=0.2", "uncertainty.chunk_samples=2")
    store = tmp_path / "chunks"

    def stop_after_two(done, total):
        if done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        montecarlo_study(cfg, 7, seed=3, store=store, progress=stop_after_two)
    assert len(list(store.glob("chunk_*.npy"))) == 2
    resumed = montecarlo_study(cfg, 7, seed=3, store=store, resume=True)
    assert (resumed.chunks, resumed.chunks_resumed) == (4, 2)
    whole = montecarlo_study(cfg, 7, seed=3)
    np.testing.assert_array_equal(resumed.metrics, whole.metrics)
    assert not store.exists()  # removed once the run completed


def test_chunks_of_another_run_are_not_resumed(tmp_path):
    store = tmp_path / "chunks"
    cfg = _config("uncertainty.I_m_rel=0.2", "uncertainty.chunk_samples=2")

    def stop(done, total):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        montecarlo_study(cfg, 6, seed=3, store=store, progress=stop)
    other = montecarlo_study(cfg, 6, seed=4, store=store, resume=True)  # another seed
    assert other.chunks_resumed == 0


@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        (["uncertainty.I_m_rel=1.0"], "uncertainty.I_m_rel"),
        (['uncertainty.distribution="normal"', "uncertainty.g_m_rel=0.34"], "uncertainty.g_m_rel"),
        (["uncertainty.R_m_rel=-0.1"], "uncertainty.R_m_rel"),
    ],
)
def test_a_spread_that_reaches_zero_or_below_is_refused_naming_the_field(overrides, key):
    with pytest.raises(ConfigError, match=rf"--set: {key}: .*\(allowed: "):
        load_config("paper_sim", overrides=overrides)


def test_each_sample_is_the_configs_whole_actuator_with_its_factors():
    """The samples keep every component the config turns on (a current loop, Stribeck friction,
    a mismatched plant spring) and scale I_m, R_m, g_m (and the back-EMF constant) and the
    plant's spring torque, whatever its profile type."""
    cfg = load_config(
        "paper_sim",
        [
            "drive.kind='current_loop'",
            "friction.tau_s_Nm=0.03",
            "plant.profile='scaled'",
            "plant.stiffness_scale=0.6",
        ],
    )
    base = actuator_model(cfg)
    (m,) = sample_models(cfg, np.array([[1.1, 0.8, 0.9, 1.25]]))
    assert isinstance(m.drive, CurrentLoopDrive)
    assert isinstance(m.friction, StribeckFriction)
    assert m.motor.I_m == pytest.approx(1.1 * base.motor.I_m)
    assert m.friction.R_m == pytest.approx(0.8 * base.friction.R_m)
    assert m.motor.g_m == pytest.approx(0.9 * base.motor.g_m)
    assert m.drive.k_e == pytest.approx(0.9 * base.drive.k_e)
    alpha = np.linspace(-0.1, 0.1, 7)
    np.testing.assert_allclose(m.spring.tau(alpha), 1.25 * base.spring.tau(alpha), rtol=1e-12)
    np.testing.assert_allclose(base.spring.tau(alpha), 0.6 * profile_from_config(cfg).tau(alpha),
                               rtol=1e-12)  # fmt: skip


@pytest.mark.parametrize("text", ["cluster", "local:0", "local:x", "tcp://", "udp://h:1"])
def test_a_bad_scheduler_is_refused(text):
    with pytest.raises(ConfigError, match="scheduler"):
        parse_scheduler(text)


def test_nsea_montecarlo_writes_a_row_per_sample_and_its_summary(tmp_path, capsys):
    out = tmp_path / "mc"
    sets = [a for o in [*SHORT, "uncertainty.I_m_rel=0.2"] for a in ("--set", o)]
    status = main(["montecarlo", "--samples", "5", "--seed", "2", "--out", str(out),
                   "--no-progress", *sets])  # fmt: skip
    assert status == 0
    rows = list(csv.DictReader((out / "samples.csv").read_text().splitlines()))
    assert len(rows) == 5
    assert "gs_9to10Nm_settling_time_s" in rows[0]
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["n_samples"], summary["n_scenarios"]) == (5, 5 * 6)
    assert (summary["varied"], summary["seed"]) == (["I_m"], 2)
    assert 0.0 <= summary["yield_pct"] <= 100.0
    assert (out / "montecarlo.png").stat().st_size > 10_000
    assert not (tmp_path / ".mc.montecarlo-chunks").exists()
    assert "yield" in capsys.readouterr().out


def test_nsea_montecarlo_bad_input_is_one_line_exit_2(tmp_path, capsys):
    status = main(["montecarlo", "--samples", "3", "--scheduler", "cluster", "--out",
                   str(tmp_path / "x"), "--no-progress"])  # fmt: skip
    err = capsys.readouterr().err
    assert status == 2
    assert err.startswith("error: --scheduler: scheduler: 'cluster' is not a scheduler")
    assert err.count("\n") == 1
    assert not (tmp_path / "x").exists()


def test_a_scheduler_address_where_nothing_answers_is_one_line_naming_the_option(tmp_path, capsys):
    import dask

    with socket.socket() as sock:  # a port that was free a moment ago: nothing listens there
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):
        status = main(["montecarlo", "--samples", "2", "--scheduler", f"tcp://127.0.0.1:{port}",
                       "--out", str(tmp_path / "x"), "--no-progress"])  # fmt: skip
    err = capsys.readouterr().err
    assert status == 2
    assert err.startswith(f"error: --scheduler: tcp://127.0.0.1:{port}: ")
    assert "(allowed: tcp://HOST:PORT of a running Dask scheduler)" in err
    assert err.count("\n") == 1


_RUNNING = [0, 0]  # chunks running now, most at once


def _slow_square(i, delay):
    import time

    _RUNNING[0] += 1
    _RUNNING[1] = max(_RUNNING[1], _RUNNING[0])
    time.sleep(delay)
    _RUNNING[0] -= 1
    if i == 3:
        raise ValueError("chunk 3 failed")
    return i * i


def test_local_chunks_overlap_two_at_a_time_and_report_in_chunk_order():
    """The next chunk is prepared while one integrates (two run at once, never more); results
    still arrive in chunk order, and a failing chunk raises after those before it were
    reported."""
    from nsea_control.studies.executor import run_chunks

    done = []
    _RUNNING[:] = [0, 0]
    run_chunks(_slow_square, [(0, 0.2), (1, 0.2), (2, 0.01), (5, 0.1)], parse_scheduler("local"),
               lambda i, r: done.append((i, r)))  # fmt: skip
    assert done == [(0, 0), (1, 1), (2, 4), (3, 25)]
    assert _RUNNING == [0, 2]
    done.clear()
    with pytest.raises(ValueError, match="chunk 3 failed"):
        run_chunks(_slow_square, [(2, 0.0), (3, 0.0), (4, 0.0)], parse_scheduler("local"),
                   lambda i, r: done.append(i), todo=[0, 1, 2])  # fmt: skip
    assert done == [0]


def test_nsea_montecarlo_refuses_a_negative_seed_in_one_line(tmp_path, capsys):
    status = main(["montecarlo", "--samples", "2", "--seed", "-1", "--out", str(tmp_path / "x"),
                   "--no-progress"])  # fmt: skip
    assert status == 2
    assert capsys.readouterr().err == "error: --seed: -1 is negative (allowed: integer >= 0)\n"
    assert not (tmp_path / "x").exists()


def test_a_spring_factor_leaves_the_steady_state_torque_the_rest_equations_predict():
    """Plant spring f tau(alpha), controller estimate tau(alpha): at rest g n i = f tau_hat and
    i = N_FF r - N1 tau_hat, so the torque settles at f g n N_FF r / (f + g n N1) (closed form,
    independent of the simulator)."""
    cfg = _config("uncertainty.profile_scale_rel=0.1", "experiments.step.controllers=['gs']",
                  "experiments.step.duration_s=0.6")  # fmt: skip
    st = montecarlo_study(cfg, 6, seed=7)
    gs = controllers_from_config(cfg, ["gs"])["gs"]
    gn = cfg.actuator.g_m * cfg.actuator.n
    f = st.factors[:, 3][:, None]
    r = np.array([b for _, _, b in st.labels])[None, :]
    predicted = f * gn * gs.N_FF * r / (f + gn * gs.N1)
    final = st.metrics[..., METRICS.index("steady_state_error_Nm")] + r
    np.testing.assert_allclose(final, predicted, rtol=1e-6)
    assert np.ptp(f) > 0.05  # the samples do differ


def test_remanence_scales_the_spring_torque_by_its_square_and_friction_its_coulomb_part():
    cfg = _config("friction.tau_c_Nm=0.002", "friction.tau_s_Nm=0.003", "friction.w_s_rad_s=1",
                  "friction.w_eps_rad_s=0.02")  # fmt: skip
    nominal = sample_models(cfg, np.ones((1, 6)))[0]
    m = sample_models(cfg, np.array([[1.0, 1.0, 1.0, 1.0, 1.5, 0.9]]))[0]
    alpha = np.linspace(-0.1, 0.1, 7)
    np.testing.assert_allclose(m.spring.tau(alpha), 0.81 * nominal.spring.tau(alpha), rtol=1e-12)
    assert m.friction.tau_c == pytest.approx(1.5 * 0.002)
    assert m.friction.tau_s == pytest.approx(1.5 * 0.003)
    assert m.friction.R_m == nominal.friction.R_m


def test_new_spreads_leave_the_draws_of_the_others_unchanged():
    base = draw_factors(_config("uncertainty.I_m_rel=0.1", "uncertainty.g_m_rel=0.05"), 50, 7)
    more = draw_factors(_config("uncertainty.I_m_rel=0.1", "uncertainty.g_m_rel=0.05",
                                "uncertainty.remanence_rel=0.02"), 50, 7)  # fmt: skip
    np.testing.assert_array_equal(base[:, :4], more[:, :4])
    assert np.all(np.abs(more[:, 5] - 1.0) <= 0.02)
    assert np.ptp(more[:, 5]) > 0.02


def test_a_friction_spread_without_friction_is_refused_naming_the_field():
    with pytest.raises(ConfigError, match=r"uncertainty.friction_rel.*tau_s_Nm = 0"):
        montecarlo_study(_config("uncertainty.friction_rel=0.1"), 2, seed=1)


def test_a_reading_delay_spread_gives_whole_sample_delays_and_slows_the_sampled_loop():
    cfg = _config("controller.sampled=true", "uncertainty.delay_samples_max=3",
                  "experiments.step.controllers=['gs']")  # fmt: skip
    f = draw_factors(cfg, 400, seed=3)
    assert set(np.unique(f[:, 6])) == {0.0, 1.0, 2.0, 3.0}
    models = sample_models(cfg, np.array([[1, 1, 1, 1, 1, 1, 0.0], [1, 1, 1, 1, 1, 1, 3.0]]))
    assert models[1].sensors.delay_samples == 3
    st = montecarlo_study(cfg, 8, seed=3)
    assert "delay_samples" in st.varied()
    over = st.metrics[:, :, METRICS.index("overshoot_pct")].max(axis=1)
    ok = st.metrics[:, :, METRICS.index("ok")].min(axis=1)
    d = st.factors[:, 6]
    assert (d == 0).any()
    assert (d == 3).any()
    assert np.ptp(over[d == 0]) == 0.0  # no delay: the nominal loop, every time
    worse = (ok[d == 3] == 0) | (over[d == 3] > over[d == 0].max())
    assert worse.all()  # 15 ms more dead time at 200 Hz: more overshoot, or no longer settled


def test_a_delay_spread_on_a_continuous_controller_is_refused_naming_the_field():
    with pytest.raises(ConfigError, match=r"uncertainty.delay_samples_max.*continuous"):
        montecarlo_study(_config("uncertainty.delay_samples_max=2"), 2, seed=1)


def test_a_samples_bandwidth_is_the_tracking_study_of_its_perturbed_config():
    """The bode study of a sample is :func:`tracking_study` (``controllers=``, the nominal
    design) of the config with that sample's inertia: the same scenarios, bit for bit, and the
    bandwidth falls as the inertia rises."""
    cfg = _config("uncertainty.I_m_rel=0.2", *BODE)
    st = montecarlo_study(cfg, 3, seed=3, studies="step,bode")
    assert st.bode_labels == (("gs", 0.0), ("gs", 9.0), ("high", 0.0), ("high", 9.0))
    assert st.bode_metrics.shape == (3, 4, len(BODE_METRICS))
    assert st.metrics.shape == (3, 4, len(METRICS))  # the step study as before
    ctrls = list(controllers_from_config(cfg, cfg.step.controllers).values())
    for i in (0, 2):
        I_m = float(cfg.actuator.I_m * st.factors[i, 0])
        ref = tracking_study(_config(*BODE, f"actuator.I_m={I_m!r}"), controllers=ctrls,
                             progress=False)  # fmt: skip
        np.testing.assert_array_equal(st.bode_metrics[i, :, 0], ref.bandwidth_hz.ravel())
    bw = st.bode_metrics[:, 0, BODE_METRICS.index("bandwidth_hz")]
    assert np.all(np.diff(bw[np.argsort(st.factors[:, 0])]) < 0)
    sens = st.summary()["sensitivity"]["bandwidth_hz"]
    assert sens["I_m"] == pytest.approx(-1.0)


def test_bode_alone_yields_against_the_least_bandwidth_and_writes_its_columns(tmp_path):
    out = tmp_path / "mc"
    sets = [a for o in [*SHORT, *BODE, "uncertainty.I_m_rel=0.2",
                        "uncertainty.min_bandwidth_hz=7.25"] for a in ("--set", o)]  # fmt: skip
    assert main(["montecarlo", "--samples", "4", "--seed", "3", "--studies", "bode", "--out",
                 str(out), "--no-progress", *sets]) == 0  # fmt: skip
    rows = list(csv.DictReader((out / "samples.csv").read_text().splitlines()))
    bw = np.array([float(r["gs_bode_0Nm_bandwidth_hz"]) for r in rows])
    assert "gs_0to1Nm_rise_time_s" not in rows[0]  # no step study
    summary = json.loads((out / "summary.json").read_text())
    assert summary["studies"] == ["bode"]
    assert summary["n_scenarios"] == 4 * 4 * 8
    assert 0 < np.sum(bw >= 7.25) < 4  # the limit splits the samples
    others = np.array([[float(r[f"{c}_bode_{o}Nm_bandwidth_hz"]) for c, o in
                        [("gs", 9), ("high", 0), ("high", 9)]] for r in rows])  # fmt: skip
    assert np.all(others >= 7.25)
    assert summary["yield_pct"] == pytest.approx(100.0 * np.mean(bw >= 7.25))
    assert (out / "montecarlo_bode.png").is_file()
    assert (out / "bode_distributions.csv").is_file()


def test_a_bode_step_too_long_for_a_sample_is_refused_before_running_naming_the_field():
    cfg = _config("uncertainty.I_m_rel=0.2", "experiments.step.controllers=['low']",
                  "experiments.tracking.n_freqs=4")  # fmt: skip
    with pytest.raises(ConfigError, match=r"simulation.sine_max_dt_s: sample \d+: .*'low'"):
        montecarlo_study(cfg, 4, seed=1, studies="step,bode")
    with pytest.raises(ConfigError, match=r"studies: 'step,nyquist'"):
        montecarlo_study(cfg, 4, seed=1, studies="step,nyquist")


def test_the_refused_sample_is_named_by_its_index_in_the_run_whatever_block_it_is_in(
    monkeypatch,
):
    """The bode check linearises the samples' loops in blocks: the sample it names is the
    first whose fastest pole is too fast for the step, counted over the whole run (here the
    step lies between the samples' poles, so that a later sample is the first refused)."""
    from nsea_control.sim import RK4_STABLE_STEP, guard
    from nsea_control.sim.guard import fastest_poles
    from nsea_control.studies import montecarlo as mc

    base = ["uncertainty.I_m_rel=0.2", "experiments.step.controllers=['low']",
            "experiments.tracking.n_freqs=4"]  # fmt: skip
    cfg = _config(*base)
    factors = mc.draw_factors(cfg, 6, 1)
    tp = cfg.tracking
    spans = np.ceil(2.0 * (np.abs(np.asarray(tp.offsets_Nm)) + tp.amplitude_Nm) + 2)
    poles = np.array([float(np.max(fastest_poles(p.model, p.controller, spans)))
                      for p in mc._sample_plants(cfg, factors)])  # fmt: skip
    fastest, second = np.sort(poles)[::-1][:2]
    step = float(RK4_STABLE_STEP / np.sqrt(fastest * second))  # too large for the fastest only
    cfg = _config(*base, f"simulation.sine_max_dt_s={step!r}")
    ctrl = mc._sample_plants(cfg, factors[:1])[0].controller
    freqs = np.asarray(cfg.tracking.freqs(), dtype=float)
    dt = float(np.max(mc._sine_grid(cfg, freqs, [ctrl] * freqs.size)[0]))
    assert second * dt <= RK4_STABLE_STEP < fastest * dt
    expected = int(np.argmax(poles))
    assert expected > 1
    monkeypatch.setattr(guard, "GUARD_BLOCK", 2)  # the refused sample in a later block
    with pytest.raises(ConfigError, match=rf"simulation.sine_max_dt_s: sample {expected}: "):
        montecarlo_study(cfg, 6, seed=1, studies="step,bode")


def test_a_deflection_offset_moves_the_rest_state_where_the_rest_equation_puts_it():
    """A zero error d of the deflection reading: at rest ``g n i = tau(alpha)`` and the law reads
    ``tau(alpha + d)``, so ``tau(alpha) = g n (N_FF r - N1 tau(alpha + d))``, solved here for
    alpha by bracketing (independent of the simulator). A sample is also the step study of the
    config whose ``[sensors]`` carries its offset."""
    from scipy.optimize import brentq

    cfg = _config("uncertainty.deflection_offset_rad=0.004", "experiments.step.controllers=['gs']",
                  "experiments.step.duration_s=0.6")  # fmt: skip
    st = montecarlo_study(cfg, 5, seed=2)
    d = st.factors[:, PARAMETERS.index("deflection_offset_rad")]
    assert np.ptp(d) > 0.004
    assert np.all(np.abs(d) <= 0.004)
    assert st.varied() == ["deflection_offset_rad"]
    gs = controllers_from_config(cfg, ["gs"])["gs"]
    tau, gn = profile_from_config(cfg).tau, cfg.actuator.g_m * cfg.actuator.n

    def rest(a, r, di):
        return tau(a) - gn * (gs.N_FF * r - gs.N1 * tau(a + di))

    for i in range(st.n_samples):
        for s, (_, _, r) in enumerate(st.labels):
            alpha = brentq(rest, -0.17, 0.17, args=(r, d[i]), xtol=1e-15)
            final = st.metrics[i, s, METRICS.index("steady_state_error_Nm")] + r
            assert final == pytest.approx(float(tau(alpha)), rel=1e-6, abs=1e-7)
    one = step_study(_config("experiments.step.controllers=['gs']",
                             "experiments.step.duration_s=0.6",
                             f"sensors.deflection_offset_rad={float(d[0])!r}"),
                     record=False)  # fmt: skip
    np.testing.assert_allclose(st.metrics[0, :, 1], one.metrics.settling_time_s, rtol=1e-12)


def test_a_torque_offset_leaves_the_closed_form_steady_state_error():
    """A zero error e of the torque reading of a sampled controller: at rest
    ``tau = g n (N_FF r - N1 (tau + e))`` with eq 9's ``N_FF = N1 + 1/(g n)``, so the torque
    settles ``e g n N1 / (1 + g n N1)`` below the reference, at every level."""
    cfg = _config("controller.sampled=true", "uncertainty.torque_offset_Nm=0.05",
                  "experiments.step.controllers=['gs']", "experiments.step.duration_s=0.6",
                  "experiments.step.levels_Nm=[[0, 1], [-5, -4]]")  # settled at 0.6 s  # fmt: skip
    st = montecarlo_study(cfg, 4, seed=8)
    e = st.factors[:, PARAMETERS.index("torque_offset_Nm")]
    gs = controllers_from_config(cfg, ["gs"])["gs"]
    gn = cfg.actuator.g_m * cfg.actuator.n
    predicted = -e * gn * gs.N1 / (1.0 + gn * gs.N1)
    sse = st.metrics[..., METRICS.index("steady_state_error_Nm")]
    np.testing.assert_allclose(sse, np.repeat(predicted[:, None], 2, axis=1), rtol=1e-5, atol=1e-7)
    assert st.summary()["most_sensitive"]["steady_state_error_Nm"] == "torque_offset_Nm"


def test_sensor_offsets_come_from_their_own_stream_and_bad_ones_are_refused():
    base = draw_factors(_config("uncertainty.I_m_rel=0.1", "uncertainty.remanence_rel=0.02"), 40, 7)
    more = draw_factors(_config("uncertainty.I_m_rel=0.1", "uncertainty.remanence_rel=0.02",
                                "uncertainty.torque_offset_Nm=0.1",
                                "uncertainty.deflection_offset_rad=0.001"), 40, 7)  # fmt: skip
    np.testing.assert_array_equal(base[:, :7], more[:, :7])
    assert np.all(base[:, 7:] == 0.0)
    assert 0.1 < np.ptp(more[:, 7]) <= 0.2
    with pytest.raises(ConfigError, match=r"uncertainty.torque_offset_Nm.*continuous"):
        montecarlo_study(_config("uncertainty.torque_offset_Nm=0.1"), 2, seed=1)
    with pytest.raises(ConfigError, match=r"uncertainty.deflection_offset_rad: .*quarter"):
        montecarlo_study(_config('uncertainty.distribution="normal"',
                                 "uncertainty.deflection_offset_rad=0.015"), 2, seed=1)  # fmt: skip
    bad_values = [
        ("uncertainty.torque_offset_Nm=-0.1", "uncertainty.torque_offset_Nm"),
        ("sensors.deflection_offset_rad=0.2", "sensors.deflection_offset_rad"),
    ]
    for bad, key in bad_values:
        with pytest.raises(ConfigError, match=rf"--set: {key}: .*\(allowed: "):
            load_config("paper_sim", overrides=[bad])


class _ShiftedForce:
    """The pair force at every gap ``g`` wider: ``F(d + g)`` (the reference for a gap offset)."""

    def __init__(self, force, g):
        self.force, self.g = force, g

    def __call__(self, d):
        return self.force(np.asarray(d) + self.g)

    def dF(self, d):
        return self.force.dF(np.asarray(d) + self.g)


GAP = ["experiments.step.duration_s=0.3", "experiments.step.levels_Nm=[[0, 1], [4, 5]]",
       "experiments.step.controllers=['gs']"]  # fmt: skip


def test_a_gap_offset_gives_each_sample_the_slice_model_of_its_wider_or_narrower_gaps():
    """Each sample's spring is the element's slice model (``slice_torque``) with the pair force
    read ``g`` further out, times the remanence factor squared; a negative offset closes the
    innermost edge R1 early: ``2 R1 sin((alpha_max - alpha_c)/2) = -g``."""
    from nsea_control.element import slice_torque

    cfg = load_config("prototype_box", [*GAP, "uncertainty.gap_offset_mm=0.2"])
    nominal = profile_from_config(cfg)
    g = nominal.geometry
    F = np.tile(np.array([1.0, 1, 1, 1, 1, 1.02, 0, 0, 0, 0]), (3, 1))
    F[:, PARAMETERS.index("gap_offset_mm")] = [0.15, -0.2, 1e-12]
    wide, narrow, same = (m.spring for m in sample_models(cfg, F))
    alpha = np.linspace(-0.95, 0.95, 13) * g.alpha_max
    tau, k = slice_torque(alpha, g, _ShiftedForce(nominal.force, 0.15e-3))
    np.testing.assert_allclose(wide.tau(alpha), 1.02**2 * tau, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(wide.k(alpha), 1.02**2 * k, rtol=1e-4)
    np.testing.assert_allclose(same.tau(alpha), 1.02**2 * nominal.tau(alpha), rtol=1e-5,
                               atol=1e-6)  # fmt: skip
    assert narrow.alpha_max < g.alpha_max
    assert 2 * g.R1 * np.sin((g.alpha_max - narrow.alpha_max) / 2) == pytest.approx(0.2e-3)
    assert narrow.k(0.0) > same.k(0.0) > wide.k(0.0)
    with pytest.raises(ConfigError, match=r"uncertainty.gap_offset_mm: .*not a magnet"):
        montecarlo_study(_config("uncertainty.gap_offset_mm=0.1"), 2, seed=1)
    with pytest.raises(ConfigError, match=r"uncertainty.gap_offset_mm: .*half the range"):
        montecarlo_study(load_config("prototype_box", ['uncertainty.distribution="normal"',
                                                       "uncertainty.gap_offset_mm=1.5"]),
                         2, seed=1)  # fmt: skip
    with pytest.raises(ConfigError, match=r"--set: uncertainty.gap_offset_mm: .*\(allowed: "):
        load_config("prototype_box", ["uncertainty.gap_offset_mm=-0.1"])


def test_a_gap_offset_leaves_the_steady_state_of_the_mismatched_rest_equation():
    """The controller believes the nominal element: at rest ``tau_g(alpha) = g n (N_FF r - N1
    tau(alpha))`` with ``tau_g`` the slice model at the sample's gap offset, solved by
    bracketing; the gap offset is what moves the steady-state error most."""
    from scipy.optimize import brentq

    from nsea_control.element import slice_torque

    cfg = load_config("prototype_box", [*GAP, "uncertainty.gap_offset_mm=0.1",
                                        "uncertainty.I_m_rel=0.1",
                                        "experiments.step.duration_s=1.0"])  # settled  # fmt: skip
    st = montecarlo_study(cfg, 4, seed=4)
    nominal = profile_from_config(cfg)
    gs = controllers_from_config(cfg, ["gs"])["gs"]
    gn = cfg.actuator.g_m * cfg.actuator.n
    offsets = st.factors[:, PARAMETERS.index("gap_offset_mm")]
    assert np.ptp(offsets) > 0.05
    for i, off in enumerate(offsets):
        shifted = _ShiftedForce(nominal.force, 1e-3 * off)

        def tau_g(a, shifted=shifted):
            return float(slice_torque(a, nominal.geometry, shifted)[0])

        for s, (_, _, r) in enumerate(st.labels):
            alpha = brentq(lambda a, r=r, tau_g=tau_g: tau_g(a) - gn * (
                gs.N_FF * r - gs.N1 * float(nominal.tau(a))), 0.0, 0.15, xtol=1e-14)  # fmt: skip
            final = st.metrics[i, s, METRICS.index("steady_state_error_Nm")] + r
            assert final == pytest.approx(tau_g(alpha), rel=1e-5)
    assert st.summary()["most_sensitive"]["steady_state_error_Nm"] == "gap_offset_mm"


def test_sensor_noise_is_keyed_by_the_sample_not_by_its_place_in_a_chunk():
    """With torque-sensor noise, chunks of 1 and of 3 give the same numbers bit for bit, and the
    samples draw different noise (each chunk's first sample used to repeat the same noise)."""
    cfg = [*SHORT, "controller.sampled=true", "sensors.torque_noise_Nm=0.01",
           "experiments.step.controllers=['gs']",
           "experiments.step.levels_Nm=[[0, 1]]"]  # fmt: skip
    a = montecarlo_study(_config(*cfg, "uncertainty.chunk_samples=1"), 3, seed=1)
    b = montecarlo_study(_config(*cfg, "uncertainty.chunk_samples=3"), 3, seed=1)
    np.testing.assert_array_equal(a.metrics, b.metrics)
    assert np.unique(a.metrics[:, 0, METRICS.index("steady_state_error_Nm")]).size == 3
