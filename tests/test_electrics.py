"""Motor electrics and the PI current loop (issue 9): the loop against an independent scipy
solution of the same equations (sampled PI, held voltage, voltage limit), the energy balance of a
run, back-EMF limiting the current at speed, the linearisation against a hand-derived state-space
model, and the ``[motor]`` / ``[drive]`` config sections."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from nsea_control import ActuatorParams, ConfigError, SinhProfile, load_config
from nsea_control.build import actuator_model, fixed_gain_controller
from nsea_control.exceptions import SimulationError
from nsea_control.experiments import scenario_status, step_study
from nsea_control.model import (
    INPUT_NAMES,
    OUTPUT_NAMES,
    ActuatorModel,
    CurrentLoopDrive,
    IdealCurrentSource,
    ImposedMotion,
)
from nsea_control.sim import StepSignal, simulate
from nsea_control.sim.signals import SineVelocityMotion

ACT = ActuatorParams()
SINH = SinhProfile(30.0, 0.0413, np.radians(10))
R_W, L, V_BUS, RATE, BW = 0.3, 2e-4, 24.0, 10_000.0, 1000.0
LOOP = [f"motor.R_w={R_W}", f"motor.L={L}", f"motor.V_bus={V_BUS}", "drive.kind='current_loop'",
        f"drive.rate_hz={RATE}", f"drive.bandwidth_hz={BW}"]  # fmt: skip
K_P, K_I = 2 * math.pi * BW * L, 2 * math.pi * BW * R_W


def _config(*extra):
    return load_config("paper_sim", [*LOOP, *extra])


def test_the_paper_drive_stays_an_ideal_current_source():
    """Off by default: two states, the current is the command (every golden output holds)."""
    model = actuator_model(load_config("paper_sim"))
    assert model.drive == IdealCurrentSource()
    assert model.state_names == ("delta", "omega")
    loop = actuator_model(_config())
    assert loop.state_names == ("delta", "omega", "i", "xi")
    assert loop.drive == CurrentLoopDrive(R_w=R_W, L=L, k_e=ACT.g_m, V_bus=V_BUS, rate_hz=RATE,
                                          bandwidth_hz=BW)  # fmt: skip
    assert loop.drive.K_p == pytest.approx(K_P)
    assert loop.drive.K_i == pytest.approx(K_I)


def _hand_loop(ctrl, v_bus):
    """Eq 7 with the winding ``L i' = v - R_w i - g_m omega`` and the fixed-gain LQR command
    ``u = N_FF r - N1 tau - N2 k alpha_dot``, on plain floats; the PI's sample is separate."""
    n, lam, k0 = ACT.n, SINH.lam, SINH.k0
    N1, N2, N_FF = ctrl.N1, ctrl.N2_fixed, ctrl.N_FF

    def command(x, r):
        alpha = x[0] / n
        tau = k0 * lam * math.sinh(alpha / lam)
        k = k0 * math.cosh(alpha / lam)
        return N_FF * r - N1 * tau - N2 * k * x[1] / n

    def f(t, x, v):
        tau = k0 * lam * math.sinh(x[0] / n / lam)
        return [x[1], (ACT.g_m * x[2] - tau / n - ACT.R_m * x[1]) / ACT.I_m,
                (v - R_W * x[2] - ACT.g_m * x[1]) / L]  # fmt: skip

    def pi_sample(x, xi, u):
        e = u - x[2]
        v_raw = K_P * e + xi
        wound = (v_raw > v_bus and e > 0) or (v_raw < -v_bus and e < 0)
        return min(max(v_raw, -v_bus), v_bus), xi if wound else xi + K_I * e / RATE

    return command, f, pi_sample


