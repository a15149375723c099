"""Sensors of the actuator as built (issue 9): encoders, torque-sensor noise, delay.

The encoders against an independent loop (eq 7 written out here, integrated by ``solve_ivp``
between the controller's samples, the counts rounded here), the noise against an independent
numpy implementation of its counter-based generator (so: reproducible, the same whatever the
threads or the batch's slicing, of the configured spread), the delay as an exact shift of the
command sequence, the linearisation against a hand-derived state-space model, the physical and
the sensed torque kept apart in the results, and the ``[sensors]`` config section's bad input.
"""

from __future__ import annotations

import importlib
import math

import control as ct
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from nsea_control import ConfigError, load_config
from nsea_control.build import actuator_model, scheduled_controller, sensors_from_config
from nsea_control.cli import main
from nsea_control.model import Blob, ExactSensing, Motor, Sensors
from nsea_control.model.layout import N_PF
from nsea_control.model.sensors import NOISE_COUNTER_OFFSET, standard_normal
from nsea_control.sim import StepSignal, simulate
from nsea_control.sim import integrator as integrator_module
from nsea_control.sim.signals import SineVelocityMotion

simulate_module = importlib.import_module("nsea_control.sim.simulate")  # the function shadows it
CFG = load_config("paper_sim")
ACT, PROF = CFG.actuator, CFG.profile
RATE_HZ = 200.0
DT = 1e-4
EVERY = round(1.0 / (RATE_HZ * DT))  # integration steps per controller sample


def _sampled():
    return scheduled_controller(CFG).sampled_at(RATE_HZ)


def _model(**sensors):
    return actuator_model(CFG).replace(sensors=Sensors(**sensors))


# --- the default -------------------------------------------------------------------------------
def test_sensing_is_exact_unless_the_sensors_section_turns_it_on():
    """Off by default: the config's model reads exactly and leaves the sensors' slots of its
    parameter row (38-48) at zero, so every golden output is unchanged
    (``tests/test_golden.py`` pins them)."""
    model = actuator_model(CFG)
    assert model.sensors == ExactSensing()
    assert not CFG.sensors.on
    pf = model.pack(Blob())
    assert pf.size == N_PF == 56
    assert np.all(pf[38:49] == 0.0)


def test_sensors_with_nothing_on_give_the_exact_run_bit_for_bit():
    """The sensors' code path with every field zero (encoders exact, no noise, no delay) is the
    exact-sensing run to the last bit, physical and sensed channels alike."""
    chans = ("tau", "tau_sensed", "alpha", "alpha_sensed", "command")
    ref = StepSignal(0.0, 2.0, 0.01)
    a = simulate(actuator_model(CFG), _sampled(), ref, n_steps=2000, dt=DT, record=chans)
    b = simulate(_model(), _sampled(), ref, n_steps=2000, dt=DT, record=chans)
    for c in chans:
        np.testing.assert_array_equal(a.records[c], b.records[c])


# --- encoders ----------------------------------------------------------------------------------
def _quantise(x, step):
    """The encoder, written out: the nearest count, halves up."""
    return np.floor(x / step + 0.5) * step


def _reference_loop(motor_cpr: int, n_samples: int, tau_to: float):
    """Eq 7 with fixed output integrated by solve_ivp between the controller's samples; at each
    sample the motor angle is read in counts (the output's encoder reads q = 0 exactly) and the
    package's sampled controller (its Python ``sample``) sets the held current."""
    n, I_m, g_m, R_m = ACT.n, ACT.I_m, ACT.g_m, ACT.R_m
    k0, lam = PROF.k0, PROF.lam
    step = 2.0 * math.pi / motor_cpr
    ctrl = _sampled()
    Ts = 1.0 / RATE_HZ

    def rhs(t, x, u):
        delta, omega = x
        tau = k0 * lam * math.sinh(delta / n / lam)
        return [omega, (g_m * u - tau / n - R_m * omega) / I_m]

    def read(x):
        theta = _quantise(x[0], step)
        return np.array([theta / n, x[1] / n, x[1], theta, 0.0, 0.0])

    x = np.zeros(2)
    z = ctrl.initial_state(read(x), 0.0)
    taus, commands = [], []
    for k in range(n_samples):
        r = tau_to if k * Ts >= 0.01 - 1e-12 else 0.0
        u, z = ctrl.sample(read(x), r, z)
        taus.append(k0 * lam * math.sinh(x[0] / n / lam))
        commands.append(u)
        sol = solve_ivp(rhs, (0.0, Ts), x, args=(u,), method="DOP853", rtol=1e-11, atol=1e-13)
        x = sol.y[:, -1]
    return np.array(taus), np.array(commands)


