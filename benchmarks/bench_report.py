"""Benchmark of ``nsea report``: wall time of the whole study on the shipped ``paper_sim`` config.

Targets: issue 5, under 60 s on the project's 2-core machine, every study included; issue 8,
warm (compiled simulator in the disk cache) under 5 s wall, and cold (first run after install:
an empty compile cache, every kernel compiled) under 60 s. Runs the real command line in a
subprocess (imports included, as a user sees it), ``REPEATS`` times warm and once cold (with
``NUMBA_CACHE_DIR`` pointing at an empty folder), and prints the medians with the per-study times
of the last warm run. ``main()`` returns 0 when the targets are met.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CONFIG = "paper_sim"
REPEATS = 3
TARGET_S = 60.0
WARM_TARGET_S = 5.0
COLD_TARGET_S = 60.0


def _nsea() -> list[str]:
    return [sys.executable, "-m", "nsea_control.cli"]


def run_once(out: Path, env: dict | None = None) -> tuple[float, dict]:
    """Run ``nsea report CONFIG --out out`` once; returns (wall time [s], summary.json)."""
    t0 = time.perf_counter()
    proc = subprocess.run(
        [*_nsea(), "report", CONFIG, "--out", str(out), "--no-progress"],
        capture_output=True,
        text=True,
        check=False,
        env=env,
    )
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"nsea report failed ({proc.returncode}): {proc.stderr[-1000:]}")
    return wall, json.loads((out / "summary.json").read_text())


def _byte_compile() -> None:
    """Write the package's bytecode, as a user's second run finds it (an installed copy, or
    the first run of an editable one, writes it; a machine with PYTHONDONTWRITEBYTECODE never
    would, and its every run would compile the 90 modules a report imports first)."""
    import compileall

    compileall.compile_dir(str(Path(__file__).parents[1] / "nsea_control"), quiet=1)


def main() -> int:
    walls = []
    _byte_compile()
    with tempfile.TemporaryDirectory() as tmp:
        cold, _ = run_once(Path(tmp) / "cold", env={**os.environ, "NUMBA_CACHE_DIR": tmp})
        run_once(Path(tmp) / "warmup")  # the default cache, whatever state it was in
        for i in range(REPEATS):
            wall, summary = run_once(Path(tmp) / f"r{i}")
            walls.append(wall)
    median = statistics.median(walls)
    # in-process breakdown of one run (imports excluded): studies, then figures + page + files
    import nsea_control as nc

    config = nc.load_config(CONFIG)
    t0 = time.perf_counter()
    rep = nc.build_report(config, progress=False)
    t1 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        nc.write_report(rep, tmp)
    t2 = time.perf_counter()
    t_import = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", "import nsea_control.cli"],
        capture_output=True,
        text=True,
        check=False,
    ).stderr.splitlines()
    import_s = next(
        (
            int(line.split("|")[1]) * 1e-6
            for line in t_import
            if line.endswith("| nsea_control.cli")
        ),
        float("nan"),
    )
    ok_warm, ok_cold = median < WARM_TARGET_S, cold < COLD_TARGET_S
    ok = median < TARGET_S and ok_warm and ok_cold
    print(f"`nsea report {CONFIG}` (subprocess, imports included), median of {REPEATS} warm runs;")
    print("cold: one run with an empty compile cache (NUMBA_CACHE_DIR in a fresh folder).")
    print()
    print("| what | time [s] | target |")
    print("| --- | ---: | --- |")
    print(
        f"| whole command, warm (wall) | {median:.2f} | < {WARM_TARGET_S:g} s "
        f"{'met' if ok_warm else 'MISSED'} (issue 5: < {TARGET_S:g} s) |"
    )
    print(
        f"| whole command, cold: compiling every kernel (wall) | {cold:.2f} | "
        f"< {COLD_TARGET_S:g} s {'met' if ok_cold else 'MISSED'} |"
    )
    print(f"| import nsea_control.cli (python -X importtime) | {import_s:.2f} | |")
    print(f"| all studies (in-process `build_report`) | {t1 - t0:.2f} | |")
    print(f"| figures + page + files (in-process `write_report`) | {t2 - t1:.2f} | |")
    for name, st in summary["studies"].items():
        note = st["status"] + (f": {st['reason']}" if st["reason"] else "")
        print(f"| study {name} (last subprocess run) | {st['runtime_s']:.2f} | {note} |")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
