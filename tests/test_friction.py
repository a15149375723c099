"""Motor-side Coulomb + Stribeck friction (issue 9): the component against its law written out
here, the closed loop against an independent scipy solution of the same equations, breakaway
under a slowly ramped current, the linearisation at a moving operating point against a
hand-derived state-space model, and the ``[friction]`` config section."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from nsea_control import ActuatorParams, ConfigError, SinhProfile, load_config
from nsea_control.build import actuator_model, fixed_gain_controller
from nsea_control.model import (
    INPUT_NAMES,
    OUTPUT_NAMES,
    ActuatorModel,
    StribeckFriction,
    ViscousFriction,
)
from nsea_control.sim import StepSignal, simulate
from nsea_control.sim.guard import StepSizeError

ACT = ActuatorParams()
SINH = SinhProfile(30.0, 0.0413, np.radians(10))
TAU_C, TAU_S, W_S, W_EPS = 0.02, 0.03, 1.0, 0.02
FRICTION = StribeckFriction(R_m=ACT.R_m, tau_c=TAU_C, tau_s=TAU_S, w_s=W_S, w_eps=W_EPS)
OVERRIDES = [f"friction.tau_c_Nm={TAU_C}", f"friction.tau_s_Nm={TAU_S}",
             f"friction.w_s_rad_s={W_S}", f"friction.w_eps_rad_s={W_EPS}"]  # fmt: skip


def friction_law(omega):
    """The regularised law of SPEC section 7, written out independently of the package."""
    stribeck = (TAU_S - TAU_C) * math.exp(-((omega / W_S) ** 2))
    return (TAU_C + stribeck) * math.tanh(omega / W_EPS) + ACT.R_m * omega


def friction_slope(omega):
    """``d tau_f / d omega`` of :func:`friction_law`, by hand."""
    e = math.exp(-((omega / W_S) ** 2))
    th = math.tanh(omega / W_EPS)
    d_static = (TAU_S - TAU_C) * e * (-2.0 * omega / W_S**2)
    static = TAU_C + (TAU_S - TAU_C) * e
    return d_static * th + static * (1.0 - th * th) / W_EPS + ACT.R_m


def _model():
    return ActuatorModel.paper(ACT, SINH).replace(friction=FRICTION)


def test_the_paper_plant_keeps_its_viscous_law_exactly():
    """Off by default: the config's model is viscous, its compiled friction ``R_m omega`` to the
    last bit (so every golden output is unchanged)."""
    model = actuator_model(load_config("paper_sim"))
    assert model.friction == ViscousFriction(R_m=ACT.R_m)
    omega = np.array([-3.0, -1e-3, 0.0, 0.7, 250.0])
    for w in omega:
        dx = model.rhs([0.0, w], 0.0)
        assert dx[1] == (0.0 - 0.0 - ACT.R_m * w) * (1.0 / ACT.I_m)
    assert model.describe()["friction"] == {"component": "ViscousFriction", "R_m": ACT.R_m}


def test_the_compiled_right_hand_side_carries_the_friction_law():
    model = _model()
    rng = np.random.default_rng(9)
    for w in [*rng.normal(0, 0.05, 10), *rng.normal(0, 3.0, 10), 0.0]:
        alpha = rng.uniform(-0.15, 0.15)
        i = rng.normal()
        got = model.rhs([ACT.n * alpha, w], i)
        tau = float(SINH.tau(alpha))
        want = (ACT.g_m * i - tau / ACT.n - friction_law(w)) / ACT.I_m
        assert got[1] == pytest.approx(want, rel=1e-12, abs=1e-9)
    np.testing.assert_allclose(FRICTION.torque(np.array([0.3, -0.3])),
                               [friction_law(0.3), friction_law(-0.3)], rtol=1e-14)  # fmt: skip


def _hand_closed_loop(ctrl):
    """Eq 7 with the friction law and the fixed-gain LQR law ``i = N_FF r - N1 tau - N2 k
    alpha_dot``, on plain floats."""
    n, lam, k0 = ACT.n, SINH.lam, SINH.k0
    N1, N2, N_FF = ctrl.N1, ctrl.N2_fixed, ctrl.N_FF

    def f(t, x, before, after, t_step):
        r = after if t >= t_step else before
        alpha = x[0] / n
        tau = k0 * lam * math.sinh(alpha / lam)
        k = k0 * math.cosh(alpha / lam)
        i = N_FF * r - N1 * tau - N2 * k * x[1] / n
        return [x[1], (ACT.g_m * i - tau / n - friction_law(x[1])) / ACT.I_m]

    return f


def test_the_closed_loop_with_friction_matches_an_independent_scipy_solution():
    """Steps up and down from rest (where the regularised sign of the speed matters), batch RK4
    at dt = 20 us against solve_ivp (DOP853, rtol 1e-11) of the loop written out here; the
    package's own scipy reference agrees too."""
    cfg = load_config("paper_sim", OVERRIDES)
    model = actuator_model(cfg)
    assert model.friction == FRICTION
    low = fixed_gain_controller(cfg, 30.0, name="low")
    levels = np.array([[0.0, 1.0], [4.0, 5.0], [9.0, 8.0], [-1.0, 1.0]])
    t_step, dt, n_steps, every = 0.01, 2e-5, 4000, 50
    ref = StepSignal(levels[:, 0], levels[:, 1], t_step)
    kw = dict(n_steps=n_steps, dt=dt, n_scenarios=len(levels), record_every=every)
    rk4 = simulate(model, low, ref, record=("tau", "current", "omega"), **kw)
    pkg = simulate(model, low, ref, method="solve_ivp", **kw)
    f = _hand_closed_loop(low)
    t_eval = np.arange(0, n_steps + 1, every) * dt
    for b, (before, after) in enumerate(levels):
        x0 = [ACT.n * float(SINH.alpha_of_tau(before)), 0.0]
        first = solve_ivp(f, (0, t_step), x0, args=(before, after, t_step), method="DOP853",
                          rtol=1e-11, atol=1e-13, dense_output=True)  # fmt: skip
        second = solve_ivp(f, (t_step, t_eval[-1]), first.y[:, -1], args=(before, after, t_step),
                           method="DOP853", rtol=1e-11, atol=1e-13, dense_output=True)  # fmt: skip
        X = np.where(t_eval < t_step, first.sol(t_eval), second.sol(t_eval))
        tau = SINH.tau(X[0] / ACT.n)
        np.testing.assert_allclose(rk4.tau[b], tau, atol=1e-5)  # RK4 through the tanh
        np.testing.assert_allclose(pkg.tau[b], tau, atol=1e-8)
        np.testing.assert_allclose(rk4.records["omega"][b], X[1], atol=1e-4 * np.abs(X[1]).max())
    speeds = rk4.records["omega"]
    assert speeds.min() < -10 * W_EPS
    assert speeds.max() > 10 * W_EPS


