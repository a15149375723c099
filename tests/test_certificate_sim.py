"""Issue 12, item 4, on the non-linear simulator: the certificate is honest both ways.

Certified loops: every continuous loop of ``paper_sim`` (GS with the exact, fit and lut laws,
the fixed low and high LQRs) runs ONE batched :func:`~nsea_control.sim.simulate` of adversarial
references, one table per scenario: the largest steps between low and high torque, square waves
and sine bursts at the largest amplitude whose peak torque keeps k inside the certified range
[30, 300] Nm/rad, some with the output moving at the config's output speed bound. Every scenario
stays bounded and converges, and the certificate's own ``V = x' P(k) x`` (``x = (tau - r,
alpha_dot)``, the exact LPV state of :mod:`nsea_control.analysis.lpv`) never rises while the
reference is constant.

The bad schedule: N2 scaled by 0.1 (as ``_bad_family`` of ``test_certificate_lmi.py``), built as a
real :class:`~nsea_control.controllers.GainScheduledLQR` on the power fit. Frozen-stable and not
certified. What the non-linear plant shows is narrower than the LPV surrogate's divergence:

- with the output fixed and the reference piecewise constant the loop cannot grow: ``k`` moves
  only with the deflection, and ``alpha'' + D(alpha) alpha' + K (tau(alpha) - r) = 0`` with
  ``D = c + beta k N2(k) > 0`` has the energy ``alpha'^2/2 + K int (tau - r) d alpha`` as a
  Lyapunov function; the bad loop converges after steps of +-6 Nm (its light damping, zeta ~
  0.08, overshoots them to ~31 Nm: a frozen-time property, not the certificate's subject);
- stiffness made to vary from outside, by the output shaken at 28 Hz (near twice the loop's
  natural frequency; 2.7-3 rad/s, 5-6 times the config's example output bound, deflection rates
  within the actuator's 11.1 rad/s) with k over 44-272 Nm/rad at up to 2e4 Nm/(rad s), 28 times
  the bad schedule's certified 724: the start-up ring near the natural frequency, which a
  frozen-stable loop damps, locks at f/2 and grows (parametric resonance; f/2 component 2.2-2.7x,
  torque swing 1.5-1.9x in 2.5 s), then leaves the range (k up to ~460) where the spring's
  hardening bounds it: it does not diverge. The certified GS loop under the same motion keeps a
  small periodic response at f and nothing at f/2.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from nsea_control.analysis import UNIFORM, frozen_verdict, paper_family, rate_certificate
from nsea_control.build import (
    actuator_model,
    fixed_gain_controller,
    profile_from_config,
    scheduled_controller,
)
from nsea_control.controllers import GainScheduledLQR
from nsea_control.sim import SineVelocityMotion, TableSignal, simulate
from nsea_control.studies import certify_study

CERTIFIED = ("gs-exact", "gs-fit", "gs-lut", "low", "high")
DT = 1e-4  # [s]
T_END = 1.4  # [s]: adversarial phase [T0, T1), then a constant reference to the end
T0, T1 = 0.05, 0.65
STEP_TIMES = (T0, 0.2, 0.35, 0.5, T1)
MOTION_HZ = {"steps + motion 5 Hz": 5.0, "steps + motion 20 Hz": 20.0}
KINDS = ("steps", "square 10 ms", "square 25 ms", "square 50 ms", "sine 5 Hz", "sine 10 Hz",
         "sine 20 Hz", *MOTION_HZ)  # fmt: skip
# Reference amplitude T [Nm] per controller group and kind: the largest (bisection, floored to
# 0.1 Nm) whose peak torque stays below 12.0 Nm, 0.33 Nm inside |tau| = 12.33 Nm where k reaches
# 300 Nm/rad. A fast square wave or sine needs a reference beyond that (the loop cannot follow it):
# what is bounded is the torque, and k, which the test checks.
AMPLITUDE_NM = {
    "gs": (9.9, 21.3, 13.3, 9.9, 11.1, 12.5, 19.5, 9.8, 9.7),
    "low": (12.0, 23.9, 20.0, 14.2, 14.9, 19.4, 23.9, 11.9, 11.7),
    "high": (7.1, 17.3, 10.7, 7.0, 9.5, 8.4, 15.3, 7.0, 6.7),
}
RECORD = ("tau", "tau_ref", "alpha", "omega", "q_dot")


def _reference(kind: str, T: float, t: np.ndarray) -> np.ndarray:
    """The reference of a kind at times ``t``: 0 until T0, the adversarial phase, then T/2."""
    if kind.startswith("steps"):
        levels = np.array([0.0, T, -T, T, -T, 0.5 * T])
        return levels[np.searchsorted(STEP_TIMES, t + 1e-12, side="right")]
    if kind.startswith("square"):
        half = float(kind.split()[1]) * 1e-3
        phase = np.where(np.floor((t - T0) / half + 1e-9) % 2 == 0, T, -T)
    else:
        phase = T * np.sin(2 * np.pi * float(kind.split()[1]) * (t - T0))
    return np.where(t < T0 - 1e-12, 0.0, np.where(t >= T1 - 1e-12, 0.5 * T, phase))


def _switches(kind: str) -> np.ndarray:
    if kind.startswith("steps"):
        return np.array(STEP_TIMES)
    if kind.startswith("square"):
        return np.arange(T0, T1 + 1e-9, float(kind.split()[1]) * 1e-3)
    return np.array([T0, T1])


def _table(kinds, amplitudes) -> TableSignal:
    """One row per scenario on common times: a 0.25 ms grid (sines) plus every switch ``t_s``
    with ``t_s - 1e-7`` (a jump that acts from the grid time ``t_s`` on, as a step signal)."""
    switches = np.concatenate([_switches(k) for k in kinds])
    times = np.unique(np.concatenate([np.arange(0.0, T_END + 1e-9, 2.5e-4), switches,
                                      switches - 1e-7]))  # fmt: skip
    return TableSignal(
        times, np.stack([_reference(k, a, times) for k, a in zip(kinds, amplitudes, strict=True)])
    )


@pytest.fixture(scope="module")
def study(paper_config):
    return certify_study(paper_config, CERTIFIED, sampled=False)


@pytest.fixture(scope="module")
def adversarial(paper_config, study):
    """The one batched run: every certified controller x every adversarial kind."""
    records = {r.controller: r for r in study.records}
    assert all(records[c].every_motion for c in CERTIFIED)  # what the batch puts to the test
    opts = paper_config.controller
    ctrls = {
        f"gs-{law}": scheduled_controller(paper_config, law=law, name=f"gs-{law}", sampled=False)
        for law in ("exact", "fit", "lut")
    }
    ctrls["low"] = fixed_gain_controller(paper_config, opts.k_low, name="low", sampled=False)
    ctrls["high"] = fixed_gain_controller(paper_config, opts.k_high, name="high", sampled=False)
    scen = [(c, j, k) for c in CERTIFIED for j, k in enumerate(KINDS)]
    amps = [AMPLITUDE_NM[c.split("-")[0]][j] for c, j, _ in scen]
    kinds = [k for _, _, k in scen]
    motion = SineVelocityMotion(
        np.array([study.physical.max_output_speed_rad_s if k in MOTION_HZ else 0.0 for k in kinds]),
        np.array([MOTION_HZ.get(k, 1.0) for k in kinds]),
    )
    ref = _table(kinds, amps)
    res = simulate(actuator_model(paper_config, output="imposed"), [ctrls[c] for c, _, _ in scen],
                   ref, n_steps=round(T_END / DT), dt=DT, motion=motion, record=RECORD,
                   labels=[f"{c} {k}" for c, _, k in scen])  # fmt: skip
    profile = profile_from_config(paper_config)
    n = paper_config.actuator.n
    v = res.records["omega"] / n - res.records["q_dot"]  # alpha_dot [rad/s]
    k = profile.k(res.alpha)
    x = np.stack([res.tau - res.tau_ref, v], axis=-1)
    V = np.empty_like(k)
    for j, (c, _, _) in enumerate(scen):
        P = records[c].deflection_rate.P(k[j])
        V[j] = np.einsum("ti,tij,tj->t", x[j], P, x[j])
    t = res.t[0]
    mid = np.stack([np.interp(t[:-1] + DT / 2, ref.times, row) for row in ref.values])
    const = (res.tau_ref[:, 1:] == res.tau_ref[:, :-1]) & (mid == res.tau_ref[:, :-1])
    return {"res": res, "scen": scen, "v": v, "k": k, "V": V, "t": t, "const": const,
            "records": records, "physical": study.physical,
            "motion": np.array([kd in MOTION_HZ for kd in kinds])}  # fmt: skip


def test_the_batch_sweeps_the_range_as_fast_as_the_actuator_inside_the_certificates(adversarial):
    a = adversarial
    res, k, v, phys = a["res"], a["k"], a["v"], a["physical"]
    assert res.success, res.message
    # every scenario sweeps k over the certified interval and stays inside it
    assert np.all(k.min(axis=1) < 30.0 + 1e-6)
    assert np.all(k.max(axis=1) > 0.95 * phys.k_max)
    assert np.all(k.max(axis=1) <= phys.k_max)
    # deflection rates: within each certificate's own bound (any rate for a common P) ...
    for j, (c, _, _) in enumerate(a["scen"]):
        assert np.abs(v[j]).max() <= a["records"][c].deflection_rate.rate
    # ... and, per controller, up to the fastest the actuator can make (motor / n + output; the
    # model has no voltage limit, so some runs go beyond it, still inside the certificates)
    for c in CERTIFIED:
        rows = [j for j, (name, _, _) in enumerate(a["scen"]) if name == c]
        assert np.abs(v[rows]).max() > 0.95 * phys.max_deflection_rate, c
    kdot = np.abs(np.diff(k, axis=1)) / DT
    assert kdot.max() > 0.3 * phys.nu_max  # peak |dk/dalpha| and peak |alpha_dot| never coincide
    assert np.abs(res.records["q_dot"][a["motion"]]).max() == pytest.approx(
        phys.max_output_speed_rad_s, rel=1e-6
    )


def test_no_certified_loop_diverges_and_every_one_converges(adversarial):
    a = adversarial
    res = a["res"]
    err = res.tau - res.tau_ref
    assert not res.nonfinite.any()
    assert not res.hit_range_limit.any()
    fixed = ~a["motion"]
    assert np.abs(err[fixed, -1]).max() < 1e-6  # [Nm], from errors of up to ~30 Nm
    # imposed motion: after the reference stops, the error settles to its periodic response
    for j in np.flatnonzero(a["motion"]):
        m = round(1.0 / MOTION_HZ[a["scen"][j][2]] / DT)  # one period of the motion
        last, before = err[j, -m:], err[j, -2 * m : -m]
        assert np.abs(last - before).max() < 1e-4
        assert np.abs(last).max() < 0.5  # [Nm]: the transparency error at 0.5 rad/s


def test_the_certificates_lyapunov_function_decreases_along_the_non_linear_runs(adversarial):
    """While the reference is constant (and the output still), ``x' = A(k) x`` holds exactly
    with k from the simulated deflection: V must not rise, at any of ~10^5 steps per run."""
    a = adversarial
    V, const = a["V"], a["const"]
    checked = 0
    for j in np.flatnonzero(~a["motion"]):
        Vj = V[j]
        live = const[j] & (Vj[:-1] > 1e-16 * Vj.max())  # above roundoff of tau - r
        dV = np.diff(Vj)[live]
        assert np.all(dV <= 1e-9 * Vj[:-1][live]), a["scen"][j]
        checked += live.sum()
        hold = a["t"] >= T1
        assert Vj[-1] < 1e-12 * Vj[hold][0]
    assert checked > 0.4 * const[~a["motion"]].size  # the rest: sines, or V at roundoff


# --- the bad schedule ------------------------------------------------------------------------
@pytest.fixture(scope="module")
def bad(paper_config):
    """GS-LQR on the power fit with N2 scaled by 0.1: a real controller object."""
    fit = scheduled_controller(paper_config, law="fit", sampled=False)
    s = fit.schedule
    assert s.form == "power"  # N2 = c0 + c1 k^p: scaling c0 and c1 scales N2 exactly
    params = {**s.params, "c0": 0.1 * s.params["c0"], "c1": 0.1 * s.params["c1"]}
    scaled = dataclasses.replace(s, params=params, lut_N2=0.1 * s.lut_N2)
    ctrl = dataclasses.replace(fit, schedule=scaled, name="gs-N2x0.1")
    assert isinstance(ctrl, GainScheduledLQR)
    k = np.linspace(30.0, 300.0, 7)
    np.testing.assert_allclose(ctrl.N2(k), 0.1 * fit.N2(k), rtol=1e-14)
    return ctrl


@pytest.fixture(scope="module")
def bad_family(paper_config, bad):
    return paper_family(paper_config.actuator, bad, k_min=30.0, k_max=300.0)


@pytest.fixture(scope="module")
def bad_cert(bad_family, study):
    return rate_certificate(bad_family, UNIFORM, target=study.physical.nu_max, rel_tol=0.25)


def test_the_bad_schedule_is_frozen_stable_and_not_certified(bad_family, bad_cert, study):
    frozen = frozen_verdict(bad_family)
    assert frozen.stable
    assert frozen.worst_damping < 0.1
    # frozen-stable well beyond the range too: what grows below is not a frozen instability
    assert frozen_verdict(dataclasses.replace(bad_family, k_max=1500.0)).stable
    assert not bad_cert.certified
    assert bad_cert.rate < 0.1 * study.physical.nu_max


def _amplitude(y: np.ndarray, t: np.ndarray, f: float) -> float:
    """Amplitude of the component at ``f`` [Hz] over whole periods of ``f``."""
    return float(2 * np.abs(np.mean((y - y.mean()) * np.exp(-2j * np.pi * f * t))))


def test_fast_stiffness_changes_grow_an_oscillation_of_the_bad_schedule_only(
    paper_config, bad, bad_family, bad_cert, study
):
    gs = scheduled_controller(paper_config, sampled=False, name="gs-exact")
    # (controller, tau_ref [Nm], output speed amplitude [rad/s], frequency [Hz])
    cases = [(c, o, a, 28.0) for c in (bad, gs) for o, a in ((5.0, 2.7), (4.5, 3.0))]
    # and the bad loop with the output fixed after steps of +-6 Nm (it overshoots to ~31 Nm;
    # at +-9.9 Nm, the gs loop's, it reaches the spring's end)
    cases += [(bad, 0.0, 0.0, 1.0)]
    steps = _table(["steps"], [6.0])
    ref = TableSignal(steps.times, np.stack([np.full(steps.times.size, c[1]) for c in cases[:4]]
                                            + [steps.values[0]]))  # fmt: skip
    T = 2.5
    res = simulate(actuator_model(paper_config, output="imposed"), [c[0] for c in cases], ref,
                   n_steps=round(T / DT), dt=DT, record=RECORD,
                   motion=SineVelocityMotion(np.array([c[2] for c in cases]),
                                             np.array([c[3] for c in cases])))  # fmt: skip
    assert not res.nonfinite.any()  # grows, but the spring's hardening bounds it
    t = res.t[0]
    profile = profile_from_config(paper_config)
    v = res.records["omega"] / paper_config.actuator.n - res.records["q_dot"]
    phys = study.physical
    decay, cert_rate = frozen_verdict(bad_family).worst_decay_rate, bad_cert.rate
    for j, (ctrl, _, _, f) in enumerate(cases[:4]):
        n_win = round(8 / f / DT)  # 4 periods of f/2
        early, late = slice(0, n_win), slice(-n_win, None)
        tau = res.tau[j]
        ptp_early, ptp_late = np.ptp(tau[early]), np.ptp(tau[late])
        sub_early = _amplitude(tau[early], t[early], f / 2)
        sub_late = _amplitude(tau[late], t[late], f / 2)
        assert np.abs(v[j]).max() < phys.max_deflection_rate  # rates the actuator can make
        if ctrl is bad:
            k = profile.k(res.alpha[j, early])
            assert k.min() > 30.0 - 1e-9
            assert k.max() < phys.k_max  # it starts inside the certified range ...
            kdot = np.abs(np.diff(k)).max() / DT
            assert kdot > 10 * cert_rate  # ... far faster than certified, within the actuator
            assert kdot < phys.nu_max
            # the start-up transient rings near the natural frequency ~ f/2; a frozen-stable
            # loop would damp it by exp(-decay t) (< 1e-3 here); it grows and locks at f/2
            assert math.exp(-decay * (t[-1] - t[n_win])) < 1e-3
            assert sub_late > 2 * sub_early
            assert sub_late > 3.0  # [Nm]
            assert ptp_late > 1.4 * ptp_early  # the torque oscillation grows
            assert profile.k(res.alpha[j, late]).max() > phys.k_max  # and leaves the range
        else:  # the certified loop: its periodic response at f, nothing at f/2
            assert ptp_late < 1.05 * ptp_early
            assert sub_late < 0.01
    # output fixed, reference piecewise constant: the bad loop converges (energy argument)
    err = res.tau[4] - res.tau_ref[4]
    assert not res.hit_range_limit[4]
    assert np.abs(err[t > 2.4]).max() < 1e-3
