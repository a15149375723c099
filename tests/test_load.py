"""A load on the output (issue 9): inertia, damping, environment stiffness and a disturbance
torque, which add the states q, q_dot. Checked against the equations written out here, the closed
loop against an independent scipy solution, the linearisation against a hand-derived 4-state
model, the paper's fixed output as the limit J_L -> inf, and the ``[load]`` config section."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from nsea_control import ActuatorParams, ConfigError, SimulationError, SinhProfile, load_config
from nsea_control.build import actuator_model, fixed_gain_controller, scheduled_controller
from nsea_control.model import INPUT_NAMES, OUTPUT_NAMES, ActuatorModel, Load
from nsea_control.sim import SineVelocityMotion, StepSignal, simulate
from nsea_control.sim.equilibrium import equilibrium_state

ACT = ActuatorParams()
SINH = SinhProfile(30.0, 0.0413, np.radians(10))
J_L, B_L, K_ENV, TAU_D = 0.01, 0.05, 200.0, 0.5
LOAD = Load(J_L=J_L, b_L=B_L, k_env=K_ENV, tau_d=TAU_D)
OVERRIDES = [f"load.J_L={J_L}", f"load.b_L={B_L}", f"load.k_env={K_ENV}",
             f"load.tau_d_Nm={TAU_D}"]  # fmt: skip


def plant(x, i):
    """Eq 7 with the load, in (delta = theta - n q, omega, q, q_dot), written out here."""
    delta, omega, q, qd = x
    tau = float(SINH.tau(delta / ACT.n, extrapolate=True))
    return [omega - ACT.n * qd, (ACT.g_m * i - tau / ACT.n - ACT.R_m * omega) / ACT.I_m, qd,
            (tau - B_L * qd - K_ENV * q + TAU_D) / J_L]  # fmt: skip


def _model():
    return ActuatorModel.paper(ACT, SINH).replace(output=LOAD)


def test_the_load_adds_its_states_and_the_right_hand_side_is_the_load_equation():
    model = _model()
    assert model.state_names == ("delta", "omega", "q", "q_dot")
    assert model.state_units == ("rad", "rad/s", "rad", "rad/s")
    rng = np.random.default_rng(4)
    for _ in range(20):
        x = [ACT.n * rng.uniform(-0.15, 0.15), rng.normal() * 20, rng.normal() * 0.1, rng.normal()]
        i = rng.normal() * 3
        w = rng.normal(size=2)  # the motion signal: a load does not read it
        np.testing.assert_allclose(model.rhs(x, i, w), plant(x, i), rtol=1e-12, atol=1e-9)
        out = dict(zip(OUTPUT_NAMES, model.outputs(x, w), strict=True))
        assert (out["y_q"], out["y_q_dot"]) == (x[2], x[3])
        assert out["y_alpha_dot"] == pytest.approx(x[1] / ACT.n - x[3], rel=1e-14)
        assert out["y_theta"] == pytest.approx(x[0] + ACT.n * x[2], rel=1e-15)


def test_rest_is_where_the_environment_holds_the_torque():
    """The model's rest state carries tau on the spring and tau + tau_d on the environment; the
    equilibrium solver confirms it is the closed loop's rest (no root solve needed)."""
    cfg = load_config("paper_sim", OVERRIDES)
    model, gs = actuator_model(cfg), scheduled_controller(cfg)
    assert model.output == LOAD
    x = model.state_at_rest(4.0)
    assert x[2] == pytest.approx((4.0 + TAU_D) / K_ENV, rel=1e-15)
    np.testing.assert_allclose(equilibrium_state(model, gs, 4.0), x, rtol=1e-12)
    np.testing.assert_allclose(model.rhs(x, 4.0 / (ACT.g_m * ACT.n)), 0.0, atol=1e-9)


