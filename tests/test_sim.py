"""The compiled batch simulator: accuracy against the scipy reference on the same model, for
every law, a mismatched profile, magnet-element springs, the current limit and the sampled
controller; convergence order; flags; zero-order hold; batching; caching."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys

import control as ct
import numpy as np
import pytest

from nsea_control import SimulationError, load_config
from nsea_control.build import (
    actuator_model,
    controllers_from_config,
    fixed_gain_controller,
    profile_from_config,
    scheduled_controller,
)
from nsea_control.model import ActuatorModel, ImposedMotion, ViscousFriction
from nsea_control.profile import SinhProfile
from nsea_control.sim import (
    SineSignal,
    SineVelocityMotion,
    StepSignal,
    StepSizeError,
    StepSpec,
    TableSignal,
    simulate,
)


@pytest.fixture(scope="module")
def model(paper_config):
    return actuator_model(paper_config)


@pytest.fixture(scope="module")
def ctrls(paper_config):
    return controllers_from_config(paper_config, ["gs", "low", "high"])


def _step_batch(ctrls):
    names = [n for n in ("gs", "low", "high") for _ in range(3)]
    lv = np.array([[0.0, 1.0], [4.0, 5.0], [9.0, 10.0]] * 3)
    return [ctrls[n] for n in names], StepSignal(lv[:, 0], lv[:, 1], 0.05)


def _against_reference(model, ctrl, ref, n_steps, dt, *, every=10, motion=None):
    """Largest |tau_rk4 - tau_solve_ivp| [Nm] and the torque span of the run."""
    kw = {"n_steps": n_steps, "dt": dt, "motion": motion}
    rk4 = simulate(model, ctrl, ref, **kw)
    ivp = simulate(model, ctrl, ref, method="solve_ivp", record_every=every, **kw)
    assert rk4.success
    assert ivp.success
    return np.abs(rk4.tau[:, ::every] - ivp.tau).max(), np.ptp(ivp.tau)


def test_fixed_step_matches_solve_ivp_on_the_step_batch(model, ctrls):
    batch, ref = _step_batch(ctrls)
    err, _ = _against_reference(model, batch, ref, 6000, 1e-4, every=20)
    assert err < 1e-8  # a factor 2 on any gain moves the torque by ~0.1 Nm


@pytest.mark.parametrize("law", ["fit", "lut"])
def test_the_fit_and_lut_laws_simulated_match_the_reference(paper_config, model, law):
    ctrl = scheduled_controller(paper_config, law=law)
    err, span = _against_reference(model, ctrl, StepSignal(8.0, 10.0, 0.01), 2000, 1e-4)
    assert err < 1e-8 * span
    exact = simulate(model, scheduled_controller(paper_config), StepSignal(8.0, 10.0, 0.01),
                     n_steps=2000, dt=1e-4)  # fmt: skip
    approx = simulate(model, ctrl, StepSignal(8.0, 10.0, 0.01), n_steps=2000, dt=1e-4)
    assert 1e-6 < np.abs(approx.tau - exact.tau).max() < 0.05  # a real, small difference


def test_a_controller_whose_profile_differs_from_the_plant_matches_the_reference(paper_config):
    """The plant's spring is 20 % softer than the controller believes (model mismatch)."""
    believed = profile_from_config(paper_config)
    plant = actuator_model(paper_config, spring=SinhProfile(24.0, believed.lam, believed.alpha_max))
    gs = scheduled_controller(paper_config, profile=believed)
    err, span = _against_reference(plant, gs, StepSignal(2.0, 6.0, 0.01), 3000, 1e-4)
    assert err < 1e-8 * span
    res = simulate(plant, gs, StepSignal(2.0, 6.0, 0.01), n_steps=3000, dt=1e-4)
    # at rest g_m i = tau/n with i = N_FF r - N1 tau_hat and tau = 0.8 tau_hat (same lam):
    # tau_hat = r (1 + 1/c) / (1 + 0.8/c), c = n g_m N1
    act = paper_config.actuator
    c = act.n * act.g_m * gs.N1
    tau_hat = believed.tau(res.alpha[0, [0, -1]])
    np.testing.assert_allclose(tau_hat, np.array([2.0, 6.0]) * (1 + 1 / c) / (1 + 0.8 / c),
                               rtol=1e-7)  # fmt: skip
    np.testing.assert_allclose(res.tau[0, [0, -1]], 0.8 * tau_hat, rtol=1e-7)