def _hand_run(ctrl, v_bus, before, after, t_step, t_eval):
    """The loop solved by DOP853 between the current loop's samples, the voltage held."""
    command, f, pi_sample = _hand_loop(ctrl, v_bus)
    i0 = (before / ACT.n + 0.0) / ACT.g_m
    x = np.array([ACT.n * float(SINH.alpha_of_tau(before)), 0.0, i0])
    xi = R_W * i0
    Ts = 1.0 / RATE
    out = np.zeros((3, t_eval.size))
    volts = np.zeros(t_eval.size)
    n_samples = round(t_eval[-1] / Ts)
    for j in range(n_samples + 1):
        t0 = j * Ts
        r = after if t0 >= t_step - 1e-12 else before
        v, xi = pi_sample(x, xi, command(x, r))
        sel = np.flatnonzero((t_eval >= t0 - 1e-12) & (t_eval < t0 + Ts - 1e-12))
        if j == n_samples:
            out[:, sel], volts[sel] = x[:, None], v
            break
        sol = solve_ivp(f, (t0, t0 + Ts), x, args=(v,), method="DOP853", rtol=1e-12,
                        atol=1e-13, dense_output=True)  # fmt: skip
        out[:, sel] = sol.sol(t_eval[sel])
        volts[sel] = v
        x = sol.y[:, -1]
    return out, volts


@pytest.mark.parametrize("v_bus", [V_BUS, 1.2])
def test_the_current_loop_matches_an_independent_scipy_solution(v_bus):
    """Steps from rest under the fixed-gain LQR, the PI sampled at 10 kHz with its voltage held:
    batch RK4 at dt = 20 us against DOP853 between the samples of the loop written out here
    (at 1.2 V of bus the voltage limit and the anti-windup act); the package's scipy reference
    agrees too, and the voltage limit is flagged exactly when the bus is too low."""
    cfg = _config(f"motor.V_bus={v_bus}")
    model = actuator_model(cfg)
    low = fixed_gain_controller(cfg, 30.0, name="low")
    levels = np.array([[0.0, 1.0], [4.0, 2.0]])
    t_step, dt, n_steps, every = 2e-3, 2e-5, 1000, 5
    ref = StepSignal(levels[:, 0], levels[:, 1], t_step)
    kw = dict(n_steps=n_steps, dt=dt, n_scenarios=len(levels), record_every=every,
              record=("tau", "current", "omega", "voltage"))  # fmt: skip
    rk4 = simulate(model, low, ref, **kw)
    pkg = simulate(model, low, ref, method="solve_ivp", **kw)
    t_eval = np.arange(0, n_steps + 1, every) * dt
    for b, (before, after) in enumerate(levels):
        X, volts = _hand_run(low, v_bus, before, after, t_step, t_eval)
        tau = SINH.tau(X[0] / ACT.n)
        np.testing.assert_allclose(rk4.tau[b], tau, atol=2e-6 * abs(after - before))
        np.testing.assert_allclose(rk4.current[b], X[2], atol=1e-5 * np.abs(X[2]).max())
        np.testing.assert_allclose(rk4.records["voltage"][b], volts, atol=1e-4 * v_bus)
        np.testing.assert_allclose(pkg.tau[b], tau, atol=1e-8)
        np.testing.assert_allclose(pkg.records["voltage"][b], volts, atol=1e-6 * v_bus)
    limited = np.abs(rk4.records["voltage"]).max(axis=1) >= v_bus * (1 - 1e-9)
    assert limited.any() == (v_bus < V_BUS)
    np.testing.assert_array_equal(rk4.voltage_limited, limited)
    np.testing.assert_array_equal(pkg.voltage_limited, limited)


def _simpson(y, h):
    """Composite Simpson over an even number of intervals along the last axis."""
    return (
        h / 3 * (y[..., 0] + y[..., -1] + 4 * y[..., 1:-1:2].sum(-1) + 2 * y[..., 2:-1:2].sum(-1))
    )


