"""The motor-side disturbance observer: one module behind the controller protocol, Q-filter
cut-off as a parameter (issue 8, item 2)."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from nsea_control.analysis import closed_loop, loop_stable
from nsea_control.build import actuator_model, dob_controller, scheduled_controller
from nsea_control.model import ViscousFriction
from nsea_control.sim import SineSignal, StepSignal, simulate


def _deviation(rough, nominal, ctrl, f=2.0):
    """Largest difference [Nm] a friction the controller does not know makes to the tracking
    of a sine (after 1 s)."""
    ref = SineSignal(4.0, 1.0, f)
    a, b = (simulate(m, ctrl, ref, n_steps=20_000, dt=1e-4) for m in (rough, nominal))
    tail = a.t[0] > 1.0
    return np.abs(a.tau[0, tail] - b.tau[0, tail]).max()


def test_with_an_exact_nominal_model_the_dob_changes_nothing(paper_config):
    """On the nominal plant the observer sees no disturbance: same trajectory, same loop."""
    model = actuator_model(paper_config)
    gs, dob = scheduled_controller(paper_config), dob_controller(paper_config, cutoff_hz=40.0)
    ref = StepSignal(2.0, 6.0, 0.01)
    a = simulate(model, gs, ref, n_steps=3000, dt=1e-4)
    b = simulate(model, dob, ref, n_steps=3000, dt=1e-4)
    np.testing.assert_allclose(b.tau, a.tau, atol=1e-9)
    w = 2 * np.pi * np.geomspace(0.5, 200.0, 9)
    g_gs = ct.frequency_response(closed_loop(model, gs, 5.0), w).complex
    g_dob = ct.frequency_response(closed_loop(model, dob, 5.0), w).complex
    np.testing.assert_allclose(np.ravel(g_dob), np.ravel(g_gs), rtol=1e-6)


def test_the_dob_rejects_motor_friction_the_lqr_does_not_know(paper_config):
    model = actuator_model(paper_config)
    rough = model.replace(friction=ViscousFriction(R_m=60 * paper_config.actuator.R_m))
    gs, dob = scheduled_controller(paper_config), dob_controller(paper_config, cutoff_hz=40.0)
    e_gs, e_dob = _deviation(rough, model, gs), _deviation(rough, model, dob)
    assert e_gs > 0.05  # the friction visibly hurts the plain loop
    assert e_dob < e_gs / 3


def test_a_higher_q_filter_cut_off_rejects_more(paper_config):
    model = actuator_model(paper_config)
    rough = model.replace(friction=ViscousFriction(R_m=60 * paper_config.actuator.R_m))
    errors = [_deviation(rough, model, dob_controller(paper_config, cutoff_hz=fq))
              for fq in (5.0, 20.0, 80.0)]  # fmt: skip
    assert errors[0] > errors[1] > errors[2]


def test_the_dob_matches_the_scipy_reference_continuous_and_sampled(paper_config):
    rough = actuator_model(paper_config).replace(
        friction=ViscousFriction(R_m=20 * paper_config.actuator.R_m))  # fmt: skip
    dob = dob_controller(paper_config, cutoff_hz=30.0)
    for ctrl in (dob, dob.sampled_at(1000.0)):
        kw = {"n_steps": 2000, "dt": 1e-4}
        rk4 = simulate(rough, ctrl, StepSignal(1.0, 3.0, 0.02), **kw)
        ivp = simulate(rough, ctrl, StepSignal(1.0, 3.0, 0.02), method="solve_ivp",
                       record_every=10, **kw)  # fmt: skip
        assert np.abs(rk4.tau[:, ::10] - ivp.tau).max() < 1e-7 * np.ptp(ivp.tau)


@pytest.mark.parametrize(("cutoff", "stable"), [(20.0, True), (400.0, False)])
def test_the_sampled_dob_needs_its_q_filter_well_below_the_sample_rate(paper_config, cutoff,
                                                                      stable):  # fmt: skip
    model = actuator_model(paper_config)
    dob = dob_controller(paper_config, cutoff_hz=cutoff, sampled=True)
    assert dob.rate_hz == 200.0
    assert loop_stable(model, dob, 5.0) is stable