@pytest.mark.parametrize("name", ["prototype_box", "arc_r40"])
def test_magnet_element_springs_match_the_reference(name):
    cfg = load_config(name)
    gs = scheduled_controller(cfg)
    err, span = _against_reference(actuator_model(cfg), gs, StepSignal(3.0, 5.0, 0.01), 2000, 1e-4)
    assert err < 1e-7 * span


def test_the_current_limit_matches_the_reference_and_binds(paper_config, model):
    gs = scheduled_controller(paper_config).with_options(current_limit_A=2.0)
    ref = StepSignal(0.0, 4.0, 0.01)
    err, span = _against_reference(model, gs, ref, 3000, 1e-4)
    assert err < 1e-6 * span  # the saturation's kink costs RK4 its order at the switch
    res = simulate(model, gs, ref, n_steps=3000, dt=1e-4)
    assert np.abs(res.current).max() == pytest.approx(2.0, abs=1e-12)
    assert res.saturated[0]
    assert res.tau[0, -1] == pytest.approx(4.0, abs=1e-3)  # 2 A hold 4.5 Nm: it gets there


def test_the_sampled_controller_matches_the_reference(paper_config, model, ctrls):
    s = ctrls["gs"].sampled_at(200.0)
    err, span = _against_reference(model, s, StepSignal(4.0, 5.0, 0.05), 4000, 1e-4, every=50)
    assert err < 1e-7 * span


def test_sine_tracking_and_imposed_motion_match_the_reference_at_per_scenario_steps(
    paper_config, ctrls
):
    gs = ctrls["gs"]
    f = np.array([0.5, 5.0, 40.0])
    dt = np.minimum(4e-3, 1 / f / 200)
    fixed = actuator_model(paper_config)
    moving = actuator_model(paper_config, output="imposed")
    cases = [
        (fixed, SineSignal(np.array([9.0, 0.0, 5.0]), 1.0, f), None),
        (moving, StepSignal(4.0, 4.0, 0.0), SineVelocityMotion(0.5, f)),
    ]
    for m, ref, motion in cases:
        kw = {"n_steps": 600, "dt": dt, "motion": motion}
        rk4 = simulate(m, gs, ref, **kw)
        ivp = simulate(m, gs, ref, method="solve_ivp", record_every=10, **kw)
        err = np.abs(rk4.tau[:, ::10] - ivp.tau).max(axis=1)
        assert np.all(err < 1e-4 * np.ptp(ivp.tau, axis=1)), err


def test_rk4_error_falls_with_the_fourth_power_of_the_step(model, ctrls):
    high = ctrls["high"]
    ref = SineSignal(5.0, 1.0, 20.0)
    exact = simulate(model, high, ref, n_steps=40, dt=2.5e-3, method="solve_ivp")
    errs = []
    for m in (1, 2):
        res = simulate(model, high, ref, n_steps=40 * m, dt=2.5e-3 / m)
        errs.append(np.abs(res.tau[0, ::m] - exact.tau[0]).max())
    assert 10.0 < errs[0] / errs[1] < 24.0  # 16 for a fourth-order method


def test_the_initial_state_is_the_loop_at_rest(model, ctrls):
    gs = ctrls["gs"]
    res = simulate(model, gs, StepSignal(7.0, 7.0, 1.0), n_steps=500, dt=1e-4)
    np.testing.assert_allclose(res.tau[0], 7.0, atol=1e-9)
    np.testing.assert_allclose(res.current[0] * 5.25e-2 * 43.0, 7.0, atol=1e-9)


def test_a_step_takes_effect_at_its_grid_time(model, ctrls):
    res = simulate(model, ctrls["gs"], StepSignal(0.0, 1.0, 0.05), n_steps=1000, dt=1e-4)
    j = 500
    assert res.tau_ref[0, j - 1] == 0.0
    assert res.tau_ref[0, j] == 1.0
    assert res.tau[0, j] == pytest.approx(0.0, abs=1e-12)  # nothing moved before the step
    assert res.tau[0, j + 1] > 1e-6