def test_electrical_input_equals_losses_plus_stored_energy_to_1e6():
    """Over a step run: ``int v i dt = int R_w i^2 + int R_m omega^2 + delta(I_m omega^2/2 +
    L i^2/2 + E_spring)`` with ``E_spring = k0 lam^2 (cosh(alpha/lam) - 1)``, to 1e-6 of the
    electrical input. The voltage is held over each sample of the loop, so every sample's
    integral is exact in Simpson's rule over its ten steps."""
    cfg = _config()
    model = actuator_model(cfg)
    low = fixed_gain_controller(cfg, 30.0, name="low")
    dt, per = 1e-5, 10
    n_steps = 400 * per
    sim = simulate(model, low, StepSignal(np.array([0.0, 2.0]), np.array([5.0, -3.0]), 1e-3),
                   n_steps=n_steps, dt=dt, n_scenarios=2,
                   record=("current", "omega", "voltage", "alpha"))  # fmt: skip
    i, w, v, a = (sim.records[c] for c in ("current", "omega", "voltage", "alpha"))
    seg = lambda y: y[:, :-1].reshape(2, -1, per)  # noqa: E731  (one row per sample)
    closed = lambda y: np.concatenate([seg(y), y[:, per::per][:, :, None]], axis=2)  # noqa: E731
    v_held = v[:, :-1:per][:, :, None]
    e_in = _simpson(closed(i) * v_held, dt).sum(axis=1)
    copper = _simpson(closed(R_W * i * i), dt).sum(axis=1)
    friction = _simpson(closed(ACT.R_m * w * w), dt).sum(axis=1)
    stored = 0.5 * ACT.I_m * w**2 + 0.5 * L * i**2 + SINH.k0 * SINH.lam**2 * (
        np.cosh(a / SINH.lam) - 1.0)  # fmt: skip
    balance = copper + friction + stored[:, -1] - stored[:, 0]
    assert np.all(np.abs(e_in) > 1e-3)
    np.testing.assert_allclose(balance, e_in, rtol=1e-6)
    assert np.all(copper > 0.05 * np.abs(e_in))  # the copper loss is a real part of the balance


def test_back_emf_limits_the_current_at_speed():
    """The output driven ever faster (a quarter sine of speed peaking at the end of the run):
    the motor turns at ``n q_dot`` and holding 5 Nm needs ``R_w i + k_e omega`` of voltage.
    Peaking at half the no-load speed ``V_bus / k_e``, the current loop follows the ideal
    current source; peaking at 1.05x it cannot (the voltage is at the bus, the torque falls
    away), and the run says so."""
    cfg = _config()
    model = actuator_model(cfg).replace(output=ImposedMotion())
    ideal = actuator_model(load_config("paper_sim")).replace(output=ImposedMotion())
    low = fixed_gain_controller(cfg, 30.0, name="low")
    no_load = V_BUS / ACT.g_m
    motion = SineVelocityMotion(np.array([0.5, 1.05]) * no_load / ACT.n, np.full(2, 6.25))
    kw = dict(motion=motion, n_steps=4000, dt=1e-5, n_scenarios=2, record=("tau", "voltage"),
              record_every=10)  # fmt: skip
    sim = simulate(model, low, StepSignal(5.0, 5.0, 0.0), **kw)
    ref = simulate(ideal, low, StepSignal(5.0, 5.0, 0.0), **kw)
    gap = np.abs(sim.tau - ref.tau)[:, -5:].max(axis=1)
    assert gap[0] < 0.02 * 5.0
    assert gap[1] > 0.5
    np.testing.assert_array_equal(sim.voltage_limited, [False, True])
    status = scenario_status(sim.hit_range_limit, sim.nonfinite, [True, False], sim.saturated,
                             voltage_limited=sim.voltage_limited)  # fmt: skip
    assert status == ["ok", "voltage limit"]