def _hand_closed_loop(ctrl):
    """The plant above with the fixed-gain LQR law on the sensed deflection rate
    ``alpha_dot = omega/n - q_dot``."""
    n, lam, k0 = ACT.n, SINH.lam, SINH.k0
    N1, N2, N_FF = ctrl.N1, ctrl.N2_fixed, ctrl.N_FF

    def f(t, x, r):
        alpha = x[0] / n
        tau = k0 * lam * math.sinh(alpha / lam)
        k = k0 * math.cosh(alpha / lam)
        i = N_FF * r - N1 * tau - N2 * k * (x[1] / n - x[3])
        return [x[1] - n * x[3], (ACT.g_m * i - tau / n - ACT.R_m * x[1]) / ACT.I_m, x[3],
                (tau - B_L * x[3] - K_ENV * x[2] + TAU_D) / J_L]  # fmt: skip

    return f


def test_the_closed_loop_with_a_load_matches_an_independent_scipy_solution():
    """Steps of the 'low' loop on the load, batch RK4 against solve_ivp of the loop written out
    here (torque and the load's motion, recorded as the channels q and q_dot), and the package's
    own scipy reference."""
    cfg = load_config("paper_sim", OVERRIDES)
    model = actuator_model(cfg)
    low = fixed_gain_controller(cfg, 30.0, name="low")
    levels = np.array([[0.0, 1.0], [4.0, 5.0], [9.0, 6.0]])
    t_step, dt, n_steps, every = 0.01, 5e-5, 4000, 40
    ref = StepSignal(levels[:, 0], levels[:, 1], t_step)
    kw = dict(n_steps=n_steps, dt=dt, n_scenarios=len(levels), record_every=every,
              record=("tau", "q", "q_dot"))  # fmt: skip
    rk4 = simulate(model, low, ref, **kw)
    pkg = simulate(model, low, ref, method="solve_ivp", **kw)
    f = _hand_closed_loop(low)
    t_eval = np.arange(0, n_steps + 1, every) * dt
    for b, (before, after) in enumerate(levels):
        x0 = model.state_at_rest(before)
        assert x0[2] == pytest.approx((before + TAU_D) / K_ENV)
        first = solve_ivp(f, (0, t_step), x0, args=(before,), method="DOP853", rtol=1e-11,
                          atol=1e-13)  # fmt: skip
        second = solve_ivp(f, (t_step, t_eval[-1]), first.y[:, -1], args=(after,),
                           method="DOP853", rtol=1e-11, atol=1e-13, dense_output=True)  # fmt: skip
        X = np.where(t_eval < t_step, x0[:, None], second.sol(t_eval))
        tau = SINH.tau(X[0] / ACT.n)
        for res, tol in ((rk4, 1e-6), (pkg, 1e-8)):
            np.testing.assert_allclose(res.tau[b], tau, atol=tol)
            np.testing.assert_allclose(res.records["q"][b], X[2], atol=tol / K_ENV)
            np.testing.assert_allclose(res.records["q_dot"][b], X[3], atol=100 * tol / K_ENV)
    assert np.ptp(rk4.records["q"][2]) > 0.01  # the load moved


def test_linearisation_equals_the_hand_derived_four_state_model():
    """At rest at tau0: spring (k), motor, friction, gearbox as in eq 8, plus the load row
    ``J_L q_dot' = (k/n) delta - k_env q - b_L q_dot``; the motion-signal inputs (q, q_dot) do
    not reach a load."""
    model = _model()
    for tau0 in (0.0, 6.0):
        k = float(SINH.k_of_tau(tau0))
        sys = model.linearize(model.state_at_rest(tau0), tau0 / (ACT.g_m * ACT.n))
        I_m, R_m, g_m, n = ACT.I_m, ACT.R_m, ACT.g_m, ACT.n
        A = [[0.0, 1.0, 0.0, -n], [-k / (n * n * I_m), -R_m / I_m, 0.0, 0.0],
             [0.0, 0.0, 0.0, 1.0], [k / (n * J_L), 0.0, -K_ENV / J_L, -B_L / J_L]]  # fmt: skip
        B = np.zeros((4, 3))
        B[1, 0] = g_m / I_m
        C = [[k / n, 0, 0, 0], [1 / n, 0, 0, 0], [0, 1 / n, 0, -1], [0, 1, 0, 0], [1, 0, n, 0],
             [0, 0, 1, 0], [0, 0, 0, 1]]  # fmt: skip
        ref = ct.ss(A, B, C, np.zeros((7, 3)))
        assert sys.state_labels == list(model.state_names)
        assert sys.input_labels == list(INPUT_NAMES)
        assert sys.output_labels == list(OUTPUT_NAMES)
        for got, want in zip((sys.A, sys.B, sys.C, sys.D), (ref.A, ref.B, ref.C, ref.D),
                             strict=True):  # fmt: skip
            np.testing.assert_allclose(got, want, rtol=1e-8, atol=1e-8)