def test_a_table_reference_is_interpolated_linearly(model, ctrls):
    t = np.array([0.0, 0.01, 0.02, 0.1])
    ref = TableSignal(t, [0.0, 0.0, 2.0, 2.0])
    res = simulate(model, ctrls["gs"], ref, n_steps=1000, dt=1e-4)
    np.testing.assert_allclose(res.tau_ref[0, [0, 100, 150, 200, 1000]], [0, 0, 1.0, 2.0, 2.0],
                               atol=1e-12)  # fmt: skip


def test_a_table_per_scenario_runs_each_row_as_its_own_reference(model, ctrls):
    """One row of values per scenario on common times: each row as if run alone with a shared
    table, and the numpy evaluation (the scipy reference's) agrees with the compiled one."""
    t = np.array([0.0, 0.01, 0.02, 0.05, 0.1])
    rows = np.array([[0.0, 0.0, 2.0, 2.0, -1.0], [3.0, 3.0, -3.0, 1.0, 1.0]])
    ref = TableSignal(t, rows)
    np.testing.assert_allclose(ref(np.array([0.015, 0.2])), [1.0, 1.0], atol=1e-15)
    batch = simulate(model, [ctrls["gs"], ctrls["high"]], ref, n_steps=1200, dt=1e-4)
    for j, name in enumerate(("gs", "high")):
        one = simulate(model, ctrls[name], TableSignal(t, rows[j]), n_steps=1200, dt=1e-4)
        np.testing.assert_array_equal(batch.tau[j], one.tau[0])
        np.testing.assert_array_equal(batch.tau_ref[j], one.tau_ref[0])
    ivp = simulate(model, [ctrls["gs"], ctrls["high"]], ref, n_steps=1200, dt=1e-4,
                   method="solve_ivp", record_every=20)  # fmt: skip
    assert np.abs(batch.tau[:, ::20] - ivp.tau).max() < 1e-6
    with pytest.raises(SimulationError, match="2 rows of values for 3 scenarios"):
        simulate(model, [ctrls["gs"]] * 3, ref, n_steps=10, dt=1e-4)


def test_leaving_the_spring_range_is_flagged_per_scenario(model, ctrls):
    gs = ctrls["gs"]
    tau_max = gs.profile.tau_max  # ~42 Nm at 10 deg
    ref = StepSignal(0.0, np.array([tau_max + 5.0, 5.0]), 0.01)
    res = simulate(model, gs, ref, n_steps=2000, dt=1e-4, n_scenarios=2)
    assert res.hit_range_limit.tolist() == [True, False]
    assert 0.01 < res.t_range_limit[0] < 0.2
    assert np.isnan(res.t_range_limit[1])
    assert res.alpha_range[0, 1] > gs.profile.alpha_max
    assert not res.success
    assert "#0 gs" in res.message
    assert "left the spring's range" in res.message


def test_a_nonfinite_state_stops_that_scenario_with_a_flag(model, ctrls):
    gs = ctrls["gs"]
    # negative damping gain: an exponentially unstable loop that overflows the sinh profile
    bad = ctrls["low"].with_options(N2_fixed=-1.0, name="bad")
    res = simulate(model, [bad, gs], StepSignal(0.0, 1.0, 0.01), n_steps=1500, dt=1e-4)
    assert res.nonfinite.tolist() == [True, False]
    t_bad = res.t_nonfinite[0]
    assert 0.01 < t_bad < 0.15
    assert np.all(np.isnan(res.tau[0, res.t[0] >= t_bad]))
    assert np.all(np.isfinite(res.tau[0, res.t[0] < t_bad]))
    assert res.hit_range_limit[0]
    assert "diverged" in res.message
    assert "#0 bad" in res.message
    np.testing.assert_allclose(res.tau[1, -1], 1.0, atol=0.02)  # the other runs on, settling


def test_the_sampled_controller_holds_its_command_and_respects_its_limit(paper_config, model):
    gs = scheduled_controller(paper_config).with_options(current_limit_A=3.0).sampled_at(200.0)
    res = simulate(model, gs, StepSignal(0.0, 5.0, 0.05), n_steps=3000, dt=1e-4)
    i = res.current[0, :-1].reshape(-1, 50)  # 200 Hz with dt = 0.1 ms: 50 steps per sample
    assert np.all(i == i[:, :1])  # zero-order hold
    assert np.abs(res.current).max() == pytest.approx(3.0)  # the limit is reached and kept
    assert res.tau[0, -1] == pytest.approx(5.0, abs=1e-3)


