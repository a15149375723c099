"""The actuator as built against the paper's ideal plant (issue 9, speed target).

A 1,002-scenario step batch of ``prototype_200hz`` (334 levels spread over -4..3 Nm, +1 Nm
steps, gs/low/high, 0.6 s at dt 1e-4) with every extension on: motor electrics with a PI current
loop at 10 kHz and its limits, Coulomb/Stribeck friction, encoders, the controller sampled at
200 Hz; against the same batch on the paper's ideal plant (ideal current source, viscous
friction, exact sensing, continuous controller, no current limit). Both in one run, repeats
interleaved, medians; the whole step study (``step_study(..., record=False)``) and the compiled
integrator alone. Target: at most 3x.
"""

from __future__ import annotations

import json

import numpy as np
from _timing import interleaved

N_LEVELS = 334
REPEATS = 3
TARGET = 3.0
ALL_ON = ["drive.rate_hz=10000", "friction.tau_c_Nm=0.002", "friction.tau_s_Nm=0.003",
          "friction.w_s_rad_s=1", "friction.w_eps_rad_s=0.02"]  # fmt: skip
IDEAL = [
    "drive.kind='ideal'",
    "drive.current_limit_A=inf",
    "controller.sampled=false",
    "controller.current_limit_A=inf",
    "sensors.motor_cpr=0",
    "sensors.output_cpr=0",
]
COMMAND = ".venv/bin/python benchmarks/run.py as_built"


def _levels() -> np.ndarray:
    lo = np.random.default_rng(9).uniform(-4.0, 3.0, N_LEVELS)
    return np.stack([lo, lo + 1.0], axis=1)


def _packed(cfg, lv, profile):
    """The step study's packed batch and its integrator call (no figures, no statuses)."""
    from nsea_control._jit import state_template
    from nsea_control.build import actuator_model, controllers_from_config
    from nsea_control.experiments import _step_grid
    from nsea_control.sim.integrator import integrate
    from nsea_control.sim.signals import FixedMotion, StepSignal
    from nsea_control.sim.simulate import _outputs, _pack_batch

    ctrls = list(controllers_from_config(cfg, profile=profile).values())
    batch = [c for c in ctrls for _ in range(lv.shape[0])]
    levels = np.tile(lv, (len(ctrls), 1))
    dt, n_steps, t_step = _step_grid(cfg, batch)
    model = actuator_model(cfg, spring=profile)
    bt = _pack_batch([model] * len(batch), batch, StepSignal(levels[:, 0], levels[:, 1], t_step),
                     FixedMotion(), np.full(len(batch), dt), None,
                     ids=np.arange(len(batch)))  # fmt: skip
    size = len(state_template(model.n_states))
    return lambda: integrate(bt, _outputs(len(batch), n_steps, (), 1, None, None, bt.dt),
                             n_steps, size)  # fmt: skip


def main() -> int:
    from nsea_control import load_config, step_study
    from nsea_control.build import extensions_text, profile_from_config

    lv = _levels()
    cfgs = {"all extensions on": load_config("prototype_200hz", ALL_ON),
            "paper's ideal plant": load_config("prototype_200hz", IDEAL)}  # fmt: skip
    profile = profile_from_config(cfgs["all extensions on"])
    for cfg in cfgs.values():  # warm: compile, fill the caches
        step_study(cfg, levels=lv[:4], record=False, progress=False, profile=profile)
    studies = {f"study: {k}": (lambda c=c: step_study(c, levels=lv, record=False, progress=False,
                                                      profile=profile))
               for k, c in cfgs.items()}  # fmt: skip
    integrators = {f"integrator: {k}": _packed(c, lv, profile) for k, c in cfgs.items()}
    timed = interleaved({**studies, **integrators}, REPEATS)
    print(f"`{COMMAND}`; {3 * N_LEVELS} scenarios, medians of {REPEATS} interleaved repeats\n")
    print("| composition | step study [s] | ratio | integrator alone [s] | ratio | statuses |")
    print("|---|---:|---:|---:|---:|---|")
    base_s = timed["study: paper's ideal plant"][0]
    base_i = timed["integrator: paper's ideal plant"][0]
    ratios = {}
    for k, cfg in cfgs.items():
        t_s, study = timed[f"study: {k}"]
        t_i = timed[f"integrator: {k}"][0]
        counts: dict[str, int] = {}
        for s in study.status:
            counts[s] = counts.get(s, 0) + 1
        ratios[k] = t_s / base_s
        print(f"| {extensions_text(cfg)} | {t_s:.3f} | {t_s / base_s:.2f}x | {t_i:.3f} | "
              f"{t_i / base_i:.2f}x | {json.dumps(counts)} |")  # fmt: skip
    met = ratios["all extensions on"] <= TARGET
    print(f"\ntarget <= {TARGET:g}x on the step study: {'met' if met else 'NOT met'}")
    return 0 if met else 1
