"""The datasheet (issue 11, speed targets).

The default torque-bandwidth map of ``paper_sim`` (10 preloads x 6 amplitudes x 30 frequencies,
non-linear; target under 10 s) and the whole ``nsea datasheet prototype_200hz`` (its map with the
8 kHz current loop, sampled controller, encoders and limits, the other topics, HTML and PDF;
target under 60 s). Medians of interleaved repeats (the datasheet once per round).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

from _timing import interleaved

REPEATS = 3
COMMAND = ".venv/bin/python benchmarks/run.py datasheet"


def _datasheet() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        nsea = Path(sys.executable).with_name("nsea")
        subprocess.run([str(nsea), "datasheet", "prototype_200hz", "--out", f"{tmp}/ds",
                        "--no-progress"], check=True, capture_output=True)  # fmt: skip


def main() -> int:
    from nsea_control.studies.torque_bandwidth import torque_bandwidth_map

    torque_bandwidth_map("paper_sim", progress=False)  # warm the compiled code
    timed = interleaved({
        "map": lambda: torque_bandwidth_map("paper_sim", progress=False),
        "datasheet": _datasheet,
    }, REPEATS)  # fmt: skip
    m, d = timed["map"][0], timed["datasheet"][0]
    print("| what | median [s] | target [s] |\n| --- | --- | --- |")
    print(f"| torque-bandwidth map, paper_sim, 10 x 6 x 30 | {m:.2f} | 10 |")
    print(f"| nsea datasheet prototype_200hz (process, warm cache) | {d:.2f} | 60 |")
    print(f"\n(`{COMMAND}`)")
    return 0 if (m <= 10 and d <= 60) else 1