def test_fast_sampling_approaches_the_continuous_loop(model, ctrls):
    gs = ctrls["gs"]
    ref = StepSignal(4.0, 5.0, 0.01)
    kw = {"n_steps": 1000, "dt": 1e-4}
    cont = simulate(model, gs, ref, **kw)
    fast = gs.sampled_at(10_000.0, derivative_filter_hz=5_000.0)
    slow = gs.sampled_at(200.0)
    d_fast = np.abs(simulate(model, fast, ref, **kw).tau - cont.tau)
    d_slow = np.abs(simulate(model, slow, ref, **kw).tau - cont.tau)
    assert d_fast.max() < 0.02
    assert d_slow.max() > 5 * d_fast.max()


def test_a_sampled_controller_needs_a_step_dividing_its_period(model, ctrls):
    gs = ctrls["gs"].sampled_at(200.0)
    with pytest.raises(SimulationError, match="divides its period"):
        simulate(model, gs, StepSignal(0.0, 1.0, 0.01), n_steps=10, dt=3e-4)


def test_a_step_too_large_for_rk4_is_refused_with_the_loops_pole(paper_config, model):
    fast = fixed_gain_controller(paper_config, 300.0).with_options(N2_fixed=5.0, name="stiff")
    with pytest.raises(StepSizeError, match=r"controller 'stiff', whose fastest closed-loop pole"):
        simulate(model, fast, StepSignal(0.0, 1.0, 0.01), n_steps=10, dt=1e-3)


def test_the_result_converts_to_python_control_time_response(model, ctrls):
    batch, ref = _step_batch(ctrls)
    res = simulate(model, batch, ref, n_steps=100, dt=1e-4)
    tr = res.to_timeresponse()
    assert isinstance(tr, ct.TimeResponseData)
    assert tr.outputs.shape == (3, 9, 101)
    np.testing.assert_array_equal(tr.outputs[0], res.tau)
    one = res.to_timeresponse(4)
    np.testing.assert_array_equal(one.outputs[0], res.tau[4])
    assert one.success


def test_per_scenario_models_batch_like_separate_runs(paper_config, ctrls):
    """A parameter study in one batch: every scenario its own motor friction."""
    light = actuator_model(paper_config)
    heavy = light.replace(friction=ViscousFriction(R_m=40 * paper_config.actuator.R_m))
    gs = ctrls["gs"]
    ref = StepSignal(4.0, 5.0, 0.01)
    both = simulate([light, heavy], gs, ref, n_steps=1500, dt=1e-4)
    for j, m in enumerate((light, heavy)):
        one = simulate(m, gs, ref, n_steps=1500, dt=1e-4)
        np.testing.assert_array_equal(both.tau[j], one.tau[0])
    assert np.abs(both.tau[0] - both.tau[1]).max() > 0.01  # the parameter reached the dynamics


def test_a_batch_larger_than_a_chunk_equals_its_scenarios_run_alone(model, ctrls):
    n = 600
    levels = np.linspace(-9.0, 9.0, n)
    batch = [ctrls[("gs", "low", "high")[j % 3]] for j in range(n)]
    res = simulate(model, batch, StepSignal(levels, levels + 0.5, 0.001), n_steps=50, dt=1e-4,
                   record=("tau",), progress=True)  # fmt: skip
    for j in (0, 511, 512, 599):
        one = simulate(model, batch[j], StepSignal(levels[j], levels[j] + 0.5, 0.001), n_steps=50,
                       dt=1e-4, record=("tau",))  # fmt: skip
        np.testing.assert_array_equal(res.tau[j], one.tau[0])


@pytest.mark.parametrize("cpus", [{0}, {0, 1}])
def test_the_integrator_runs_one_thread_per_core_this_process_may_use(model, ctrls, monkeypatch,
                                                                      cpus):  # fmt: skip
    import nsea_control.sim.integrator as integrator
    from nsea_control.sim.budget import SECONDS_PER_SCENARIO_STEP, estimate_run

    pools = []

    class Recording(integrator.ThreadPoolExecutor):
        def __init__(self, max_workers):
            pools.append(max_workers)
            super().__init__(max_workers=max_workers)

    monkeypatch.setattr("os.sched_getaffinity", lambda pid: cpus, raising=False)
    monkeypatch.setattr(integrator, "ThreadPoolExecutor", Recording)
    simulate(model, [ctrls["gs"]] * 8, StepSignal(0.0, 1.0, 0.001), n_steps=20, dt=1e-4,
             record=("tau",))  # fmt: skip
    assert pools == ([] if len(cpus) == 1 else [2])  # a CPU affinity of one core: no threads
    assert estimate_run(8, 1000, 0)[0] == pytest.approx(
        8 * 1000 * SECONDS_PER_SCENARIO_STEP / len(cpus)
    )


