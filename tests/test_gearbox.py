"""Gearbox efficiency and backlash (issue 9): the component against its laws written out here,
the closed loop against an independent scipy solution, the energy balance with the gear's loss,
no torque inside the gap, rest states, the linearisation against hand-derived state-space
models, and the ``[gearbox]`` config section."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest
from scipy.integrate import simpson, solve_ivp
from scipy.optimize import brentq

from nsea_control import ActuatorParams, ConfigError, SinhProfile, load_config
from nsea_control.build import actuator_model, controllers_from_config, fixed_gain_controller
from nsea_control.cli import main
from nsea_control.model import ActuatorModel, Gearbox
from nsea_control.sim import StepSignal, simulate
from nsea_control.sim.equilibrium import equilibrium_states

ACT = ActuatorParams()
N, I_M, G_M, R_M = ACT.n, ACT.I_m, ACT.g_m, ACT.R_m
K0, LAM, A_MAX = 30.0, 0.0413, math.radians(10)
SINH = SinhProfile(K0, LAM, A_MAX)
ETA, W_EPS, B_DEG = 0.8, 0.1, 1.0
H = 0.5 * math.radians(B_DEG)  # half the gap [rad]
OVERRIDES = [f"gearbox.efficiency={ETA}", f"gearbox.efficiency_w_eps_rad_s={W_EPS}",
             f"gearbox.backlash_deg={B_DEG}"]  # fmt: skip


def tau_sinh(alpha):
    return K0 * LAM * np.sinh(alpha / LAM)


def k_sinh(alpha):
    return K0 * np.cosh(alpha / LAM)


def dead_zone(alpha_g, h=H):
    """Spring deflection of the gear-side deflection through a gap of half-width ``h``."""
    return np.where(alpha_g > h, alpha_g - h, np.where(alpha_g < -h, alpha_g + h, 0.0))


def gear_torque(tau, omega, eta=ETA, w_eps=W_EPS):
    """Motor-side torque of the spring torque: the quadratic in ``t = sign(tau) tanh(omega /
    w_eps)`` through ``(-1, eta)``, ``(0, 1)``, ``(1, 1/eta)`` (Lagrange form), times ``tau/n``."""
    t = np.sign(tau) * np.tanh(omega / w_eps)
    factor = eta * t * (t - 1) / 2 + (1 - t * t) + t * (t + 1) / (2 * eta)
    return factor * tau / N


def _model(**gear):
    return ActuatorModel.paper(ACT, SINH).replace(gearbox=Gearbox(n=N, **gear))


def test_a_lossless_gear_without_backlash_is_the_paper_gear_to_the_last_bit():
    """Off by default: the compiled right-hand side is eq 7's expression, bit for bit, in the
    order that puts the current last (``rotor_acceleration``)."""
    model = actuator_model(load_config("paper_sim"))
    assert model.gearbox == Gearbox(n=N)
    rng = np.random.default_rng(3)
    for _ in range(20):
        delta, w, i = rng.normal(0, 3.0), rng.normal(0, 30.0), rng.normal()
        tau = model.outputs([delta, w])[0]  # the compiled spring at delta/n
        assert tau == pytest.approx(float(SINH.tau(delta / N, extrapolate=True)), rel=1e-12)
        dx = model.rhs([delta, w], i)
        assert dx[1] == (G_M * (1.0 / I_M)) * i - (tau * (1.0 / N) + R_M * w) * (1.0 / I_M)
    assert model.state_at_rest(5.0)[0] == N * float(SINH.alpha_of_tau(5.0))


def test_the_compiled_right_hand_side_carries_the_efficiency_and_backlash_laws():
    model = actuator_model(load_config("paper_sim", OVERRIDES))
    assert model.gearbox == Gearbox(n=N, efficiency=ETA, w_eps=W_EPS, backlash=2 * H)
    rng = np.random.default_rng(9)
    for w in [*rng.normal(0, 0.1, 10), *rng.normal(0, 20.0, 10), 0.0]:
        alpha_g = rng.uniform(-0.15, 0.15)
        i = rng.normal()
        got = model.rhs([N * alpha_g, w], i)
        tau = tau_sinh(dead_zone(alpha_g))
        want = (G_M * i - gear_torque(tau, w) - R_M * w) / I_M
        assert got[1] == pytest.approx(want, rel=1e-12, abs=1e-9)
        out = model.outputs([N * alpha_g, w])
        assert out[0] == pytest.approx(tau, rel=1e-12, abs=1e-15)  # physical torque
        assert out[1] == pytest.approx(alpha_g, rel=1e-15)  # sensed: the gap included


def test_the_gear_loss_is_never_negative_and_is_the_full_loss_away_from_rest():
    """``P_loss = tau_gear omega - tau omega/n >= 0`` everywhere; beyond the regularisation the
    motor supplies ``tau/(n eta)`` driving and receives ``tau eta/n`` back-driven; at rest the
    gear is lossless."""
    model = _model(efficiency=ETA, w_eps=W_EPS)
    omega = np.concatenate([-np.geomspace(1e-4, 100, 40), [0.0], np.geomspace(1e-4, 100, 40)])
    alpha = np.array([-0.12, -0.03, 0.03, 0.12])
    for a in alpha:
        tau = tau_sinh(a)
        for w in omega:
            i = 0.3
            acc = model.rhs([N * a, w], i)[1]
            t_gear = G_M * i - R_M * w - acc * I_M
            assert (t_gear - tau / N) * w >= -1e-15 * abs(tau * w)

        def reflected(w, a=a):
            return G_M * 0.3 - R_M * w - model.rhs([N * a, w], 0.3)[1] * I_M

        fast = 50 * W_EPS * np.sign(tau)
        assert reflected(fast) == pytest.approx(tau / (N * ETA), rel=1e-10)  # driving
        assert reflected(-fast) == pytest.approx(tau * ETA / N, rel=1e-10)  # back-driven
        assert reflected(0.0) == pytest.approx(tau / N, rel=1e-10)


def test_the_spring_carries_no_torque_inside_the_gap_and_its_own_outside():
    model = _model(backlash=2 * H)
    inside = np.linspace(-H, H, 21)
    for a in inside:
        assert model.outputs([N * a, 0.0])[0] == 0.0
    for a in (H + 1e-3, -H - 0.05, H + 0.1):
        assert model.outputs([N * a, 0.0])[0] == pytest.approx(
            float(SINH.tau(a - math.copysign(H, a))), rel=1e-13
        )


def _rest_alpha(ctrl, r):
    """The hand-written loop at rest at reference ``r``: ``g_m i = tau(dz(alpha_g))/n`` with the
    controller's estimate ``tau(alpha_g)`` (it reads the encoders, the gap included)."""
    if r == 0.0:
        return 0.0

    def f(a):
        return G_M * (ctrl.N_FF * r - ctrl.N1 * tau_sinh(a)) - tau_sinh(dead_zone(a)) / N

    return brentq(f, -A_MAX, A_MAX, xtol=1e-15, rtol=1e-15)