@pytest.mark.parametrize(("omega0", "tau0"), [(0.0, 0.0), (40.0, 6.0)])
def test_linearisation_equals_the_hand_derived_state_space(omega0, tau0):
    """States ``(delta, omega, i, xi)``; the PI in continuous time (``v = K_p (u - i) + xi``,
    ``xi' = K_i (u - i)``) below the voltage limit."""
    drive = CurrentLoopDrive(R_w=R_W, L=L, k_e=ACT.g_m, V_bus=V_BUS, rate_hz=RATE,
                             bandwidth_hz=BW)  # fmt: skip
    model = ActuatorModel.paper(ACT, SINH).replace(drive=drive)
    k = float(SINH.k_of_tau(tau0))
    i0 = tau0 / (ACT.n * ACT.g_m)
    x0 = [ACT.n * float(SINH.alpha_of_tau(tau0)), omega0, i0, R_W * i0 + ACT.g_m * omega0]
    sys = model.linearize(x0, i0)
    I_m, g_m, n = ACT.I_m, ACT.g_m, ACT.n
    A = [[0, 1, 0, 0], [-k / (n * n * I_m), -ACT.R_m / I_m, g_m / I_m, 0],
         [0, -g_m / L, -(K_P + R_W) / L, 1 / L], [0, 0, -K_I, 0]]  # fmt: skip
    B = [[0, 0, -n], [0, 0, 0], [K_P / L, 0, 0], [K_I, 0, 0]]
    C = np.zeros((7, 4))
    C[0, 0], C[1, 0], C[2, 1], C[3, 1], C[4, 0] = k / n, 1 / n, 1 / n, 1, 1
    D = np.zeros((7, 3))
    D[2, 2], D[4, 1], D[5, 1], D[6, 2] = -1.0, n, 1.0, 1.0
    ref = ct.ss(A, B, C, D)
    assert sys.state_labels == ["delta", "omega", "i", "xi"]
    assert sys.input_labels == list(INPUT_NAMES)
    assert sys.output_labels == list(OUTPUT_NAMES)
    for got, want in zip((sys.A, sys.B, sys.C, sys.D), (ref.A, ref.B, ref.C, ref.D), strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-7, atol=1e-6 * np.abs(want).max())
    # the closed current loop is first order at the design bandwidth (pole-zero cancellation)
    locked = ct.ss([[-(K_P + R_W) / L, 1 / L], [-K_I, 0]], [[K_P / L], [K_I]], [[1, 0]], 0)
    assert locked.dcgain() == pytest.approx(1.0)
    assert abs(locked(2j * math.pi * BW)) == pytest.approx(1 / math.sqrt(2), rel=1e-9)


def test_a_step_study_runs_on_the_current_loop_and_names_a_voltage_limit():
    """The step study picks a step that divides the loop's period; at a low bus voltage the
    large step says ``voltage limit`` instead of a wrong number."""
    cfg = _config("controller.sampled=true", "experiments.step.duration_s=0.3")
    study = step_study(cfg, levels=[[0.0, 1.0]], controllers=["gs"], progress=False)
    assert study.simulation.dt[0] == pytest.approx(1e-4)
    assert study.status == ("ok",)
    weak = _config("controller.sampled=true", "experiments.step.duration_s=0.3",
                   "motor.V_bus=0.4", "drive.current_limit_A=1.3")  # fmt: skip
    study = step_study(weak, levels=[[0.0, 8.0]], controllers=["gs"], progress=False)
    assert study.status == ("voltage limit",)


def test_inconsistent_hardware_is_named_in_one_line():
    with pytest.raises(ConfigError, match=r"drive\.current_limit_A: 100 A is above what "
                       r"motor\.V_bus / motor\.R_w = 80 A can drive.*<= 80 A"):  # fmt: skip
        _config("drive.current_limit_A=100")
    with pytest.raises(ConfigError, match=r"drive\.rate_hz: 100 Hz: the current loop is slower "
                       r"than the torque controller.*>= 200 Hz"):  # fmt: skip
        _config("controller.sampled=true", "drive.rate_hz=100", "drive.bandwidth_hz=10")
    with pytest.raises(ConfigError, match=r"drive\.rate_hz: 7100 Hz is not a whole multiple"):
        _config("controller.sampled=true", "drive.rate_hz=7100")
    with pytest.raises(ConfigError, match=r"drive\.bandwidth_hz: 3000 is above a fifth"):
        _config("drive.bandwidth_hz=3000")
    with pytest.raises(ConfigError, match=r"actuator\.input: 'torque': a current-loop drive"):
        _config("actuator.input='torque'")
    with pytest.raises(ConfigError, match=r"drive\.type: unknown key"):
        load_config("paper_sim", ["drive.type='ideal'"])
    with pytest.raises(ConfigError, match=r"motor\.L: 0 is out of range"):
        load_config("paper_sim", ["motor.L=0"])


def test_an_integration_step_that_does_not_divide_the_loop_period_is_refused():
    cfg = _config()
    with pytest.raises(SimulationError, match=r"current loop at 10000 Hz needs an integration "
                       r"step that divides its period"):  # fmt: skip
        simulate(actuator_model(cfg), fixed_gain_controller(cfg, 30.0, name="low"),
                 StepSignal(0.0, 1.0, 0.0), n_steps=10, dt=3e-5)  # fmt: skip
