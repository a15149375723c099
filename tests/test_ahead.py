"""A first run compiles the integrator kernel in a forked child (sim.ahead.compile_ahead) while
it goes on; its first integration on that kernel waits for the child."""

from __future__ import annotations

import numpy as np
import pytest

from nsea_control import Config
from nsea_control.background import ForkedCall, can_fork
from nsea_control.build import actuator_model, scheduled_controller
from nsea_control.sim import StepSignal, integrator, simulate
from nsea_control.sim.ahead import compile_ahead


def _paper():
    cfg = Config()
    return actuator_model(cfg), scheduled_controller(cfg), cfg.simulation.dt_s


def test_nothing_is_forked_when_the_kernels_are_cached(monkeypatch):
    monkeypatch.setattr(integrator, "_AHEAD", {})
    cfg = Config()
    simulate(actuator_model(cfg), scheduled_controller(cfg), StepSignal(0.0, 1.0, 0.01),
             n_steps=5, dt=1e-4)  # fmt: skip
    import nsea_control.sim.ahead as ahead

    monkeypatch.setattr(ahead, "kernel_is_cached", lambda size: True)
    assert compile_ahead(_paper) == 0
    assert integrator._AHEAD == {}


def test_a_first_run_forks_the_kernel_of_its_config_and_integrates_after_the_child(monkeypatch):
    """With the kernel reported missing, the child is forked for the scenario's kernel (the
    paper's: 4 slots) and the next integration on it takes the child's result first."""
    if not can_fork():
        pytest.skip("no fork here")
    import nsea_control.sim.ahead as ahead

    monkeypatch.setattr(integrator, "_AHEAD", {})
    monkeypatch.setattr(ahead, "kernel_is_cached", lambda size: False)
    cfg = Config()
    assert compile_ahead(_paper) == 4
    call = integrator._AHEAD[4]
    assert isinstance(call, ForkedCall)
    assert call.forked
    res = simulate(actuator_model(cfg), scheduled_controller(cfg), StepSignal(0.0, 1.0, 0.01),
                   n_steps=200, dt=1e-4)  # fmt: skip
    assert integrator._AHEAD == {}
    assert call.from_child  # the child ran the kernel and returned its size
    assert np.isfinite(res.tau).all()


def test_a_scenario_that_cannot_be_built_forks_nothing(monkeypatch):
    import nsea_control.sim.ahead as ahead

    monkeypatch.setattr(integrator, "_AHEAD", {})
    monkeypatch.setattr(ahead, "kernel_is_cached", lambda size: False)

    def broken():
        raise ValueError("no model")

    assert compile_ahead(broken) == 0
    assert integrator._AHEAD == {}