def test_nothing_recorded_keeps_no_samples_and_says_what_is_missing(model, ctrls):
    res = simulate(model, ctrls["gs"], StepSignal(0.0, 1.0, 0.01), n_steps=100, dt=1e-4, record=())
    assert res.t.shape == (1, 0)
    with pytest.raises(SimulationError, match="'tau' was not recorded"):
        _ = res.tau


def test_a_second_process_loads_the_compiled_integrator_from_the_disk_cache(tmp_path):
    """Run twice in fresh interpreters: the second compiles nothing (numba's cache counters)."""
    script = (
        "import json\n"
        "from nsea_control import Config\n"
        "from nsea_control.build import actuator_model, scheduled_controller\n"
        "from nsea_control.sim import StepSignal, simulate\n"
        "from nsea_control.sim.integrator import kernel\n"
        "cfg = Config()\n"
        "simulate(actuator_model(cfg), scheduled_controller(cfg), StepSignal(0.0, 1.0, 0.01),\n"
        "         n_steps=10, dt=1e-4)\n"
        "k = kernel(4)\n"
        "print(json.dumps({'hits': sum(k.stats.cache_hits.values()),\n"
        "                  'misses': sum(k.stats.cache_misses.values())}))\n"
    )
    runs = [json.loads(subprocess.run([sys.executable, "-c", script], capture_output=True,
                                      text=True, check=True).stdout.splitlines()[-1])
            for _ in range(2)]  # fmt: skip
    assert runs[1] == {"hits": 1, "misses": 0}


def test_compiled_caches_of_other_sources_unused_for_a_month_are_removed(tmp_path):
    """Each version compiles into its own folder; old ones go once unused for STALE_DAYS, the
    current one and recently used ones stay, and a missing or read-only cache never raises."""
    import os
    import time

    from nsea_control._jit import STALE_DAYS, prune_stale_caches

    now = time.time()
    current, recent, old = (tmp_path / f"nsea-{n}" for n in ("cur", "recent", "old"))
    for folder, age_days in ((recent, STALE_DAYS - 1), (old, STALE_DAYS + 1)):
        (folder / "sim").mkdir(parents=True)
        os.utime(folder, (now - age_days * 86400, now - age_days * 86400))
    (tmp_path / "sil").mkdir()  # the C libraries' cache: not a compiled-code folder
    os.utime(tmp_path / "sil", (0, 0))
    assert prune_stale_caches(current) == [old]
    assert current.is_dir()
    assert recent.is_dir()
    assert (tmp_path / "sil").is_dir()
    assert not old.exists()
    assert current.stat().st_mtime >= now - 1
    blocked = tmp_path / "file"
    blocked.write_text("")
    assert prune_stale_caches(blocked / "nsea-x") == []


@pytest.mark.parametrize("scale", [0.9, 0.95, 1.05, 1.1])
def test_the_rest_state_of_a_plant_stiffer_or_softer_than_the_controllers_spring_is_found(scale):
    """Model mismatch moves the rest state off the paper's guess; the batched Newton solve (and
    its robust fallback) finds it for every controller and level: the loop then stays put."""
    cfg = load_config("paper_sim")
    p = profile_from_config(cfg)
    model = ActuatorModel.paper(cfg.actuator, SinhProfile(p.k0 * scale, p.lam, p.alpha_max))
    ctrls = list(controllers_from_config(cfg, ["gs", "low", "high"], profile=p).values())
    levels = np.array([1.0, 5.0, 9.0, 10.0])
    batch = [c for c in ctrls for _ in levels]
    ref = StepSignal(np.tile(levels, 3), np.tile(levels, 3), 1.0)
    res = simulate(model, batch, ref, n_steps=500, dt=1e-4, n_scenarios=len(batch),
                   record=("tau",))  # fmt: skip
    tau = res.records["tau"]
    assert np.all(np.abs(tau - tau[:, :1]) <= 1e-9 * np.abs(tau[:, :1]))
    assert np.any(np.abs(tau[:, 0] - np.tile(levels, 3)) > 1e-3)  # mismatch: tau != tau_ref


