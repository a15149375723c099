"""Frozen-time verdicts and certificates of PID+FF, the DOB and the sampled-data gs_d, against
independent references.

- python-control closed loops built here by hand from eq 8 (in ``(tau, tau_dot)``, not the
  family's ``(tau, v)``), continuous and ZOH-sampled with the law's difference filter and a
  sample of delay;
- the model core's linearisation of the compiled laws (what the simulator runs,
  :func:`~nsea_control.analysis.loop_poles`), which knows nothing of :mod:`._laws`;
- the DOB's own theory: with the nominal model equal to the plant its estimate obeys
  ``d_hat' = -d_hat/tau_q``, so its loop has the LQR's poles and ``-2 pi f_q``;
- simulations of the compiled loop at frozen stiffness (a linear spring): the envelope of the
  error decays (or grows) at the family's spectral abscissa (radius).

Tolerances are relative and tight (1e-9 on poles, 3 % on simulated rates): a factor of 2 in a
gain, the filter's time constant, the sample period or the delay fails them.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest

from nsea_control import ConfigError
from nsea_control.analysis import frozen_verdict, loop_poles, paper_family, rate_certificate
from nsea_control.build import (
    actuator_model,
    discrete_scheduled_controller,
    dob_controller,
    linear_profile,
    pid_controller,
    scheduled_controller,
)
from nsea_control.plant import linear_plant
from nsea_control.sim import StepSignal, simulate

K = np.array([30.0, 62.5, 140.0, 233.0, 300.0])
F_C = 50.0  # derivative filter [Hz] of paper_sim


@pytest.fixture(scope="module")
def laws(paper_config):
    cfg = paper_config
    pid, dob = pid_controller(cfg, sampled=False), dob_controller(cfg, sampled=False)
    return {"pid": pid, "dob": dob, "gs_d": discrete_scheduled_controller(cfg)}


def _family(cfg, ctrl, sampled, delay=0):
    return paper_family(cfg.actuator, ctrl, k_min=30.0, k_max=300.0, sampled=sampled,
                        delay_samples=delay, rate_hz=None if ctrl.sampled else 200.0,
                        derivative_filter_hz=None if ctrl.sampled else F_C)  # fmt: skip


def _spectral(poles, sampled):
    return np.sort(np.abs(poles)) if sampled else np.sort(poles.real)


def _pid_reference(act, pid, k, Ts=None, delay=0):
    """PID+FF on eq 8 (states tau, tau_dot), by hand: continuous ``z' = -tau``,
    ``u = -Kp tau + Ki z - Kd tau_dot``; sampled with the filtered difference
    ``d_j = f d_(j-1) + (1 - f)(tau_j - tau_(j-1))/Ts`` and ``z_(j+1) = z_j - Ts tau_j``."""
    plant = linear_plant(act, float(k))
    if Ts is None:
        K_ = ct.ss([[0.0]], [[-1.0, 0.0]], [[pid.Ki]], [[-pid.Kp, -pid.Kd]])
        return ct.feedback(plant, K_, sign=1).poles()
    f = math.exp(-2 * math.pi * F_C * Ts)
    g = (1 - f) / Ts
    # controller states (tau_prev, d_prev, z), input tau_j (the plant's first output)
    A = [[0.0, 0.0, 0.0], [-g, f, 0.0], [0.0, 0.0, 1.0]]
    B = [[1.0, 0.0], [g, 0.0], [-Ts, 0.0]]
    C = [[pid.Kd * g, -pid.Kd * f, pid.Ki]]
    D = [[-pid.Kp - pid.Kd * g, 0.0]]
    K_ = ct.ss(A, B, C, D, Ts)
    plant_d = ct.c2d(plant, Ts, "zoh")
    if delay:
        plant_d = plant_d * ct.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]], Ts)
    return ct.feedback(plant_d, K_, sign=1).poles()


@pytest.mark.parametrize(("Ts", "delay"), [(None, 0), (1 / 200, 0), (1 / 200, 1), (1 / 500, 1)])
def test_pid_family_has_the_poles_of_a_hand_built_loop(paper_config, laws, Ts, delay):
    pid = laws["pid"]
    ctrl = pid if Ts is None else pid.sampled_at(1 / Ts, F_C)
    fam = _family(paper_config, ctrl, Ts is not None, delay)
    assert fam.states[-1 - delay] == "z"
    for k, Ak in zip(K, fam.A(K), strict=True):
        ours = np.linalg.eigvals(Ak)
        ref = _pid_reference(paper_config.actuator, pid, k, Ts, delay)
        np.testing.assert_allclose(_spectral(ours, fam.sampled), _spectral(ref, fam.sampled),
                                   rtol=1e-9, atol=1e-9)  # fmt: skip


def test_dob_family_has_the_lqr_poles_and_the_q_filter_pole(paper_config, laws):
    """Nominal model = plant: the disturbance estimate decouples at -2 pi f_q."""
    dob = laws["dob"]
    fam = _family(paper_config, dob, False)
    lqr = paper_family(paper_config.actuator, dob.inner, k_min=30.0, k_max=300.0)
    for ours, inner in zip(fam.A(K), lqr.A(K), strict=True):
        expected = np.concatenate([np.linalg.eigvals(inner), [-2 * math.pi * dob.cutoff_hz]])
        np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(ours)),
                                   np.sort_complex(expected), rtol=1e-9)  # fmt: skip


@pytest.mark.parametrize("name", ["pid", "dob", "dob_mismatch", "gs_d"])
@pytest.mark.parametrize("sampled", [False, True])
def test_families_match_the_model_cores_linearisation(paper_config, laws, name, sampled):
    """Poles of the family = poles of the loop the model core linearises from the compiled law
    and plant, at the rest state of the torque where k(tau) is each test stiffness."""
    cfg = paper_config
    if name == "gs_d" and not sampled:
        pytest.skip("gs_d is a sampled-data design")
    ctrl = laws.get(name)
    if name == "dob_mismatch":  # its nominal inertia and friction are not the plant's
        ctrl = laws["dob"].with_options(I_m=1.3 * cfg.actuator.I_m, R_m=0.5 * cfg.actuator.R_m)
    if sampled and not ctrl.sampled:
        ctrl = ctrl.sampled_at(200.0, F_C)
    fam = _family(cfg, ctrl, sampled)
    model = actuator_model(cfg)
    for tau in (0.3, 4.0, 9.0, 12.1):
        k = float(ctrl.profile.k_of_tau(tau))
        ours = np.linalg.eigvals(fam.A(np.array([k]))[0])
        ref = loop_poles(model, ctrl, tau)
        if sampled:  # the model core keeps delay states the family does not need (poles at 0)
            ref = ref[np.abs(ref) > 1e-9]
            ours = ours[np.abs(ours) > 1e-9]
        np.testing.assert_allclose(_spectral(ours, sampled), _spectral(ref, sampled),
                                   rtol=1e-7, atol=1e-9, err_msg=f"{name} tau={tau}")  # fmt: skip


def _error_rate(ctrl_of, cfg, k, *, t_end, window, dt=1e-4):
    """Envelope rate [1/s] of the torque error of the compiled loop on a linear spring of
    stiffness ``k`` after a small step: the log-linear fit of its peaks within ``window``."""
    spring = linear_profile(k, 1.0)
    model = actuator_model(cfg, spring=spring)
    ctrl = ctrl_of(spring)
    res = simulate(model, ctrl, StepSignal(1.0, 1.05, 0.002), n_steps=round(t_end / dt), dt=dt)
    t, e = res.t[0], np.abs(res.tau[0] - 1.05)
    inside = (t >= window[0]) & (t <= window[1])
    peak = np.zeros_like(inside)
    peak[1:-1] = (e[1:-1] > e[:-2]) & (e[1:-1] >= e[2:])
    sel = inside & peak
    assert sel.sum() >= 4  # several oscillation peaks in the window
    return float(np.polyfit(t[sel], np.log(e[sel]), 1)[0])


def test_a_simulation_at_frozen_stiffness_decays_at_the_frozen_abscissa(paper_config):
    """Continuous PID at k = 140 Nm/rad: the compiled loop's error decays at max Re s."""
    cfg, k = paper_config, 140.0
    fam = _family(cfg, pid_controller(cfg, sampled=False), False)
    a = float(np.linalg.eigvals(fam.A(np.array([k]))[0]).real.max())
    rate = _error_rate(lambda s: pid_controller(cfg, profile=s, sampled=False), cfg, k,
                       t_end=1.0, window=(0.1, 0.9))  # fmt: skip
    assert rate == pytest.approx(a, rel=0.03)


