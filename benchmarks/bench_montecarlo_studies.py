"""Cost per sample of the Monte Carlo studies (issue 13 item 2): step, bode, gap offsets.

Local mode (this process, both cores), chunks of 16 samples, medians of 2 runs after a warm-up.
The step study is paper_sim's (3 levels x 3 controllers, 0.6 s at dt 1e-4); the bode study is
every step controller tracking ``offset + 1 Nm sin`` at the 2 tracking offsets and 30
frequencies (0.5-60 Hz, 6 periods each). The 'low' controller at 9 Nm (stiff region) needs
``sine_max_dt_s = 1.5 ms`` with the I_m spread (the run refuses 4 ms, naming the field), the
scheduled controller alone runs at the default 4 ms. The gap-offset rows time the step study of
prototype_box with and without ``gap_offset_mm`` (per-sample slice-model spring tables).
"""

from __future__ import annotations

import statistics
import time

SPREAD = ["uncertainty.I_m_rel=0.2", "uncertainty.R_m_rel=0.3", "uncertainty.g_m_rel=0.05",
          "uncertainty.chunk_samples=16"]  # fmt: skip
GS = "experiments.step.controllers=['gs']"
RUNS = [  # name, config, studies, samples, overrides
    ("step (9 scenarios)", "paper_sim", "step", 64, ()),
    ("bode, 3 controllers, sine_max_dt_s 1.5 ms (180 scenarios)", "paper_sim", "bode", 16,
     ("simulation.sine_max_dt_s=1.5e-3",)),
    ("bode, gs only, default 4 ms (60 scenarios)", "paper_sim", "bode", 32, (GS,)),
    ("bode, gs only, 10 frequencies (20 scenarios)", "paper_sim", "bode", 32,
     (GS, "experiments.tracking.n_freqs=10")),
    ("prototype_box step, I_m spread (9 scenarios)", "prototype_box", "step", 32, ()),
    ("prototype_box step, I_m and gap offset 0.05 mm", "prototype_box", "step", 32,
     ("uncertainty.gap_offset_mm=0.05",)),
]  # fmt: skip


def _time(name, studies, n, extra, repeats=2) -> float:
    from nsea_control import load_config
    from nsea_control.studies.montecarlo import montecarlo_study

    cfg = load_config(name, [*SPREAD, *extra])
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        montecarlo_study(cfg, n, seed=1, studies=studies)
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> int:
    for _, config, studies, _, extra in RUNS:  # compile / load the kernels of every run
        _time(config, studies, 2, extra, repeats=1)
    rows = ["| run | samples | median time [s] | per sample [ms] | x step |",
            "|---|---:|---:|---:|---:|"]  # fmt: skip
    base = None
    for name, config, studies, n, extra in RUNS:
        t = _time(config, studies, n, extra)
        per = 1e3 * t / n
        base = per if base is None else base
        rows.append(f"| {name} | {n} | {t:.2f} | {per:.1f} | {per / base:.1f} |")
    print("Command: `.venv/bin/python benchmarks/run.py montecarlo_studies`\n")
    print("\n".join(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