def test_the_batched_newton_solve_itself_finds_the_rest_states_of_mismatched_plants():
    """The robust per-scenario fallback must stay a fallback: Newton on the packed rows closes
    every mismatched rest state on its own, and they are where the loop does not move."""
    from nsea_control.model import Blob
    from nsea_control.sim.equilibrium import equilibrium_rows, equilibrium_state
    from nsea_control.sim.simulate import _rows

    cfg = load_config("paper_sim")
    p = profile_from_config(cfg)
    gs = scheduled_controller(cfg, sampled=False)
    models = [ActuatorModel.paper(cfg.actuator, SinhProfile(p.k0 * s, p.lam, p.alpha_max))
              for s in (0.9, 0.95, 1.05, 1.1)]  # fmt: skip
    refs = np.array([1.0, 5.0, 9.0, 10.0])
    blob = Blob()
    pf, cf = _rows(models, blob), _rows([gs] * 4, blob)
    guess = np.stack([m.state_at_rest(r) for m, r in zip(models, refs, strict=True)])
    guess1 = np.stack([m.state_at_rest(r + 1.0) for m, r in zip(models, refs, strict=True)])
    signals = np.stack([refs, np.zeros(4), np.zeros(4)], axis=1)
    X, at_rest = equilibrium_rows(pf, cf, blob.array(), guess, guess1, signals, 2)
    assert at_rest.all()
    assert np.all(np.abs(X[:, 0] - guess[:, 0]) > 1e-4)  # the guesses were not at rest
    for j, m in enumerate(models):
        np.testing.assert_allclose(X[j], equilibrium_state(m, gs, refs[j]), rtol=1e-9, atol=1e-12)


def _packed(model, controllers, n_steps, dt):
    """A packed step batch of ``controllers`` on ``model`` and its outputs (step metrics and
    the torque recorded every 10 steps), as :func:`~nsea_control.sim.simulate` makes them."""
    from nsea_control.sim.signals import FixedMotion
    from nsea_control.sim.simulate import _outputs, _pack_batch

    B = len(controllers)
    ref = StepSignal(np.zeros(B), np.linspace(1.0, 9.0, B), 0.01)
    dts = np.full(B, dt)
    bt = _pack_batch([model] * B, controllers, ref, FixedMotion(), dts, None, ids=np.arange(B))
    spec = StepSpec(t_step=0.01, tau_from=np.zeros(B), tau_to=np.linspace(1.0, 9.0, B))
    return bt, lambda: _outputs(B, n_steps, ("tau", "current"), 10, spec, None, dts)