def test_a_quantised_run_equals_an_independent_loop_with_the_same_encoder():
    """A coarse motor encoder (512 counts/rev: one count is 3.3e-4 rad of deflection) under the
    sampled GS-LQR: the compiled batch integrator's torque and held command at every sample
    equal the independent loop's to 1e-6 Nm and 1e-6 A, while the quantisation moves the run by
    far more than that (so the test would see the encoder ignored, or read at the wrong
    resolution)."""
    cpr, n_samples, tau_to = 512, 60, 1.3
    taus, commands = _reference_loop(cpr, n_samples, tau_to)
    n_steps = (n_samples - 1) * EVERY
    res = simulate(_model(motor_cpr=cpr), _sampled(), StepSignal(0.0, tau_to, 0.01),
                   n_steps=n_steps, dt=DT, x0=np.zeros(2), record=("tau", "command"),
                   record_every=EVERY)  # fmt: skip
    np.testing.assert_allclose(res.tau[0], taus, rtol=0, atol=1e-6)
    np.testing.assert_allclose(res.records["command"][0], commands, rtol=0, atol=1e-6)
    exact = simulate(actuator_model(CFG), _sampled(), StepSignal(0.0, tau_to, 0.01),
                     n_steps=n_steps, dt=DT, x0=np.zeros(2), record=("tau",),
                     record_every=EVERY)  # fmt: skip
    assert np.max(np.abs(exact.tau[0] - taus)) > 1e-3
    # the same loop with the encoder at twice the resolution differs
    assert np.max(np.abs(_reference_loop(2 * cpr, n_samples, tau_to)[0] - taus)) > 1e-3


def test_the_sensed_deflection_is_the_encoders_counts():
    """``alpha_sensed = theta_enc/n - q_enc`` with both angles on their counts, while the
    recorded ``alpha`` stays the physical deflection; the difference is within one count."""
    m_cpr, o_cpr = 1000, 3000
    model = actuator_model(CFG, output="imposed").replace(
        sensors=Sensors(motor_cpr=m_cpr, output_cpr=o_cpr)
    )
    motion = SineVelocityMotion(1.0, 3.0)
    res = simulate(model, _sampled(), StepSignal(0.0, 1.0, 0.01), motion=motion, n_steps=3000,
                   dt=DT, record=("alpha", "alpha_sensed", "q"))  # fmt: skip
    alpha, sensed, q = (res.records[c][0] for c in ("alpha", "alpha_sensed", "q"))
    theta = ACT.n * (alpha + q)
    mq, oq = 2 * math.pi / m_cpr, 2 * math.pi / o_cpr
    expected = _quantise(theta, mq) / ACT.n - _quantise(q, oq)
    np.testing.assert_allclose(sensed, expected, rtol=0, atol=1e-12)
    assert 0 < np.max(np.abs(sensed - alpha)) <= 0.5 * (mq / ACT.n + oq) + 1e-12


def test_the_solve_ivp_reference_reads_through_the_same_sensors():
    """The scipy reference path (``method="solve_ivp"``) with encoders, noise and a delay
    agrees with the compiled integrator to 1e-6 Nm, physical and sensed torque alike."""
    model = _model(motor_cpr=4096, torque_noise=0.05, noise_seed=11, delay_samples=1)
    kw = dict(n_steps=400, dt=DT, record=("tau", "tau_sensed", "command"), record_every=EVERY,
              n_scenarios=2)  # fmt: skip
    ref = StepSignal(0.0, 1.0, 0.01)
    a = simulate(model, _sampled(), ref, **kw)
    b = simulate(model, _sampled(), ref, method="solve_ivp", **kw)
    for c in ("tau", "tau_sensed", "command"):
        np.testing.assert_allclose(a.records[c], b.records[c], rtol=0, atol=1e-6)