def test_the_fixed_output_is_the_limit_of_an_infinite_load_inertia():
    """A free load of inertia J_L follows the fixed output's step response to O(1/J_L)."""
    cfg = load_config("paper_sim")
    gs = scheduled_controller(cfg)
    ref = StepSignal(0.0, 1.0, 0.01)
    kw = dict(n_steps=3000, dt=1e-4)
    fixed = simulate(actuator_model(cfg), gs, ref, **kw).tau[0]
    err = {}
    for J in (1e4, 1e6):
        model = actuator_model(load_config("paper_sim", [f"load.J_L={J:g}"]))
        assert model.n_states == 4
        err[J] = np.abs(simulate(model, gs, ref, **kw).tau[0] - fixed).max()
    assert err[1e6] < 1e-7
    assert err[1e4] / err[1e6] == pytest.approx(100.0, rel=0.01)


@pytest.mark.parametrize(("overrides", "side"), [(OVERRIDES, "a load on its output"),
                                                ((), "a fixed output")])  # fmt: skip
def test_only_an_imposed_output_follows_an_imposed_motion(overrides, side):
    """A load moves under the spring torque and a fixed output stays at q = 0: a motion given
    with either is refused with one line, not followed."""
    cfg = load_config("paper_sim", list(overrides))
    with pytest.raises(SimulationError, match=f"motion: a model with {side}.*ImposedMotion"):
        simulate(actuator_model(cfg), scheduled_controller(cfg), StepSignal(0.0, 0.0, 0.0),
                 n_steps=10, dt=1e-4, motion=SineVelocityMotion(0.5, 1.0))  # fmt: skip
    # the transparency study's imposed output replaces the load
    assert actuator_model(cfg, output="imposed").n_states == 2


def test_the_load_section_is_validated_with_one_line_naming_the_field():
    assert not load_config("paper_sim").load.on
    assert actuator_model("paper_sim").n_states == 2
    with pytest.raises(ConfigError, match=r"load\.k_env: 100 acts on a load, but J_L = inf"):
        load_config("paper_sim", ["load.k_env=100"])
    with pytest.raises(ConfigError, match=r"load\.J_L: 0 is out of range"):
        load_config("paper_sim", ["load.J_L=0"])
    with pytest.raises(ConfigError, match=r"load\.J: unknown key.*J_L"):
        load_config("paper_sim", ["load.J=1"])
    with pytest.raises(ConfigError, match=r"load\.J_L: a load needs a finite inertia"):
        actuator_model("paper_sim", output="load")


def test_the_tracking_study_runs_on_a_load_started_where_its_environment_holds_the_torque():
    """The sine studies start a load at the quasi-static position of the periodic start; the
    non-linear loop's bandwidth then matches the linearised 4-state loop's."""
    from nsea_control import tracking_study

    cfg = load_config("paper_sim", OVERRIDES)
    study = tracking_study(cfg, offsets=[0.0, 6.0], freqs_hz=np.geomspace(1.0, 60.0, 12))
    assert set(np.ravel(study.status)) == {"ok"}
    np.testing.assert_allclose(study.bandwidth_hz, study.linearised_bandwidth_hz, rtol=0.05)