def test_breakaway_under_a_slowly_ramped_current_is_within_one_percent_of_tau_s():
    """The motor current ramps at 5 mNm/s of motor torque from rest; the rotor creeps (the
    regularisation has no true sticking) and breaks away when the motor torque, net of the
    spring's reaction, passes the peak of the friction curve. "Starts moving": the speed passes
    a tenth of the Stribeck speed."""
    model = _model()
    rate = 5e-3  # [Nm/s]

    def moving(t, x):
        return x[1] - 0.1 * W_S

    moving.terminal, moving.direction = True, 1
    sol = solve_ivp(lambda t, x: model.rhs(x, rate * t / ACT.g_m), (0.0, 2 * TAU_S / rate),
                    [0.0, 0.0], method="LSODA", rtol=1e-10, atol=1e-12,
                    events=moving)  # fmt: skip
    (t_b,), (x_b,) = sol.t_events[0], sol.y_events[0]
    net = rate * t_b - float(SINH.tau(x_b[0] / ACT.n)) / ACT.n
    assert net == pytest.approx(TAU_S, rel=0.01)
    assert net == pytest.approx(FRICTION.breakaway_torque(), rel=0.005)
    assert FRICTION.breakaway_torque() == pytest.approx(TAU_S, rel=0.01)
    assert x_b[0] > 0  # it crept before: what the regularisation changes