# --- torque-sensor noise -----------------------------------------------------------------------
M64 = (1 << 64) - 1
G = 0x9E3779B97F4A7C15


def _mix(z: int) -> int:
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & M64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & M64
    return z ^ (z >> 31)


def _normal(seed: int, scenario: int, counter: int) -> float:
    """The generator of :func:`standard_normal`, written out in Python integers."""
    h = _mix((seed + G) & M64)
    h = _mix(h ^ ((scenario + G) & M64))
    h = _mix(h ^ ((counter + G) & M64))
    u1 = ((_mix((h + G) & M64) >> 11) + 1) / 2.0**53
    u2 = (_mix((h + 2 * G) & M64) >> 11) / 2.0**53
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


def test_the_compiled_generator_is_splitmix64_and_box_muller():
    for key in [(0, 0, 0), (7, 3, 16), (2**32 - 1, 999, 12345)]:
        assert standard_normal(*key) == pytest.approx(_normal(*key), abs=1e-14)


STD = 0.04


def _noisy(seed=5, n_scenarios=6, n_samples=200, **kw):
    model = _model(torque_noise=STD, noise_seed=seed, **kw)
    return simulate(model, _sampled(), StepSignal(0.0, 1.0, 0.01), n_steps=n_samples * EVERY,
                    dt=DT, n_scenarios=n_scenarios,
                    record=("tau", "tau_sensed", "alpha_sensed", "command"),
                    record_every=EVERY)  # fmt: skip


def _noise(res):
    """What the controller read minus its belief at the sensed deflection: the noise."""
    belief = _sampled().profile.tau(res.records["alpha_sensed"], extrapolate=True)
    return res.records["tau_sensed"] - belief


def test_the_noise_on_the_torque_reading_is_the_keyed_draw_of_each_sample():
    """The torque the controller read at sample ``k`` of scenario ``b`` is its belief plus
    ``std * N(seed, b, k)``, exactly as the independent generator draws it; the physical torque
    carries no such term."""
    res = _noisy(n_scenarios=3, n_samples=40)
    e = _noise(res)[:, :-1]  # the last record is the end, after the last sample
    want = np.array([[STD * _normal(5, b, k + NOISE_COUNTER_OFFSET) for k in range(e.shape[1])]
                     for b in range(3)])  # fmt: skip
    np.testing.assert_allclose(e, want, rtol=0, atol=1e-9)
    assert np.max(np.abs(res.tau - res.records["tau_sensed"])) > STD


def test_the_noise_has_the_configured_spread():
    """Over 6 x 400 draws the sample standard deviation is within 5 % of the configured 0.04 Nm
    (its own spread is 1.4 %), the mean within 4 standard errors of zero."""
    e = _noise(_noisy(n_scenarios=6, n_samples=400))[:, :-1].ravel()
    assert np.std(e) == pytest.approx(STD, rel=0.05)
    assert abs(np.mean(e)) < 4 * STD / math.sqrt(e.size)
    assert np.mean(np.abs(e) < STD) == pytest.approx(0.6827, abs=0.04)


def test_a_run_with_noise_is_reproducible_with_its_seed_and_changes_with_another():
    a, b, c = _noisy(seed=5), _noisy(seed=5), _noisy(seed=6)
    for ch in ("tau", "tau_sensed", "command"):
        np.testing.assert_array_equal(a.records[ch], b.records[ch])
    assert np.max(np.abs(a.records["tau_sensed"] - c.records["tau_sensed"])) > STD
    # each scenario of a batch draws its own noise
    assert np.max(np.abs(a.records["tau_sensed"][0] - a.records["tau_sensed"][1])) > STD