def _hand_closed_loop(ctrl):
    """Eq 7 through the lossy gear with backlash and the fixed-gain LQR on the sensed
    deflection ``alpha_g``, on plain floats."""
    N1, N2, N_FF = ctrl.N1, ctrl.N2_fixed, ctrl.N_FF

    def f(t, x, before, after, t_step):
        r = after if t >= t_step else before
        alpha_g = x[0] / N
        tau = float(tau_sinh(dead_zone(alpha_g)))
        i = N_FF * r - N1 * tau_sinh(alpha_g) - N2 * k_sinh(alpha_g) * x[1] / N
        return [x[1], (G_M * i - float(gear_torque(tau, x[1])) - R_M * x[1]) / I_M]

    return f


def test_the_closed_loop_with_efficiency_and_backlash_matches_an_independent_scipy_solution():
    """Steps from rest (each scenario's rest state found by the package's solver and checked
    against a root of the loop written here) through the gap and both power-flow directions:
    batch RK4 at dt = 20 us against solve_ivp (DOP853, rtol 1e-11); the package's own scipy
    reference agrees too."""
    cfg = load_config("paper_sim", OVERRIDES)
    model = actuator_model(cfg)
    low = fixed_gain_controller(cfg, 30.0, name="low")
    levels = np.array([[0.0, 1.0], [4.0, 5.0], [9.0, 8.0], [-1.0, 1.0]])
    t_step, dt, n_steps, every = 0.01, 2e-5, 4000, 50
    ref = StepSignal(levels[:, 0], levels[:, 1], t_step)
    kw = dict(n_steps=n_steps, dt=dt, n_scenarios=len(levels), record_every=every)
    rk4 = simulate(model, low, ref, record=("tau", "alpha", "omega"), **kw)
    pkg = simulate(model, low, ref, method="solve_ivp", **kw)
    f = _hand_closed_loop(low)
    t_eval = np.arange(0, n_steps + 1, every) * dt
    crossed = 0
    for b, (before, after) in enumerate(levels):
        a0 = _rest_alpha(low, before)
        assert rk4.records["alpha"][b, 0] == pytest.approx(a0, abs=1e-12)
        first = solve_ivp(f, (0, t_step), [N * a0, 0.0], args=(before, after, t_step),
                          method="DOP853", rtol=1e-11, atol=1e-13, dense_output=True)  # fmt: skip
        second = solve_ivp(f, (t_step, t_eval[-1]), first.y[:, -1], args=(before, after, t_step),
                           method="DOP853", rtol=1e-11, atol=1e-13, dense_output=True)  # fmt: skip
        X = np.where(t_eval < t_step, first.sol(t_eval), second.sol(t_eval))
        tau = tau_sinh(dead_zone(X[0] / N))
        np.testing.assert_allclose(rk4.tau[b], tau, atol=2e-5)
        np.testing.assert_allclose(pkg.tau[b], tau, atol=1e-7)
        np.testing.assert_allclose(rk4.records["alpha"][b], X[0] / N, atol=1e-7)
        crossed += np.any(np.abs(X[0] / N) < H)
        # the controller is fooled by the gap: the spring ends below the reference it settles
        assert tau[-1] < after if after > 0 else tau[-1] > after
    assert crossed >= 1  # a step went through the gap
    speeds = rk4.records["omega"]
    assert speeds.min() < -10 * W_EPS  # both power flows
    assert speeds.max() > 10 * W_EPS


