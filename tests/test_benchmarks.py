"""The benchmarks of ``make bench`` still run against the toolbox's API: every module imports and
has its ``main``, the hand-written baseline kernel computes the step study's closed loop, and the
generated log of the ``analyze`` benchmark holds the tests it is meant to hold. (The benchmarks
are not run here: they take minutes.)"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from nsea_control import load_config, step_study

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"


@pytest.fixture(scope="module", autouse=True)
def _benchmarks_importable():
    sys.path.insert(0, str(BENCH))
    yield
    sys.path.remove(str(BENCH))


@pytest.mark.parametrize("path", sorted(BENCH.glob("bench_*.py")), ids=lambda p: p.stem)
def test_every_benchmark_module_imports_and_has_a_main(path):
    spec = importlib.util.spec_from_file_location(f"_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert callable(module.main)


def test_the_hand_kernel_ends_each_step_where_the_step_study_does():
    import bench_simulation as bench
    import hand_kernel

    from nsea_control.build import controllers_from_config

    cfg = load_config("paper_sim")
    ctrls = controllers_from_config(cfg)
    levels = np.array([[0.0, 1.0], [4.5, 5.5], [8.0, 9.0]])
    batch_ctrls = [ctrls[name] for name in ctrls for _ in levels]
    all_levels = np.tile(levels, (len(ctrls), 1))
    batch, x0 = bench._pack_steps(cfg, batch_ctrls, all_levels)
    hand = bench._hand(cfg, batch_ctrls, all_levels, x0, hand_kernel.step_batch_scalar)
    study = step_study(cfg, levels=levels, record=False, progress=False)
    final = study.simulation.step["steady_state_error"] + study.tau_to
    np.testing.assert_allclose(hand, final, rtol=0, atol=1e-9)
    out = bench._integrator_alone(batch)  # the packed batch the integrator benchmark times
    assert np.all(out.flags[:, 0] == 0.0)  # no scenario left the spring's range


def test_the_analyze_benchmark_log_holds_steps_sines_a_chirp_and_motion(tmp_path):
    import bench_analyze

    from nsea_control.logs import analyze_log

    log = tmp_path / "log.csv"
    rows = bench_analyze.generate_log(log, minutes=2.5)
    result = analyze_log(log)
    assert rows == 150_000
    assert set(result.detection.kinds) == {"step", "sine", "chirp", "transparency"}