def test_the_noise_is_the_same_whatever_the_threads_or_the_batch_slicing(monkeypatch):
    """One thread, three threads, and chunks of 2 scenarios give the same run to the bit."""
    monkeypatch.setattr(integrator_module, "usable_cores", lambda: 1)
    one = _noisy(n_scenarios=7, n_samples=50)
    monkeypatch.setattr(integrator_module, "usable_cores", lambda: 3)
    three = _noisy(n_scenarios=7, n_samples=50)
    monkeypatch.setattr(simulate_module, "_CHUNK", 2)
    sliced = _noisy(n_scenarios=7, n_samples=50)
    for ch in ("tau", "tau_sensed", "command"):
        np.testing.assert_array_equal(one.records[ch], three.records[ch])
        np.testing.assert_array_equal(one.records[ch], sliced.records[ch])


# --- delay -------------------------------------------------------------------------------------
@pytest.mark.parametrize("delay", [1, 3])
def test_a_delay_of_n_samples_shifts_the_command_sequence_by_n_samples(delay):
    """With the command cut from the plant (g_m = 0 in the plant, not in the controller's
    design) and the output moved, the readings are the same with and without the delay, so the
    delayed controller's commands are the undelayed ones N samples later, exactly; the first N
    see the rest reading at t = 0 (the undelayed first command)."""
    base = actuator_model(CFG, output="imposed")
    base = base.replace(motor=Motor(I_m=ACT.I_m, g_m=0.0))
    motion = SineVelocityMotion(2.0, 4.0)
    ref = StepSignal(0.5, 0.5, 0.0)

    def run(d):
        m = base.replace(sensors=Sensors(delay_samples=d))
        res = simulate(m, _sampled(), ref, motion=motion, n_steps=60 * EVERY, dt=DT,
                       x0=np.zeros(2), record=("command", "tau"), record_every=EVERY)  # fmt: skip
        return res.records["command"][0][:-1], res.tau[0]

    u0, tau0 = run(0)
    ud, taud = run(delay)
    np.testing.assert_array_equal(taud, tau0)  # the plant does not see the command
    np.testing.assert_array_equal(ud[delay:], u0[:-delay])
    np.testing.assert_array_equal(ud[:delay], np.full(delay, u0[0]))
    assert np.ptp(u0) > 0.1  # the commands do move


def test_a_delayed_loop_reads_the_torque_of_n_samples_ago():
    """In closed loop the torque read at sample k is the physical torque's belief at sample
    k - 1 (delay 1, exact encoders, no noise; the sampled GS-LQR's belief is the plant's
    spring)."""
    res = simulate(_model(delay_samples=1), _sampled(), StepSignal(0.0, 1.0, 0.01),
                   n_steps=40 * EVERY, dt=DT, record=("tau", "tau_sensed"),
                   record_every=EVERY)  # fmt: skip
    np.testing.assert_allclose(res.records["tau_sensed"][0][1:-1], res.tau[0][:-2], atol=1e-9)
    assert np.max(np.abs(res.records["tau_sensed"][0] - res.tau[0])) > 1e-2


# --- linearisation -----------------------------------------------------------------------------
def test_the_linearisation_with_sensors_equals_the_hand_derived_state_space():
    """Encoders linearise to identity, noise is zero-mean and the delay belongs to the sampled
    loop: the model with every sensor on linearises to eq 7's hand-derived small-signal model
    with the exact sensed outputs, at a loaded operating point."""
    model = actuator_model(CFG, output="imposed").replace(
        sensors=Sensors(motor_cpr=4096, output_cpr=16384, torque_noise=0.1, delay_samples=2)
    )
    tau0 = 3.0
    x0 = model.state_at_rest(tau0)
    sys = model.linearize(x0, tau0 / (ACT.g_m * ACT.n))
    n, I_m, g_m, R_m = ACT.n, ACT.I_m, ACT.g_m, ACT.R_m
    alpha0 = x0[0] / n
    k = PROF.k0 * math.cosh(alpha0 / PROF.lam)  # d/dalpha of k0 lam sinh(alpha/lam)
    A = [[0.0, 1.0], [-k / (I_m * n * n), -R_m / I_m]]
    B = [[0.0, 0.0, -n], [g_m / I_m, 0.0, 0.0]]
    # outputs: tau, y_alpha, y_alpha_dot, y_omega, y_theta, y_q, y_q_dot
    C = [[k / n, 0.0], [1 / n, 0.0], [0.0, 1 / n], [0.0, 1.0], [1.0, 0.0], [0.0, 0.0], [0.0, 0.0]]
    D = [[0, 0, 0], [0, 0, 0], [0, 0, -1], [0, 0, 0], [0, n, 0], [0, 1, 0], [0, 0, 1]]
    hand = ct.ss(A, B, C, D)
    for got, want in ((sys.A, hand.A), (sys.B, hand.B), (sys.C, hand.C), (sys.D, hand.D)):
        np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-9)
    # ... while the model's own outputs are the counts
    y = model.outputs(x0)
    step = 2 * math.pi / 4096
    assert y[4] == pytest.approx(_quantise(x0[0], step), abs=1e-15)
    assert y[1] != x0[0] / n