def test_rest_states_add_half_the_gap_and_the_solver_finds_the_fooled_loops_rest():
    """``states_at_rest`` of the plant puts the spring's deflection on the far side of the gap;
    the closed loop's rest (the controller reads the gap as deflection) is solved for and is the
    root of the loop written here."""
    cfg = load_config("paper_sim", OVERRIDES)
    model = actuator_model(cfg)
    X = model.states_at_rest([-5.0, 0.0, 5.0])
    alpha = SINH.alpha_of_tau(np.array([-5.0, 0.0, 5.0]))
    np.testing.assert_allclose(X[:, 0], N * (alpha + H * np.sign(alpha)), rtol=1e-14)
    low = fixed_gain_controller(cfg, 30.0, name="low")
    refs = np.array([-4.0, 0.0, 2.0, 9.0])
    Xr = equilibrium_states(model, low, refs, np.zeros(4), np.zeros(4))
    want = [N * _rest_alpha(low, r) for r in refs]
    np.testing.assert_allclose(Xr[:, 0], want, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(Xr[:, 1], 0.0, atol=1e-9)


def _balance(over, levels, *, dt=1e-5, n_steps=20_000):
    cfg = load_config("paper_sim", over)
    g = cfg.gearbox
    model = actuator_model(cfg)
    ctrls = list(controllers_from_config(cfg).values())
    levels = np.asarray(levels, dtype=float)
    batch = [c for c in ctrls for _ in levels]
    lv = np.tile(levels, (len(ctrls), 1))
    res = simulate(model, batch, StepSignal(lv[:, 0], lv[:, 1], 0.01), n_steps=n_steps, dt=dt,
                   record=("current", "omega", "alpha", "tau"))  # fmt: skip
    i, w, alpha_g, tau_rec = (res.records[c] for c in ("current", "omega", "alpha", "tau"))
    t = res.t[0]
    alpha = dead_zone(alpha_g, 0.5 * g.backlash)
    tau = tau_sinh(alpha)
    np.testing.assert_allclose(tau_rec, tau, rtol=1e-12, atol=1e-13)
    p_in = G_M * i * w
    p_gear = (gear_torque(tau, w, g.efficiency, g.efficiency_w_eps_rad_s) - tau / N) * w
    p_loss = R_M * w**2 + p_gear
    stored = 0.5 * I_M * w**2 + K0 * LAM**2 * (np.cosh(alpha / LAM) - 1.0)
    e_in = simpson(p_in, x=t, axis=1)
    e_gear = simpson(p_gear, x=t, axis=1)
    residual = e_in - simpson(p_loss, x=t, axis=1) - (stored[:, -1] - stored[:, 0])
    scale = simpson(np.abs(p_in), x=t, axis=1)
    return residual, scale, e_gear, p_gear, alpha_g, tau


@pytest.mark.parametrize("gear", ["efficiency", "efficiency+backlash"])
def test_energy_in_is_friction_and_gear_loss_plus_the_change_of_stored_energy(gear):
    """``integral g_m i omega dt = integral (R_m omega^2 + P_gear) dt + Delta(I_m omega^2/2 +
    E(alpha))`` to 1e-6 of the input energy, with ``P_gear = tau_gear omega - tau omega/n``
    (the difference of the two powers) and ``E`` at the spring's deflection; gs, low and high,
    steps up and down."""
    over = OVERRIDES if "backlash" in gear else OVERRIDES[:2]
    residual, scale, e_gear, p_gear, alpha_g, tau = _balance(over, [[0.0, 5.0], [9.0, 1.0],
                                                                    [-2.0, 3.0]])  # fmt: skip
    assert np.all(scale > 0.05)
    assert np.all(e_gear > 5e-3 * scale)  # the gear's loss takes part: 5000x the tolerance
    assert np.all(p_gear >= -1e-12)
    np.testing.assert_array_less(np.abs(residual), 1e-6 * scale)
    if "backlash" in gear:
        gap = np.abs(alpha_g) <= H
        assert gap.any()
        assert np.all(tau[gap] == 0.0)


def _hand_ss(A10, A11, k, *, omega_row=True):
    """The 2-state model with inputs (u, q, q_dot), outputs (tau, *sensed) (see test_friction),
    ``A[1, 0] = A10``, ``A[1, 1] = A11`` and the spring's torque row ``k/n``."""
    A = [[0.0, 1.0], [A10, A11]]
    B = [[0.0, 0.0, -N], [G_M / I_M, 0.0, 0.0]]
    C = [[k / N, 0], [1 / N, 0], [0, 1 / N], [0, 1], [1, 0], [0, 0], [0, 0]]
    D = np.zeros((7, 3))
    D[2, 2], D[4, 1], D[5, 1], D[6, 2] = -1.0, N, 1.0, 1.0
    return ct.ss(A, B, C, D)


def _assert_ss(sys, ref):
    np.testing.assert_allclose(sys.A, ref.A, rtol=1e-7, atol=1e-6)
    for got, want in zip((sys.B, sys.C, sys.D), (ref.B, ref.C, ref.D), strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize(("omega0", "tau0", "factor"),
                         [(5.0, 4.0, 1 / ETA), (-5.0, 4.0, ETA), (5.0, -9.0, ETA)])  # fmt: skip
def test_linearisation_of_a_lossy_gear_in_motion_scales_the_reflected_stiffness(
    omega0, tau0, factor
):  # fmt: skip
    """Moving well beyond ``w_eps``: ``A[1, 0] = -k/(n^2 I_m)`` times ``1/eta`` driving and
    ``eta`` back-driven; nothing else changes."""
    model = _model(efficiency=ETA, w_eps=W_EPS)
    k = float(SINH.k_of_tau(tau0))
    sys = model.linearize([N * float(SINH.alpha_of_tau(tau0)), omega0], 0.7)
    _assert_ss(sys, _hand_ss(-factor * k / (N * N * I_M), -R_M / I_M, k))


def test_linearisation_of_a_lossy_gear_at_rest_is_lossless_plus_the_regularisation_slope():
    """At rest the regularised gear is lossless in stiffness and adds the steep viscous term
    ``a |tau|/(n w_eps)``, ``a = (1/eta - eta)/2``: what the regularisation changes."""
    model = _model(efficiency=ETA, w_eps=W_EPS)
    tau0 = 6.0
    k = float(SINH.k_of_tau(tau0))
    a = 0.5 * (1 / ETA - ETA)
    sys = model.linearize(model.state_at_rest(tau0), 0.0)
    _assert_ss(sys, _hand_ss(-k / (N * N * I_M), -(R_M + a * tau0 / (N * W_EPS)) / I_M, k))


@pytest.mark.parametrize("tau0", [-7.0, 0.5, 9.0])
def test_linearisation_outside_the_gap_has_the_springs_stiffness_and_inside_none(tau0):
    model = _model(backlash=2 * H)
    k = float(SINH.k_of_tau(tau0))
    x0 = model.state_at_rest(tau0)
    assert model.outputs(x0)[0] == pytest.approx(tau0, rel=1e-12)
    _assert_ss(model.linearize(x0, 0.0), _hand_ss(-k / (N * N * I_M), -R_M / I_M, k))
    inside = model.linearize([0.3 * N * H, 0.0], 0.0)
    _assert_ss(inside, _hand_ss(0.0, -R_M / I_M, 0.0))


def test_the_gearbox_section_is_validated_with_one_line_naming_the_field(capsys):
    with pytest.raises(ConfigError, match=r"gearbox\.efficiency: 0 is out of range"):
        load_config("paper_sim", ["gearbox.efficiency=0"])
    with pytest.raises(ConfigError, match=r"gearbox\.efficiency: 1\.2 is out of range"):
        load_config("paper_sim", ["gearbox.efficiency=1.2"])
    with pytest.raises(ConfigError, match=r"gearbox\.backlash: unknown key.*backlash_deg"):
        load_config("paper_sim", ["gearbox.backlash=1"])
    cfg = load_config("paper_sim", ["gearbox.backlash_deg=12"])
    with pytest.raises(ConfigError) as err:
        actuator_model(cfg)
    msg = str(err.value)
    assert msg.startswith("--set: gearbox.backlash_deg: 12 deg is wider than the spring's "
                          "alpha_max = 10 deg")  # fmt: skip
    assert "backlash_deg <= 10 deg" in msg
    assert "\n" not in msg
    assert main(["step", "paper_sim", "--set", "gearbox.backlash_deg=12", "--out",
                 "/nonexistent-never-written"]) == 2  # fmt: skip
    err_lines = capsys.readouterr().err.strip().splitlines()
    assert len(err_lines) == 1
    assert "gearbox.backlash_deg" in err_lines[0]
    assert not load_config("paper_sim").gearbox.on
    assert load_config("paper_sim", ["gearbox.backlash_deg=10"]).gearbox.on  # the bound itself
    actuator_model(load_config("paper_sim", ["gearbox.backlash_deg=10"]))
