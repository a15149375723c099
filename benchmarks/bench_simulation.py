"""Simulation studies (issue 4): batch steps, one step, the default Bode study.

Targets, each against a baseline measured in the same run (medians of repeats):

1. 1,000 step scenarios (0.6 s each, levels and controllers mixed) in at most 1/50 of the time
   of 1,000 python-control ``input_output_response`` runs of the same closed loop (20 runs timed
   and scaled), with a torque error below 1e-6 Nm against a tight ``solve_ivp`` reference.
2. One step response not slower than scipy ``solve_ivp`` (RK45, rtol 1e-6) at equal or better
   accuracy (both measured against the tight reference).
3. The default Bode study (2 offsets x 30 frequencies x 3 plants) in under 2 s and at least 10x
   faster than a ``solve_ivp`` (RK45, rtol 1e-6) loop over the same points (a sixth of the
   frequencies timed, every fifth one, and scaled by 5).
"""

from __future__ import annotations

import statistics
import time

import control as ct
import numpy as np
from scipy.integrate import solve_ivp


def _median(fn, repeats: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def _closed_loop_rhs(actuator, profile, ctrl):
    """Closed loop (eq 7 + control law) for scipy: f(t, x, tau_ref)."""
    n, I_m, R_m, g_m = actuator.n, actuator.I_m, actuator.R_m, actuator.g_m

    def f(t, x, ref):
        alpha = x[0] / n
        alpha_dot = x[1] / n
        i = float(ctrl.current(ref, alpha, alpha_dot))
        tau = float(profile.tau(alpha, extrapolate=True))
        return [x[1], (g_m * i - tau / n - R_m * x[1]) / I_m]

    return f


def _closed_loop_iosys(actuator, profile, ctrl):
    """The same closed loop as a python-control NonlinearIOSystem, input tau_ref."""
    f = _closed_loop_rhs(actuator, profile, ctrl)

    def updfcn(t, x, u, params):
        return f(t, x, u[0])

    def outfcn(t, x, u, params):
        return [float(profile.tau(x[0] / actuator.n, extrapolate=True))]

    return ct.nlsys(updfcn, outfcn, inputs=["tau_ref"], states=["theta", "omega"], outputs=["tau"])


def main() -> int:
    # the adaptive baselines' rejected trial steps overflow the sinh profile: keep quiet
    with np.errstate(all="ignore"):
        return _run()


def _run() -> int:
    from nsea_control import load_config, tracking_study
    from nsea_control.controllers import controllers_from_config
    from nsea_control.experiments import comparison_plants
    from nsea_control.simulate import StepSignal, equilibrium_state, simulate

    cfg = load_config("paper_sim")
    act = cfg.actuator
    ctrls = controllers_from_config(cfg, ["gs", "low", "high"])
    profile = ctrls["gs"].profile
    rows: list[tuple[str, str, str, str]] = []
    ok = True

    # --- 1. batch of 1000 steps --------------------------------------------------------------
    B = 1000
    rng = np.random.default_rng(4)
    names = ["gs", "low", "high"]
    batch = [ctrls[names[j % 3]] for j in range(B)]
    lo = rng.uniform(-10.0, 9.0, B)
    hi = lo + rng.choice([-1.0, 1.0], B) * rng.uniform(0.2, 1.0, B)
    ref = StepSignal(lo, hi, 0.05)
    T = np.arange(6001) * 1e-4
    t_batch, res = _median(
        lambda: simulate(act, profile, batch, ref, n_steps=6000, dt=1e-4, n_scenarios=B), 3
    )
    # accuracy on 20 scenarios against DOP853 at rtol 1e-10
    sub = np.arange(0, B, B // 20)
    tight = simulate(
        act, profile, [batch[j] for j in sub], StepSignal(lo[sub], hi[sub], 0.05),
        n_steps=6000, dt=1e-4, method="solve_ivp", record_every=10,
    )  # fmt: skip
    err_batch = float(np.abs(res.tau[sub, ::10] - tight.tau).max())

    def io_runs(k: int) -> None:
        for j in range(k):
            c = batch[j]
            sys = _closed_loop_iosys(act, profile, c)
            x0 = [float(v) for v in equilibrium_state(act, profile, lo[j])]
            ct.input_output_response(sys, T, np.where(T >= 0.05, hi[j], lo[j]), X0=x0)

    t_io20, _ = _median(lambda: io_runs(20), 1)
    t_io = t_io20 * B / 20
    ratio1 = t_io / t_batch
    ok1 = ratio1 >= 50 and err_batch < 1e-6
    ok &= ok1
    rows.append(
        (
            "1000 steps, batch RK4 (dt 0.1 ms)",
            f"{t_batch:.2f} s",
            f"input_output_response x1000 (20 timed): {t_io:.0f} s",
            f"{ratio1:.0f}x faster (target >= 50x); max error {err_batch:.1e} Nm (< 1e-6)",
        )
    )

    # --- 2. one step response ----------------------------------------------------------------
    gs = ctrls["gs"]
    f = _closed_loop_rhs(act, profile, gs)
    x0 = [float(v) for v in equilibrium_state(act, profile, 9.0)]
    one_ref = StepSignal(np.array([9.0]), np.array([10.0]), 0.05)
    ref_tight = simulate(act, profile, gs, one_ref, n_steps=6000, dt=1e-4, method="solve_ivp")

    def rk45():
        return solve_ivp(
            lambda t, x: f(t, x, 10.0 if t >= 0.05 else 9.0),
            (0.0, 0.6),
            x0,
            method="RK45",
            rtol=1e-6,
            t_eval=T,
        )

    t_rk45, sol = _median(rk45, 7)
    err_rk45 = float(np.abs(profile.tau(sol.y[0] / act.n) - ref_tight.tau[0]).max())
    dt1 = 5e-4
    t_one, one = _median(
        lambda: simulate(act, profile, gs, one_ref, n_steps=round(0.6 / dt1), dt=dt1), 7
    )
    err_one = float(np.abs(one.tau[0] - ref_tight.tau[0, ::5]).max())
    ok2 = t_one <= t_rk45 and err_one <= err_rk45
    ok &= ok2
    rows.append(
        (
            f"one step, RK4 (dt {dt1 * 1e3:g} ms)",
            f"{1e3 * t_one:.1f} ms, error {err_one:.1e} Nm",
            f"solve_ivp RK45 rtol 1e-6: {1e3 * t_rk45:.1f} ms, error {err_rk45:.1e} Nm",
            f"{t_rk45 / t_one:.2f}x (target >= 1x at <= error)",
        )
    )

    # --- 3. default bode study -----------------------------------------------------------------
    t_bode, study = _median(lambda: tracking_study(cfg, progress=False), 3)
    plants = comparison_plants(cfg)
    sim = cfg.simulation
    periods = sim.settle_periods + sim.measure_periods
    freqs = study.freqs_hz[::5]

    def ivp_loop():
        for p in plants:
            fp = _closed_loop_rhs(act, p.profile, p.controller)
            for off in study.offsets:
                x0p = [float(v) for v in equilibrium_state(act, p.profile, off)]
                for fr in freqs:
                    w = 2 * np.pi * fr
                    amp = cfg.tracking.amplitude_Nm
                    solve_ivp(
                        lambda t, x, fp=fp, off=off, w=w, amp=amp: fp(
                            t, x, off + amp * np.sin(w * t)
                        ),
                        (0.0, periods / fr),
                        x0p,
                        method="RK45",
                        rtol=1e-6,
                    )

    t_loop6, _ = _median(ivp_loop, 1)
    t_loop = t_loop6 * study.freqs_hz.size / freqs.size
    ratio3 = t_loop / t_bode
    ok3 = t_bode < 2.0 and ratio3 >= 10
    ok &= ok3
    lin_dev = float(np.max(np.abs(study.bandwidth_hz / study.linearised_bandwidth_hz - 1)))
    rows.append(
        (
            "default bode study (180 sine runs)",
            f"{t_bode:.2f} s (target < 2 s)",
            f"solve_ivp RK45 loop (36 timed, x5): {t_loop:.1f} s",
            f"{ratio3:.0f}x faster (target >= 10x); bandwidths within "
            f"{100 * lin_dev:.1f} % of the linearised loops",
        )
    )

    print("| case | nsea-control | baseline (same run) | result |")
    print("| --- | --- | --- | --- |")
    for r in rows:
        print("| " + " | ".join(r) + " |")
    print(f"\nTargets met: {'yes' if ok else 'NO'} (batch {ok1}, single {ok2}, bode {ok3})")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