# --- results -----------------------------------------------------------------------------------
def test_the_step_study_records_the_torque_the_controller_read():
    cfg = load_config("paper_sim", ["controller.sampled=true", "sensors.torque_noise_Nm=0.05",
                                    "experiments.step.t_step_s=0.01",
                                    "experiments.step.duration_s=0.05"])  # fmt: skip
    from nsea_control.experiments import step_study

    study = step_study(cfg, levels=[(0.0, 1.0)], controllers=["gs"])
    sim = study.simulation
    assert set(sim.records) >= {"tau", "tau_sensed"}
    assert np.max(np.abs(sim.tau_sensed - sim.tau)) > 0.05


# --- bad input ---------------------------------------------------------------------------------
def _cli_error(capsys, *sets):
    argv = ["step", "paper_sim", "--out", "/nonexistent-never-written"]
    for s in sets:
        argv += ["--set", s]
    code = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    return code, err


def test_an_encoder_that_cannot_resolve_the_deflection_range_is_refused(capsys):
    """alpha_max = 10 deg: the deflection step must stay below 0.5 deg, so the motor encoder
    needs 2 pi/(43 cpr) <= 0.00873 rad: cpr >= 17."""
    code, err = _cli_error(capsys, "sensors.motor_cpr=16")
    assert code == 2
    assert len(err) == 1
    assert "sensors.motor_cpr" in err[0]
    assert "motor_cpr >= 17" in err[0]
    sensors_from_config(load_config("paper_sim", ["sensors.motor_cpr=17"]))  # just enough
    with pytest.raises(ConfigError, match=r"sensors\.output_cpr.*output_cpr >= 720"):
        sensors_from_config(load_config("paper_sim", ["sensors.output_cpr=719"]))


def test_noise_or_delay_with_a_continuous_controller_is_refused(capsys):
    code, err = _cli_error(capsys, "sensors.torque_noise_Nm=0.01")
    assert code == 2
    assert len(err) == 1
    assert "sensors.torque_noise_Nm" in err[0]
    assert "controller.sampled = true" in err[0]
    with pytest.raises(ConfigError, match=r"sensors\.delay_samples.*controller\.sampled = true"):
        actuator_model(load_config("paper_sim", ["sensors.delay_samples=1"]))
    # the simulator refuses it too, for models built in Python
    with pytest.raises(ConfigError, match=r"sensors\.torque_noise_Nm.*controller\.sampled"):
        simulate(_model(torque_noise=0.01), scheduled_controller(CFG), StepSignal(0.0, 1.0, 0.0),
                 n_steps=10, dt=DT)  # fmt: skip


@pytest.mark.parametrize(
    ("item", "match"),
    [
        ("sensors.delay_samples=5", r"sensors\.delay_samples.*0 <= value <= 4"),
        ("sensors.torque_noise_Nm=-1", r"sensors\.torque_noise_Nm.*0 <= value <= 100"),
        ("sensors.motor_cpr=1.5", r"sensors\.motor_cpr.*integer"),
        ("sensors.noise_seed=-1", r"sensors\.noise_seed"),
    ],
)
def test_out_of_range_sensor_fields_name_the_field_and_the_range(item, match):
    with pytest.raises(ConfigError, match=match):
        load_config("paper_sim", [item])


