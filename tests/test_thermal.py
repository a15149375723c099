"""The motor's two-node thermal model (issue 9 item 4): the continuous current of SPEC section 7
holds the winding at its limit, the winding temperature over a run against an independent
solve_ivp of the two-node equations with the copper's resistance rise, the flag of a run that
passes the limit, thermal runaway, rated and peak torque, and the ``[thermal]`` section."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

from nsea_control import ConfigError, load_config
from nsea_control.analysis.thermal import ALPHA_CU, torque_ratings, winding_temperature
from nsea_control.exceptions import SimulationError

CFG = load_config("paper_sim")
TH, R_W = CFG.thermal, CFG.motor.R_w


def test_the_continuous_current_holds_the_winding_at_its_limit():
    """A day at ``i_c`` settles at ``T_max`` (SPEC's formula, written out here)."""
    dT = TH.T_max_C - TH.T_ambient_C
    i_c = math.sqrt(dT / ((TH.R_th1 + TH.R_th2) * R_W * (1 + ALPHA_CU * dT)))
    ratings = torque_ratings(CFG)
    assert ratings.continuous_current_A == pytest.approx(i_c, rel=1e-12)
    t = np.arange(0.0, 86_400.0, 10.0)
    run = winding_temperature(CFG, t, np.full(t.size, i_c))
    assert run.winding_C[0, -1] == pytest.approx(TH.T_max_C, abs=1e-6)
    assert run.housing_C[0, -1] - TH.T_ambient_C == pytest.approx(
        TH.R_th2 * R_W * (1 + ALPHA_CU * dT) * i_c**2, rel=1e-6)  # fmt: skip
    np.testing.assert_array_equal(winding_temperature(CFG, t, np.full(t.size, 1.05 * i_c))
                                  .exceeded, [True])  # fmt: skip
    assert not run.exceeded[0] or run.peak_C[0] - TH.T_max_C < 1e-6


def test_the_winding_temperature_of_a_run_matches_an_independent_solution():
    """Bursts of current (held over 0.5 s samples) against solve_ivp of the two-node model with
    the loss ``R_w (1 + alpha_Cu theta_w) i^2``, winding and housing to 1 mK."""
    h = 0.5
    t = np.arange(0.0, 300.0, h)
    i = np.where((t % 60.0) < 20.0, 10.0, 2.0)
    run = winding_temperature(CFG, np.stack([t, t]), np.stack([i, 0.5 * i]))
    C_w, C_h = TH.tau_winding_s / TH.R_th1, TH.tau_housing_s / TH.R_th2

    def f(tt, x, amps):
        loss = R_W * (1 + ALPHA_CU * x[0]) * amps**2
        flow = (x[0] - x[1]) / TH.R_th1
        return [(loss - flow) / C_w, (flow - x[1] / TH.R_th2) / C_h]

    for row, scale in enumerate((1.0, 0.5)):
        x, want = np.zeros(2), [np.zeros(2)]
        for k in range(t.size - 1):
            sol = solve_ivp(f, (t[k], t[k + 1]), x, args=(scale * i[k],), rtol=1e-10, atol=1e-12)
            x = sol.y[:, -1]
            want.append(x)
        want = np.array(want)
        np.testing.assert_allclose(run.winding_C[row] - TH.T_ambient_C, want[:, 0], atol=1e-3)
        np.testing.assert_allclose(run.housing_C[row] - TH.T_ambient_C, want[:, 1], atol=1e-3)
    assert run.peak_C[0] > TH.T_ambient_C + 20.0  # the run heats the winding noticeably


def test_thermal_runaway_is_an_error_not_a_temperature():
    """``alpha_Cu R_w i^2 (R_th1 + R_th2) >= 1``: no steady state exists."""
    i = 1.2 / math.sqrt(ALPHA_CU * R_W * (TH.R_th1 + TH.R_th2))
    t = np.arange(0.0, 20_000.0, 10.0)
    with pytest.raises(SimulationError, match="thermal runaway"):
        winding_temperature(CFG, t, np.full(t.size, i))


def test_rated_and_peak_torque_follow_the_motor_data():
    r = torque_ratings(CFG)
    a = CFG.actuator
    assert r.rated_torque_Nm == pytest.approx(a.g_m * r.continuous_current_A * a.n)
    assert r.peak_current_A == pytest.approx(CFG.motor.V_bus / R_W)  # no drive limit: the bus
    limited = torque_ratings(load_config("paper_sim", ["drive.current_limit_A=12"]))
    assert limited.peak_torque_Nm == pytest.approx(a.g_m * 12.0 * a.n)
    hot = torque_ratings(load_config("paper_sim", ["thermal.T_ambient_C=85"]))
    assert hot.rated_torque_Nm < 0.75 * r.rated_torque_Nm


def test_the_thermal_section_is_validated_with_one_line_naming_the_field():
    with pytest.raises(ConfigError, match=r"thermal\.T_max_C: 20 is not above T_ambient_C"):
        load_config("paper_sim", ["thermal.T_max_C=20"])
    with pytest.raises(ConfigError, match=r"thermal\.R_th1: 0 is out of range"):
        load_config("paper_sim", ["thermal.R_th1=0"])


def test_the_sample_recursion_is_exact_at_the_simulators_step():
    """At h = 1e-4 s the two eigenvalues of the one-sample map are 1 - 4e-6 and closer: a
    transfer-function filter of them (scipy.signal's ss2tf + lfilter, used before) lost 1.4e-7
    of the rise after 0.6 s; the state-space recursion keeps it to 1e-11 of the matrix
    exponential's exact solution ``x(t) = A^-1 (e^(A t) - I) B u`` for a constant loss."""
    from nsea_control.analysis.thermal import _response, _zoh_maps

    h, n, loss = 1e-4, 6001, 3.0
    Ad, Bd = _zoh_maps(CFG, h)
    got = _response(Ad, Bd, np.full((1, n), loss))[:, 0, -1]
    tw, thh, ratio = TH.tau_winding_s, TH.tau_housing_s, TH.R_th2 / TH.R_th1
    A = np.array([[-1.0 / tw, 1.0 / tw], [ratio / thh, -(ratio + 1.0) / thh]])
    t_end = (n - 1) * h
    want = np.linalg.solve(A, (scipy.linalg.expm(A * t_end) - np.eye(2)) @ [1.0 / tw, 0.0]) * loss
    np.testing.assert_allclose(got, want, rtol=1e-11)
