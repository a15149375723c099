"""The compiled simulator (issue 8): step batches, the integrator alone, the default Bode study.

Targets, each against a baseline measured in the same run (medians of repeats):

1. 10,000 step scenarios of paper_sim (0.6 s at dt 1e-4, levels spread over 0-9 Nm, gs/low/high),
   as the step study runs them (``step_study(..., record=False)``: guard, rest states, online
   figures, statuses), in at most 2x the time of a hand-written single-purpose compiled kernel of
   the same closed loop (``hand_kernel.py``), and at least 200x faster per scenario than
   python-control ``input_output_response`` on a lean closed-loop function (plain floats and
   ``math``, default solver); peak memory of that run under 1 GiB.
2. The integrator alone (packed batch in, no figures), generic as it is, within 1.2x of the hand
   kernel.
3. The default Bode study (3 plants x 2 offsets x 30 frequencies) at least 25x faster than a
   ``solve_ivp`` (RK45, rtol 1e-6) loop with a lean right-hand side over the same runs (same
   periods, same initial states; every third frequency timed and scaled by 3), and under 0.2 s
   warm.
"""

from __future__ import annotations

import json
import math
import statistics
import subprocess
import sys
import time
from pathlib import Path

import control as ct
import numpy as np
from scipy.integrate import solve_ivp

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))
from _timing import interleaved  # noqa: E402  (a sibling module of the benchmarks)

N_SCENARIOS = 10_002  # 3334 levels x 3 controllers
N_STEPS = 6000
DT = 1e-4
ROUNDS = 5