def test_the_component_checks_its_own_arguments():
    with pytest.raises(ConfigError, match="delay_samples"):
        Sensors(delay_samples=9)
    with pytest.raises(ConfigError, match="torque_noise"):
        Sensors(torque_noise=float("nan"))
    assert Sensors(motor_cpr=4096).quantises
    assert not Sensors(torque_noise=1.0).quantises


@pytest.mark.parametrize("delay", [1, 2])
def test_the_sampled_loop_delays_every_reading_as_a_hand_built_delay_line(delay):
    """The linearised sampled loop (``analysis.sampled_closed_loop``) with the sensors' delay of
    N samples equals a loop built here: eq 7's small-signal plant held by ZOH (``expm`` of the
    hand-derived matrices), a delay line of N samples on the sensed signals, the controller's
    own linearisation; the same frequency response to 1e-6 relative, and a delay moves it by
    far more than that."""
    from scipy.linalg import expm

    from nsea_control.analysis.loop import operating_point, sampled_closed_loop

    tau_op = 3.0
    ctrl = _sampled()
    model = actuator_model(CFG).replace(sensors=Sensors(motor_cpr=4096, delay_samples=delay))
    loop = sampled_closed_loop(model, ctrl, tau_op)
    op = operating_point(model, ctrl, tau_op)
    n, I_m, g_m, R_m = ACT.n, ACT.I_m, ACT.g_m, ACT.R_m
    k = PROF.k0 * math.cosh(op.x[0] / n / PROF.lam)
    A = np.array([[0.0, 1.0], [-k / (I_m * n * n), -R_m / I_m]])
    B = np.array([[0.0], [g_m / I_m]])
    Ts = 1.0 / RATE_HZ
    M = expm(np.block([[A, B], [np.zeros((1, 3))]]) * Ts)
    Ad, Bd = M[:2, :2], M[:2, 2:]
    Cy = np.array([[1 / n, 0.0], [0.0, 1 / n], [0.0, 1.0], [1.0, 0.0], [0.0, 0.0], [0.0, 0.0]])
    c_tau = np.array([[k / n, 0.0]])
    lin = ctrl.linearize(op.y, tau_op, ctrl.initial_state(op.y, tau_op))
    Ac, Bc, Cc, Dc = (np.asarray(m) for m in (lin.A, lin.B, lin.C, lin.D))
    nz, m = Ac.shape[0], 6
    # closed-loop state [x (2), w (N x 6: the readings of 1..N samples ago), z (nz)]
    N = 2 + m * delay + nz
    Acl, Bcl = np.zeros((N, N)), np.zeros((N, 1))
    w0, zc = 2, 2 + m * delay
    last = slice(w0 + m * (delay - 1), w0 + m * delay)
    Acl[:2, :2] = Ad
    Acl[:2, zc:] = Bd @ Cc
    Acl[:2, last] = Bd @ Dc[:, 1:]
    Bcl[:2] = Bd * Dc[0, 0]
    Acl[w0 : w0 + m, :2] = Cy  # the reading taken now enters the line
    for j in range(1, delay):
        Acl[w0 + m * j : w0 + m * (j + 1), w0 + m * (j - 1) : w0 + m * j] = np.eye(m)
    Acl[zc:, zc:] = Ac
    Acl[zc:, last] = Bc[:, 1:]
    Bcl[zc:, 0] = Bc[:, 0]
    Ccl = np.zeros((1, N))
    Ccl[0, :2] = c_tau
    hand = ct.ss(Acl, Bcl, Ccl, [[0.0]], Ts)
    w = np.array([0.0, 1.0, 10.0, 60.0, 300.0])  # [rad/s], below Nyquist (628 rad/s)
    got = ct.frequency_response(loop, w).complex.ravel()
    want = ct.frequency_response(hand, w).complex.ravel()
    np.testing.assert_allclose(got, want, rtol=1e-6)
    undelayed = sampled_closed_loop(actuator_model(CFG), ctrl, tau_op)
    assert np.max(np.abs(ct.frequency_response(undelayed, w).complex.ravel() - want)) > 1e-2
