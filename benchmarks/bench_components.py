"""What each model component of the actuator as built (issue 9) costs when it is on.

A 1,000-scenario step batch of paper_sim (334 levels spread over 0-9 Nm, +1 Nm steps, gs/low/high,
0.6 s at dt 1e-4), run on the paper's plant and on the same plant with each component on, all in
one run, repeats interleaved, medians. Two timings per composition: the whole step study
(``step_study(..., record=False)``: guard, rest states, online figures, statuses) and the compiled
integrator alone on the packed batch. Ratios are against the paper's plant of the same run.

Components: Coulomb + Stribeck friction (tau_c 2 mNm, tau_s 3 mNm at the motor, w_s 1 rad/s,
w_eps 0.02 rad/s: the steps still settle); a load (J_L 0.01 kg m^2, b_L 0.05 Nms/rad, k_env
200 Nm/rad, tau_d 0.5 Nm: an environment spring, so that every level has a rest state); both
together; the motor electrics with a PI current loop sampled at 10 kHz (the example motor of
``[motor]``, 1 kHz current bandwidth: two more states and a sample every step); and ten times the
friction (tau_s 30 mNm, 1.3 Nm at the output), where the LQR without
integral action leaves most steps outside their 2 % band: the same compiled work, but the study
then linearises the loop of every unsettled scenario for its status.
"""

from __future__ import annotations

import json
import statistics
import time

import numpy as np

N_LEVELS = 334  # x 3 controllers = 1002 scenarios
N_STEPS = 6000
DT = 1e-4
REPEATS = 3
FRICTION = ["friction.tau_c_Nm=0.002", "friction.tau_s_Nm=0.003", "friction.w_s_rad_s=1",
            "friction.w_eps_rad_s=0.02"]  # fmt: skip
HEAVY = ["friction.tau_c_Nm=0.02", "friction.tau_s_Nm=0.03", "friction.w_s_rad_s=1",
         "friction.w_eps_rad_s=0.02"]  # fmt: skip
LOAD = ["load.J_L=0.01", "load.b_L=0.05", "load.k_env=200", "load.tau_d_Nm=0.5"]
DRIVE = ["drive.kind='current_loop'", "drive.rate_hz=10000", "drive.bandwidth_hz=1000"]
CASES = {
    "paper plant (eq 7)": [],
    "+ Coulomb/Stribeck friction": FRICTION,
    "+ load (J_L, b_L, k_env, tau_d)": LOAD,
    "+ friction + load": FRICTION + LOAD,
    "+ motor electrics, PI current loop at 10 kHz": DRIVE,
    "+ 10x friction (steps not settled)": HEAVY,
}


def _levels() -> np.ndarray:
    rng = np.random.default_rng(8)
    lo = rng.uniform(0.0, 8.0, N_LEVELS)
    return np.stack([lo, lo + 1.0], axis=1)


def _prepare(cfg, lv):
    """The packed batch of the step study's scenarios and its state size."""
    from nsea_control._jit import state_template
    from nsea_control.build import actuator_model, controllers_from_config
    from nsea_control.sim.signals import FixedMotion, StepSignal
    from nsea_control.sim.simulate import _outputs, _pack_batch

    ctrls = list(controllers_from_config(cfg).values())
    batch = [c for c in ctrls for _ in range(lv.shape[0])]
    levels = np.tile(lv, (len(ctrls), 1))
    model = actuator_model(cfg)
    ref = StepSignal(levels[:, 0], levels[:, 1], 0.05)
    bt = _pack_batch([model] * len(batch), batch, ref, FixedMotion(), np.full(len(batch), DT),
                     None, ids=np.arange(len(batch)))  # fmt: skip
    size = len(state_template(model.n_states))
    return bt, size, lambda: _outputs(len(batch), N_STEPS, (), 1, None, None, bt.dt)


def measure(configs: dict, lv: np.ndarray, repeats: int):
    """Medians over ``repeats`` interleaved rounds of the step study and of the integrator alone
    per config, and the study's status counts: ``(study [s], integrator [s], statuses)``, each a
    dict by config name (shared by bench_gearbox and bench_sensors)."""
    from nsea_control import step_study
    from nsea_control.sim.integrator import integrate

    packed = {name: _prepare(cfg, lv) for name, cfg in configs.items()}
    for cfg in configs.values():  # warm: compile every state size, fill the caches
        step_study(cfg, levels=lv[:4], record=False, progress=False)
    study_t: dict[str, list[float]] = {n: [] for n in configs}
    integ_t: dict[str, list[float]] = {n: [] for n in configs}
    statuses: dict[str, dict[str, int]] = {}
    for _ in range(repeats):
        for name, cfg in configs.items():
            t0 = time.perf_counter()
            study = step_study(cfg, levels=lv, record=False, progress=False)
            study_t[name].append(time.perf_counter() - t0)
            values, counts = np.unique(study.status, return_counts=True)
            statuses[name] = dict(zip(values.tolist(), counts.tolist(), strict=True))
            bt, size, outputs = packed[name]
            out = outputs()
            t0 = time.perf_counter()
            integrate(bt, out, N_STEPS, size)
            integ_t[name].append(time.perf_counter() - t0)
    med_s = {n: statistics.median(v) for n, v in study_t.items()}
    med_i = {n: statistics.median(v) for n, v in integ_t.items()}
    return med_s, med_i, statuses


def print_table(
    command: str,
    med_s: dict,
    med_i: dict,
    statuses: dict,
    *,
    repeats: int,
    bases: dict | None = None,
    states: dict | None = None,
) -> None:
    """The Markdown table of :func:`measure`'s figures and the ratios as JSON; each row's ratio
    is against ``bases[name]`` (default: the first row)."""
    first = next(iter(med_s))
    bases = bases or {}
    print(f"Command: `.venv/bin/python benchmarks/run.py {command}`\n")
    print(f"{3 * N_LEVELS} step scenarios (paper_sim, 0.6 s at dt 1e-4, gs/low/high), medians of "
          f"{repeats} interleaved repeats, one run.\n")  # fmt: skip
    col = " states |" if states else ""
    print(f"| composition |{col} step study [s] | ratio | integrator alone [s] | ratio | "
          "statuses |")  # fmt: skip
    print("|---|" + ("---:|" if states else "") + "---:|---:|---:|---:|---|")
    ratios = {}
    for name in med_s:
        b = bases.get(name) or first
        ratios[name] = (med_s[name] / med_s[b], med_i[name] / med_i[b])
        st = ", ".join(f"{k} {v}" for k, v in statuses[name].items())
        cell = f" {states[name]} |" if states else ""
        print(f"| {name} |{cell} {med_s[name]:.3f} | {ratios[name][0]:.2f}x | "
              f"{med_i[name]:.3f} | {ratios[name][1]:.2f}x | {st} |")  # fmt: skip
    print(
        json.dumps(
            {
                "study_ratio": {n: round(r[0], 3) for n, r in ratios.items()},
                "integrator_ratio": {n: round(r[1], 3) for n, r in ratios.items()},
            }
        )
    )


def main() -> int:
    from nsea_control import load_config
    from nsea_control.build import actuator_model

    lv = _levels()
    configs = {name: load_config("paper_sim", over) for name, over in CASES.items()}
    med_s, med_i, statuses = measure(configs, lv, REPEATS)
    states = {name: actuator_model(cfg).n_states for name, cfg in configs.items()}
    print_table("components", med_s, med_i, statuses, repeats=REPEATS, states=states)
    return 0
