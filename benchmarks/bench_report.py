"""Benchmark of ``nsea report``: wall time of the whole study on the shipped ``paper_sim`` config.

Target (issue 5): under 60 s on the project's 2-core machine, every study included. Runs the
real command line in a subprocess (imports included, as a user sees it), ``REPEATS`` times, and
prints the median with the per-study times of the last run. ``main()`` returns 0 when the target
is met.
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CONFIG = "paper_sim"
REPEATS = 3
TARGET_S = 60.0


def _nsea() -> list[str]:
    return [sys.executable, "-m", "nsea_control.cli"]


def run_once(out: Path) -> tuple[float, dict]:
    """Run ``nsea report CONFIG --out out`` once; returns (wall time [s], summary.json)."""
    t0 = time.perf_counter()
    proc = subprocess.run(
        [*_nsea(), "report", CONFIG, "--out", str(out), "--no-progress"],
        capture_output=True,
        text=True,
        check=False,
    )
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"nsea report failed ({proc.returncode}): {proc.stderr[-1000:]}")
    return wall, json.loads((out / "summary.json").read_text())


def main() -> int:
    walls = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(REPEATS):
            wall, summary = run_once(Path(tmp) / f"r{i}")
            walls.append(wall)
    median = statistics.median(walls)
    ok = median < TARGET_S
    print(f"`nsea report {CONFIG}` (subprocess, imports included), median of {REPEATS}:")
    print()
    print("| what | time [s] | target |")
    print("| --- | ---: | --- |")
    print(f"| whole command (wall) | {median:.2f} | < {TARGET_S:g} s {'met' if ok else 'MISSED'} |")
    print(f"| all studies (inside) | {summary['runtime_s']:.2f} | |")
    for name, st in summary["studies"].items():
        note = st["status"] + (f": {st['reason']}" if st["reason"] else "")
        print(f"| study {name} | {st['runtime_s']:.2f} | {note} |")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