def test_a_simulation_at_frozen_stiffness_grows_at_the_frozen_radius(paper_config):
    """PID+FF sampled at 200 Hz is frozen-unstable above ~160 Nm/rad (it is tuned at k_low):
    at 280 Nm/rad the compiled loop's error grows by the spectral radius per sample."""
    cfg, k = paper_config, 280.0
    fam = _family(cfg, pid_controller(cfg, sampled=False).sampled_at(200.0, F_C), True)
    rho = float(np.abs(np.linalg.eigvals(fam.A(np.array([k]))[0])).max())
    assert rho > 1.1
    rate = _error_rate(lambda s: pid_controller(cfg, profile=s, sampled=False).sampled_at(
        200.0, F_C), cfg, k, t_end=0.16, window=(0.04, 0.15))  # fmt: skip
    assert rate == pytest.approx(math.log(rho) * 200.0, rel=0.03)


def test_frozen_verdicts_report_the_worst_damping_and_decay_where_they_occur(paper_config, laws):
    for ctrl, sampled in ((laws["pid"], False), (laws["dob"].sampled_at(200.0, F_C), True)):
        fam = _family(paper_config, ctrl, sampled)
        v = frozen_verdict(fam)
        k = np.linspace(30.0, 300.0, 20_001)
        lam = np.linalg.eigvals(fam.A(k))
        s = np.log(np.where(np.abs(lam) > 1e-300, lam, 1e-300)) / fam.Ts if sampled else lam
        zeta, decay = (-s.real / np.abs(s)).min(axis=1), -s.real.max(axis=1)
        assert v.worst_damping == pytest.approx(zeta.min(), abs=1e-3)
        assert v.k_worst_damping == pytest.approx(k[np.argmin(zeta)], abs=0.5)
        assert v.worst_decay_rate == pytest.approx(decay.min(), rel=1e-3)
        assert v.k_worst_decay == pytest.approx(k[np.argmin(decay)], abs=0.5)
        value = np.abs(lam).max(axis=1) if sampled else lam.real.max(axis=1)
        assert value.max() <= v.bound
        assert v.stable


