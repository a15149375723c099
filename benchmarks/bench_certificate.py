"""Benchmark of the stability certificate (issue 12) on the shipped ``paper_sim`` config.

Target: the certificate of ``paper_sim``, continuous and 200 Hz (frozen verdicts and rate
certificates of GS exact/fit/lut, low and high), under 30 s on the project's 2-core machine.
Measured two ways, ``REPEATS`` times each, medians printed: the computation in-process
(``certify_study``), and the real command line ``nsea certify`` in a subprocess (imports and the
two figures included, as a user sees it). Also timed, for information: the 200 Hz loop on
[30, 250] Nm/rad, where it is frozen-stable, so that its LMIs are solved too. ``main()`` returns
0 when the target is met.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CONFIG = "paper_sim"
REPEATS = 3
TARGET_S = 30.0


def _timed(func) -> tuple[float, object]:
    t0 = time.perf_counter()
    out = func()
    return time.perf_counter() - t0, out


def _cli_once(out: Path) -> float:
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "nsea_control.cli", "certify", CONFIG, "--out", str(out)],
        capture_output=True,
        text=True,
        check=False,
    )
    if proc.returncode != 0:
        raise RuntimeError(f"nsea certify failed ({proc.returncode}): {proc.stderr[-1000:]}")
    return time.perf_counter() - t0


def main() -> int:
    from nsea_control.studies import certify_study

    study_times, study = [], None
    for _ in range(REPEATS):
        t, study = _timed(lambda: certify_study(CONFIG))
        study_times.append(t)
    with tempfile.TemporaryDirectory() as tmp:
        cli_times = [_cli_once(Path(tmp) / f"run{j}") for j in range(REPEATS)]
    t_sub, sub = _timed(lambda: certify_study(CONFIG, continuous=False, k_range=(30.0, 250.0)))
    median_study, median_cli = statistics.median(study_times), statistics.median(cli_times)
    print("| run | what | median [s] | repeats |")
    print("|---|---|---:|---:|")
    print(f"| `certify_study('{CONFIG}')` | 5 controllers x (continuous, 200 Hz): frozen "
          f"verdicts + LMI certificates | {median_study:.2f} | {REPEATS} |")  # fmt: skip
    print(f"| `nsea certify {CONFIG}` (subprocess) | the same + imports, CSV, JSON, 2 figures | "
          f"{median_cli:.2f} | {REPEATS} |")  # fmt: skip
    print(f"| `certify_study(..., continuous=False, k_range=(30, 250))` | 200 Hz loops where "
          f"frozen-stable: their LMIs solved (information) | {t_sub:.2f} | 1 |")  # fmt: skip
    print("\n| controller | mode | solves | LMI time [s] | verdict |")
    print("|---|---|---:|---:|---|")
    for r in (*study.records, *sub.records):
        certs = [c for c in (r.deflection_rate, r.stiffness_rate) if c is not None]
        solves = sum(c.n_solves for c in certs)
        lmi = sum(c.runtime_s for c in certs)
        print(f"| {r.controller} | {r.mode} [{r.frozen.k_min:g}, {r.frozen.k_max:g}] | "
              f"{solves} | {lmi:.2f} | {r.verdict} |")  # fmt: skip
    ok = median_study < TARGET_S and median_cli < TARGET_S
    print(
        f"\ntarget: certificate of {CONFIG} (continuous and 200 Hz) < {TARGET_S:g} s: "
        f"{median_study:.2f} s in-process, {median_cli:.2f} s via the CLI -> "
        f"{'met' if ok else 'NOT MET'}"
    )
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