@pytest.mark.parametrize(("omega0", "tau0"), [(3.0, 4.0), (-0.01, 1.0), (0.05, 9.0)])
def test_linearisation_at_a_moving_operating_point_equals_the_hand_derived_state_space(
    omega0, tau0
):  # fmt: skip
    """At a moving point (delta0, omega0, u0) of the paper's composition with friction: the
    friction's slope joins the damping, ``A[1, 1] = -(R_m + d tau_f/d omega)/I_m`` with the
    slope of the regularised Coulomb/Stribeck law derived by hand."""
    model = _model()
    k = float(SINH.k_of_tau(tau0))
    x0 = [ACT.n * float(SINH.alpha_of_tau(tau0)), omega0]
    u0 = 0.7
    sys = model.linearize(x0, u0)
    I_m, g_m, n = ACT.I_m, ACT.g_m, ACT.n
    A = [[0.0, 1.0], [-k / (n * n * I_m), -friction_slope(omega0) / I_m]]
    B = [[0.0, 0.0, -n], [g_m / I_m, 0.0, 0.0]]
    C = [[k / n, 0], [1 / n, 0], [0, 1 / n], [0, 1], [1, 0], [0, 0], [0, 0]]
    D = np.zeros((7, 3))
    D[2, 2], D[4, 1], D[5, 1], D[6, 2] = -1.0, n, 1.0, 1.0
    ref = ct.ss(A, B, C, D)
    assert sys.input_labels == list(INPUT_NAMES)
    assert sys.output_labels == list(OUTPUT_NAMES)
    np.testing.assert_allclose(sys.A, ref.A, rtol=1e-7, atol=1e-6)
    for got, want in zip((sys.B, sys.C, sys.D), (ref.B, ref.C, ref.D), strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-8, atol=1e-9)


def test_the_step_guard_sees_the_regularisation_slope():
    """At rest the regularised law is a steep viscous one (slope ``tau_s/w_eps``): a pole of
    about ``tau_s/(w_eps I_m)`` that fixed-step RK4 must resolve; the guard refuses a step it
    cannot take, naming that pole."""
    cfg = load_config("paper_sim", [*OVERRIDES[:3], "friction.w_eps_rad_s=0.002"])
    model = actuator_model(cfg)
    low = fixed_gain_controller(cfg, 30.0, name="low")
    with pytest.raises(StepSizeError) as err:
        simulate(model, low, StepSignal(0.0, 1.0, 0.01), n_steps=100, dt=1e-4)
    assert err.value.pole == pytest.approx(TAU_S / (0.002 * ACT.I_m), rel=0.01)


def test_the_friction_section_is_validated_with_one_line_naming_the_field():
    with pytest.raises(ConfigError, match=r"friction\.tau_s_Nm: 0\.01 is below tau_c_Nm"):
        load_config("paper_sim", ["friction.tau_c_Nm=0.02", "friction.tau_s_Nm=0.01"])
    with pytest.raises(ConfigError, match=r"friction\.tau_s: unknown key.*tau_s_Nm"):
        load_config("paper_sim", ["friction.tau_s=0.01"])
    with pytest.raises(ConfigError, match=r"friction\.w_s_rad_s: 0 is out of range"):
        load_config("paper_sim", ["friction.w_s_rad_s=0"])
    with pytest.raises(ConfigError, match=r"friction\.w_eps_rad_s: .*not below w_s_rad_s"):
        load_config("paper_sim", ["friction.tau_s_Nm=0.03", "friction.w_eps_rad_s=2"])
    assert not load_config("paper_sim").friction.on


def test_a_sine_study_too_coarse_for_the_friction_names_the_sine_step_field():
    """The sine studies' longest step is set by ``simulation.sine_max_dt_s``: the guard's refusal
    names that field (the step study's ``simulation.dt_s`` is not what makes it long)."""
    from nsea_control import tracking_study

    cfg = load_config("paper_sim", OVERRIDES)
    with pytest.raises(ConfigError, match=r"simulation\.sine_max_dt_s: 0\.004 s is too large") as e:
        tracking_study(cfg, offsets=[0.0], freqs_hz=[0.5, 5.0])
    assert "(allowed: sine_max_dt_s <= " in str(e.value)
