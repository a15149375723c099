"""Benchmark of ``nsea analyze``: wall time on a 10-minute log sampled at 1 kHz (600 000 rows).

Target: issue 10, under 2 s for the whole command (imports, reading, detection, metrics, figures
and files), run as a user runs it: ``python -m nsea_control.cli analyze LOG --out DIR`` in a
subprocess, with the bytecode caches a user's installation has (:data:`USER_ENV`), median of
``REPEATS`` runs after one warm-up (interleaved with as many runs without the caches); beside the
wall time its CPU time (user + system of the command and of its figure processes, which import
matplotlib and draw while the command reads the log: on two free cores the wall time is well
under the CPU time, on a loaded machine it is not). The log is generated once
(:func:`generate_log`, not timed): torque steps, stepped sines at two offsets, a chirp and an
imposed output motion, through a second-order closed loop with the transparency error of a
series-elastic actuator, torque noise 5 mNm and 2 mNm quantisation. Also printed: the in-process
breakdown of one run, and one run with ``--config paper_sim`` (the model simulated for every
test; no target). ``main()`` returns 0 when the target is met.
"""

from __future__ import annotations

import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPEATS = 5
TARGET_S = 2.0
RATE_HZ = 1000.0
MINUTES = 10.0


def _reference(rate_hz: float, minutes: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Reference torque [Nm] and output angle [rad] of the generated protocol."""
    dt = 1.0 / rate_hz
    ref: list[np.ndarray] = []
    q: list[np.ndarray] = []

    def hold(level, seconds):
        n = round(seconds / dt)
        ref.append(np.full(n, float(level)))
        q.append(np.zeros(n))

    def sine(offset, amp, f, periods):
        tt = np.arange(round(periods / f / dt)) * dt
        ref.append(offset + amp * np.sin(2 * np.pi * f * tt))
        q.append(np.zeros(tt.size))

    for _ in range(2):  # stepped sines at two offsets
        for offset in (0.0, 9.0):
            hold(offset, 0.5)
            for f in np.geomspace(1.0, 40.0, 12):
                sine(offset, 1.0, f, 6)
            hold(offset, 0.5)
    hold(5.0, 0.5)  # a logarithmic chirp 1 -> 40 Hz over 60 s
    tt = np.arange(round(60.0 / dt)) * dt
    k = np.log(40.0) / 60.0
    ref.append(5.0 + np.sin(2 * np.pi * (np.exp(k * tt) - 1) / k))
    q.append(np.zeros(tt.size))
    hold(5.0, 0.5)
    for f in (2.0, 5.0, 10.0, 20.0):  # imposed output motion, 0.5 rad/s, at 2 Nm
        tt = np.arange(round(6 / f / dt)) * dt
        w = 2 * np.pi * f
        ref.append(np.full(tt.size, 2.0))
        q.append(0.5 / w * (1 - np.cos(w * tt)))
    levels = [0.0, 1.0, 5.0, 9.0, 4.0, 0.0, -2.0, 2.0]
    j = 0
    n_total = round(minutes * 60.0 / dt)
    while sum(r.size for r in ref) < n_total:  # steps fill the rest
        hold(levels[j % len(levels)], 0.5)
        j += 1
    r, qq = np.concatenate(ref)[:n_total], np.concatenate(q)[:n_total]
    return np.arange(n_total) * dt, r, qq


def generate_log(path: Path, *, rate_hz: float = RATE_HZ, minutes: float = MINUTES,
                 seed: int = 0) -> int:  # fmt: skip
    """Write the benchmark log to ``path``; returns its number of rows."""
    from scipy.signal import bilinear, lfilter

    t, ref, q = _reference(rate_hz, minutes)
    wn, zeta = 2 * np.pi * 10.0, 0.6  # closed-loop torque response
    b, a = bilinear([wn**2], [1.0, 2 * zeta * wn, wn**2], fs=rate_hz)
    tau = lfilter(b, a, ref - ref[0], zi=None) + ref[0]
    q_dot = np.gradient(q, t)
    tau = tau - 0.4 * lfilter(*bilinear([1.0], [1 / (2 * np.pi * 15.0), 1.0], fs=rate_hz), q_dot)
    rng = np.random.default_rng(seed)
    tau = np.round((tau + rng.normal(0.0, 0.005, t.size)) / 0.002) * 0.002
    data = np.column_stack([t, ref, tau, q])
    np.savetxt(path, data, delimiter=",", header="t_s,tau_ref_Nm,tau_Nm,q_rad", comments="",
               fmt=["%.4f", "%.6g", "%.4f", "%.6g"])  # fmt: skip
    return int(t.size)


def _child_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


USER_ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
"""The environment of a user's shell: Python keeps its bytecode caches (this machine's
environment sets ``PYTHONDONTWRITEBYTECODE=1``, so every process compiles the project's modules
again; an installed package has its caches from the install)."""


def _run(log: Path, out: Path, *extra: str, env=None) -> tuple[float, float, dict]:
    """One ``nsea analyze`` subprocess: (wall [s], CPU user + system [s], summary.json)."""
    cpu0, t0 = _child_cpu(), time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "nsea_control.cli", "analyze", str(log),
                           "--out", str(out), *extra], capture_output=True, text=True,
                          check=False, env=USER_ENV if env is None else env)  # fmt: skip
    wall, cpu = time.perf_counter() - t0, _child_cpu() - cpu0
    if proc.returncode != 0:
        raise RuntimeError(f"nsea analyze failed ({proc.returncode}): {proc.stderr[-1000:]}")
    return wall, cpu, json.loads((out / "summary.json").read_text())


def _stages(log: Path, out: Path) -> dict[str, float]:
    """CPU time [s] of each stage of one run, in-process (imports excluded)."""
    import nsea_control.plotting  # noqa: F401 - imported before the figures are timed
    from nsea_control._io import OutputDir
    from nsea_control.commands._figures import draw_figures
    from nsea_control.commands.analyze import LOG_FIGURE, _figure_jobs, _write_tables
    from nsea_control.logs import detect_tests, measure_tests, read_log, resample_log
    from nsea_control.logs.analysis import LogAnalysis
    from nsea_control.logs.measures import LogMetrics

    times = {}
    clock = time.process_time
    t0 = clock()
    raw = read_log(log)
    times["read the CSV (read_log)"] = clock() - t0
    t0 = clock()
    uniform = resample_log(raw)
    detection = detect_tests(uniform)
    times["uniform grid and detection"] = clock() - t0
    t0 = clock()
    empty = LogAnalysis(uniform, detection, LogMetrics("measured", (), (), ()))
    measured = measure_tests(detection.tests, empty.windows(), source="measured")
    times["figures of merit of every test"] = clock() - t0
    result = LogAnalysis(uniform, detection, measured)
    t0 = clock()
    data = result.to_dict()
    times["summary records (bandwidths)"] = clock() - t0
    with OutputDir(out) as staged:
        t0 = clock()
        _write_tables(staged, result, data)
        times["CSV tables"] = clock() - t0
        t0 = clock()
        log_figure = [(LOG_FIGURE[0], staged.path_for(LOG_FIGURE[1]))]
        draw_figures(result, log_figure + _figure_jobs(staged, result))
        times["figures (3 PNG, drawn here one after the other)"] = clock() - t0
    return times


def _import_seconds(code: str) -> float:
    """CPU time of ``code`` (imports) in a fresh interpreter [s], median of 3."""
    runs = []
    for _ in range(3):
        proc = subprocess.run([sys.executable, "-c", f"import time; t = time.process_time(); "
                               f"{code}; print(time.process_time() - t)"], capture_output=True,
                              text=True, check=True, env=USER_ENV)  # fmt: skip
        runs.append(float(proc.stdout.split()[-1]))
    return statistics.median(runs)


BASE_IMPORTS = "import numpy, nsea_control.cli, nsea_control.logs"
"""What the command's own process imports before any work (no matplotlib, no scipy)."""
FIGURE_IMPORTS = "import matplotlib; matplotlib.use('Agg'); import nsea_control.plotting"
"""What its figure process imports on top, while the first one reads and analyses the log."""


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "log_10min_1khz.csv"
        rows = generate_log(log)
        _run(log, Path(tmp) / "warmup")  # also writes the bytecode caches
        walls, cpus, uncached = [], [], []
        for i in range(REPEATS):
            wall, cpu, summary = _run(log, Path(tmp) / f"r{i}")
            walls.append(wall)
            cpus.append(cpu)
            uncached.append(_run(log, Path(tmp) / f"n{i}", env=dict(os.environ,
                                 PYTHONDONTWRITEBYTECODE="1"))[0])  # fmt: skip
        imports = _import_seconds(BASE_IMPORTS)
        figure_imports = _import_seconds(BASE_IMPORTS + "; " + FIGURE_IMPORTS)
        stages = _stages(log, Path(tmp) / "inproc")
        cfg_wall, _, cfg_summary = _run(log, Path(tmp) / "cfg", "--config", "paper_sim")
        size_mb = log.stat().st_size / 1e6
    median = statistics.median(walls)
    ok = median < TARGET_S
    kinds = ", ".join(f"{k} {sum(x['kind'] == k for x in summary['tests'])}"
                      for k in summary["detected"])  # fmt: skip
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"`nsea analyze LOG` on a generated {MINUTES:g}-minute {RATE_HZ / 1e3:g} kHz log "
          f"({rows} rows, {size_mb:.1f} MB; tests found: {kinds}), subprocess with imports, "
          f"median of {REPEATS} runs after a warm-up (load average {load:.2f} at the "
          "end).")  # fmt: skip
    print()
    print("| what | time [s] | target |")
    print("| --- | ---: | --- |")
    print(f"| whole command (wall, min {min(walls):.2f}, max {max(walls):.2f}) | {median:.2f} | "
          f"< {TARGET_S:g} s {'met' if ok else 'MISSED'} |")  # fmt: skip
    print(f"| whole command, CPU time (user + system) | {statistics.median(cpus):.2f} | |")
    print(f"| whole command without bytecode caches (PYTHONDONTWRITEBYTECODE=1, wall) | "
          f"{statistics.median(uncached):.2f} | |")  # fmt: skip
    print(f"| imports of the command's process: numpy, nsea_control.cli and .logs (CPU) | "
          f"{imports:.2f} | |")  # fmt: skip
    print(f"| imports of the figure process on top: matplotlib, nsea_control.plotting (CPU, "
          f"during the reading) | {max(figure_imports - imports, 0.0):.2f} | |")  # fmt: skip
    for name, seconds in stages.items():
        print(f"| {name} (in-process, CPU) | {seconds:.2f} | |")
    print(f"| whole command with --config paper_sim (wall, one run) | {cfg_wall:.2f} | none |")
    print()
    print(
        f"With --config: {len(cfg_summary['comparison'])} figures compared between "
        "measurement and model (every test simulated)."
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