def _outputs_equal(a, b) -> None:
    for name in ("rec", "step_acc", "flags"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


def _both_kernels(bt, outputs, n_steps):
    """``bt`` integrated on the paper's kernel and on the generic one (size 8)."""
    from nsea_control.sim.integrator import _KERNELS

    paper, generic = outputs(), outputs()
    B = bt.dt.size
    _KERNELS[4](bt, paper, n_steps, 0, B)
    _KERNELS[8](bt, generic, n_steps, 0, B)
    return paper, generic


def test_the_papers_kernel_gives_the_numbers_of_the_generic_kernel(model, ctrls):
    """Every law the paper's kernel runs (exact, fixed, fit, LUT), bit for bit: folding the
    composition into the code and the zero padding of the generic kernel change no number."""
    from nsea_control.sim.integrator import kernel_size

    laws = [scheduled_controller(load_config("paper_sim", [f"controller.schedule='{law}'"]))
            for law in ("fit", "lut")]  # fmt: skip
    bt, outputs = _packed(model, [ctrls["gs"], ctrls["low"], ctrls["high"], *laws], 600, 1e-4)
    assert kernel_size(bt, 4) == 4
    paper, generic = _both_kernels(bt, outputs, 600)
    _outputs_equal(paper, generic)
    assert np.all(np.isfinite(paper.rec))


def test_the_papers_kernel_runs_the_linear_springs_of_the_bode_study_as_the_generic_one(ctrls):
    from nsea_control.profile import PolynomialProfile

    cfg = load_config("paper_sim")
    linear = actuator_model(cfg).replace(spring=PolynomialProfile([30.0], 0.17))
    bt, outputs = _packed(linear, [fixed_gain_controller(cfg, 30.0)], 600, 1e-4)
    from nsea_control.sim.integrator import kernel_size

    assert kernel_size(bt, 4) == 4
    paper, generic = _both_kernels(bt, outputs, 600)
    _outputs_equal(paper, generic)
    assert np.all(np.isfinite(paper.rec))


def test_the_papers_kernel_takes_an_imposed_output_motion_as_the_generic_kernel_does(model, ctrls):
    from nsea_control.sim.simulate import _outputs, _pack_batch

    imposed = model.replace(output=ImposedMotion())
    motion = SineVelocityMotion(np.array([0.5, 2.0]), np.array([2.0, 7.0]))
    dts = np.full(2, 1e-4)
    held = StepSignal(np.ones(2), np.ones(2), 0.0)
    bt = _pack_batch([imposed] * 2, [ctrls["gs"], ctrls["low"]], held, motion, dts, None,
                     ids=np.arange(2))  # fmt: skip
    outputs = lambda: _outputs(2, 800, ("tau", "q_dot"), 10, None, None, dts)  # noqa: E731
    paper, generic = _both_kernels(bt, outputs, 800)
    _outputs_equal(paper, generic)
    assert np.ptp(paper.rec[:, 1]) > 0.5  # the output moved


def test_the_papers_kernel_changes_no_row_of_its_composition_and_knows_only_its_slots():
    """The fold is the identity on every row the kernel accepts (each accepted value of each
    declared slot), and it touches no slot it does not declare."""
    from nsea_control.controllers.layout import N_CF
    from nsea_control.model.layout import N_PF
    from nsea_control.sim.integrator import PAPER_LAW, PAPER_PLANT, paper_rows_eval

    for pick in (0, -1):  # the first accepted values, then the last
        pf, cf = np.full(N_PF, np.nan), np.full(N_CF, np.nan)
        for row, spec in ((pf, PAPER_PLANT), (cf, PAPER_LAW)):
            for slot, values in spec:
                row[slot] = values[pick]
        folded_pf, folded_cf = pf.copy(), cf.copy()
        paper_rows_eval(folded_pf, folded_cf)
        np.testing.assert_array_equal(folded_pf, pf)
        np.testing.assert_array_equal(folded_cf, cf)
    pf, cf = np.full(N_PF, np.nan), np.full(N_CF, np.nan)
    paper_rows_eval(pf, cf)
    for row, spec in ((pf, PAPER_PLANT), (cf, PAPER_LAW)):
        assert np.flatnonzero(~np.isnan(row)).tolist() == sorted(slot for slot, _ in spec)
        assert all(row[slot] in values for slot, values in spec)


@pytest.mark.parametrize("change", ["friction", "spring", "efficiency", "backlash", "encoders",
                                    "belief", "pid", "sampled", "current loop", "drive limit",
                                    "controller limit", "mixed"])  # fmt: skip
def test_a_batch_off_the_papers_composition_runs_on_the_generic_kernel(model, ctrls, change):
    from nsea_control.build import pid_controller
    from nsea_control.model import (
        CurrentLoopDrive,
        Gearbox,
        IdealCurrentSource,
        Sensors,
        StribeckFriction,
    )
    from nsea_control.profile import HermiteProfile
    from nsea_control.sim.integrator import kernel_size

    gs, n, R_m = ctrls["gs"], model.gearbox.n, model.friction.R_m
    table = HermiteProfile.tabulated(model.spring, 65)
    variant = {
        "friction": (model.replace(friction=StribeckFriction(R_m=R_m, tau_c=0.01, tau_s=0.02,
                                                             w_s=1.0, w_eps=0.1)), gs),
        "spring": (model.replace(spring=table), gs),
        "efficiency": (model.replace(gearbox=Gearbox(n=n, efficiency=0.9)), gs),
        "backlash": (model.replace(gearbox=Gearbox(n=n, backlash=1e-3)), gs),
        "encoders": (model.replace(sensors=Sensors(motor_cpr=4096, output_cpr=16384)), gs),
        "belief": (model, dataclasses.replace(gs, profile=table)),
        "pid": (model, pid_controller(load_config("paper_sim"))),
        "sampled": (model, gs.sampled_at(200.0)),
        "current loop": (model.replace(drive=CurrentLoopDrive(R_w=0.5, L=1e-4, k_e=0.05,
                                                              V_bus=24.0)), gs),
        "drive limit": (model.replace(drive=IdealCurrentSource(current_limit_A=2.0)), gs),
        "controller limit": (model, gs.with_options(current_limit_A=2.0)),
        "mixed": (model, gs),
    }[change]  # fmt: skip
    m, c = variant
    if change == "mixed":  # one paper scenario beside one off it
        m2 = model.replace(friction=StribeckFriction(R_m=R_m, tau_c=0.01, tau_s=0.02, w_s=1.0,
                                                     w_eps=0.1))  # fmt: skip
        models, controllers = [model, m2], [gs, gs]
    else:
        models, controllers = [m], [c]
    from nsea_control.sim.signals import FixedMotion
    from nsea_control.sim.simulate import _pack_batch

    B = len(models)
    bt = _pack_batch(models, controllers, StepSignal(np.zeros(B), np.ones(B), 0.01),
                     FixedMotion(), np.full(B, 1e-4), None, ids=np.arange(B))  # fmt: skip
    assert kernel_size(bt, 4) == 8
    paper = _pack_batch([model], [gs], StepSignal(np.zeros(1), np.ones(1), 0.01), FixedMotion(),
                        np.full(1, 1e-4), None, ids=np.arange(1))  # fmt: skip
    assert kernel_size(paper, 4) == 4


def test_a_current_limit_clips_on_the_generic_kernel_and_is_no_operation_when_infinite():
    """The paper's kernel leaves the clips out (its limits are the constant inf); a limit of inf
    passes every value, NaN included, as the two comparisons did."""
    from nsea_control._jit import clip

    assert [clip(x, 2.0) for x in (3.0, -3.0, 1.5)] == [2.0, -2.0, 1.5]
    for x in (1e308, -1e308, math.inf, -math.inf, 0.25):
        assert clip(x, math.inf) == x
    assert np.isnan([clip(math.nan, math.inf), clip(math.nan, 2.0)]).all()


def test_a_batch_that_samples_runs_on_the_kernel_with_the_sample_hooks(model, paper_config):
    from nsea_control.sim.integrator import kernel_size

    sampled = controllers_from_config(load_config("paper_sim", ["controller.sampled=true"]))
    assert sampled["gs"].sampled
    bt, _ = _packed(model, [sampled["gs"], sampled["low"]], 600, 1e-4)
    assert kernel_size(bt, 4) == 8
    assert kernel_size(bt, 16) == 16
    res = simulate(model, sampled["gs"], StepSignal(0.0, 5.0, 0.01), n_steps=600, dt=1e-4)
    every = round(1.0 / (sampled["gs"].rate_hz * 1e-4))
    changes = np.count_nonzero(np.diff(res.current[0]))  # the command is held between samples
    assert 0 < changes <= 600 // every + 1


def test_a_first_run_says_once_on_stderr_that_it_compiles_the_simulator(monkeypatch, capsys):
    import importlib

    sim_module = importlib.import_module("nsea_control.sim.simulate")
    monkeypatch.setattr(sim_module, "_SAID_COMPILING", set())
    monkeypatch.setattr(sim_module, "kernel_is_cached", lambda size: False)
    sim_module._say_if_compiling(4)
    sim_module._say_if_compiling(4)
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.count("compiling the simulator") == 1
    monkeypatch.setattr(sim_module, "kernel_is_cached", lambda size: True)
    sim_module._say_if_compiling(8)
    assert capsys.readouterr().err == ""


def test_a_kernel_counts_as_cached_when_compiled_here_or_indexed_on_disk(
    model, ctrls, tmp_path, monkeypatch
):
    import numba

    from nsea_control.sim.integrator import kernel, kernel_is_cached

    simulate(model, ctrls["gs"], StepSignal(0.0, 1.0, 0.01), n_steps=10, dt=1e-4)
    assert kernel_is_cached(4)  # compiled (or loaded) in this process
    if kernel(16).signatures:
        pytest.skip("the 16-slot kernel was compiled in this process")
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))
    assert not kernel_is_cached(16)
    (tmp_path / "sim_0123").mkdir()
    (tmp_path / "sim_0123" / "integrator._integrate16-380.py311.nbi").write_bytes(b"")
    assert kernel_is_cached(16)