def _median(fn, repeats: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def _levels(n: int) -> np.ndarray:
    rng = np.random.default_rng(8)
    lo = rng.uniform(0.0, 8.0, n)
    return np.stack([lo, lo + 1.0], axis=1)


def _lean_rhs(cfg, ctrl):
    """The closed loop (eq 7 + the LQR law) on plain floats and ``math``: f(x, ref)."""
    act, p = cfg.actuator, cfg.profile
    n, I_m, R_m, g_m = act.n, act.I_m, act.R_m, act.g_m
    k0, lam = p.k0, p.lam
    N1, N_FF = ctrl.N1, ctrl.N_FF
    if hasattr(ctrl, "schedule"):
        q = ctrl.schedule.params
        c, beta, q2r, two_N1 = q["c"], q["beta"], q["q2_over_R"], 2.0 * q["N1"]

        def n2k(k):
            bk = beta * k
            y = bk * (two_N1 + bk * q2r)
            return y / (math.sqrt(c * c + y) + c) / beta
    else:
        N2 = ctrl.N2_fixed

        def n2k(k):
            return N2 * k

    def f(x, ref):
        a = min(max(x[0] / n / lam, -700.0), 700.0)  # rejected trial steps may overflow
        e, ie = math.exp(a), math.exp(-a)
        tau = 0.5 * k0 * lam * (e - ie)
        k = 0.5 * k0 * (e + ie)
        i = N_FF * ref - N1 * tau - n2k(k) * x[1] / n
        return [x[1], (g_m * i - tau / n - R_m * x[1]) / I_m]

    return f


def _pack_steps(cfg, batch, levels):
    """The packed batch the step study integrates (for timing the integrator alone)."""
    from nsea_control.build import actuator_model
    from nsea_control.sim.signals import FixedMotion, StepSignal
    from nsea_control.sim.simulate import _pack_batch

    model = actuator_model(cfg)
    ref = StepSignal(levels[:, 0], levels[:, 1], 0.05)
    bt = _pack_batch([model] * len(batch), batch, ref, FixedMotion(), np.full(len(batch), DT), None,
                     ids=np.arange(len(batch)))  # fmt: skip
    return bt, bt.x0


def _integrator_alone(batch):
    from nsea_control.sim.integrator import integrate
    from nsea_control.sim.simulate import _outputs

    out = _outputs(batch.dt.size, N_STEPS, (), 1, None, None, batch.dt)
    integrate(batch, out, N_STEPS, 4)
    return out


def _hand(cfg, batch_ctrls, levels, x0, kernel):
    from hand_kernel import fold_params

    params = fold_params(cfg, batch_ctrls)
    out = np.empty(len(batch_ctrls))
    kernel(x0[:, 0].copy(), levels[:, 0].copy(), levels[:, 1].copy(), 0.05, params,
           1.0 / cfg.actuator.n, DT, N_STEPS, out)  # fmt: skip
    return out


def _peak_memory_mb() -> float:
    script = (
        "import resource, numpy as np\n"
        "from nsea_control import load_config, step_study\n"
        f"rng = np.random.default_rng(8); lo = rng.uniform(0.0, 8.0, {N_SCENARIOS // 3})\n"
        "step_study(load_config('paper_sim'), levels=np.stack([lo, lo + 1.0], 1),"
        " record=False, progress=False)\n"
        "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)\n"
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         check=True)  # fmt: skip
    return float(out.stdout.split()[-1])


def _steps_section(cfg) -> tuple[list[str], bool]:
    import hand_kernel

    from nsea_control import step_study
    from nsea_control.build import controllers_from_config

    ctrls = controllers_from_config(cfg)
    lv = _levels(N_SCENARIOS // 3)
    names = [n for n in ctrls for _ in range(lv.shape[0])]
    batch_ctrls = [ctrls[n] for n in names]
    levels = np.tile(lv, (3, 1))
    batch, x0 = _pack_steps(cfg, batch_ctrls, levels)
    kernels = {name: getattr(hand_kernel, name) for name in ("step_batch_scalar",
                                                              "step_batch_lanes")}  # fmt: skip
    for kern in kernels.values():
        _hand(cfg, batch_ctrls[:8], levels[:8], x0[:8], kern)  # compile
    contenders = {
        "study": lambda: step_study(cfg, levels=lv, record=False, progress=False),
        "integrator": lambda: _integrator_alone(batch),
        **{name: (lambda kern=kern: _hand(cfg, batch_ctrls, levels, x0, kern))
           for name, kern in kernels.items()},
    }  # fmt: skip
    timed = interleaved(contenders, ROUNDS)
    study_t, study = timed["study"]
    integ_t, _ = timed["integrator"]
    hand = {name: timed[name] for name in kernels}
    best = min(hand, key=lambda k: hand[k][0])
    hand_t, hand_tau = hand[best]
    final = study.simulation.step["steady_state_error"] + study.tau_to
    agree = float(np.max(np.abs(final - hand_tau)))
    # python-control baseline: 20 scenarios, scaled
    sample = list(range(0, len(batch_ctrls), len(batch_ctrls) // 20))[:20]
    t_grid = np.arange(N_STEPS + 1) * DT

    def ct_run():
        for j in sample:
            f = _lean_rhs(cfg, batch_ctrls[j])
            sys_ = ct.nlsys(lambda t, x, u, p, f=f: f(x, u[0]), None, inputs=1, states=2)
            r = np.where(t_grid >= 0.05, levels[j, 1], levels[j, 0])
            ct.input_output_response(sys_, t_grid, r, X0=x0[j, :2])

    ct_t, _ = _median(ct_run, 1)
    per_study = study_t / len(batch_ctrls)
    per_ct = ct_t / len(sample)
    mem = _peak_memory_mb()
    rows = [
        f"Medians of {ROUNDS} interleaved rounds (study, integrator, both hand layouts in turn).",
        "",
        "| case | time [s] | per scenario [ms] | ratio | target |",
        "|---|---:|---:|---:|---|",
        f"| hand-written kernel ({best.removeprefix('step_batch_')}) | {hand_t:.3f} | "
        f"{1e3 * hand_t / len(batch_ctrls):.4f} | 1 | baseline |",
        f"| integrator alone (packed batch) | {integ_t:.3f} | "
        f"{1e3 * integ_t / len(batch_ctrls):.4f} | {integ_t / hand_t:.2f}x hand | <= 1.2x |",
        f"| step study, {len(batch_ctrls)} scenarios, record=False | {study_t:.3f} | "
        f"{1e3 * per_study:.4f} | {study_t / hand_t:.2f}x hand | <= 2x |",
        f"| python-control input_output_response (20 timed) | {ct_t:.2f} | {1e3 * per_ct:.2f} | "
        f"{per_ct / per_study:,.0f}x slower | >= 200x |",
    ]
    other = {k: v[0] for k, v in hand.items() if k != best}
    notes = [
        f"Other hand layout: {', '.join(f'{k}: {v:.3f} s' for k, v in other.items())}. "
        f"Final torques of the step study and the hand kernel agree to {agree:.1e} Nm. "
        f"Peak memory of the 10,000-scenario step study (fresh process): {mem:.0f} MB "
        "(target < 1024 MB)."
    ]
    ok = (integ_t <= 1.2 * hand_t and study_t <= 2.0 * hand_t and per_ct >= 200 * per_study
          and mem < 1024 and agree < 1e-9)  # fmt: skip
    return [*rows, "", *notes], ok


def _bode_section(cfg) -> tuple[list[str], bool]:
    from nsea_control import tracking_study
    from nsea_control.experiments import _periodic_start, _sine_grid, comparison_plants

    tracking_study(cfg, progress=False)  # warm
    study_t, study = _median(lambda: tracking_study(cfg, progress=False), 5)
    plants = comparison_plants(cfg)
    tp = cfg.tracking
    freqs, offsets = tp.freqs(), np.asarray(tp.offsets_Nm)
    P, L, F = (a.ravel() for a in np.meshgrid(np.arange(3), np.arange(offsets.size),
                                              np.arange(freqs.size), indexing="ij"))  # fmt: skip
    x0 = _periodic_start(cfg, plants, offsets, freqs, (P, L, F), True, tp.amplitude_Nm)
    dt, n_steps, _ = _sine_grid(cfg, freqs[F], [plants[p].controller for p in P])
    timed = np.flatnonzero(F % 3 == 0)

    def ivp_loop():
        for s in timed:
            ctrl, prof = plants[P[s]].controller, plants[P[s]].profile
            f = _lean_rhs_general(cfg, ctrl, prof)
            off, w = offsets[L[s]], 2 * np.pi * freqs[F[s]]
            solve_ivp(lambda t, x, f=f, off=off, w=w: f(x, off + tp.amplitude_Nm * math.sin(w * t)),
                      (0.0, n_steps * dt[s]), x0[s], method="RK45", rtol=1e-6)  # fmt: skip

    with np.errstate(all="ignore"):
        ivp_t, _ = _median(ivp_loop, 1)
    ivp_scaled = ivp_t * P.size / timed.size
    bw = np.nanmax(np.abs(study.bandwidth_hz / study.linearised_bandwidth_hz - 1))
    rows = [
        "| case | time [s] | ratio | target |",
        "|---|---:|---:|---|",
        f"| default tracking_study ({P.size} sine runs, warm) | {study_t:.3f} | 1 | < 0.2 s |",
        f"| solve_ivp RK45 rtol 1e-6 loop ({timed.size} timed, x{P.size / timed.size:g}) | "
        f"{ivp_scaled:.2f} | {ivp_scaled / study_t:.0f}x slower | >= 25x |",
    ]
    notes = [f"Bandwidths within {100 * bw:.1f} % of the linearised loops."]
    return [*rows, "", *notes], study_t < 0.2 and ivp_scaled >= 25 * study_t


def _lean_rhs_general(cfg, ctrl, profile):
    """Lean closed loop for the sinh plant (GS) or a linear SEA (fixed gains)."""
    if hasattr(ctrl, "schedule"):
        return _lean_rhs(cfg, ctrl)
    act = cfg.actuator
    n, I_m, R_m, g_m = act.n, act.I_m, act.R_m, act.g_m
    k, N1, N2, N_FF = float(profile.coeffs[0]), ctrl.N1, ctrl.N2_fixed, ctrl.N_FF

    def f(x, ref):
        tau = k * x[0] / n
        i = N_FF * ref - N1 * tau - N2 * k * x[1] / n
        return [x[1], (g_m * i - tau / n - R_m * x[1]) / I_m]

    return f


def main() -> int:
    from nsea_control import load_config

    cfg = load_config("paper_sim")
    steps, ok1 = _steps_section(cfg)
    bode, ok2 = _bode_section(cfg)
    print("Command: `.venv/bin/python benchmarks/run.py simulation`\n")
    print("### Step batch\n")
    print("\n".join(steps))
    print("\n### Default Bode study\n")
    print("\n".join(bode))
    print(f"\ntargets: {'met' if ok1 and ok2 else 'NOT met'}")
    print(json.dumps({"steps_ok": ok1, "bode_ok": ok2}))
    return 0 if ok1 and ok2 else 1