def test_the_scheduled_n1_of_gs_d_is_what_the_verdict_uses(paper_config, laws):
    """gs_d schedules N1d(k) (3.43 at 30 Nm/rad, 2.09 at 300) with its feed-forward. The same
    design with N1 frozen at its k_min value is another loop: its verdict differs (worst damping
    0.61 at 300 Nm/rad instead of 0.70 at 30), and each verdict's poles are that loop's own
    (the model core's linearisation of each compiled controller)."""
    gd = laws["gs_d"]
    frozen_n1 = gd.with_options(N1=float(gd.N1_at(30.0)))
    assert float(gd.N1_at(300.0)) < 0.7 * float(gd.N1_at(30.0))
    model = actuator_model(paper_config)
    verdicts = {}
    for name, ctrl in (("scheduled", gd), ("frozen", frozen_n1)):
        fam = _family(paper_config, ctrl, True)
        assert fam.states == ("tau", "v")  # sensed rate: no filter states
        verdicts[name] = v = frozen_verdict(fam)
        assert v.stable
        for tau in (0.3, 6.0, 12.2):
            k = float(ctrl.profile.k_of_tau(tau))
            rho = np.abs(np.linalg.eigvals(fam.A(np.array([k]))[0])).max()
            assert rho == pytest.approx(np.abs(loop_poles(model, ctrl, tau)).max(), rel=1e-8)
    s, f = verdicts["scheduled"], verdicts["frozen"]
    assert s.k_worst_damping == pytest.approx(30.0, abs=1.0)
    assert f.k_worst_damping == pytest.approx(300.0, abs=1.0)
    assert f.worst_damping < s.worst_damping - 0.05
    # at the top of the range the two loops differ by their N1 (2.09 vs 3.43): different poles
    k = np.array([300.0])
    a = np.linalg.eigvals(_family(paper_config, gd, True).A(k)[0])
    b = np.linalg.eigvals(_family(paper_config, frozen_n1, True).A(k)[0])
    assert np.abs(np.sort(np.abs(a)) - np.sort(np.abs(b))).max() > 0.02


def test_a_scheduled_n1_under_a_constant_feed_forward_is_refused(paper_config, laws):
    gd = laws["gs_d"]
    constant_ff = gd.with_options(N_FF_offset=None)
    with pytest.raises(ConfigError, match="equilibrium torque moves with k"):
        _family(paper_config, constant_ff, True)


def test_common_lyapunov_matrices_of_pid_and_dob_hold_densely(paper_config, laws):
    """Both continuous loops have a common P: A(k)'P + P A(k) < 0 at 20,000 random k."""
    k = np.random.default_rng(11).uniform(30.0, 300.0, 20_000)
    for name in ("pid", "dob"):
        fam = _family(paper_config, laws[name], False)
        cert = rate_certificate(fam)
        assert cert.common_p, name
        P = cert.P(k)
        A = fam.A(k)
        lam = np.linalg.eigvalsh(np.swapaxes(A, 1, 2) @ P + P @ A)[:, -1]
        assert lam.max() < 0, name


def test_the_dob_at_200hz_rate_certificate_holds_between_its_grid_points(paper_config, laws):
    """The sampled DOB's certificate (Lipschitz constant estimated from dL/dk): its LMIs hold at
    20,000 random stiffnesses and both extreme next stiffnesses, not only on its grids."""
    fam = _family(paper_config, laws["dob"].sampled_at(200.0, F_C), True)
    cert = rate_certificate(fam, target=8e4, rel_tol=0.25)
    assert 5e3 < cert.rate < 8e4
    assert not cert.common_p
    h = cert.rate * fam.Ts
    k = np.random.default_rng(12).uniform(30.0, 300.0, 20_000)
    Ad, P = fam.A(k), cert.P(k)
    assert np.linalg.eigvalsh(P)[:, 0].min() > 0
    for sign in (-1.0, 1.0):
        Q = cert.P(np.clip(k + sign * h, 30.0, 300.0))
        lam = np.linalg.eigvalsh(np.swapaxes(Ad, 1, 2) @ Q @ Ad - P)[:, -1]
        assert lam.max() < 0


def test_a_dob_around_the_gs_lqr_keeps_its_laws_n2_schedule(paper_config):
    dob = dob_controller(paper_config, sampled=False)
    gs = scheduled_controller(paper_config, sampled=False)
    fam = _family(paper_config, dob, False)
    assert fam.info["kind"] == "dob"
    assert fam.info["inner"] == gs.name
    assert fam.info["law"] == "exact"
    assert fam.states == ("tau", "v", "xi")
