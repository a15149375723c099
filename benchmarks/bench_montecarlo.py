"""Monte Carlo throughput (issue 13): local, Dask LocalCluster with 1 and 2 workers, chunk overhead.

Scenarios are ``samples x 3 levels x 3 controllers`` step runs of paper_sim (0.6 s at dt 1e-4,
I_m, R_m, g_m spread). The target of the issue is 100,000 scenarios under 60 s locally on this
2-core machine; the run here times a tenth of it and extrapolates linearly (the work is
embarrassingly parallel in chunks). The per-chunk overhead is the time of a run cut into many
one-sample chunks minus the same run in one chunk, per extra chunk; from it, the chunk size that
keeps the overhead under 5 % and the throughput expected on 100 workers.
"""

from __future__ import annotations

import json
import math
import statistics
import time

SPREAD = ["uncertainty.I_m_rel=0.2", "uncertainty.R_m_rel=0.3", "uncertainty.g_m_rel=0.05"]
N_SAMPLES = 1112  # x 9 = 10,008 scenarios
REPEATS = 3


def _cfg(chunk: int):
    from nsea_control import load_config

    return load_config("paper_sim", overrides=[*SPREAD, f"uncertainty.chunk_samples={chunk}"])


def _time(n, chunk, scheduler="local", repeats=REPEATS) -> float:
    from nsea_control.studies.montecarlo import montecarlo_study

    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        montecarlo_study(_cfg(chunk), n, seed=1, scheduler=scheduler)
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> int:
    _time(4, 4, repeats=1)  # compile / load the kernels
    local = _time(N_SAMPLES, 256)
    one = _time(N_SAMPLES, 256, "local:1", repeats=1)
    two = _time(N_SAMPLES, 256, "local:2", repeats=1)
    n_over = 48
    whole = _time(n_over, n_over)
    split = _time(n_over, 1)
    overhead = max(split - whole, 0.0) / (n_over - 1)
    per_sample = local / N_SAMPLES
    chunk_5pct = max(1, math.ceil(overhead / (0.05 * per_sample)))
    scen = N_SAMPLES * 9
    projected_100k = local * 100_000 / scen
    w1 = scen / one
    rows = [
        "| run | scenarios | median time [s] | throughput [scenarios/s] |",
        "|---|---:|---:|---:|",
        f"| local (this process, both cores), chunks of 256 samples | {scen} | {local:.2f} | "
        f"{scen / local:,.0f} |",
        f"| Dask LocalCluster, 1 worker (1 run) | {scen} | {one:.2f} | {w1:,.0f} |",
        f"| Dask LocalCluster, 2 workers (1 run) | {scen} | {two:.2f} | {scen / two:,.0f} |",
    ]
    print("Command: `.venv/bin/python benchmarks/run.py montecarlo`\n")
    print("\n".join(rows))
    print()
    print(f"Per-chunk overhead (local, {n_over} one-sample chunks vs one chunk): "
          f"{1e3 * overhead:.1f} ms; one sample (9 scenarios) costs {1e3 * per_sample:.1f} ms, so "
          f"chunks of >= {chunk_5pct} samples keep the overhead under 5 %.")  # fmt: skip
    print(f"Expected on 100 single-core workers with such chunks: ~{100 * w1 * 0.95:,.0f} "
          "scenarios/s (1-worker throughput x 100 x 0.95; the scheduler's own limits not "
          "measured here).")  # fmt: skip
    ok = projected_100k < 60.0
    print(f"\n100,000 scenarios locally (linear in the scenarios): {projected_100k:.0f} s "
          f"(target < 60 s) -> {'met' if ok else 'NOT met'}")  # fmt: skip
    print(json.dumps({"montecarlo_ok": ok}))
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
